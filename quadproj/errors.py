"""Input checks shared by the host API: one place, one message style ("X must ...; got ...")."""
import numpy as np


class ShapeError(ValueError):
    """An array argument has the wrong shape; carries ``expected`` and ``actual``."""

    def __init__(self, name, expected, actual):
        self.expected = expected
        self.actual = actual
        super().__init__(f"{name} must have shape {expected}; got {actual}")


def as_points(points, name="points"):
    """points as a C-contiguous (N, 3) float64 array; raises ShapeError/ValueError otherwise."""
    try:
        array = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be an array of numbers with shape (N, 3); got {type(points).__name__}") from exc
    if array.ndim != 2 or array.shape[1] != 3:
        raise ShapeError(name, "(N, 3)", tuple(array.shape))
    return np.ascontiguousarray(array)


def as_finite_vector3(value, name):
    """value as a finite float64 array of shape (3,)."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be 3 finite numbers; got {value!r}") from exc
    if array.shape != (3,):
        raise ShapeError(name, "(3,)", tuple(array.shape))
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite; got {array.tolist()}")
    return array


def as_finite_float(value, name):
    """value as a finite Python float."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a finite number; got {value!r}") from exc
    if not np.isfinite(number):
        raise ValueError(f"{name} must be a finite number; got {number}")
    return number
