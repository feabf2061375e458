"""The host paths of the dense renders as they were before their device kernels (quadproj/engine/render.py): each
loops over tiles or chunks in numpy around one kernel (CatadioptricCamera.backproject or .project). Kept as the
reference the device renders are tested against (tests/test_render_device.py) and the baseline of
bench/bench_render.py; same arguments and answers as quadproj.maps.render_environment, render_point_cloud and
ray_map.
"""
import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..core.array_types import ArrayLike, Device, Float32Array, FloatArray
from ..core.errors import as_finite_vector3, as_points, as_positive_int
from .remap import RayMap, SceneSphere, _tile_rows
from .environment import ENVIRONMENT_SAMPLES, as_environment, sample_environment, subpixel_offsets


def ray_map_host(camera: CatadioptricCamera, *, tile_rows: int | None = None, device: Device = None,
                 progress: bool = False, offset: tuple[float, float] = (0.0, 0.0)) -> RayMap:
    """The RayMap of every pixel of ``camera``'s image, by CatadioptricCamera.backproject in tiles of
    ``tile_rows`` image rows (memory of the Warp arrays bounded by the tile; default as for remap_maps).
    ``progress`` shows a tqdm bar. ``offset`` (du, dv), pixels: trace the point (u + du, v + dv) of each pixel
    instead of its centre (supersampled renders)."""
    offset = np.asarray(offset, dtype=np.float64)
    if offset.shape != (2,) or not np.all(np.abs(offset) <= 0.5):
        raise ValueError(f"offset must be (du, dv) pixels within the pixel, |du|, |dv| <= 0.5; got {offset.tolist()}")
    tile_rows = _tile_rows(tile_rows, camera.camera.width, device)
    height, width = camera.camera.height, camera.camera.width
    points = np.full((height, width, 3), np.nan)
    directions = np.full((height, width, 3), np.nan)
    valid = np.zeros((height, width), dtype=bool)
    starts = range(0, height, int(tile_rows))
    if progress:
        from tqdm import tqdm

        starts = tqdm(starts, desc="ray map", unit="tile")
    for start in starts:
        rows = slice(start, min(start + int(tile_rows), height))
        v, u = np.mgrid[rows, 0:width]
        rays = camera.backproject(np.column_stack([u.ravel(), v.ravel()]) + offset, device=device)
        shape = v.shape
        points[rows] = rays.origins.reshape(shape + (3,))
        directions[rows] = rays.directions.reshape(shape + (3,))
        valid[rows] = rays.valid.reshape(shape)
    points[~valid] = np.nan
    directions[~valid] = np.nan
    return RayMap(points, directions, valid)


def render_environment_host(camera: CatadioptricCamera, environment: ArrayLike, *, radius: float | None = None,
                       center: ArrayLike | None = None, background: float = 0.0, samples: int = ENVIRONMENT_SAMPLES,
                       method: str = "warp", device: Device = None) -> Float32Array:
    """The catadioptric camera's image (H, W, C) float32 of an equirectangular ``environment`` (He, We, C).

    ``radius`` None: the environment is at infinity (each pixel shows the environment in its reflected ray's
    direction). A radius (metres): the environment is painted on the sphere of that radius about ``center`` (world;
    default the camera's centre), and each pixel shows the sphere point its reflected ray reaches.
    ``samples``: rays per pixel side (subpixel_offsets), averaged, a ray that misses the mirror counting as
    ``background``; 1 traces the pixel centres only. ``method``: sample_environment's sampler.
    """
    env = as_environment(environment)
    offsets = subpixel_offsets(samples)
    height, width = camera.camera.height, camera.camera.width
    background = np.broadcast_to(np.asarray(background, dtype=np.float32), (env.shape[2],))
    if radius is not None:
        center = camera.camera.center if center is None else as_finite_vector3(center, "center")
        sphere = SceneSphere(radius, center=center)
    total = np.zeros((height * width, env.shape[2]))
    for offset in offsets:
        rays = ray_map_host(camera, tile_rows=height, device=device, offset=offset)
        origins = rays.mirror_points.reshape(-1, 3)
        directions = rays.directions.reshape(-1, 3)
        if radius is not None:
            t = sphere.distance(origins, directions)
            directions = (origins + t[:, None] * directions - sphere.center) / sphere.radius
        image = sample_environment(env, directions, method=method, device=device)
        image[~np.all(np.isfinite(directions), axis=1)] = background
        total += image
    return (total / len(offsets)).astype(np.float32).reshape(height, width, env.shape[2])


