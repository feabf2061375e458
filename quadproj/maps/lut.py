"""Forward lookup table: (azimuth, elevation, inverse depth) about a centre -> source pixel, by trilinear
interpolation of exact projections at the nodes of a regular grid.

A world point P is described about ``centre`` c (world frame) by
    r = |P - c| (metres), inverse depth rho = 1 / r (1/m),
    azimuth = atan2(y, x) (radians, from world +x towards +y), elevation = asin(z / r) (radians, up positive),
with (x, y, z) = P - c. The grid has ``shape`` = (na, ne, nd) nodes spaced evenly over the closed ranges (both ends are
nodes). Each node is projected exactly (CatadioptricCamera.project); a lookup interpolates the 8 nodes around a
point, and is invalid when the point lies outside the grid or any of those nodes is invalid. Errors against exact
projection: docs/maps.md. Files: OpenEXR through quadproj.maps.exr_files (float32 channels u, v, valid; the grid as
JSON metadata).
"""
import json
from dataclasses import dataclass
from typing import Any, Self

import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..core.array_types import ArrayLike, BoolArray, Device, FloatArray, PathLike
from ..core.device import resolve_device
from ..core.errors import as_finite_vector3, as_points
from ..engine.render import lut_projection

CONVENTION = ("quadproj forward LUT: node (ia, ie, id) at image x = ia, y = id * ne + ie; u, v are source pixel "
              "coordinates with (0, 0) the centre of the top-left pixel (NaN where invalid); valid is 1 or 0")
CHANNELS = ("u", "v", "valid")


