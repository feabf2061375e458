"""Remap maps from a catadioptric image to a virtual view, in tiles of rows (bounded memory for any size).

A non-central camera has no single viewpoint, so a virtual view of its image exists only for a chosen scene
surface: each target pixel's ray (quadproj.maps.views) meets the scene (SceneSphere, ScenePlane, or a range image)
at a world point, and the exact forward projection turns that point into a source pixel. Maps follow OpenCV's
cv2.remap convention: float32 map_x, map_y with pixel centres at integers; NaN where the target pixel has no
source (plus a validity mask).

``ray_map`` is the other direction: per source pixel, the reflected ray it sees (docs/maps.md).
"""
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..camera.catadioptric import CatadioptricCamera, CatadioptricProjection
from ..core.array_types import ArrayLike, BoolArray, Device, Float32Array, FloatArray, IntArray, NDArray
from ..core.device import resolve_device
from ..core.errors import as_finite_float, as_finite_vector3
from ..engine.dense import map_arguments, map_outputs, maps_to_host
from ..engine.render import ray_map_warp
from .views import CylindricalView, EquirectangularView, PerspectiveView, StereographicView, _View

FUSED_VIEWS = (PerspectiveView, EquirectangularView, CylindricalView, StereographicView)
"""The views whose rays the fused remap kernel computes itself (kernels/views.py)."""


@dataclass
class SceneSphere:
    """The scene as a sphere of ``radius`` about ``center`` (world): e.g. a far environment."""

    radius: float
    center: ArrayLike = (0.0, 0.0, 0.0)

    def __post_init__(self):
        self.radius = as_finite_float(self.radius, "radius")
        if self.radius <= 0:
            raise ValueError(f"radius must be positive; got {self.radius}")
        self.center = as_finite_vector3(self.center, "center")

    def distance(self, origin, directions, rows=None):
        """Ray parameter t >= 0 of the far intersection (the sphere seen from inside); NaN where none.

        origin: (3,) or one per ray (N, 3); directions: (N, 3) unit vectors; returns t (N,) in metres. Solved in
        units of the radius, so that any finite radius works (radius ** 2 overflows beyond 1e154)."""
        with np.errstate(over="ignore", invalid="ignore"):
            oc = (origin - self.center) / self.radius
            b = np.sum(directions * oc, axis=-1)
            disc = b * b - (np.sum(oc * oc, axis=-1) - 1.0)
            t = (-b + np.sqrt(disc)) * self.radius
        return np.where((disc >= 0) & (t >= 0), t, np.nan)


@dataclass
class ScenePlane:
    """The scene as the plane through ``point`` with ``normal`` (world), e.g. a floor."""

    point: ArrayLike
    normal: ArrayLike

    def __post_init__(self):
        self.point = as_finite_vector3(self.point, "point")
        normal = as_finite_vector3(self.normal, "normal")
        if np.linalg.norm(normal) == 0:
            raise ValueError("normal must be non-zero")
        self.normal = normal / np.linalg.norm(normal)

    def distance(self, origin, directions, rows=None):
        """Ray parameter t > 0 of the intersection; NaN where the ray is parallel or points away."""
        denominator = directions @ self.normal
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((self.point - origin) @ self.normal) / denominator
        return np.where(np.isfinite(t) & (t > 0), t, np.nan)


@dataclass
class SceneRange:
    """The scene as a range image of the target view: distance along each target pixel's ray, (H, W)."""

    range_image: ArrayLike

    def distance(self, origin, directions, rows):
        image = np.asarray(self.range_image, dtype=np.float64)
        t = image[rows].ravel()
        return np.where(np.isfinite(t) & (t > 0), t, np.nan)


@dataclass
class RemapMaps:
    """map_x, map_y: (H, W) float32 source pixel coordinates (cv2.remap convention), NaN where invalid;
    valid: (H, W) bool; status: (H, W) int32 quadproj.Status of each target pixel (INVALID_POINT where its ray
    misses the scene) from the fused kernel, None from an ``engine`` callable."""

    map_x: Float32Array
    map_y: Float32Array
    valid: BoolArray
    status: IntArray | None = None


CPU_TILE_ROWS = 64
GPU_TILE_PIXELS = 1 << 20


