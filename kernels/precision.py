"""The two precisions of the geometric device code: the Warp types and the validity tolerances of each.

Factories (kernels/geometry.py, kernels/fast_path.py) build one set of ``@wp.func`` s per precision from the
same source. Lengths are normalised by the mirror size, so the tolerances are fractions of it.
"""
from dataclasses import dataclass

import warp as wp


@dataclass(frozen=True)
class Precision:
    name: str
    scalar: type
    vec2: type
    vec3: type
    vec4: type
    mat33: type
    mat44: type
    surface_tol: float  # |F(M)| / |grad F(M)|: distance to the surface
    reflection_tol: float  # reflection_residual: sine of the angle between bisector and normal
    clip_tol: float  # beyond z_min, z_max
    blocking_tol: float  # a crossing this close to M is M itself (segment_blocked)
    converged_step: float  # Newton has converged once a step is below this x (1 + |M|)


FLOAT64 = Precision("float64", wp.float64, wp.vec2d, wp.vec3d, wp.vec4d, wp.mat33d, wp.mat44d,
                    surface_tol=1e-10, reflection_tol=1e-8, clip_tol=1e-12, blocking_tol=1e-10,
                    converged_step=1e-13)
# float32 resolves 6e-8: residuals of a converged Newton are ~1e-7, so the tests are 100x looser
FLOAT32 = Precision("float32", wp.float32, wp.vec2f, wp.vec3f, wp.vec4f, wp.mat33f, wp.mat44f,
                    surface_tol=1e-5, reflection_tol=1e-4, clip_tol=1e-6, blocking_tol=1e-5,
                    converged_step=2e-6)
