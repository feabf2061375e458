"""Several mirrors seen by one pinhole camera (the multi-mirror rigs of the paper)."""
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from .catadioptric import CatadioptricCamera
from ..core.array_types import ArrayLike, BoolArray, Device, FloatArray, IntArray
from ..core.errors import ShapeError, as_points
from ..engine.rig import forward_project_mirrors
from ..geometry.rays import first_hit
from ..core.tables import Status


@dataclass
class RigProjection:
    """Result of ``CatadioptricRig.project``: pixels (M, N, 2), valid (M, N), mirror_points (M, N, 3) world,
    status (M, N): row m is the image of every point in mirror m (NaN where that mirror shows none)."""

    pixels: FloatArray
    valid: BoolArray
    mirror_points: FloatArray
    status: IntArray


@dataclass
class RigRays:
    """Result of ``CatadioptricRig.backproject``: mirror_index (N,) int (-1 where the pixel sees no mirror),
    origins and unit directions (N, 3) of the reflected rays, world coordinates, valid (N,)."""

    mirror_index: np.ndarray
    origins: FloatArray
    directions: FloatArray
    valid: BoolArray


class CatadioptricRig:
    """Mirrors (each a CatadioptricCamera with its own mirror and pose) that share one pinhole camera.

    The mirrors are assumed not to hide one another from the camera or from the points.
    """

    def __init__(self, cameras: Iterable[CatadioptricCamera]) -> None:
        try:
            cameras = list(cameras)
        except TypeError:
            cameras = []
        if not cameras or not all(isinstance(c, CatadioptricCamera) for c in cameras):
            raise ValueError("CatadioptricRig needs a non-empty list of quadproj.CatadioptricCamera")
        first = cameras[0].camera
        for index, cat in enumerate(cameras[1:], start=1):
            other = cat.camera
            same = (np.array_equal(other.K, first.K) and np.array_equal(other.dist, first.dist)
                    and np.array_equal(other.R, first.R) and np.array_equal(other.t, first.t)
                    and (other.width, other.height) == (first.width, first.height))
            if not same:
                raise ValueError(f"mirror {index} is seen by a different pinhole camera than mirror 0; a rig has one")
        self.mirrors = cameras
        self.camera = first

    def project(self, points_world: ArrayLike, *, device: Device = None, threads: int | None = None,
                fused: bool = True) -> RigProjection:
        """World points (N, 3) -> their image in every mirror: a RigProjection with leading axis M.

        ``fused`` True (default): per mirror one fused kernel (CatadioptricCamera.project, kernels/dense_project.py)
        does the whole walk, world point to pixel. False: all mirrors' reflections in one launch
        (forward_project_mirrors), then the pinhole in host numpy (the path before the fused kernel; the same
        answers to ~1e-11 px). ``threads``: CPU threads (fused only)."""
        points_world = as_points(points_world, "points_world")
        if fused:
            result = None
            for m, cat in enumerate(self.mirrors):  # one mirror's arrays at a time, not M of them and their stack
                part = cat.project(points_world, device=device, threads=threads)
                if result is None:
                    result = RigProjection(*(np.empty((len(self.mirrors),) + getattr(part, name).shape,
                                                      getattr(part, name).dtype)
                                             for name in ("pixels", "valid", "mirror_points", "status")))
                for name in ("pixels", "valid", "mirror_points", "status"):
                    getattr(result, name)[m] = getattr(part, name)
            return result
        points = np.stack([cat.to_mirror(points_world) for cat in self.mirrors])
        cops = [cat.to_mirror(self.camera.center[None])[0] for cat in self.mirrors]
        mirror_points, valid, status = forward_project_mirrors(points, cops, [c.mirror for c in self.mirrors],
                                                               device=device)
        pixels = np.full(points.shape[:2] + (2,), np.nan)
        world = np.full(points.shape, np.nan)
        for m, cat in enumerate(self.mirrors):
            world[m] = cat.to_world(mirror_points[m])
            pixels[m], in_front = self.camera.project(world[m])
            behind = valid[m] & ~in_front
            outside = valid[m] & in_front & ~self.camera.in_image(np.nan_to_num(pixels[m], nan=-1.0))
            status[m, behind], status[m, outside] = Status.BEHIND_CAMERA, Status.OUTSIDE_IMAGE
            valid[m] &= ~behind & ~outside
        pixels[~valid] = np.nan
        world[~valid] = np.nan
        return RigProjection(pixels, valid, world, status)

    def backproject(self, pixels: ArrayLike, *, device: Device = None) -> RigRays:
        """Pixels (N, 2) -> which mirror the camera ray meets first, and the reflected ray there."""
        pixels = np.asarray(pixels, dtype=np.float64)
        if pixels.ndim != 2 or pixels.shape[1] != 2:
            raise ShapeError("pixels", "(N, 2)", tuple(pixels.shape))
        rays_world = self.camera.pixel_rays(pixels)
        center = self.camera.center
        distance = np.full(len(pixels), np.inf)
        index = np.full(len(pixels), -1)
        for m, cat in enumerate(self.mirrors):
            origin = cat.to_mirror(center[None])[0]
            t = first_hit(np.broadcast_to(origin, rays_world.shape), rays_world @ cat.mirror_R, cat.mirror)
            closer = np.isfinite(t) & (t < distance)
            distance[closer], index[closer] = t[closer], m
        origins = np.full((len(pixels), 3), np.nan)
        directions = np.full((len(pixels), 3), np.nan)
        for m, cat in enumerate(self.mirrors):
            mine = index == m
            if mine.any():
                rays = cat.backproject(pixels[mine], device=device)
                origins[mine], directions[mine] = rays.origins, rays.directions
        return RigRays(index, origins, directions, index >= 0)
