"""The two precisions of the device code: the Warp types and the tolerances of each.

Factories (``make_*`` in kernels/geometry.py, polynomial.py, roots.py, reflection.py, forward.py, fast_path.py)
build one set of ``@wp.func`` s per precision from the same source; float64's are the module-level names.
float32's live in their own Warp module (``module``), so that they compile only when a float32 kernel runs.
Lengths are normalised by the mirror size, so the tolerances are fractions of it.
"""
from dataclasses import dataclass

import warp as wp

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
    eps: float  # machine epsilon
    surface_tol: float  # |F(M)| / |grad F(M)|: distance to the surface
    reflection_tol: float  # reflection_residual: sine of the angle between bisector and normal
    clip_tol: float  # beyond z_min, z_max
    blocking_tol: float  # a crossing this close to M is M itself (segment_blocked)
    converged_step: float  # the fast path's Newton has converged once a step is below this x (1 + |M|)
    polish_step: float  # the full solve's polish stops below this step (x (1 + |M|)); also "zero" leading terms
    tiny: float  # a degenerate plane of reflection (|c1, c2| below this x (|c3| + 1))
    rim_slack: float  # rho^2 = x^2 + y^2 this far below 0 still counts as on the circle


FLOAT64 = Precision("float64", wp.float64, wp.vec2d, wp.vec3d, wp.vec4d, wp.mat33d, wp.mat44d, vec8d, vec11d,
                    mat88d, mat83d, module=None, eps=2.220446049250313e-16,
                    surface_tol=1e-10, reflection_tol=1e-8, clip_tol=1e-12, blocking_tol=1e-10,
                    converged_step=1e-13, polish_step=1e-14, tiny=1e-12, rim_slack=1e-9)
# float32 resolves 6e-8: residuals of a converged Newton are ~1e-7, so the tests are 100x looser
FLOAT32 = Precision("float32", wp.float32, wp.vec2f, wp.vec3f, wp.vec4f, wp.mat33f, wp.mat44f, vec8f, vec11f,
                    mat88f, mat83f, module="quadproj_kernels_float32", eps=1.1920929e-07,
                    surface_tol=1e-5, reflection_tol=1e-4, clip_tol=1e-6, blocking_tol=1e-5,
                    converged_step=2e-6, polish_step=1e-7, tiny=1e-6, rim_slack=1e-5)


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
