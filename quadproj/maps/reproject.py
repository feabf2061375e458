"""Dense reprojection of depth images: what another camera (a virtual view of quadproj.maps.views, or a pinhole)
saw with depth becomes, in one projection on the device, remap maps from the catadioptric image to that view and
the catadioptric image of its colours.

A depth image (H, W) of the source holds, per source pixel (OpenCV: pixel centres at integers), either the range
(metres along the pixel's unit ray from the source's centre: ``depth="range"``, quadproj.maps.remap.SceneRange) or
the z-depth (metres along the optical axis, as a depth camera gives it: ``depth="z"``, for a PerspectiveView or a
PinholeCamera). Non-finite or non-positive depths are holes. Each source pixel's world point is projected exactly
(as CatadioptricCamera.project) and:
- ``maps``: the source pixel -> catadioptric pixel remap maps (RemapMaps, the source's shape; the same maps as
  remap_maps(camera, view, SceneRange(range_image)));
- ``image`` (with ``colours``): every point splatted onto its nearest catadioptric pixel through the device z-buffer
  of render_point_cloud (the nearest light path wins each pixel).
"""
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..core.array_types import ArrayLike, Device, Float32Array, FloatArray
from ..core.device import resolve_device
from ..core.errors import ShapeError, as_positive_int
from ..engine.render import ZBuffer, device_array, project_points
from ..geometry.pinhole import PinholeCamera
from .remap import RemapMaps
from .views import PerspectiveView, _View


@dataclass
class DepthReprojection:
    """Result of reproject_depth. maps: RemapMaps of the source's shape (H, W): where each source pixel is seen in
    the catadioptric image (NaN and valid False at holes and where the mirror shows no reflection); image: (H_cam,
    W_cam, C) float32 catadioptric image of the colours, None without colours; depth: (H_cam, W_cam) float64 light
    path lengths |COP - M| + |M - P|, metres, of the points that won each pixel (NaN where none), None without
    colours."""

    maps: RemapMaps
    image: Float32Array | None = None
    depth: FloatArray | None = None


def _source_rays(source, height, width):
    """(centre (3,), unit directions (H * W, 3), optical axis (3,) or None) of every pixel of ``source``, world."""
    v, u = np.mgrid[0:height, 0:width]
    pixels = np.column_stack([u.ravel(), v.ravel()]).astype(np.float64)
    if isinstance(source, PinholeCamera):
        return source.center, source.pixel_rays(pixels), source.R[2]
    directions, seen = source.directions(pixels)
    directions = np.where(seen[:, None], directions, np.nan)
    return source.center, directions, source.R[2] if isinstance(source, PerspectiveView) else None


def depth_points(source: _View | PinholeCamera, depth_image: ArrayLike, *,
                 depth: Literal["range", "z"] = "range") -> FloatArray:
    """World points (H * W, 3), metres, of a depth image (H, W) of ``source`` (a quadproj.maps view or a
    PinholeCamera, whose width and height it must have), row-major; NaN rows at holes. ``depth``: "range" (along
    each pixel's unit ray) or "z" (along the optical axis; PerspectiveView and PinholeCamera only)."""
    if not isinstance(source, (_View, PinholeCamera)):
        raise ValueError(f"source must be a quadproj.maps view or a quadproj.PinholeCamera; got "
                         f"{type(source).__name__}")
    if depth not in ("range", "z"):
        raise ValueError(f"depth must be 'range' or 'z'; got {depth!r}")
    values = np.asarray(depth_image, dtype=np.float64)
    if values.shape != (source.height, source.width):
        raise ShapeError("depth_image", f"({source.height}, {source.width}), the source's height and width",
                         values.shape)
    centre, directions, axis = _source_rays(source, source.height, source.width)
    t = values.ravel()
    if depth == "z":
        if axis is None:
            raise ValueError(f"depth='z' needs a PerspectiveView or a PinholeCamera (an optical axis); got "
                             f"{type(source).__name__} (use depth='range')")
        with np.errstate(divide="ignore", invalid="ignore"):
            t = t / (directions @ axis)
    with np.errstate(invalid="ignore"):
        hole = ~(np.isfinite(t) & (t > 0))
    points = centre + t[:, None] * directions
    points[hole] = np.nan
    return points


def reproject_depth(camera: CatadioptricCamera, source: _View | PinholeCamera, depth_image: ArrayLike,
                    colours: ArrayLike | None = None, *, depth: Literal["range", "z"] = "range", samples: int = 1,
                    background: ArrayLike = 0.0, device: Device = None) -> DepthReprojection:
    """Reproject a depth image (H, W) of ``source`` into the catadioptric ``camera``: remap maps (always) and,
    with ``colours`` (H, W, C) or (H, W) (the source's image), the catadioptric image of those colours and its
    depth. ``depth`` as for depth_points; ``samples``, ``background`` as for render_point_cloud. One projection of
    the H * W points on ``device`` serves both (the module's docstring)."""
    if not isinstance(camera, CatadioptricCamera):
        raise ValueError(f"camera must be a quadproj.CatadioptricCamera; got {type(camera).__name__}")
    points = depth_points(source, depth_image, depth=depth)
    samples = as_positive_int(samples, "samples")
    device = resolve_device(device)
    shape = (source.height, source.width)
    points_device = device_array(points, device, "vec3d")
    if colours is None:
        pixels, _, valid = project_points(camera, points_device)
        return DepthReprojection(_maps(pixels, valid, shape))
    colours = np.asarray(colours, dtype=np.float32)
    if colours.ndim == 2:
        colours = colours[..., None]
    if colours.ndim != 3 or colours.shape[:2] != shape:
        raise ShapeError("colours", f"({shape[0]}, {shape[1]}, C) or ({shape[0]}, {shape[1]}), the depth image's "
                         "shape", colours.shape)
    background = np.broadcast_to(np.asarray(background, dtype=np.float32), (colours.shape[2],))
    zbuffer = ZBuffer(camera, samples, colours.shape[2], device)
    pixels, _, valid = zbuffer.add(points_device, device_array(colours.reshape(-1, colours.shape[2]), device,
                                                               "float32"))
    image, nearest = zbuffer.resolve(background)
    return DepthReprojection(_maps(pixels, valid, shape), image.numpy(), nearest.numpy())


def _maps(pixels, valid, shape):
    """RemapMaps (shape) of a projection's pixels (N,) vec2d and valid (N,) uint8 Warp arrays."""
    source = pixels.numpy().reshape(shape + (2,))
    ok = valid.numpy().astype(bool).reshape(shape)
    return RemapMaps(np.where(ok, source[..., 0], np.nan).astype(np.float32),
                     np.where(ok, source[..., 1], np.nan).astype(np.float32), ok)
