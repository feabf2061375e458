"""Equirectangular environments (Blender's convention, docs/conventions.md "Views"): lookup coordinates of
directions, bilinear samples, and the subpixel grid the renders supersample with. Shared by the device renders
(render.py) and their host reference (render_reference.py).
"""
import numpy as np

from ..core.array_types import ArrayLike, Device, Float32Array, FloatArray
from ..core.errors import as_positive_int
from .remap import RemapMaps
from .unwarp import EDGE_PADDING, unwarp

ENVIRONMENT_SAMPLES = 2
"""render_environment's default samples per pixel side (4 rays per pixel): enough that lines one environment
pixel wide no longer break up where the mirror shrinks the environment, at 4 times the cost of one ray."""


def environment_lookup_maps(directions: FloatArray, env_width: int,
                            env_height: int) -> tuple[FloatArray, FloatArray]:
    """Remap-map coordinates (x, y) in an equirectangular image of the given size for unit directions (N, 3):
    the inverse of the full EquirectangularView. x (longitude -atan2(y, x), increasing to the right) lies in
    -0.5..We-0.5 and wraps there (both ends are longitude 180 deg); y (latitude, +90 deg at the top) in
    -0.5..He-0.5."""
    longitude = -np.arctan2(directions[:, 1], directions[:, 0])
    latitude = np.arcsin(np.clip(directions[:, 2], -1.0, 1.0))
    x = (longitude + np.pi) / (2 * np.pi) * env_width - 0.5
    y = (np.pi / 2 - latitude) / np.pi * env_height - 0.5
    return x, y


def as_environment(environment):
    env = np.asarray(environment, dtype=np.float32)
    if env.ndim == 2:
        env = env[..., None]
    if env.ndim != 3:
        raise ValueError(f"environment must have shape (He, We) or (He, We, C); got {env.shape}")
    return env


def sample_environment(environment: ArrayLike, directions: ArrayLike, *, method: str = "warp",
                       device: Device = None) -> Float32Array:
    """Colours (N, C) float32 of an equirectangular ``environment`` in unit world ``directions`` (N, 3), sampled by
    unwarp's ``method`` ("warp": bilinear; "oiio": st_warp, triangle filter); NaN directions give 0.

    Longitude wraps (the environment is read with EDGE_PADDING columns of its other end on either side, so the
    seam at 180 deg blends its two edge columns); latitude clamps to the top and bottom rows (unwarp's rule)."""
    env = as_environment(environment)
    directions = np.asarray(directions, dtype=np.float64)
    ok = np.all(np.isfinite(directions), axis=1)
    x, y = environment_lookup_maps(np.nan_to_num(directions), env.shape[1], env.shape[0])
    columns = np.arange(-EDGE_PADDING, env.shape[1] + EDGE_PADDING) % env.shape[1]
    maps = RemapMaps(np.where(ok, x + EDGE_PADDING, np.nan).astype(np.float32)[:, None],
                     np.where(ok, y, np.nan).astype(np.float32)[:, None], ok[:, None])
    return unwarp(env[:, columns], maps, method=method, device=device)[:, 0, :]


def subpixel_offsets(samples: int) -> FloatArray:
    """The (du, dv) offsets (samples ** 2, 2), pixels, of a ``samples`` x ``samples`` grid of points within a pixel:
    the centres of its sub-cells, (i + 0.5) / samples - 0.5."""
    samples = as_positive_int(samples, "samples")
    steps = (np.arange(samples) + 0.5) / samples - 0.5
    du, dv = np.meshgrid(steps, steps)
    return np.column_stack([du.ravel(), dv.ravel()])