def _tile_rows(tile_rows, width, device):
    """The rows per tile: ``tile_rows`` checked, or the default for ``device`` (resolved as forward_project
    does)."""
    if tile_rows is None:
        if resolve_device(device) == "cpu":
            return CPU_TILE_ROWS
        return max(CPU_TILE_ROWS, GPU_TILE_PIXELS // max(int(width), 1))
    if isinstance(tile_rows, (bool, np.bool_)) or int(tile_rows) != tile_rows or int(tile_rows) < 1:
        raise ValueError(f"tile_rows must be a positive integer; got {tile_rows!r}")
    return int(tile_rows)


def remap_maps(camera: CatadioptricCamera, view: _View, scene: SceneSphere | ScenePlane | SceneRange, *,
               tile_rows: int | None = None, device: Device = None, progress: bool = False,
               engine: Literal["warp"] | Callable[[CatadioptricCamera, FloatArray], CatadioptricProjection] = "warp",
               threads: int | None = None) -> RemapMaps:
    """Maps that take the catadioptric ``camera``'s image to ``view`` for the scene surface ``scene``.

    Works in tiles of ``tile_rows`` target rows (memory bounded by the tile; default: 64 rows on the CPU, about
    a million pixels on a GPU, where each tile's launch and copies cost more than on the CPU). ``progress``
    shows a tqdm bar.
    ``engine`` "warp": one fused kernel per tile on ``device`` (kernels/dense_project.py: pixel -> view ray ->
    scene point -> reflection -> pinhole -> map_x, map_y, valid, status), CPU tiles split over ``threads``; a
    SceneRange's range image may be a device array (Warp, DLPack, __cuda_array_interface__), used in place.
    A callable ``engine(camera, points_world)`` returning a CatadioptricProjection projects with it instead,
    the view rays and the scene in host numpy (for benchmarks and cross-checks: the numpy baseline
    quadproj.reference.baseline_camera.project_numpy; ``lambda c, p: c.project(p, fused=False)`` is the host
    path before the fused kernel). ``remap_maps_warp`` leaves the maps on the device.
    """
    _check_map_inputs(camera, view, scene, engine)
    if engine == "warp" and _fused_kernel_knows(view, scene):
        return _fused_maps(camera, view, scene, tile_rows, device, progress, threads)
    if engine == "warp":  # a view or scene of the caller's own: its rays in numpy, the projection fused
        tile_rows = _tile_rows(tile_rows, view.width, device)
        engine = lambda cat, points: cat.project(points, device=device, threads=threads)  # noqa: E731
    else:
        tile_rows = _tile_rows(tile_rows, view.width, "cpu")
    map_x = np.full((view.height, view.width), np.nan, dtype=np.float32)
    map_y = np.full((view.height, view.width), np.nan, dtype=np.float32)
    valid = np.zeros((view.height, view.width), dtype=bool)
    for start in _tile_starts(view.height, tile_rows, progress):
        rows = np.arange(start, min(start + int(tile_rows), view.height))
        pixels = view.pixel_grid(rows)
        directions, seen = view.directions(pixels)
        t = scene.distance(view.center, directions, rows)
        points = view.center + t[:, None] * directions
        ok = seen & np.isfinite(t)
        points = np.where(ok[:, None], points, np.nan)
        result = engine(camera, points)
        good = (result.valid & ok).reshape(len(rows), view.width)
        source = result.pixels.reshape(len(rows), view.width, 2)
        map_x[rows] = np.where(good, source[..., 0], np.nan)
        map_y[rows] = np.where(good, source[..., 1], np.nan)
        valid[rows] = good
    return RemapMaps(map_x, map_y, valid)


def remap_maps_warp(camera: CatadioptricCamera, view: _View, scene: SceneSphere | ScenePlane | SceneRange, *,
                    tile_rows: int | None = None, device: Device = None, progress: bool = False,
                    threads: int | None = None) -> dict[str, Any]:
    """``remap_maps`` with the maps left on ``device`` (the pattern of forward_project_warp): a dict of Warp
    arrays of shape (H, W): map_x, map_y float32 (NaN where not valid), valid uint8, status int32
    (quadproj.Status). ``wp.to_torch``, ``cupy.from_dlpack`` or ``np.from_dlpack`` (CPU) view them without a
    copy. A SceneRange's range image on ``device`` is used in place. One fused launch per tile."""
    _check_map_inputs(camera, view, scene, "warp")
    if not _fused_kernel_knows(view, scene):
        raise ValueError(f"remap_maps_warp takes the views of quadproj.maps.views and SceneSphere, ScenePlane or "
                         f"SceneRange; got {type(view).__name__} and {type(scene).__name__} (use remap_maps)")
    device = resolve_device(device)
    arguments = map_arguments(camera, view, scene, device)
    tile_rows = _tile_rows(tile_rows, view.width, device)
    out = map_outputs(view.height * view.width, device)
    for start in _tile_starts(view.height, tile_rows, progress):
        stop = min(start + tile_rows, view.height)
        arguments.launch(start * view.width, (stop - start) * view.width, out, 0, device, threads)
    return {name: array.reshape((view.height, view.width)) for name, array in out.items()}


def _fused_maps(camera, view, scene, tile_rows, device, progress, threads):
    """remap_maps with engine "warp": the fused kernel per tile into tile buffers on ``device``, each tile
    copied into the host maps (on a GPU pipelined over streams: engine.dense.maps_to_host)."""
    device = resolve_device(device)
    arguments = map_arguments(camera, view, scene, device)
    tile_rows = _tile_rows(tile_rows, view.width, device)
    shape = (view.height, view.width)
    if device != "cpu":  # tiles pipelined over CUDA streams into pinned staging (engine.transfer)
        return RemapMaps(**_pipelined_maps(arguments, shape, device, tile_rows * view.width, progress))
    host = dict(map_x=np.empty(shape, np.float32), map_y=np.empty(shape, np.float32),
                valid=np.empty(shape, bool), status=np.empty(shape, np.int32))
    tile = map_outputs(min(tile_rows, view.height) * view.width, device)
    for start in _tile_starts(view.height, tile_rows, progress):
        stop = min(start + tile_rows, view.height)
        count = (stop - start) * view.width
        arguments.launch(start * view.width, count, tile, start * view.width, device, threads)
        for name, target in host.items():
            target[start:stop] = tile[name].numpy()[:count].reshape(stop - start, view.width)
    return RemapMaps(**host)


def _pipelined_maps(arguments, shape, device, tile_pixels, progress):
    """engine.dense.maps_to_host under a tqdm bar (in pixels) with ``progress``."""
    if not progress:
        return maps_to_host(arguments, shape, device, tile_pixels)
    from tqdm import tqdm

    with tqdm(total=shape[0] * shape[1], desc="remap maps", unit="px", unit_scale=True) as bar:
        return maps_to_host(arguments, shape, device, tile_pixels, bar.update)


def _fused_kernel_knows(view, scene):
    """True where kernels/views.py and kernels/scenes.py hold the view's and the scene's arithmetic (these
    classes exactly: a subclass may change it)."""
    return type(view) in FUSED_VIEWS and type(scene) in (SceneSphere, ScenePlane, SceneRange)


def _check_map_inputs(camera, view, scene, engine):
    """ValueError for a bad engine, camera, view or scene (a range image of another shape than the view)."""
    if engine != "warp" and not callable(engine):
        raise ValueError(f"engine must be 'warp' or a callable (camera, points_world); got {engine!r}")
    if not isinstance(camera, CatadioptricCamera):
        raise ValueError(f"camera must be a quadproj.CatadioptricCamera; got {type(camera).__name__}")
    if not hasattr(view, "directions"):
        raise ValueError(f"view must be one of the quadproj.maps.views classes; got {type(view).__name__}")
    if not hasattr(scene, "distance"):
        raise ValueError(f"scene must be SceneSphere, ScenePlane or SceneRange; got {type(scene).__name__}")
    if isinstance(scene, SceneRange) and tuple(np.shape(scene.range_image)) != (view.height, view.width):
        raise ValueError(f"range_image must have the view's shape ({view.height}, {view.width}); "
                         f"got {tuple(np.shape(scene.range_image))}")


def _tile_starts(height, tile_rows, progress):
    """The first rows of the tiles, under a tqdm bar with ``progress``."""
    starts = range(0, height, int(tile_rows))
    if progress:
        from tqdm import tqdm

        starts = tqdm(starts, desc="remap maps", unit="tile")
    return starts


@dataclass
class RayMap:
    """Per source pixel (pixel centres at integers, row v, column u) the ray the catadioptric camera sees:
    mirror_points (H, W, 3) float64, world frame, metres: where the pixel's camera ray first meets the mirror;
    directions (H, W, 3) float64: the unit reflected direction (world); valid (H, W) bool. NaN where invalid."""

    mirror_points: FloatArray
    directions: FloatArray
    valid: BoolArray


def _progress_bar(progress, rows, description):
    """A tqdm bar over image ``rows`` (``update(n)``, ``close()``), or one that shows nothing."""
    from tqdm import tqdm

    return tqdm(total=rows, desc=description, unit="row", disable=not progress)


def ray_map(camera: CatadioptricCamera, *, tile_rows: int | None = None, device: Device = None,
            progress: bool = False, offset: tuple[float, float] = (0.0, 0.0)) -> RayMap:
    """The RayMap of every pixel of ``camera``'s image, one kernel a tile of ``tile_rows`` image rows
    (kernels/render.py: ray_map_kernel; memory of the Warp arrays bounded by the tile; default as for remap_maps;
    CPU tiles run on all cores). The host path it replaced: quadproj.maps.render_reference.ray_map_host.
    ``progress`` shows a tqdm bar. ``offset`` (du, dv), pixels: trace the point (u + du, v + dv) of each pixel
    instead of its centre (supersampled renders)."""
    if not isinstance(camera, CatadioptricCamera):
        raise ValueError(f"camera must be a quadproj.CatadioptricCamera; got {type(camera).__name__}")
    offset = np.asarray(offset, dtype=np.float64)
    if offset.shape != (2,) or not np.all(np.abs(offset) <= 0.5):
        raise ValueError(f"offset must be (du, dv) pixels within the pixel, |du|, |dv| <= 0.5; got {offset.tolist()}")
    device = resolve_device(device)
    tile_rows = _tile_rows(tile_rows, camera.camera.width, device)
    height, width = camera.camera.height, camera.camera.width
    bar = _progress_bar(progress, height, "ray map")
    origins, directions, valid = ray_map_warp(camera, offset, device, tile_rows, on_tile=bar.update)
    bar.close()
    points, directions = origins.numpy().reshape(height, width, 3), directions.numpy().reshape(height, width, 3)
    valid = valid.numpy().astype(bool)
    return RayMap(points, directions, valid)


def st_map(maps: RemapMaps, source_width: int, source_height: int, *,
           orientation: Literal["oiio", "nuke"] = "oiio") -> Float32Array:
    """ST map (H, W, 2) float32 of remap maps for a source image of the given size.

    s = (map_x + 0.5) / source_width, t = (map_y + 0.5) / source_height (the +0.5 puts pixel centres at integers
    in the maps and at half-integers in s, t). ``orientation`` "oiio": t grows downwards, as OpenImageIO's
    ImageBufAlgo.st_warp reads it by default; "nuke": t grows upwards (t = 1 - that), Nuke's STMap (and st_warp with
    flip_t=True). Invalid pixels get NaN.
    """
    if orientation not in ("oiio", "nuke"):
        raise ValueError(f"orientation must be 'oiio' or 'nuke'; got {orientation!r}")
    s = (maps.map_x.astype(np.float64) + 0.5) / source_width
    t = (maps.map_y.astype(np.float64) + 0.5) / source_height
    if orientation == "nuke":
        t = 1.0 - t
    out = np.stack([s, t], axis=-1).astype(np.float32)
    out[~maps.valid] = np.nan
    return out


INTER_BITS = 5
"""OpenCV's fixed-point remap precision: 1/32 pixel (cv::INTER_BITS)."""


def to_fixed_point(maps: RemapMaps) -> tuple[NDArray[np.int16], NDArray[np.uint16]]:
    """OpenCV's fixed-point maps (what cv2.convertMaps(map_x, map_y, cv2.CV_16SC2) returns): ``xy`` (H, W, 2) int16,
    the integer parts, and ``fraction`` (H, W) uint16, (fy * 32 + fx) with fx, fy in 1/32 pixel. Invalid pixels get
    xy = (-32768, -32768), outside any image, so cv2.remap fills them with its border value."""
    scale = 1 << INTER_BITS
    with np.errstate(invalid="ignore"):
        fx = np.rint(np.nan_to_num(maps.map_x.astype(np.float64)) * scale).astype(np.int64)
        fy = np.rint(np.nan_to_num(maps.map_y.astype(np.float64)) * scale).astype(np.int64)
    if np.any(np.abs(fx[maps.valid]) >= 32768 * scale) or np.any(np.abs(fy[maps.valid]) >= 32768 * scale):
        raise ValueError("maps reach beyond +-32767 pixels: fixed-point maps cannot hold them")
    xy = np.stack([fx >> INTER_BITS, fy >> INTER_BITS], axis=-1).astype(np.int16)
    fraction = ((fy & (scale - 1)) * scale + (fx & (scale - 1))).astype(np.uint16)
    xy[~maps.valid] = -32768
    fraction[~maps.valid] = 0
    return xy, fraction