def _as_range(value, name, low=-np.inf, high=np.inf, width=np.inf):
    try:
        a, b = (float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be two numbers (low, high); got {value!r}") from None
    if not (np.isfinite(a) and np.isfinite(b) and a < b):
        raise ValueError(f"{name} must be finite with low < high; got ({a}, {b})")
    if a < low or b > high or b - a > width + 1e-12:
        raise ValueError(f"{name} must lie in [{low:g}, {high:g}] and span at most {width:g}; got ({a}, {b})")
    return (a, b)


@dataclass
class ForwardLUT:
    """centre (3,) world, metres; azimuth_range, elevation_range (low, high) radians; inverse_depth_range (low,
    high) 1/m; pixels (na, ne, nd, 2) float64 source pixels at the nodes (NaN where invalid); valid (na, ne, nd)."""

    centre: np.ndarray
    azimuth_range: tuple
    elevation_range: tuple
    inverse_depth_range: tuple
    pixels: np.ndarray
    valid: np.ndarray

    @property
    def shape(self) -> tuple[int, ...]:
        """(na, ne, nd): nodes along azimuth, elevation and inverse depth."""
        return self.valid.shape

    def axes(self) -> tuple[FloatArray, ...]:
        """The node values: azimuths (na,), elevations (ne,) radians, inverse depths (nd,) 1/m."""
        return tuple(np.linspace(lo, hi, n) for (lo, hi), n in
                     zip((self.azimuth_range, self.elevation_range, self.inverse_depth_range), self.shape))

    def node_points(self) -> FloatArray:
        """World points (na, ne, nd, 3) of the grid nodes."""
        a, e, rho = np.meshgrid(*self.axes(), indexing="ij")
        return to_points(self.centre, a, e, rho)

    @classmethod
    def build(cls, camera: CatadioptricCamera, centre: ArrayLike, azimuth_range: tuple[float, float],
              elevation_range: tuple[float, float], inverse_depth_range: tuple[float, float],
              shape: tuple[int, ...], *, device: Device = None, progress: bool = True,
              chunk: int = 1_000_000) -> Self:
        """Project every node of the grid exactly through the CatadioptricCamera ``camera``: per chunk of
        ``chunk`` nodes one kernel generates them and the projection runs on ``device`` (engine/render.py).

        azimuth_range: width at most 2 pi (e.g. (-pi, pi)); elevation_range within [-pi/2, pi/2]; inverse_depth_range
        strictly positive (1/m; a far limit such as 1e-4 stands for 10 km); shape (na, ne, nd), each >= 2.
        ``progress`` shows a tqdm bar over chunks of ``chunk`` nodes.
        """
        from ..camera.catadioptric import CatadioptricCamera

        if not isinstance(camera, CatadioptricCamera):
            raise ValueError(f"camera must be a quadproj.CatadioptricCamera; got {type(camera).__name__}")
        centre = as_finite_vector3(centre, "centre")
        azimuth_range = _as_range(azimuth_range, "azimuth_range", width=2 * np.pi)
        elevation_range = _as_range(elevation_range, "elevation_range", -np.pi / 2, np.pi / 2)
        inverse_depth_range = _as_range(inverse_depth_range, "inverse_depth_range")
        if inverse_depth_range[0] <= 0:
            raise ValueError(f"inverse_depth_range must be positive (1/m; use a small value for far points); "
                             f"got {inverse_depth_range}")
        try:
            shape = tuple(int(n) for n in shape)
        except (TypeError, ValueError):
            raise ValueError(f"shape must be three integers (na, ne, nd); got {shape!r}") from None
        if len(shape) != 3 or min(shape) < 2:
            raise ValueError(f"shape must be three integers (na, ne, nd), each at least 2; got {shape}")
        lut = cls(centre, azimuth_range, elevation_range, inverse_depth_range, np.full(shape + (2,), np.nan),
                  np.zeros(shape, bool))
        pixels, valid = lut.pixels.reshape(-1, 2), lut.valid.reshape(-1)
        ranges = (azimuth_range, elevation_range, inverse_depth_range)
        device = resolve_device(device)
        starts = range(0, len(valid), int(chunk))
        if progress:
            from tqdm import tqdm

            starts = tqdm(starts, desc="forward LUT", unit="chunk")
        for start in starts:
            count = min(int(chunk), len(valid) - start)
            pixels[start:start + count], valid[start:start + count] = lut_projection(
                camera, centre, ranges, shape, start, count, device)
        return lut

    def coordinates(self, points: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(azimuth, elevation, inverse depth), each (N,), of world points (N, 3); the azimuth is brought into
        [azimuth_low, azimuth_low + 2 pi)."""
        d = as_points(points, "points") - self.centre
        r = np.linalg.norm(d, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            elevation = np.arcsin(np.clip(d[:, 2] / r, -1.0, 1.0))
            rho = 1.0 / r
        low = self.azimuth_range[0]
        azimuth = low + np.mod(np.arctan2(d[:, 1], d[:, 0]) - low, 2 * np.pi)
        return azimuth, elevation, rho

    def lookup(self, points: ArrayLike) -> tuple[FloatArray, BoolArray]:
        """Source pixels (N, 2) float64 of world points (N, 3) by trilinear interpolation, and valid (N,) bool:
        False (and NaN pixels) outside the grid or where any of the 8 surrounding nodes is invalid."""
        coords = self.coordinates(points)
        n = len(coords[0])
        index, weight = [], []
        inside = np.ones(n, dtype=bool)
        for value, (lo, hi), count in zip(coords, (self.azimuth_range, self.elevation_range, self.inverse_depth_range),
                                          self.shape):
            f = (value - lo) / (hi - lo) * (count - 1)
            with np.errstate(invalid="ignore"):  # a point on the boundary may round to just outside it
                inside &= (f >= -1e-9) & (f <= count - 1 + 1e-9)
            i0 = np.clip(np.floor(np.nan_to_num(f)), 0, count - 2).astype(np.int64)
            index.append(i0)
            weight.append(np.clip(np.nan_to_num(f) - i0, 0.0, 1.0))
        pixels = np.zeros((n, 2))
        valid = inside.copy()
        for corner in range(8):
            bits = [(corner >> k) & 1 for k in range(3)]
            ia, ie, id_ = (index[k] + bits[k] for k in range(3))
            w = np.prod([weight[k] if bits[k] else 1.0 - weight[k] for k in range(3)], axis=0)
            valid &= self.valid[ia, ie, id_]
            pixels += w[:, None] * np.nan_to_num(self.pixels[ia, ie, id_])
        pixels[~valid] = np.nan
        return pixels, valid

    def random_points(self, count: int, seed: int = 0) -> FloatArray:
        """``count`` world points (N, 3) uniform in (azimuth, elevation, inverse depth) inside the grid."""
        rng = np.random.default_rng(seed)
        coords = [rng.uniform(lo, hi, int(count)) for lo, hi in
                  (self.azimuth_range, self.elevation_range, self.inverse_depth_range)]
        return to_points(self.centre, *coords)

    def save(self, path: PathLike, description: dict[str, Any] | None = None) -> None:
        """Write the LUT to OpenEXR (``path`` .exr): an image na wide and ne * nd high, float32 channels u, v,
        valid; the centre, ranges, shape and ``description`` (a dict) as the JSON attribute quadproj:lut."""
        from .exr_files import write_exr

        na, ne, nd = self.shape
        image = np.concatenate([self.pixels, self.valid[..., None].astype(np.float64)], axis=-1)  # (na, ne, nd, 3)
        image = np.transpose(image, (2, 1, 0, 3)).reshape(nd * ne, na, 3)
        grid = dict(centre=self.centre.tolist(), azimuth_range=list(self.azimuth_range),
                    elevation_range=list(self.elevation_range), inverse_depth_range=list(self.inverse_depth_range),
                    shape=[na, ne, nd], description=description or {})
        write_exr(path, image, CHANNELS, {"quadproj:convention": CONVENTION, "quadproj:lut": json.dumps(grid)})

    @classmethod
    def load(cls, path: PathLike) -> Self:
        """A LUT written by ``save`` (node pixels come back as float32 values)."""
        from .exr_files import MapFileError, read_exr

        image, grid = read_exr(path, CHANNELS, CONVENTION, "quadproj:lut")
        try:
            na, ne, nd = (int(n) for n in grid["shape"])
            if image.shape[:2] != (nd * ne, na):
                raise MapFileError(f"{path}: image size {image.shape[1]} x {image.shape[0]} does not match the grid "
                                   f"shape {grid['shape']}")
            cells = np.transpose(image.reshape(nd, ne, na, 3), (2, 1, 0, 3)).astype(np.float64)
            valid = cells[..., 2] > 0.5
            pixels = cells[..., :2].copy()
            pixels[~valid] = np.nan
            return cls(as_finite_vector3(grid["centre"], "centre"), tuple(grid["azimuth_range"]),
                       tuple(grid["elevation_range"]), tuple(grid["inverse_depth_range"]), pixels, valid)
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, MapFileError):
                raise
            raise MapFileError(f"{path}: 'quadproj:lut' does not describe a grid ({exc})") from None


def to_points(centre: ArrayLike, azimuth: ArrayLike, elevation: ArrayLike, inverse_depth: ArrayLike) -> FloatArray:
    """World points (..., 3) at (azimuth, elevation) radians and inverse depth (1/m) about ``centre`` (3,)."""
    r = 1.0 / np.asarray(inverse_depth, dtype=np.float64)
    cos_e = np.cos(elevation)
    return np.asarray(centre) + r[..., None] * np.stack(
        [cos_e * np.cos(azimuth), cos_e * np.sin(azimuth), np.sin(elevation)], axis=-1)


def interpolation_error(lut: ForwardLUT, camera: CatadioptricCamera, count: int = 100_000, seed: int = 0,
                        device: Device = None) -> dict[str, Any]:
    """Pixel distance |lookup - exact projection| on ``count`` random points inside the grid, where both are valid:
    dict(median, p99, max (px), both_valid (fraction of the points valid both ways), lut_only and exact_only
    (fractions valid in the LUT only / in exact projection only), disagree (their sum), errors (the array, px))."""
    points = lut.random_points(count, seed)
    pixels, valid = lut.lookup(points)
    exact = camera.project(points, device=device)
    both = valid & exact.valid
    errors = np.linalg.norm(pixels[both] - exact.pixels[both], axis=1)
    return dict(median=float(np.median(errors)), p99=float(np.percentile(errors, 99)), max=float(errors.max()),
                both_valid=float(both.mean()), lut_only=float(np.mean(valid & ~exact.valid)),
                exact_only=float(np.mean(~valid & exact.valid)), disagree=float(np.mean(valid != exact.valid)),
                errors=errors)
