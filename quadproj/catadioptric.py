"""The whole catadioptric camera: world points -> mirror -> pinhole pixels, and pixels -> reflected rays.

Frames: world; mirror (X_world = mirror_R X_mirror + mirror_t, the mirror's axis is its z); camera
(x_cam = R X_world + t, OpenCV). Lengths in the caller's unit (metres in the docs).
"""
from dataclasses import dataclass

import numpy as np

from .device import resolve_device
from .errors import as_finite_vector3, as_points
from .forward import forward_project
from .mirror import Mirror
from .pinhole import PinholeCamera, _as_rotation
from .status import Status


PARAMETER_NAMES = (
    "camera_rotation_x", "camera_rotation_y", "camera_rotation_z",  # R <- exp([w]x) R, radians
    "camera_tx", "camera_ty", "camera_tz",                          # t of x_cam = R X_world + t
    "fx", "fy", "cx", "cy",                                         # pixels
    "k1", "k2", "p1", "p2", "k3",                                   # OpenCV distortion
    "mirror_rotation_x", "mirror_rotation_y", "mirror_rotation_z",  # mirror_R <- exp([e]x) mirror_R, radians
    "mirror_tx", "mirror_ty", "mirror_tz",                          # mirror_t of X_world = mirror_R X_mirror + mirror_t
    "A", "B", "C",                                                  # the mirror's coefficients
)
"""Columns of ``d_pixels_d_params``. Rotations are local perturbations (left-multiplied), the usual
parametrisation for calibration and bundle adjustment; the rest are the model's own numbers."""