def render_point_cloud_host(camera: CatadioptricCamera, points: ArrayLike, colours: ArrayLike, *,
                       background: ArrayLike = 0.0, samples: int = 1, device: Device = None, chunk: int = 1_000_000,
                       progress: bool = False,
                       return_depth: bool = False) -> Float32Array | tuple[Float32Array, FloatArray]:
    """The catadioptric camera's image (H, W, C) float32 of a coloured point cloud, with a z-buffer.

    points (N, 3) world, metres; colours (N, C) or (N,). Each point is projected exactly (CatadioptricCamera.project)
    and lands on its nearest pixel (floor(u + 0.5), floor(v + 0.5)); where several land on one pixel the one with the
    shortest light path |COP - M| + |M - P| (M its mirror point) wins. ``samples`` > 1: the z-buffer has ``samples``
    x ``samples`` cells per pixel, and a pixel is the mean of its cells that got a point (so a thin line keeps its
    share of a pixel; it needs about samples ** 2 times as many points to cover the image). Works in chunks of
    ``chunk`` points (bounded memory); ``progress`` shows a tqdm bar. Pixels without a point get ``background`` (a
    number or one per channel). With ``return_depth`` also the winning path lengths (H, W) float64 (the shortest of
    a pixel's cells), NaN where no point landed.
    """
    points = as_points(points, "points")
    colours = np.asarray(colours, dtype=np.float32)
    if colours.ndim == 1:
        colours = colours[:, None]
    if colours.ndim != 2 or len(colours) != len(points):
        raise ValueError(f"colours must have shape (N, C) with N = {len(points)} (one row per point); "
                         f"got {colours.shape}")
    chunk = int(chunk)
    if chunk < 1:
        raise ValueError(f"chunk must be a positive integer; got {chunk}")
    k = as_positive_int(samples, "samples")
    height, width = camera.camera.height, camera.camera.width
    background = np.broadcast_to(np.asarray(background, dtype=np.float32), (colours.shape[1],))
    cells = np.zeros((height * k * width * k, colours.shape[1]), dtype=np.float32)
    depth = np.full(height * k * width * k, np.inf)
    cop = camera.camera.center
    starts = range(0, len(points), chunk)
    if progress:
        from tqdm import tqdm

        starts = tqdm(starts, desc="point cloud", unit="chunk")
    for start in starts:
        pts = points[start:start + chunk]
        result = camera.project(pts, device=device)
        ok = np.nonzero(result.valid)[0]
        m = result.mirror_points[ok]
        path = np.linalg.norm(m - cop, axis=1) + np.linalg.norm(pts[ok] - m, axis=1)
        # valid pixels lie in -0.5 <= u < W - 0.5: cell floor((u + 0.5) k) of the k-times finer grid
        cell = np.floor((result.pixels[ok] + 0.5) * k).astype(np.int64)
        cell = np.minimum(cell, [width * k - 1, height * k - 1])  # u + 0.5 may round up to W
        index = cell[:, 1] * (width * k) + cell[:, 0]
        order = np.lexsort((path, index))  # by cell, then by path length: the first of each cell wins
        first = np.ones(len(order), dtype=bool)
        first[1:] = index[order[1:]] != index[order[:-1]]
        winners = order[first]
        nearer = path[winners] < depth[index[winners]]
        winners = winners[nearer]
        depth[index[winners]] = path[winners]
        cells[index[winners]] = colours[start + ok[winners]]
    hit = np.isfinite(depth).reshape(height, k, width, k)
    count = hit.sum(axis=(1, 3))
    total = (cells.reshape(height, k, width, k, -1) * hit[..., None]).sum(axis=(1, 3))
    with np.errstate(invalid="ignore", divide="ignore"):
        image = np.where(count[..., None] > 0, total / count[..., None], background).astype(np.float32)
    if return_depth:
        nearest = depth.reshape(height, k, width, k).min(axis=(1, 3))
        return image, np.where(np.isfinite(nearest), nearest, np.nan)
    return image
