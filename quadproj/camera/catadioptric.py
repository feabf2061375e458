"""The whole catadioptric camera: world points -> mirror -> pinhole pixels, and pixels -> reflected rays.

Frames: world; mirror (X_world = mirror_R X_mirror + mirror_t, the mirror's axis is its z); camera
(x_cam = R X_world + t, OpenCV). Lengths in the caller's unit (metres in the docs).
"""
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..core.array_types import ArrayLike, BoolArray, Device, FloatArray, IntArray
from ..core.device import resolve_device, warp
from ..core.errors import ShapeError, as_finite_vector3, as_points, as_positive_int, as_rotation
from ..core.interop import as_warp_points
from ..core.rows import DEFAULT_CHUNK_POINTS, row_chunks
from ..core.results import ForwardProjection
from ..engine.camera import backproject, pixel_jacobians
from ..engine.dense import project_device, project_numpy_io
from ..engine.forward import forward_project
from ..geometry.mirror import Mirror
from ..geometry.pinhole import PinholeCamera
from ..core.tables import Status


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
    quadproj.camera.catadioptric.PARAMETER_NAMES. NaN where invalid.
    """

    pixels: FloatArray
    valid: BoolArray
    mirror_points: FloatArray
    status: IntArray
    d_pixels_d_points: FloatArray | None = None
    d_pixels_d_params: FloatArray | None = None

    def with_jacobians(self, d_pixels_d_points: FloatArray, d_pixels_d_params: FloatArray) -> "CatadioptricProjection":
        """This projection with its Jacobians set (NaN in the rows that are not valid)."""
        d_pixels_d_points[~self.valid] = np.nan
        d_pixels_d_params[~self.valid] = np.nan
        self.d_pixels_d_points, self.d_pixels_d_params = d_pixels_d_points, d_pixels_d_params
        return self


@dataclass
class Rays:
    """Result of ``CatadioptricCamera.backproject``: origins (N, 3) on the mirror and unit directions (N, 3) of
    the reflected rays, world coordinates; valid (N,) bool (NaN rows where the pixel's ray misses the mirror)."""

    origins: FloatArray
    directions: FloatArray
    valid: BoolArray


class CatadioptricCamera:
    """A pinhole camera looking at one quadric mirror placed by X_world = mirror_R X_mirror + mirror_t."""

    def __init__(self, mirror: Mirror, camera: PinholeCamera, mirror_R: ArrayLike | None = None,
                 mirror_t: ArrayLike | None = None) -> None:
        if not isinstance(mirror, Mirror):
            raise ValueError(f"mirror must be a quadproj.Mirror; got {type(mirror).__name__}")
        if not isinstance(camera, PinholeCamera):
            raise ValueError(f"camera must be a quadproj.PinholeCamera; got {type(camera).__name__}")
        self.mirror = mirror
        self.camera = camera
        self.mirror_R = np.eye(3) if mirror_R is None else as_rotation(mirror_R, "mirror_R")
        self.mirror_t = np.zeros(3) if mirror_t is None else as_finite_vector3(mirror_t, "mirror_t")

    def to_mirror(self, points_world: ArrayLike) -> FloatArray:
        """World (N, 3) -> mirror frame (N, 3)."""
        return (np.asarray(points_world, dtype=np.float64) - self.mirror_t) @ self.mirror_R

    def to_world(self, points_mirror: ArrayLike) -> FloatArray:
        """Mirror frame (N, 3) -> world (N, 3)."""
        return np.asarray(points_mirror, dtype=np.float64) @ self.mirror_R.T + self.mirror_t

    def project(self, points_world: ArrayLike, *, device: Device = None, jacobians: bool = False,
                precision: Literal["float64", "float32"] = "float64",
                threads: int | None = None, fused: bool = True) -> CatadioptricProjection:
        """World points (N, 3) -> pixels: the exact reflection on the mirror, then the pinhole with distortion.

        Invalid where the mirror shows no reflection of the point (see forward_project), where that reflection is
        behind the camera (Status.BEHIND_CAMERA) or outside the image (Status.OUTSIDE_IMAGE). With ``jacobians``
        also d pixels / d points_world (N, 2, 3) and d pixels / d parameters (N, 2, 24, PARAMETER_NAMES): the
        reflection point's derivatives come from the implicit function theorem, the rest by the chain rule in
        kernels/camera.py.
        ``points_world`` may also be a device array (a Warp array of vec3d, or a float64 (N, 3) array from
        PyTorch, CuPy, JAX: DLPack / __cuda_array_interface__), used in place on its device; the results come
        back as numpy arrays (``project_warp`` leaves them on the device).
        ``fused`` True (default): one kernel per chunk does the whole walk, world point to pixel
        (kernels/dense_project.py; the Jacobians a second launch on the same device). False: the reflection by
        forward_project and the transforms and the pinhole in host numpy (the path before the fused kernel, for
        cross-checks and benchmarks; on the CPU for the Jacobians). Both give the same answers (to ~1e-12 px:
        the 3 x 3 transforms round in another order).
        ``precision`` "float32": the reflection by forward_project's float32 path (pixels within 1e-3 px of
        float64's at 2000 px, docs/perf.md), on the host path; no jacobians then. (The numpy baseline of the
        same camera: quadproj.reference.baseline_camera.project_numpy.) ``threads``: CPU threads, as for
        forward_project.
        """
        if _is_device_array(points_world):
            return _projection_to_numpy(self.project_warp(points_world, jacobians=jacobians, threads=threads))
        points_world = as_points(points_world, "points_world")
        if fused and precision == "float64":
            if not isinstance(jacobians, (bool, np.bool_)):
                raise ValueError(f"jacobians must be True or False; got {jacobians!r}")
            if threads is not None:
                as_positive_int(threads, "threads")
            host = project_numpy_io(points_world, self, resolve_device(device), jacobians=bool(jacobians),
                                    threads=threads)
            return CatadioptricProjection(**host)
        result = forward_project(self.to_mirror(points_world), self.center_in_mirror_frame(), self.mirror,
                                 device=device, jacobians=jacobians, precision=precision, threads=threads)
        projection = self.image_of(result)
        if not jacobians:
            return projection
        return projection.with_jacobians(*pixel_jacobians(self, points_world, result, projection.mirror_points,
                                                          threads=threads))

    def project_warp(self, points_world: Any, *, jacobians: bool = False, threads: int | None = None,
                     block_dim: int = 256) -> dict[str, Any]:
        """``project`` on device-resident world points, results left on that device (the pattern of
        forward_project_warp): no host copies, for GPU pipelines.

        points_world: a Warp array of vec3d, or a float64 (N, 3) C-contiguous array from PyTorch, CuPy, JAX or
        anything with ``__dlpack__`` / ``__cuda_array_interface__``, used in place (core.interop.as_warp_points).
        Returns a dict of Warp arrays on the points' device: pixels (N,) vec2d, mirror_points (N,) vec3d (world),
        valid (N,) uint8, status (N,) int32 (quadproj.Status); with ``jacobians`` also d_pixels_d_points (N,)
        2 x 3 matrices and d_pixels_d_params (N, 24) vec2d (column c: d pixel / d PARAMETER_NAMES[c]). NaN where
        not valid. ``threads``: CPU threads (CPU arrays); ``block_dim``: CUDA threads per block.
        """
        if not isinstance(jacobians, (bool, np.bool_)):
            raise ValueError(f"jacobians must be True or False; got {jacobians!r}")
        if threads is not None:
            as_positive_int(threads, "threads")
        out = project_device(as_warp_points(points_world), self, jacobians=bool(jacobians), threads=threads,
                             block_dim=as_positive_int(block_dim, "block_dim"))
        return {name: value for name, value in out.items() if name != "mirror_jacobians"}

    def project_chunks(self, points_world: ArrayLike, *, chunk_points: int = DEFAULT_CHUNK_POINTS,
                       **options: Any) -> Iterator[tuple[int, int, CatadioptricProjection]]:
        """``project`` in bounded memory: yields (start, stop, CatadioptricProjection of points_world[start:stop])
        over chunks of ``chunk_points`` rows for any N (1e8 points with Jacobians in a few GB). ``points_world``
        (N, 3): any array that slices cheaply (a ``numpy.memmap``, a Zarr array); ``options`` as for project."""
        for start, stop, rows in row_chunks(points_world, chunk_points, "points_world"):
            yield start, stop, self.project(rows, **options)

    def center_in_mirror_frame(self) -> FloatArray:
        """The pinhole's centre of projection in the mirror frame, (3,)."""
        return self.to_mirror(self.camera.center[None])[0]

    def image_of(self, result: ForwardProjection) -> CatadioptricProjection:
        """The pixels of a forward projection's reflection points (``result``: a ForwardProjection in the mirror
        frame, from the engine or the numpy reference): mirror points to the world, the pinhole with distortion,
        BEHIND_CAMERA and OUTSIDE_IMAGE. A CatadioptricProjection without Jacobians; NaN where invalid."""
        mirror_world = self.to_world(result.mirror_points.astype(np.float64))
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

    def backproject(self, pixels: ArrayLike, *, device: Device = None) -> Rays:
        """Pixels (N, 2) -> the camera ray's first hit on the clipped mirror and the reflected unit direction.

        No root finding (a ray-quadric intersection); kernels/camera.py: backproject_kernel, on ``device``.
        """
        pixels = np.asarray(pixels, dtype=np.float64)
        if pixels.ndim != 2 or pixels.shape[1] != 2:
            raise ShapeError("pixels", "(N, 2)", tuple(pixels.shape))
        return Rays(*backproject(self, pixels, device))


def _is_device_array(points: Any) -> bool:
    """True for arrays that project takes in place on their device: Warp arrays, __cuda_array_interface__ or
    DLPack producers on a GPU, and DLPack producers that numpy cannot convert. numpy arrays, lists and CPU arrays
    that numpy converts (a CPU torch tensor of any dtype) go the host way, as before."""
    if isinstance(points, (np.ndarray, list, tuple)):
        return False
    if type(points).__module__.startswith("warp"):
        return isinstance(points, warp().array)
    if hasattr(points, "__cuda_array_interface__"):
        return True
    if not hasattr(points, "__dlpack__"):
        return False
    on_cpu = hasattr(points, "__dlpack_device__") and points.__dlpack_device__()[0] == 1  # kDLCPU
    return not (on_cpu and hasattr(points, "__array__"))


def _projection_to_numpy(out: dict[str, Any]) -> CatadioptricProjection:
    """A CatadioptricProjection of project_warp's Warp arrays, copied to the host."""
    n = out["valid"].shape[0]
    jacobians = {}
    if "d_pixels_d_points" in out:
        jacobians = dict(d_pixels_d_points=out["d_pixels_d_points"].numpy().reshape(n, 2, 3),
                         d_pixels_d_params=np.transpose(out["d_pixels_d_params"].numpy().reshape(n, -1, 2),
                                                        (0, 2, 1)))
    return CatadioptricProjection(out["pixels"].numpy().reshape(n, 2), out["valid"].numpy().astype(bool),
                                  out["mirror_points"].numpy().reshape(n, 3), out["status"].numpy(), **jacobians)
