"""Rotation vectors (axis * angle, radians) for the solver: the exponential map and its left Jacobian.

A pose R = exp([w]x) R_ref is moved by the vector w; a left perturbation exp([e]x) R (what the kernels
differentiate, quadproj.camera.catadioptric.PARAMETER_NAMES) relates to a change of w by e = J_l(w) dw.
"""
import numpy as np

from ..core.array_types import FloatArray
from ..geometry.pinhole import rodrigues


def skew(v: FloatArray) -> FloatArray:
    """[v]x (3, 3): the matrix of the cross product v x ."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def exp_rotation(w: FloatArray) -> FloatArray:
    """exp([w]x), the (3, 3) rotation by |w| radians about w (Rodrigues' formula)."""
    return rodrigues(w)


def left_jacobian(w: FloatArray) -> FloatArray:
    """J_l(w) (3, 3): d exp([w + dw]x) = exp([J_l(w) dw]x) exp([w]x) to first order."""
    angle = float(np.linalg.norm(w))
    W = skew(w)
    if angle < 1e-8:
        return np.eye(3) + 0.5 * W
    return (np.eye(3) + (1 - np.cos(angle)) / angle ** 2 * W
            + (angle - np.sin(angle)) / angle ** 3 * (W @ W))


def perpendicular_basis(axis: FloatArray) -> FloatArray:
    """(3, 2): two orthonormal vectors perpendicular to the unit ``axis``, with b1 x b2 = axis."""
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    b1 = np.cross(axis, helper)
    b1 /= np.linalg.norm(b1)
    return np.column_stack([b1, np.cross(axis, b1)])


def rotation_between(a: FloatArray, b: FloatArray) -> FloatArray:
    """The smallest rotation vector w (perpendicular to both) with exp([w]x) a = b, for unit vectors a, b."""
    cross = np.cross(a, b)
    sine, cosine = np.linalg.norm(cross), float(np.dot(a, b))
    if sine < 1e-15:
        if cosine > 0:
            return np.zeros(3)
        raise ValueError("the two axes are opposite: no smallest rotation between them")
    return cross / sine * np.arctan2(sine, cosine)
