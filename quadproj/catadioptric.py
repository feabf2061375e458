"""The whole catadioptric camera: world points -> mirror -> pinhole pixels, and pixels -> reflected rays.

Frames: world; mirror (X_world = mirror_R X_mirror + mirror_t, the mirror's axis is its z); camera
(x_cam = R X_world + t, OpenCV). Lengths in the caller's unit (metres in the docs).
"""
from dataclasses import dataclass

import numpy as np

from .device import resolve_device
from .errors import as_finite_vector3, as_points
from .forward import forward_project
from .groundtruth import first_hit, mirror_normals
from .mirror import Mirror
from .pinhole import PinholeCamera, _as_rotation
from .status import Status


@dataclass
class CatadioptricProjection:
    """Result of ``CatadioptricCamera.project``.

    pixels: (N, 2) float64, OpenCV pixel coordinates (0, 0 = centre of the top-left pixel); NaN where invalid.
    valid: (N,) bool. mirror_points: (N, 3) world coordinates of the reflection points (NaN where invalid).
    status: (N,) int32 quadproj.Status (BEHIND_CAMERA, OUTSIDE_IMAGE added to the mirror's codes).
    """

    pixels: np.ndarray
    valid: np.ndarray
    mirror_points: np.ndarray
    status: np.ndarray


@dataclass
class Rays:
    """Result of ``CatadioptricCamera.backproject``: origins (N, 3) on the mirror and unit directions (N, 3) of
    the reflected rays, world coordinates; valid (N,) bool (NaN rows where the pixel's ray misses the mirror)."""

    origins: np.ndarray
    directions: np.ndarray
    valid: np.ndarray


class CatadioptricCamera:
    """A pinhole camera looking at one quadric mirror placed by X_world = mirror_R X_mirror + mirror_t."""

    def __init__(self, mirror, camera, mirror_R=None, mirror_t=None):
        if not isinstance(mirror, Mirror):
            raise ValueError(f"mirror must be a quadproj.Mirror; got {type(mirror).__name__}")
        if not isinstance(camera, PinholeCamera):
            raise ValueError(f"camera must be a quadproj.PinholeCamera; got {type(camera).__name__}")
        self.mirror = mirror
        self.camera = camera
        self.mirror_R = np.eye(3) if mirror_R is None else _as_rotation(mirror_R, "mirror_R")
        self.mirror_t = np.zeros(3) if mirror_t is None else as_finite_vector3(mirror_t, "mirror_t")

    def to_mirror(self, points_world):
        """World (N, 3) -> mirror frame (N, 3)."""
        return (np.asarray(points_world, dtype=np.float64) - self.mirror_t) @ self.mirror_R

    def to_world(self, points_mirror):
        """Mirror frame (N, 3) -> world (N, 3)."""
        return np.asarray(points_mirror, dtype=np.float64) @ self.mirror_R.T + self.mirror_t

    def project(self, points_world, *, device=None):
        """World points (N, 3) -> pixels: the exact reflection on the mirror, then the pinhole with distortion.

        Invalid where the mirror shows no reflection of the point (see forward_project), where that reflection is
        behind the camera (Status.BEHIND_CAMERA) or outside the image (Status.OUTSIDE_IMAGE).
        """
        points_world = as_points(points_world, "points_world")
        cop = self.to_mirror(self.camera.center[None])[0]
        result = forward_project(self.to_mirror(points_world), cop, self.mirror, device=device)
        mirror_world = self.to_world(result.mirror_points)
        pixels, in_front = self.camera.project(mirror_world)
        status = result.status.copy()
        ok = result.valid
        behind = ok & ~in_front
        status[behind] = Status.BEHIND_CAMERA
        outside = ok & in_front & ~self.camera.in_image(np.nan_to_num(pixels, nan=-1.0))
        status[outside] = Status.OUTSIDE_IMAGE
        valid = ok & ~behind & ~outside
        pixels[~valid] = np.nan
        mirror_world[~valid] = np.nan
        return CatadioptricProjection(pixels, valid, mirror_world, status)

    def backproject(self, pixels, *, device=None):
        """Pixels (N, 2) -> the camera ray's first hit on the clipped mirror and the reflected unit direction.

        Computed on the host with numpy (no root finding: a ray-quadric intersection); ``device`` is checked and
        reserved for a device kernel.
        """
        resolve_device(device)
        pixels = np.asarray(pixels, dtype=np.float64)
        if pixels.ndim != 2 or pixels.shape[1] != 2:
            from .errors import ShapeError

            raise ShapeError("pixels", "(N, 2)", tuple(pixels.shape))
        rays_world = self.camera.pixel_rays(pixels)
        origin = self.to_mirror(self.camera.center[None])[0]
        directions = rays_world @ self.mirror_R  # to the mirror frame (a direction: no translation)
        t = first_hit(np.broadcast_to(origin, directions.shape), directions, self.mirror)
        valid = np.isfinite(t) & np.all(np.isfinite(directions), axis=1)
        hits = origin + np.where(valid, t, np.nan)[:, None] * directions
        n = mirror_normals(np.where(valid[:, None], hits, 1.0), self.mirror)
        reflected = directions - 2 * np.einsum("ij,ij->i", directions, n)[:, None] * n
        origins = self.to_world(hits)
        out_dirs = reflected @ self.mirror_R.T
        origins[~valid] = np.nan
        out_dirs[~valid] = np.nan
        return Rays(origins, out_dirs, valid)