@dataclass
class CatadioptricProjection:
    """Result of ``CatadioptricCamera.project``.

    pixels: (N, 2) float64, OpenCV pixel coordinates (0, 0 = centre of the top-left pixel); NaN where invalid.
    valid: (N,) bool. mirror_points: (N, 3) world coordinates of the reflection points (NaN where invalid).
    status: (N,) int32 quadproj.Status (BEHIND_CAMERA, OUTSIDE_IMAGE added to the mirror's codes).
    d_pixels_d_points: (N, 2, 3) with jacobians=True, else None. d_pixels_d_params: (N, 2, 24), columns named by
    quadproj.catadioptric.PARAMETER_NAMES. NaN where invalid.
    """

    pixels: np.ndarray
    valid: np.ndarray
    mirror_points: np.ndarray
    status: np.ndarray
    d_pixels_d_points: np.ndarray = None
    d_pixels_d_params: np.ndarray = None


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

    def project(self, points_world, *, device=None, jacobians=False, engine="warp", precision="float64"):
        """World points (N, 3) -> pixels: the exact reflection on the mirror, then the pinhole with distortion.

        Invalid where the mirror shows no reflection of the point (see forward_project), where that reflection is
        behind the camera (Status.BEHIND_CAMERA) or outside the image (Status.OUTSIDE_IMAGE). With ``jacobians``
        also d pixels / d points_world (N, 2, 3) and d pixels / d parameters (N, 2, 24, PARAMETER_NAMES): the
        reflection point's derivatives come from the implicit function theorem in the forward kernel, the rest
        by the chain rule in kernels/camera.py (on the CPU; the few flops per point do not pay a GPU round trip).
        ``engine`` "numpy" runs the numpy baseline instead of the Warp kernel (for benchmarks). ``precision``
        "float32": the reflection by forward_project's float32 path (pixels within 1e-3 px of float64's at 2000 px,
        docs/perf.md); no jacobians then.
        """
        points_world = as_points(points_world, "points_world")
        cop = self.to_mirror(self.camera.center[None])[0]
        points_mirror = self.to_mirror(points_world)
        if engine == "warp":
            result = forward_project(points_mirror, cop, self.mirror, device=device, jacobians=jacobians,
                                     precision=precision)
        elif engine == "numpy":
            from .baseline import forward_project_numpy

            if precision != "float64":
                raise ValueError(f"engine='numpy' is float64 only; got precision={precision!r}")
            result = forward_project_numpy(points_mirror, cop, self.mirror, jacobians=jacobians)
        else:
            raise ValueError(f"engine must be 'warp' or 'numpy'; got {engine!r}")
        mirror_world = self.to_world(result.mirror_points.astype(np.float64))
        pixels, in_front = self.camera.project(mirror_world)
        status = result.status.copy()
        ok = result.valid
        behind = ok & ~in_front
        status[behind] = Status.BEHIND_CAMERA
        outside = ok & in_front & ~self.camera.in_image(np.nan_to_num(pixels, nan=-1.0))
        status[outside] = Status.OUTSIDE_IMAGE
        valid = ok & ~behind & ~outside
        d_points = d_params = None
        if jacobians and engine == "numpy":
            from .baseline_camera import pixel_jacobians_numpy

            d_points, d_params = pixel_jacobians_numpy(self, points_world, result, mirror_world)
        elif jacobians:
            d_points, d_params = self._jacobians(points_world, result, mirror_world)
            d_points[~valid] = np.nan
            d_params[~valid] = np.nan
        pixels[~valid] = np.nan
        mirror_world[~valid] = np.nan
        return CatadioptricProjection(pixels, valid, mirror_world, status, d_points, d_params)

    def _jacobians(self, points_world, result, mirror_world):
        """Chain rule (kernels/camera.py) from the kernel's dM/d(P, COP, A, B, C) (mirror frame) to pixels."""
        from .device import warp
        from .kernels.camera import mat23d, pixel_jacobians_kernel

        wp = warp()
        cam = self.camera
        n = len(points_world)
        vec5d = wp.types.vector(length=5, dtype=wp.float64)
        arrays = [wp.array(np.ascontiguousarray(a), dtype=dtype, device="cpu") for a, dtype in (
            (mirror_world, wp.vec3d), (points_world, wp.vec3d), (result.d_m_d_points, wp.mat33d),
            (result.d_m_d_cop, wp.mat33d), (result.d_m_d_mirror, wp.mat33d))]
        d_points = wp.empty(n, dtype=mat23d, device="cpu")
        d_params = wp.empty((n, len(PARAMETER_NAMES)), dtype=wp.vec2d, device="cpu")
        if n:
            wp.launch(pixel_jacobians_kernel, dim=n,
                      inputs=arrays + [wp.mat33d(*cam.K.ravel()), vec5d(*cam.dist), wp.mat33d(*cam.R.ravel()),
                                       wp.vec3d(*cam.t), wp.mat33d(*self.mirror_R.ravel()), wp.vec3d(*self.mirror_t)],
                      outputs=[d_points, d_params], device="cpu")
        return (d_points.numpy().reshape(n, 2, 3),
                np.transpose(d_params.numpy().reshape(n, len(PARAMETER_NAMES), 2), (0, 2, 1)))

    def backproject(self, pixels, *, device=None):
        """Pixels (N, 2) -> the camera ray's first hit on the clipped mirror and the reflected unit direction.

        No root finding (a ray-quadric intersection); kernels/camera.py: backproject_kernel, on ``device``.
        """
        from .device import warp
        from .kernels.camera import backproject_kernel

        wp = warp()
        device = resolve_device(device)
        pixels = np.asarray(pixels, dtype=np.float64)
        if pixels.ndim != 2 or pixels.shape[1] != 2:
            from .errors import ShapeError

            raise ShapeError("pixels", "(N, 2)", tuple(pixels.shape))
        n = len(pixels)
        cam, m = self.camera, self.mirror
        origins = wp.empty(n, dtype=wp.vec3d, device=device)
        directions = wp.empty(n, dtype=wp.vec3d, device=device)
        valid = wp.empty(n, dtype=wp.uint8, device=device)
        if n:
            vec5d = wp.types.vector(length=5, dtype=wp.float64)
            wp.launch(backproject_kernel, dim=n,
                      inputs=[wp.array(np.ascontiguousarray(pixels), dtype=wp.vec2d, device=device),
                              wp.mat33d(*np.linalg.inv(cam.K).ravel()), vec5d(*cam.dist), wp.mat33d(*cam.R.ravel()),
                              wp.vec3d(*cam.t), wp.mat33d(*self.mirror_R.ravel()), wp.vec3d(*self.mirror_t),
                              m.A, m.B, m.C, m.z_min, m.z_max],
                      outputs=[origins, directions, valid], device=device)
        return Rays(origins.numpy().reshape(n, 3), directions.numpy().reshape(n, 3),
                    valid.numpy().astype(bool).reshape(n))
