"""Synthetic catadioptric images, two ways that must agree, each on the device (quadproj/engine/render.py).

Backward (``render_environment``): each camera pixel's reflected ray looks up an equirectangular environment,
either at infinity (the ray's direction) or on a sphere of finite ``radius`` (the direction, from the sphere's
centre, of where the ray meets it). The environment's convention is the full EquirectangularView's, which is
Blender's: longitude -180..180 deg left to right, increasing to the right (turning right, clockwise seen from
above), +x in the middle column; latitude +90 deg at the top row (docs/conventions.md, "Views"). Forward
(``render_point_cloud``): every point of a coloured point cloud is projected exactly and splatted on its nearest
pixel, the nearest point (shortest light path COP -> mirror -> point) winning each pixel (a device z-buffer).
Both renders can supersample: ``samples`` per pixel side, averaged. Images are (H, W, C) float32; pixels that see
nothing get ``background``. The host paths these replaced (numpy around one kernel a tile) are
quadproj.maps.render_reference's, the reference of tests/test_render_device.py.
"""
from typing import Literal

import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..core.array_types import ArrayLike, Device, Float32Array, FloatArray
from ..core.device import resolve_device
from ..core.errors import as_finite_vector3, as_points, as_positive_int
from ..core.interop import as_warp_points
from ..engine.render import (as_device_colours, device_array, is_device_array, render_environment_warp,
                             splat_points)
from .environment import (ENVIRONMENT_SAMPLES, as_environment, environment_lookup_maps, sample_environment,
                          subpixel_offsets)
from .remap import SceneSphere, _tile_rows
from .render_reference import render_environment_host

__all__ = ["ENVIRONMENT_SAMPLES", "environment_lookup_maps", "sample_environment", "subpixel_offsets",
           "render_environment", "environment_point_cloud", "render_point_cloud", "procedural_environment"]


def render_environment(camera: CatadioptricCamera, environment: ArrayLike, *, radius: float | None = None,
                       center: ArrayLike | None = None, background: float = 0.0, samples: int = ENVIRONMENT_SAMPLES,
                       method: str = "warp", device: Device = None, tile_rows: int | None = None,
                       output: Literal["numpy", "warp"] = "numpy") -> Float32Array:
    """The catadioptric camera's image (H, W, C) float32 of an equirectangular ``environment`` (He, We, C).

    ``radius`` None: the environment is at infinity (each pixel shows the environment in its reflected ray's
    direction). A radius (metres): the environment is painted on the sphere of that radius about ``center`` (world;
    default the camera's centre), and each pixel shows the sphere point its reflected ray reaches.
    ``samples``: rays per pixel side (subpixel_offsets), averaged, a ray that misses the mirror counting as
    ``background``; 1 traces the pixel centres only. ``method`` "warp": one kernel a tile of ``tile_rows`` rows
    (kernels/render.py, bilinear, longitude wrapped; default tiles as remap_maps'); "oiio": the host path with
    OpenImageIO's st_warp (triangle filter) as sampler. ``output="warp"``: the image stays on ``device``, a Warp
    array (method "warp" only).
    """
    if output not in ("numpy", "warp"):
        raise ValueError(f"output must be 'numpy' or 'warp'; got {output!r}")
    if method == "oiio" and output == "numpy":
        return render_environment_host(camera, environment, radius=radius, center=center, background=background,
                                       samples=samples, method=method, device=device)
    if method != "warp":
        raise ValueError(f"method must be 'warp' or 'oiio' (output='numpy' only); got {method!r}")
    if not isinstance(camera, CatadioptricCamera):
        raise ValueError(f"camera must be a quadproj.CatadioptricCamera; got {type(camera).__name__}")
    env = as_environment(environment)
    offsets = subpixel_offsets(samples)
    background = np.broadcast_to(np.asarray(background, dtype=np.float32), (env.shape[2],))
    sphere = None
    if radius is not None:
        center = camera.camera.center if center is None else as_finite_vector3(center, "center")
        scene = SceneSphere(radius, center=center)
        sphere = (scene.center, scene.radius)
    device = resolve_device(device)
    tile_rows = _tile_rows(tile_rows, camera.camera.width, device)
    image = render_environment_warp(camera, env, offsets, background, sphere, device, tile_rows)
    return image.numpy() if output == "numpy" else image


def environment_point_cloud(environment: ArrayLike, count: int, radius: float, *, center: ArrayLike = (0.0, 0.0, 0.0),
                            elevation_range: tuple[float, float] | None = None, seed: int = 0,
                            device: Device = None) -> tuple[FloatArray, Float32Array]:
    """``count`` points (N, 3) uniformly distributed on the sphere of ``radius`` metres about ``center`` (world),
    within ``elevation_range`` (radians, default the whole sphere), coloured (N, C) by the environment in their
    direction from the centre: the point cloud that render_environment(..., radius, center) paints."""
    count = int(count)
    if count < 1:
        raise ValueError(f"count must be a positive integer; got {count}")
    radius = SceneSphere(radius).radius
    center = as_finite_vector3(center, "center")
    low, high = (-np.pi / 2, np.pi / 2) if elevation_range is None else map(float, elevation_range)
    if not -np.pi / 2 <= low < high <= np.pi / 2:
        raise ValueError(f"elevation_range must be (low, high) radians with -pi/2 <= low < high <= pi/2; "
                         f"got {elevation_range}")
    rng = np.random.default_rng(seed)
    z = rng.uniform(np.sin(low), np.sin(high), count)  # uniform in z: uniform on the sphere's area
    azimuth = rng.uniform(-np.pi, np.pi, count)
    rho = np.sqrt(1.0 - z * z)
    directions = np.column_stack([rho * np.cos(azimuth), rho * np.sin(azimuth), z])
    return center + radius * directions, sample_environment(environment, directions, device=device)


