"""What a calibration estimates, packed into one vector x and back into a CatadioptricCamera.

x holds changes from the ``initial`` camera (x = 0 is the initial camera), in groups:
- "mirror_pose" (5 entries): the mirror's axis tilted by the rotation vector tilt_1 b1 + tilt_2 b2 (radians,
  world frame: b1, b2 perpendicular to the initial axis), mirror_R = exp([tilt]x) mirror_R0, and its origin moved
  by shift_1 b1 + shift_2 b2 + shift_axis a0 (lengths). The turn about the axis is not observable (every mirror
  here is rotationally symmetric): it is the gauge, held at the initial one. With "mirror_shape" too, the move
  along the axis is left out: it equals a change of B and C.
- "intrinsics" (fx, fy, cx, cy, pixels), "distortion" (k1, k2, p1, p2, k3), "mirror_shape" (A, B, C).
The pinhole's pose (R, t) is never estimated: it defines the world frame.
"""
from dataclasses import dataclass

import numpy as np

from ..camera.catadioptric import PARAMETER_NAMES, CatadioptricCamera
from ..core.array_types import FloatArray
from ..geometry.mirror import Mirror
from ..geometry.pinhole import PinholeCamera
from .rotations import exp_rotation, left_jacobian, perpendicular_basis, rotation_between

GROUPS = ("mirror_pose", "intrinsics", "distortion", "mirror_shape")
"""The names ``calibrate(estimate=...)`` accepts."""

_KERNEL_COLUMN = {name: k for k, name in enumerate(PARAMETER_NAMES)}


def check_estimate(estimate) -> tuple[str, ...]:
    """``estimate`` as a tuple of known group names (in GROUPS order); ValueError for unknown, empty or repeated."""
    if isinstance(estimate, str):
        estimate = (estimate,)
    estimate = tuple(estimate)
    unknown = [name for name in estimate if name not in GROUPS]
    if unknown or not estimate or len(set(estimate)) != len(estimate):
        raise ValueError(f"estimate must name one or more of {GROUPS}, each once; got {estimate!r}")
    return tuple(name for name in GROUPS if name in estimate)


