"""The benchmark's mirrors and cameras, shared by ``quadproj bench``, the bench/ scripts and the tests: each case a
Mirror and the off-axis camera centre it is seen from; the suite's configurations (a case seen off-axis or from
the axis) and their ground truth, traced backwards in bounded chunks (quadproj.reference.groundtruth).
"""
import math
from dataclasses import dataclass

import numpy as np

from ..geometry.mirror import Mirror
from ..reference.groundtruth import trace_backward


@dataclass(frozen=True)
class MirrorCase:
    """A mirror and the off-axis COP it is seen from (mirror frame, mirror sizes). ``convex``: the mirror is
    convex as seen from that COP (a point shows once); ``expression``: how the mirror is built, for reports."""

    mirror: Mirror
    cop: tuple
    convex: bool
    expression: str

    @property
    def mirror_and_cop(self):
        """(mirror, cop as a float array)."""
        return self.mirror, np.array(self.cop, dtype=float)


def mirror_case(constructor, *args, cop, convex, **kwargs):
    """The MirrorCase of ``constructor(*args, **kwargs)`` (a Mirror class method) seen from ``cop``."""
    words = [repr(a) for a in args] + [f"{key}={value!r}" for key, value in kwargs.items()]
    return MirrorCase(constructor(*args, **kwargs), tuple(float(c) for c in cop), convex,
                      f"Mirror.{constructor.__name__}({', '.join(words)})")


CASES = {
    "hyperboloid_convex": mirror_case(Mirror.hyperboloid, 1.0, 0.8, sheet="lower", z_rim=-3.0, cop=(0.2, 0.3, 2.0),
                                      convex=True),  # degree 8
    "hyperboloid_concave": mirror_case(Mirror.hyperboloid, 1.0, 0.8, z_rim=3.0, cop=(0.2, 0.3, 5.0), convex=False),
    "sphere": mirror_case(Mirror.sphere, 1.0, cop=(0.3, 0.2, 3.0), convex=True),  # degree 4
    "ellipsoid": mirror_case(Mirror.ellipsoid, 1.0, 0.6, cop=(0.4, -0.3, 2.5), convex=True),
    "paraboloid_convex": mirror_case(Mirror.paraboloid, -0.5, z_min=-2.0, cop=(0.3, 0.1, 3.0), convex=True),
    "paraboloid_concave": mirror_case(Mirror.paraboloid, 0.5, z_max=2.0, cop=(0.3, 0.1, 4.0), convex=False),  # degree 7
}
"""name -> MirrorCase: the mirrors of the benchmarks (tests/conftest.py names them the same)."""

MIRRORS = {"hyperboloid": CASES["hyperboloid_convex"], "sphere": CASES["sphere"],
           "paraboloid": CASES["paraboloid_concave"], "ellipsoid": CASES["ellipsoid"]}
"""The suite's mirrors (what --mirrors takes), in the order that seeds their ground truth."""
CAMERAS = ("off-axis", "axial")
"""off-axis: the COP of ``MIRRORS``; axial: the same height on the mirror axis, COP = (0, 0, z)."""


@dataclass
class Configuration:
    """One mirror and camera centre (mirror frame)."""

    mirror_name: str
    camera: str
    mirror: Mirror
    cop: np.ndarray
    pinhole: object = None  # an accuracy.BenchPinhole, set by run_suite from a sample of ground-truth points

    @property
    def name(self):
        return f"{self.mirror_name}, {self.camera}"

    @classmethod
    def build(cls, mirror_name, camera):
        if mirror_name not in MIRRORS:
            raise ValueError(f"unknown mirror {mirror_name!r}; expected one of {', '.join(MIRRORS)}")
        if camera not in CAMERAS:
            raise ValueError(f"unknown camera {camera!r}; expected one of {', '.join(CAMERAS)}")
        mirror, cop = MIRRORS[mirror_name].mirror_and_cop
        if camera == "axial":
            cop[:2] = 0.0
        return cls(mirror_name, camera, mirror, cop)


class GroundTruth:
    """``count`` ground-truth pairs (points P, mirror points M) of a configuration, in chunks of at most
    ``chunk_size``. Chunk i comes from trace_backward with seed [*seed, i] (seed: a tuple of ints), so the same
    arguments give the same points; a single chunk is kept in memory, larger sets are traced again on every pass
    (bounded memory)."""

    def __init__(self, config, count, chunk_size, seed=(0,)):
        self.config, self.count, self.chunk_size, self.seed = config, int(count), int(chunk_size), tuple(seed)
        self._cached = None

    @property
    def chunk_count(self):
        return math.ceil(self.count / self.chunk_size)

    def chunks(self):
        """Yields (points (n, 3), mirror_points (n, 3)) chunk by chunk, n <= chunk_size, count points in all."""
        if self.chunk_count == 1:
            if self._cached is None:
                self._cached = self._trace(self.count, 0)
            yield self._cached
            return
        for index in range(self.chunk_count):
            start = index * self.chunk_size
            yield self._trace(min(self.chunk_size, self.count - start), index)

    def _trace(self, count, index):
        """Exactly ``count`` pairs of chunk ``index``: rays are traced with some to spare (blocked ones are dropped)."""
        mirror, cop = self.config.mirror, self.config.cop
        spare = 3
        for _ in range(6):
            points, mirror_points = trace_backward(mirror, cop, spare * count + 100, seed=[*self.seed, index])
            if len(points) >= count:
                return points[:count], mirror_points[:count]
            spare *= 2
        raise ValueError(f"{self.config.name}: only {len(points)} of {count} ground-truth points could be traced")
