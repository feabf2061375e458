"""Calibration of a CatadioptricRig (one pinhole, several mirrors): the packing of its parameters and its problem.

x holds the shared pinhole's entries first ("intrinsics", "distortion": one pinhole), then each mirror's own
("mirror_pose", "mirror_shape"), named mirror_<m>_tilt_1, ..., mirror_<m>_A. Each mirror has its ParameterLayout
(parameters.py); ``index[m]`` picks that layout's entries out of x. The rows of the problem: per view, per mirror,
the corners that mirror shows; one board pose per view, shared by all mirrors.
"""
from dataclasses import dataclass, field

import numpy as np

from ..camera.rig import CatadioptricRig
from ..core.array_types import BoolArray, FloatArray
from .parameters import ParameterLayout, check_estimate
from .problem import CalibrationProblem, project_unbounded

SHARED = ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3")
"""The pinhole's entries: one for the whole rig."""


def mirror_name(m: int, name: str) -> str:
    """The rig's name of mirror ``m``'s entry ``name``: mirror_tilt_1 -> mirror_0_tilt_1, A -> mirror_0_A."""
    return f"mirror_{m}_{name[len('mirror_'):] if name.startswith('mirror_') else name}"


@dataclass(frozen=True)
class RigLayout:
    """The packing of the estimated parameters of a rig: ``names`` (P,), ``camera(x)`` (a CatadioptricRig),
    ``mirrors[m]`` (mirror m's ParameterLayout) and ``index[m]`` (its entries' positions in x)."""

    initial: CatadioptricRig
    groups: tuple[str, ...]
    mirrors: tuple[ParameterLayout, ...] = field(init=False)
    names: tuple[str, ...] = field(init=False)
    index: tuple[np.ndarray, ...] = field(init=False)

    def __post_init__(self) -> None:
        groups = check_estimate(self.groups)
        mirrors = tuple(ParameterLayout(camera, groups) for camera in self.initial.mirrors)
        names = [name for name in mirrors[0].names if name in SHARED]
        index = []
        for m, layout in enumerate(mirrors):
            own = [mirror_name(m, name) for name in layout.names if name not in SHARED]
            names += own
            index.append(np.array([names.index(name if name in SHARED else mirror_name(m, name))
                                   for name in layout.names], dtype=np.intp))
        for key, value in (("groups", groups), ("mirrors", mirrors), ("names", tuple(names)), ("index", tuple(index))):
            object.__setattr__(self, key, value)

    @property
    def size(self) -> int:
        return len(self.names)

    @property
    def length_scale(self) -> float:
        """The mean mirror size (a length): the scale of typical board shifts."""
        return float(np.mean([layout.length_scale for layout in self.mirrors]))

    def camera(self, x: FloatArray) -> CatadioptricRig:
        """The rig with parameters x (x = 0: the initial rig)."""
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.size,):
            raise ValueError(f"x must have shape ({self.size},) for {self.names}; got {x.shape}")
        return CatadioptricRig([layout.camera(x[i]) for layout, i in zip(self.mirrors, self.index)])

    def typical_steps(self) -> FloatArray:
        """(P,) a typical change of each entry (ParameterLayout.typical_steps per mirror)."""
        return self._scatter([layout.typical_steps() for layout in self.mirrors])

    def coordinates_of(self, rig: CatadioptricRig) -> FloatArray:
        """x (P,) of another rig of the same design (e.g. the truth in a test); ParameterLayout.coordinates_of."""
        return self._scatter([layout.coordinates_of(camera) for layout, camera in zip(self.mirrors, rig.mirrors)])

    def _scatter(self, parts: list[FloatArray]) -> FloatArray:
        x = np.zeros(self.size)
        for part, i in zip(parts, self.index):
            x[i] = part
        return x


@dataclass
class RigProjection:
    """The rows of a RigProblem projected: pixels (M, 2), valid (M,); with jacobians d pixels / d x (M, 2, P) and
    d pixels / d world points (M, 2, 3)."""

    pixels: FloatArray
    valid: BoolArray
    d_camera: FloatArray | None = None
    d_points: FloatArray | None = None


@dataclass
class RigProblem(CalibrationProblem):
    """CalibrationProblem for a rig: ``board_points[v]``, ``observed[v]`` are view v's rows of all mirrors (in
    mirror order), ``mirror_of_row`` (M,) the mirror of each row. Each mirror's rows go through its own camera."""

    mirror_of_row: np.ndarray = None

    def predict(self, z: FloatArray, jacobians: bool = False) -> RigProjection:
        layout, x = self.layout, z[:self.layout.size]
        points, M, P = self.world_points(z), len(self.mirror_of_row), layout.size
        out = RigProjection(np.full((M, 2), np.nan), np.zeros(M, dtype=bool))
        if jacobians:
            out.d_camera, out.d_points = np.zeros((M, 2, P)), np.zeros((M, 2, 3))
        for m, (mirror_layout, i) in enumerate(zip(layout.mirrors, layout.index)):
            rows = self.mirror_of_row == m
            if not rows.any():
                continue
            part = project_unbounded(mirror_layout.camera(x[i]), points[rows], device=self.device,
                                     jacobians=jacobians)
            out.pixels[rows], out.valid[rows] = part.pixels, part.valid
            if jacobians:
                d_camera = np.zeros((int(rows.sum()), 2, P))
                d_camera[:, :, i] = mirror_layout.chain(part.d_pixels_d_params, x[i])
                out.d_camera[rows], out.d_points[rows] = d_camera, part.d_pixels_d_points
        return out

    def derivatives(self, z: FloatArray) -> tuple[FloatArray, FloatArray, BoolArray]:
        projection = self.predict(z, jacobians=True)
        return projection.d_camera, projection.d_points, projection.valid