def _as_colours(colours, count):
    """Colours (N, C) float32 of ``count`` points ((N,) is one channel)."""
    colours = np.asarray(colours, dtype=np.float32)
    if colours.ndim == 1:
        colours = colours[:, None]
    if colours.ndim != 2 or len(colours) != count:
        raise ValueError(f"colours must have shape (N, C) with N = {count} (one row per point); "
                         f"got {colours.shape}")
    return colours


def render_point_cloud(camera: CatadioptricCamera, points: ArrayLike, colours: ArrayLike, *,
                       background: ArrayLike = 0.0, samples: int = 1, device: Device = None, chunk: int = 1_000_000,
                       progress: bool = False, return_depth: bool = False,
                       output: Literal["numpy", "warp"] = "numpy") -> Float32Array | tuple[Float32Array, FloatArray]:
    """The catadioptric camera's image (H, W, C) float32 of a coloured point cloud, with a z-buffer.

    points (N, 3) world, metres; colours (N, C) or (N,). Each point is projected exactly (as CatadioptricCamera.project)
    and lands on its nearest pixel (floor(u + 0.5), floor(v + 0.5)); where several land on one pixel the one with the
    shortest light path |COP - M| + |M - P| (M its mirror point) wins, the first of the cloud among equals.
    ``samples`` > 1: the z-buffer has ``samples`` x ``samples`` cells per pixel, and a pixel is the mean of its
    cells that got a point (so a thin line keeps its share of a pixel; it needs about samples ** 2 times as many
    points to cover the image). Projection and z-buffer run on ``device`` (kernels/zbuffer.py: atomic min of the
    path length, then of the point's index among the nearest), in chunks of ``chunk`` points (bounded memory);
    ``progress`` shows a tqdm bar. Pixels without a point get ``background`` (a number or one per channel). With
    ``return_depth`` also the winning path lengths (H, W) float64 (the shortest of a pixel's cells), NaN where no
    point landed.
    Device-resident use: ``points`` a Warp array (N,) vec3d or a float64 (N, 3) array through DLPack /
    ``__cuda_array_interface__`` (PyTorch, CuPy, JAX) and ``colours`` a float32 Warp / DLPack array on the same
    device are used in place (``device`` is theirs); ``output="warp"`` leaves the image (and depth) there as Warp
    arrays.
    """
    if not isinstance(camera, CatadioptricCamera):
        raise ValueError(f"camera must be a quadproj.CatadioptricCamera; got {type(camera).__name__}")
    if output not in ("numpy", "warp"):
        raise ValueError(f"output must be 'numpy' or 'warp'; got {output!r}")
    chunk = as_positive_int(chunk, "chunk")
    samples = as_positive_int(samples, "samples")
    # as_warp_points and reshapes view the caller's memory without owning it, and Python 3.11+ hands the arguments'
    # only references to this frame: keep the caller's arrays alive until the image is made
    caller_arrays = (points, colours)
    if is_device_array(points):
        points = as_warp_points(points)
        device = str(points.device)
        colours = as_device_colours(colours, points.shape[0], device)
    else:
        points = as_points(points, "points")
        colours = _as_colours(colours, len(points))
        device = resolve_device(device)
    count, channels = points.shape[0], colours.shape[1]
    background = np.broadcast_to(np.asarray(background, dtype=np.float32), (channels,))
    starts = range(0, count, chunk)
    if progress:
        from tqdm import tqdm

        starts = tqdm(starts, desc="point cloud", unit="chunk")
    chunks = ((device_array(points[start:min(start + chunk, count)], device, "vec3d"),
               device_array(colours[start:min(start + chunk, count)], device, "float32")) for start in starts)
    image, depth = splat_points(camera, chunks, samples, channels, background, device)
    del caller_arrays
    if output == "numpy":
        image, depth = image.numpy(), depth.numpy()
    return (image, depth) if return_depth else image


def procedural_environment(width: int = 512, height: int = 256) -> Float32Array:
    """A smooth, colourful test environment (He, We, 3) in [0, 1]: bands of longitude and latitude, a sky."""
    lat = np.pi / 2 - (np.arange(height) + 0.5) / height * np.pi
    lon = -np.pi + (np.arange(width) + 0.5) / width * 2 * np.pi
    lon, lat = np.meshgrid(lon, lat)
    r = 0.5 + 0.4 * np.sin(3 * lon) * np.cos(lat)
    g = 0.5 + 0.4 * np.sin(4 * lat + lon)
    b = 0.35 + 0.55 * np.clip(np.sin(lat), 0, 1) + 0.1 * np.cos(5 * lon)
    return np.clip(np.stack([r, g, b], axis=-1), 0, 1).astype(np.float32)
