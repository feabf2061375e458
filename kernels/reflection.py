"""Reflection points on the mirror x^2 + y^2 + A z^2 + B z - C = 0: seeds from a root z, a geometric polish, and
the validity tests. All in one frame (any frame in which the mirror has that equation), lengths normalised
by the mirror size; built per precision by make_reflection (float64: the module-level names).
"""
from functools import lru_cache
from types import SimpleNamespace

import warp as wp

from .geometry import make_geometry
from .precision import FLOAT64, func_decorator


@lru_cache(maxsize=None)
def make_reflection(precision):
    """The @wp.func s of this module in ``precision`` (kernels/precision.py), as a namespace."""
    T = precision.scalar
    vec3, mat33 = precision.vec3, precision.mat33
    func = func_decorator(precision)
    tol = precision.tolerances
    TINY, RIM_SLACK, POLISH_STEP = tol.tiny, tol.rim_slack, tol.polish_step
    geometry = make_geometry(precision)
    mirror_value, mirror_gradient = geometry.mirror_value, geometry.mirror_gradient
    reflection_residual, lagrange_system = geometry.reflection_residual, geometry.lagrange_system
    least_squares_multiplier = geometry.least_squares_multiplier

    @func
    def seeds_on_circle(z: T, rho2: T, c1: T, c2: T, c3: T,
                        cop: vec3, point: vec3, A: T, B: T):
        """The two points of height z on the mirror and in the plane c1 x + c2 y + c3 = 0, best first.

        The plane meets the circle x^2 + y^2 = rho2 in two points; the one with the smaller reflection residual
        comes first. The flag is 0 when the line misses the circle or the plane is degenerate.
        """
        norm = wp.sqrt(c1 * c1 + c2 * c2)
        if norm <= T(TINY) * (wp.abs(c3) + T(1.0)):
            return vec3(), vec3(), int(0)
        n1 = c1 / norm
        n2 = c2 / norm
        offset = -c3 / norm
        chord2 = rho2 - offset * offset
        if chord2 < T(-RIM_SLACK):
            return vec3(), vec3(), int(0)
        half = wp.sqrt(wp.max(chord2, T(0.0)))
        m_plus = vec3(offset * n1 - half * n2, offset * n2 + half * n1, z)
        m_minus = vec3(offset * n1 + half * n2, offset * n2 - half * n1, z)
        if reflection_residual(m_plus, cop, point, A, B) <= reflection_residual(m_minus, cop, point, A, B):
            return m_plus, m_minus, int(1)
        return m_minus, m_plus, int(1)

    @func
    def fermat_system(m: vec3, cop: vec3, point: vec3, A: T, B: T, C: T):
        """The reflection constraints at M and their Jacobian (Fermat: |M - COP| + |M - P| stationary on F = 0),
        with lambda by least squares. Returns the 4x4 KKT matrix, G (vec4d), lambda and the two projections of
        lagrange_system."""
        lam = least_squares_multiplier(m, cop, point, A, B)
        kkt, residual, proj_cop, proj_point = lagrange_system(m, lam, cop, point, A, B, C)
        return kkt, residual, lam, proj_cop, proj_point

    @func
    def polish_reflection(m: vec3, cop: vec3, point: vec3, A: T, B: T,
                          C: T, iterations: int):
        """Newton on the stationarity of the path length |M - COP| + |M - P| on the mirror (Fermat).

        Unknowns M and a Lagrange multiplier (re-estimated by least squares each step); equations
        grad L + lambda grad F = 0, F = 0. Stops early once the step is below the precision's polish_step x
        (1 + |M|) (quadproj.core.tables). A step is at most half the distance from M to the COP and to P: the
        path length bends on that scale (|M - P| is a cone at P), so that from a seed a few times |M - P| away
        (P within ~1e-8 sizes of the mirror, where a root's rounding moves its seed by more) an uncapped Newton
        step overshoots by |M - P|^-2 and the polish diverges (issue 12, F3). Returns M.
        """
        for it in range(iterations):
            kkt, residual, lam, proj_cop, proj_point = fermat_system(m, cop, point, A, B, C)
            step = wp.inverse(kkt) * (-residual)
            dm = vec3(step[0], step[1], step[2])
            reach = T(0.5) * wp.min(wp.length(m - cop), wp.length(m - point))
            length = wp.length(dm)
            if length > reach:
                dm = dm * (reach / length)
            m = m + dm
            if wp.length(dm) <= T(POLISH_STEP) * (T(1.0) + wp.length(m)):
                break
        return m

    @func
    def reflection_jacobians(m: vec3, cop: vec3, point: vec3, A: T, B: T):
        """Derivatives of the reflection point M by the implicit function theorem on the reflection constraints.

        With G and J = dG/d(M, lambda) of fermat_system at the solved M, dM/dtheta = -(J^-1 dG/dtheta)[0:3]. Returns
        (dM/dP, dM/dCOP, dM/d(A, B, C)) as 3x3 matrices (columns: the parameter's components).
        """
        two = T(2.0)
        zero = T(0.0)
        kkt, residual, lam, proj_cop, proj_point = fermat_system(m, cop, point, A, B, zero)
        kkt_inv = wp.inverse(kkt)
        # the 3x3 block of J^-1 acting on the first three equations, and its column for the F equation
        block = mat33(kkt_inv[0, 0], kkt_inv[0, 1], kkt_inv[0, 2],
                          kkt_inv[1, 0], kkt_inv[1, 1], kkt_inv[1, 2],
                          kkt_inv[2, 0], kkt_inv[2, 1], kkt_inv[2, 2])
        f_column = vec3(kkt_inv[0, 3], kkt_inv[1, 3], kkt_inv[2, 3])
        d_m_d_point = block * proj_point  # dG/dP = -proj_point, so -J^-1 dG/dP = +block proj_point
        d_m_d_cop = block * proj_cop
        # dG/dA = (lambda (0, 0, 2z), z^2), dG/dB = (lambda (0, 0, 1), z), dG/dC = (0, -1)
        col_a = -(block * vec3(zero, zero, two * lam * m[2]) + f_column * m[2] * m[2])
        col_b = -(block * vec3(zero, zero, lam) + f_column * m[2])
        col_c = f_column
        d_m_d_abc = mat33(col_a[0], col_b[0], col_c[0], col_a[1], col_b[1], col_c[1], col_a[2], col_b[2], col_c[2])
        return d_m_d_point, d_m_d_cop, d_m_d_abc

    return SimpleNamespace(mirror_value=mirror_value, mirror_gradient=mirror_gradient,
                           reflection_residual=reflection_residual, reflection_tolerance=geometry.reflection_tolerance,
                           segment_blocked=geometry.segment_blocked,
                           seeds_on_circle=seeds_on_circle, fermat_system=fermat_system,
                           polish_reflection=polish_reflection, reflection_jacobians=reflection_jacobians)


_float64 = make_reflection(FLOAT64)
mirror_value = _float64.mirror_value
mirror_gradient = _float64.mirror_gradient
reflection_residual = _float64.reflection_residual
reflection_tolerance = _float64.reflection_tolerance
segment_blocked = _float64.segment_blocked
seeds_on_circle = _float64.seeds_on_circle
fermat_system = _float64.fermat_system
polish_reflection = _float64.polish_reflection
reflection_jacobians = _float64.reflection_jacobians
