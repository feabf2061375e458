"""The fast path warm-started along a reference ray (plane sweep, kernels/stereo.py): the reflection point of the
scene point at the next depth starts Newton from the last ones, and the fast path's certificate decides.

Where it certifies, the point is the only valid reflection there is (docs/fast_path.md: the proof does not depend
on the start), so the sample is the exact projection's; where it refuses, the caller runs the whole projection
(image_of_point: the cold fast path, then the full solve). Frame and units: the solve's (kernels/fast_path.py),
the mirror moved to its centre and divided by its size.

The certificate is kernels/fast_path.py's own is_certified, so a certificate here is one there.
``warm_newton`` is the fast path's newton_on_mirror
made cheaper for a close start: the KKT step by its Schur complement (a 3x3 inverse, not 4x4; a singular one only
fails the certificate) and a stop one step sooner (WARM_STOP_STEP). tests/test_stereo_warm.py holds the warm
samples equal to CatadioptricCamera.project's.
"""
import warp as wp

from .fast_path import FAST_POLISH_ITERATIONS, NOT_CERTIFIED, is_certified
from .geometry import make_geometry
from .precision import FLOAT64

_geometry = make_geometry(FLOAT64)
_tol = FLOAT64.tolerances
WARM_STOP_STEP = wp.constant(_tol.converged_step ** 0.5)
"""warm_newton stops after a step below this x (1 + |M|): Newton converges quadratically, so the M it returns
is then within ~ converged_step of the root, as the fast path's rule leaves it, one iteration sooner (that rule
takes a last step only to see it below converged_step)."""
FARTHEST_POINT = wp.constant(_tol.farthest_point)


@wp.func
def warm_newton(m: wp.vec3d, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64, C: wp.float64):
    """Newton on the reflection constraints in (M, lambda) from M = m (as fast_path.newton_on_mirror, with the
    Schur-complement step): (M, 1) once a step is below WARM_STOP_STEP (1 + |M|), else (M, 0) (NaN included)."""
    lam = _geometry.least_squares_multiplier(m, cop, point, A, B)
    for _it in range(FAST_POLISH_ITERATIONS):
        kkt, residual, _proj_cop, _proj_point = _geometry.lagrange_system(m, lam, cop, point, A, B, C)
        # the KKT system [H g; g^T 0] (dm, dlam) = -(r, f) by its Schur complement: a 3x3 solve, not a 4x4 inverse
        hess = wp.mat33d(kkt[0, 0], kkt[0, 1], kkt[0, 2], kkt[1, 0], kkt[1, 1], kkt[1, 2],
                         kkt[2, 0], kkt[2, 1], kkt[2, 2])
        g = wp.vec3d(kkt[0, 3], kkt[1, 3], kkt[2, 3])
        r = wp.vec3d(residual[0], residual[1], residual[2])
        h_inv = wp.inverse(hess)
        h_g = h_inv * g
        h_r = h_inv * r
        dlam = (residual[3] - wp.dot(g, h_r)) / wp.dot(g, h_g)
        dm = -(h_r + dlam * h_g)
        m = m + dm
        lam = lam + dlam
        if wp.length(dm) <= wp.float64(WARM_STOP_STEP) * (wp.float64(1.0) + wp.length(m)):
            return m, int(1)
    return m, int(0)


@wp.func
def warm_reflection(start: wp.vec3d, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64,
                    C: wp.float64, z_min: wp.float64, z_max: wp.float64, sheet_side: wp.float64):
    """(M, outcome) of Newton from ``start`` and the certificate (solve frame); NOT_CERTIFIED for a point too far
    for the fast path (fast_path.certified_reflection's farthest_point) or where Newton does not converge."""
    if not (wp.max(wp.max(wp.abs(point[0]), wp.abs(point[1])), wp.abs(point[2])) < wp.float64(FARTHEST_POINT)):
        return start, int(NOT_CERTIFIED)
    m, converged = warm_newton(start, cop, point, A, B, C)
    if converged == 0:
        return m, int(NOT_CERTIFIED)
    return m, is_certified(m, cop, point, A, B, C, z_min, z_max, sheet_side)
