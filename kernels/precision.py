"""The two precisions of the device code: the Warp types of each, and its tolerances (quadproj.core.tables).

Factories (``make_*`` in kernels/geometry.py, polynomial.py, roots.py, reflection.py, forward.py, fast_path.py)
build one set of ``@wp.func`` s per precision from the same source; float64's are the module-level names.
float32's live in their own Warp module (``module``), so that they compile only when a float32 kernel runs.
"""
from dataclasses import dataclass

import warp as wp

from ..core.tables import TOLERANCES, Tolerances
from .types import mat83d, mat83f, mat88d, mat88f, vec8d, vec8f, vec11d, vec11f


@dataclass(frozen=True)
class Precision:
    name: str
    scalar: type
    vec2: type
    vec3: type
    vec4: type
    mat33: type
    mat44: type
    vec8: type
    vec11: type
    mat88: type
    mat83: type
    module: str  # Warp module of the functions (None: the defining file's)
    tolerances: Tolerances  # quadproj.core.tables: the one table the host and the numpy reference read too


FLOAT64 = Precision("float64", wp.float64, wp.vec2d, wp.vec3d, wp.vec4d, wp.mat33d, wp.mat44d, vec8d, vec11d,
                    mat88d, mat83d, module=None, tolerances=TOLERANCES["float64"])
FLOAT32 = Precision("float32", wp.float32, wp.vec2f, wp.vec3f, wp.vec4f, wp.mat33f, wp.mat44f, vec8f, vec11f,
                    mat88f, mat83f, module="quadproj_kernels_float32", tolerances=TOLERANCES["float32"])


def func_decorator(precision):
    """``@wp.func`` for ``precision``'s functions (in its Warp module)."""
    if precision.module is None:
        return wp.func
    return lambda f: wp.func(f, module=precision.module)


def kernel_decorator(precision, **options):
    """``@wp.kernel(**options)`` in ``precision``'s Warp module."""
    if precision.module is None:
        return wp.kernel(**options)
    return wp.kernel(module=precision.module, **options)
