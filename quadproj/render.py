"""Synthetic catadioptric images: an equirectangular environment seen through the mirror (backward tracing).

The environment is a far sphere: a reflected ray of direction d sees environment pixel (longitude, latitude) of d,
with the EquirectangularView convention (x at longitude 0, z up, row 0 at latitude +pi/2). Pixels whose camera
ray misses the mirror get ``background``.
"""
import numpy as np

from .maps import RemapMaps
from .unwarp import unwarp


def environment_lookup_maps(directions, env_width, env_height):
    """Remap-map coordinates (x, y) in an equirectangular image of the given size for unit directions (N, 3)."""
    lon = np.arctan2(directions[:, 1], directions[:, 0])
    lat = np.arcsin(np.clip(directions[:, 2], -1.0, 1.0))
    x = (lon + np.pi) / (2 * np.pi) * env_width - 0.5
    y = (np.pi / 2 - lat) / np.pi * env_height - 0.5
    return np.clip(x, 0, env_width - 1), np.clip(y, 0, env_height - 1)


def render_environment(camera, environment, *, background=0.0, device=None):
    """The catadioptric camera's image (H, W, C) float32 of an equirectangular ``environment`` (He, We, C)."""
    env = np.asarray(environment, dtype=np.float32)
    if env.ndim == 2:
        env = env[..., None]
    if env.ndim != 3:
        raise ValueError(f"environment must have shape (He, We) or (He, We, C); got {env.shape}")
    cam = camera.camera
    v, u = np.mgrid[0:cam.height, 0:cam.width]
    rays = camera.backproject(np.column_stack([u.ravel(), v.ravel()]).astype(np.float64), device=device)
    x, y = environment_lookup_maps(np.nan_to_num(rays.directions), env.shape[1], env.shape[0])
    shape = (cam.height, cam.width)
    maps = RemapMaps(np.where(rays.valid, x, np.nan).astype(np.float32).reshape(shape),
                     np.where(rays.valid, y, np.nan).astype(np.float32).reshape(shape), rays.valid.reshape(shape))
    return unwarp(env, maps, method="warp", fill=background, device=device)


def procedural_environment(width=512, height=256):
    """A smooth, colourful test environment (He, We, 3) in [0, 1]: bands of longitude and latitude, a sky."""
    lat = np.pi / 2 - (np.arange(height) + 0.5) / height * np.pi
    lon = -np.pi + (np.arange(width) + 0.5) / width * 2 * np.pi
    lon, lat = np.meshgrid(lon, lat)
    r = 0.5 + 0.4 * np.sin(3 * lon) * np.cos(lat)
    g = 0.5 + 0.4 * np.sin(4 * lat + lon)
    b = 0.35 + 0.55 * np.clip(np.sin(lat), 0, 1) + 0.1 * np.cos(5 * lon)
    return np.clip(np.stack([r, g, b], axis=-1), 0, 1).astype(np.float32)
