"""Reflection points on the mirror x^2 + y^2 + A z^2 + B z - C = 0: seeds from a root z, a geometric polish, and
the validity tests. All in one frame (any frame in which the mirror has that equation), float64, lengths
normalised by the mirror size.
"""
import warp as wp

from .geometry import make_geometry
from .precision import FLOAT64

_geometry = make_geometry(FLOAT64)
mirror_value = _geometry.mirror_value
mirror_gradient = _geometry.mirror_gradient
reflection_residual = _geometry.reflection_residual
lagrange_system = _geometry.lagrange_system
least_squares_multiplier = _geometry.least_squares_multiplier
segment_blocked = _geometry.segment_blocked

# validity tolerances of the full solve (kernels/forward.py); the fast path uses the same (kernels/precision.py)
SURFACE_TOL = wp.constant(wp.float64(FLOAT64.surface_tol))
REFLECTION_TOL = wp.constant(wp.float64(FLOAT64.reflection_tol))
CLIP_TOL = wp.constant(wp.float64(FLOAT64.clip_tol))


@wp.func
def seeds_on_circle(z: wp.float64, rho2: wp.float64, c1: wp.float64, c2: wp.float64, c3: wp.float64,
                    cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64):
    """The two points of height z on the mirror and in the plane c1 x + c2 y + c3 = 0, best first.

    The plane meets the circle x^2 + y^2 = rho2 in two points; the one with the smaller reflection residual
    comes first. The flag is 0 when the line misses the circle or the plane is degenerate.
    """
    norm = wp.sqrt(c1 * c1 + c2 * c2)
    if norm <= wp.float64(1e-12) * (wp.abs(c3) + wp.float64(1.0)):
        return wp.vec3d(), wp.vec3d(), int(0)
    n1 = c1 / norm
    n2 = c2 / norm
    offset = -c3 / norm
    chord2 = rho2 - offset * offset
    if chord2 < wp.float64(-1e-9):
        return wp.vec3d(), wp.vec3d(), int(0)
    half = wp.sqrt(wp.max(chord2, wp.float64(0.0)))
    m_plus = wp.vec3d(offset * n1 - half * n2, offset * n2 + half * n1, z)
    m_minus = wp.vec3d(offset * n1 + half * n2, offset * n2 - half * n1, z)
    if reflection_residual(m_plus, cop, point, A, B) <= reflection_residual(m_minus, cop, point, A, B):
        return m_plus, m_minus, int(1)
    return m_minus, m_plus, int(1)


@wp.func
def fermat_system(m: wp.vec3d, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64, C: wp.float64):
    """The reflection constraints at M and their Jacobian (Fermat: |M - COP| + |M - P| stationary on F = 0),
    with lambda by least squares. Returns the 4x4 KKT matrix, G (vec4d), lambda and the two projections of
    lagrange_system."""
    lam = least_squares_multiplier(m, cop, point, A, B)
    kkt, residual, proj_cop, proj_point = lagrange_system(m, lam, cop, point, A, B, C)
    return kkt, residual, lam, proj_cop, proj_point


@wp.func
def polish_reflection(m: wp.vec3d, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64,
                      C: wp.float64, iterations: int):
    """Newton on the stationarity of the path length |M - COP| + |M - P| on the mirror (Fermat).

    Unknowns M and a Lagrange multiplier (re-estimated by least squares each step); equations
    grad L + lambda grad F = 0, F = 0. Stops early once the step is below 1e-14 (1 + |M|). Returns M.
    """
    for it in range(iterations):
        kkt, residual, lam, proj_cop, proj_point = fermat_system(m, cop, point, A, B, C)
        step = wp.inverse(kkt) * (-residual)
        dm = wp.vec3d(step[0], step[1], step[2])
        m = m + dm
        if wp.length(dm) <= wp.float64(1e-14) * (wp.float64(1.0) + wp.length(m)):
            break
    return m


@wp.func
def reflection_jacobians(m: wp.vec3d, cop: wp.vec3d, point: wp.vec3d, A: wp.float64, B: wp.float64):
    """Derivatives of the reflection point M by the implicit function theorem on the reflection constraints.

    With G and J = dG/d(M, lambda) of fermat_system at the solved M, dM/dtheta = -(J^-1 dG/dtheta)[0:3]. Returns
    (dM/dP, dM/dCOP, dM/d(A, B, C)) as 3x3 matrices (columns: the parameter's components).
    """
    two = wp.float64(2.0)
    zero = wp.float64(0.0)
    kkt, residual, lam, proj_cop, proj_point = fermat_system(m, cop, point, A, B, zero)
    kkt_inv = wp.inverse(kkt)
    # the 3x3 block of J^-1 acting on the first three equations, and its column for the F equation
    block = wp.mat33d(kkt_inv[0, 0], kkt_inv[0, 1], kkt_inv[0, 2],
                      kkt_inv[1, 0], kkt_inv[1, 1], kkt_inv[1, 2],
                      kkt_inv[2, 0], kkt_inv[2, 1], kkt_inv[2, 2])
    f_column = wp.vec3d(kkt_inv[0, 3], kkt_inv[1, 3], kkt_inv[2, 3])
    d_m_d_point = block * proj_point  # dG/dP = -proj_point, so -J^-1 dG/dP = +block proj_point
    d_m_d_cop = block * proj_cop
    # dG/dA = (lambda (0, 0, 2z), z^2), dG/dB = (lambda (0, 0, 1), z), dG/dC = (0, -1)
    col_a = -(block * wp.vec3d(zero, zero, two * lam * m[2]) + f_column * m[2] * m[2])
    col_b = -(block * wp.vec3d(zero, zero, lam) + f_column * m[2])
    col_c = f_column
    d_m_d_abc = wp.mat33d(col_a[0], col_b[0], col_c[0], col_a[1], col_b[1], col_c[1], col_a[2], col_b[2], col_c[2])
    return d_m_d_point, d_m_d_cop, d_m_d_abc
