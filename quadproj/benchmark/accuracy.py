"""How the benchmark scores a method's answers against the ground truth: the "recovered" fraction and the p99.9
errors, in mirror sizes and in pixels of an ideal pinhole (BenchPinhole), in bounded memory whatever the number
of points.
"""
import math
from dataclasses import dataclass, field

import numpy as np

RECOVERED_TOLERANCE = 1e-9
"""A ground-truth mirror point counts as recovered when a method returns one within this (x mirror size)."""
FLOAT32_TOLERANCE = 1e-4
"""The same for float32 methods (they stop at float32 resolution: p99.9 1e-6 to 1e-5, max 2e-4 mirror sizes)."""
IMAGE_SIZE_PX = 2000
"""Width in pixels of the ideal image used for pixel errors (see ``BenchPinhole``)."""


class BenchPinhole:
    """An ideal pinhole at the configuration's COP that turns mirror points into pixels, for pixel errors.

    The benchmark mirrors have their own camera centres (not the demo camera's), so each configuration gets an
    undistorted pinhole at its COP, looking along the mean direction to the ground-truth mirror points, with the
    focal length (pixels) that puts the widest ground-truth ray at the edge of an image IMAGE_SIZE_PX wide
    (field of view capped at 160 degrees). A mirror point's pixel is where the ray COP -> M meets that image.
    """

    def __init__(self, cop, sample_mirror_points):
        self.cop = np.asarray(cop, float)
        directions = _unit(np.asarray(sample_mirror_points, float) - self.cop)
        self.axis = _unit(directions.mean(axis=0))
        helper = np.eye(3)[np.argmin(np.abs(self.axis))]
        self.right = _unit(np.cross(self.axis, helper))
        self.down = np.cross(self.axis, self.right)
        half_angle = np.arccos(np.clip(directions @ self.axis, -1.0, 1.0)).max()
        half_angle = min(max(half_angle, 1e-3), np.radians(80.0))
        self.focal_px = 0.5 * IMAGE_SIZE_PX / np.tan(half_angle)

    def pixels(self, mirror_points):
        """(n, 3) mirror points -> (n, 2) pixels relative to the image centre; NaN where not in front."""
        d = np.asarray(mirror_points, float) - self.cop
        depth = d @ self.axis
        with np.errstate(invalid="ignore", divide="ignore"):
            xy = np.stack([d @ self.right, d @ self.down], axis=1) * (self.focal_px / depth)[:, None]
        xy[~(depth > 0)] = np.nan
        return xy

    def pixel_errors(self, mirror_points, true_mirror_points):
        """(n,) pixel distance between the images of two sets of mirror points; inf where either has none."""
        err = np.linalg.norm(self.pixels(mirror_points) - self.pixels(true_mirror_points), axis=1)
        return np.where(np.isfinite(err), err, np.inf)


def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


class ErrorPercentile:
    """Percentiles of a stream of errors (inf = no answer) in bounded memory: exact while at most
    ``exact_limit`` values came in, then from a log histogram (BINS_PER_DECADE bins per decade from 1e-20; the
    upper edge of the bin holding the percentile, so at most 10**(1/50) - 1 = 4.7% above the exact value)."""

    BINS_PER_DECADE, LOWEST, HIGHEST = 50, 1e-20, 1e20

    def __init__(self, exact_limit=2_000_000):
        self.exact_limit = exact_limit
        self.values = []
        self.count = 0
        self.histogram = None

    def add(self, errors):
        errors = np.asarray(errors, float).ravel()
        self.count += len(errors)
        if self.histogram is None:
            self.values.append(errors)
            if self.count <= self.exact_limit:
                return
            errors, self.values = np.concatenate(self.values), []
            decades = int(round(math.log10(self.HIGHEST / self.LOWEST)))
            self.histogram = np.zeros(decades * self.BINS_PER_DECADE + 2, dtype=np.int64)  # + below, above/inf
        with np.errstate(divide="ignore"):
            position = np.floor((np.log10(np.maximum(errors, 0.0)) - math.log10(self.LOWEST)) * self.BINS_PER_DECADE)
        index = np.clip(np.nan_to_num(position, nan=np.inf, posinf=np.inf, neginf=-1), -1, len(self.histogram) - 2)
        np.add.at(self.histogram, index.astype(np.int64) + 1, 1)

    @property
    def exact(self):
        return self.histogram is None

    def percentile(self, q):
        """The q-th percentile (0..100): numpy's 'higher' method, or the histogram's bin edge; None if empty."""
        if self.count == 0:
            return None
        if self.exact:
            return float(np.percentile(np.concatenate(self.values), q, method="higher"))
        rank = math.ceil(q / 100 * self.count)
        index = int(np.searchsorted(np.cumsum(self.histogram), max(rank, 1)))
        if index >= len(self.histogram) - 1:
            return math.inf
        return self.LOWEST * 10 ** (index / self.BINS_PER_DECADE)  # upper edge of bin index - 1


@dataclass
class Accuracy:
    """Accuracy of one method on all its points: recovered fraction and p99.9 errors (mirror sizes, pixels)."""

    count: int = 0
    recovered: int = 0
    tolerance: float = RECOVERED_TOLERANCE
    mirror_errors: ErrorPercentile = field(default_factory=ErrorPercentile)
    pixel_errors: ErrorPercentile = field(default_factory=ErrorPercentile)

    def add(self, solutions, true_mirror_points, mirror, pinhole):
        """solutions: (n, K, 3) mirror points a method returned for n points (NaN rows: none); the one nearest
        the ground truth is compared (a concave mirror shows some points several times: any image counts)."""
        distance = np.linalg.norm(solutions - true_mirror_points[:, None], axis=2) / mirror.size
        distance = np.where(np.isfinite(distance), distance, np.inf)
        nearest = np.argmin(distance, axis=1)
        rows = np.arange(len(distance))
        error = distance[rows, nearest]
        self.count += len(error)
        self.recovered += int(np.sum(error <= self.tolerance))
        self.mirror_errors.add(error)
        self.pixel_errors.add(pinhole.pixel_errors(solutions[rows, nearest], true_mirror_points))

    def summary(self):
        return dict(recovered=self.recovered / self.count if self.count else None,
                    p999_mirror_error=self.mirror_errors.percentile(99.9),
                    p999_pixel_error=self.pixel_errors.percentile(99.9),
                    percentiles_exact=self.mirror_errors.exact)