@dataclass(frozen=True)
class ParameterLayout:
    """The packing of the estimated parameters for one initial camera: ``names`` (P,), ``camera(x)``,
    ``chain(d_pixels_d_params, x)`` (the kernels' 24 columns -> the P entries of x) and ``typical_steps`` (P,)."""

    initial: CatadioptricCamera
    groups: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "groups", check_estimate(self.groups))

    @property
    def length_scale(self) -> float:
        """The mirror's size (a length): the scale of typical shifts."""
        return float(self.initial.mirror.size)

    @property
    def axis(self) -> FloatArray:
        """The initial mirror's axis in the world, (3,)."""
        return self.initial.mirror_R[:, 2]

    @property
    def tilt_basis(self) -> FloatArray:
        """(3, 2) world directions b1, b2 of tilt_1, tilt_2 (and of shift_1, shift_2)."""
        return perpendicular_basis(self.axis)

    @property
    def shift_basis(self) -> FloatArray:
        """(3, 2 or 3): world directions of the mirror's shifts (b1, b2 and, without mirror_shape, the axis)."""
        if "mirror_shape" in self.groups:
            return self.tilt_basis
        return np.column_stack([self.tilt_basis, self.axis])

    @property
    def names(self) -> tuple[str, ...]:
        """The name of each entry of x."""
        names = []
        for group in self.groups:
            if group == "mirror_pose":
                names += ["mirror_tilt_1", "mirror_tilt_2", "mirror_shift_1", "mirror_shift_2", "mirror_shift_axis"][
                    :2 + self.shift_basis.shape[1]]
            else:
                names += list(self._kernel_names(group))
        return tuple(names)

    @property
    def size(self) -> int:
        """P, the number of estimated entries."""
        return len(self.names)

    @staticmethod
    def _kernel_names(group: str) -> tuple[str, ...]:
        return {"intrinsics": ("fx", "fy", "cx", "cy"), "distortion": ("k1", "k2", "p1", "p2", "k3"),
                "mirror_shape": ("A", "B", "C")}[group]

    def _split(self, x: FloatArray) -> dict[str, FloatArray]:
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (self.size,):
            raise ValueError(f"x must have shape ({self.size},) for {self.names}; got {x.shape}")
        parts, start = {}, 0
        for group in self.groups:
            count = 2 + self.shift_basis.shape[1] if group == "mirror_pose" else len(self._kernel_names(group))
            parts[group] = x[start:start + count]
            start += count
        return parts

    def camera(self, x: FloatArray) -> CatadioptricCamera:
        """The camera with parameters x (x = 0: the initial camera)."""
        parts, cam, mirror = self._split(x), self.initial.camera, self.initial.mirror
        mirror_R, mirror_t = self.initial.mirror_R, self.initial.mirror_t
        K, dist, shape = cam.K.copy(), cam.dist.copy(), np.array([mirror.A, mirror.B, mirror.C])
        if "mirror_pose" in parts:
            pose = parts["mirror_pose"]
            mirror_R = exp_rotation(self.tilt_basis @ pose[:2]) @ mirror_R
            mirror_t = mirror_t + self.shift_basis @ pose[2:]
        if "intrinsics" in parts:
            K[0, 0], K[1, 1], K[0, 2], K[1, 2] = np.array([K[0, 0], K[1, 1], K[0, 2], K[1, 2]]) + parts["intrinsics"]
        if "distortion" in parts:
            dist = dist + parts["distortion"]
        if "mirror_shape" in parts:
            shape = shape + parts["mirror_shape"]
        return CatadioptricCamera(Mirror(*shape, mirror.z_min, mirror.z_max),
                                  PinholeCamera(K, cam.width, cam.height, dist, cam.R, cam.t), mirror_R, mirror_t)

    def chain(self, d_pixels_d_params: FloatArray, x: FloatArray) -> FloatArray:
        """d pixels / d x (N, 2, P) from the kernels' d pixels / d parameters (N, 2, 24) at the camera of x."""
        parts, blocks = self._split(x), []
        for group in self.groups:
            if group == "mirror_pose":
                rotation = _columns(d_pixels_d_params, "mirror_rotation_x", 3)
                tilt = self.tilt_basis @ parts[group][:2]
                blocks.append(rotation @ left_jacobian(tilt) @ self.tilt_basis)
                blocks.append(_columns(d_pixels_d_params, "mirror_tx", 3) @ self.shift_basis)
            else:
                names = self._kernel_names(group)
                blocks.append(_columns(d_pixels_d_params, names[0], len(names)))
        return np.concatenate(blocks, axis=2)

    def typical_steps(self) -> FloatArray:
        """(P,) a typical change of each entry (column scales of the rank check; finite-difference steps): 1 mrad,
        1e-3 mirror sizes, 1e-3 of the focal length, 0.1 px, 1e-3 for distortion and A, the size's powers for B, C."""
        size, f = self.initial.mirror.size, float(self.initial.camera.K[0, 0])
        steps = {"mirror_tilt_1": 1e-3, "mirror_tilt_2": 1e-3, "fx": 1e-3 * f, "fy": 1e-3 * f, "cx": 0.1, "cy": 0.1,
                 "A": 1e-3, "B": 1e-3 * size, "C": 1e-3 * size ** 2}
        return np.array([steps.get(name, 1e-3 * size if name.startswith("mirror_shift") else 1e-3)
                         for name in self.names])

    def coordinates_of(self, camera: CatadioptricCamera) -> FloatArray:
        """x (P,) of another camera of the same design (e.g. the truth in a test), for the estimated groups:
        the smallest tilt that turns the initial axis onto ``camera``'s (the turn about the axis does not count).
        With "mirror_shape", ``camera``'s mirror origin first slides along its axis into the plane of shift_1,
        shift_2, and A, B, C change to describe the same surface from there."""
        axis, origin = camera.mirror_R[:, 2], camera.mirror_t
        A, B, C = camera.mirror.A, camera.mirror.B, camera.mirror.C
        if "mirror_shape" in self.groups and "mirror_pose" in self.groups:
            slide = -np.dot(origin - self.initial.mirror_t, self.axis) / np.dot(axis, self.axis)
            origin = origin + slide * axis  # the surface in the slid frame: z -> z + slide
            B, C = B + 2 * A * slide, C - A * slide ** 2 - B * slide
        parts = []
        for group in self.groups:
            if group == "mirror_pose":
                tilt = rotation_between(self.axis, axis)
                parts += [self.tilt_basis.T @ tilt, self.shift_basis.T @ (origin - self.initial.mirror_t)]
            elif group == "intrinsics":
                parts.append(_intrinsics(camera.camera.K) - _intrinsics(self.initial.camera.K))
            elif group == "distortion":
                parts.append(camera.camera.dist - self.initial.camera.dist)
            else:
                initial = self.initial.mirror
                parts.append(np.array([A - initial.A, B - initial.B, C - initial.C]))
        return np.concatenate(parts)


def _intrinsics(K: FloatArray) -> FloatArray:
    return np.array([K[0, 0], K[1, 1], K[0, 2], K[1, 2]])


def _columns(d_pixels_d_params: FloatArray, first: str, count: int) -> FloatArray:
    start = _KERNEL_COLUMN[first]
    return d_pixels_d_params[:, :, start:start + count]
