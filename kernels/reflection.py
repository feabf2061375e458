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
    # polish_reflection refines a candidate whose reflection residual lies between these (radians): above a few
    # ulps (a polish that stalled), below 100x the validity tolerance (a candidate, not a stray seed)
    REFINE_FROM, REFINE_UP_TO = 64.0 * tol.eps, 100.0 * tol.reflection
    # ... or whose miss over the miss's weakest slope (its position error, sizes) exceeds REFINE_ERROR: where the
    # miss hardly changes along one tangent direction a residual of a few ulps can still be 1e-9 sizes off (issue
    # 12, F34), and far below an ulp 1e-7 sizes off (F42: reflection_miss has no floor of its own)
    REFINE_ERROR = 0.01 * tol.eps ** 0.5
    RANK_TOL = 1e4 * tol.eps  # refine_reflection: a tangent slope below this x the other one is rounding only
    NEAR_DISTANCE = tol.near_distance  # and not within this of the COP or the point (F3: the polish finishes those)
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
    def onto_mirror(m: vec3, A: T, B: T, C: T):
        """M moved along the gradient onto F = 0 (three Newton steps; M next to the surface)."""
        for it in range(3):
            g = mirror_gradient(m, A, B)
            m = m - mirror_value(m, A, B, C) / wp.dot(g, g) * g
        return m

    @func
    def reflection_miss(m: vec3, cop: vec3, point: vec3, A: T, B: T):
        """unit(P - M) - reflect(unit(COP - M)) about the normal at M (its length: reflection_residual), less its
        component along unit(P - M). Two unit vectors differ along either only to second order, so that component
        is rounding alone, an ulp of 1; the rest errs by eps times the directions' components across the ray,
        which for a ray along a coordinate axis lie far below an ulp of 1 (issue 12, F42: camera and reflected
        rays nearly along a cylinder's axis, the COP and P 1e4..1e5 sizes away: the miss changes by 1e-9 rad per
        size along the generator, and the whole miss's ulp hid reflections 1e-7 sizes off)."""
        to_cop = wp.normalize(cop - m)
        to_point = wp.normalize(point - m)
        n = wp.normalize(mirror_gradient(m, A, B))
        miss = to_point - (T(2.0) * wp.dot(to_cop, n) * n - to_cop)
        return miss - wp.dot(miss, to_point) * to_point

    @func
    def tangent_basis(m: vec3, A: T, B: T):
        """Two orthonormal directions e1, e2 of the tangent plane at M (e1 x e2 = the outward normal)."""
        n = wp.normalize(mirror_gradient(m, A, B))
        helper = vec3(T(1.0), T(0.0), T(0.0))
        if wp.abs(n[0]) > T(0.9):
            helper = vec3(T(0.0), T(1.0), T(0.0))
        e1 = wp.normalize(wp.cross(n, helper))
        return e1, wp.cross(n, e1)

    @func
    def reflection_miss_slope(m: vec3, cop: vec3, point: vec3, A: T, B: T, e: vec3):
        """The derivative of reflection_miss as M moves along the tangent direction e (radians per size),
        analytic: d unit(X - M) = -(e - u (u . e)) / |X - M| for u = unit(X - M), d n = (I - n n^T) H e / |grad F|
        with H = diag(2, 2, 2A), and the reflected ray 2 (u_c . n) n - u_c differentiated by the product rule. (M
        stays on the mirror to first order; the curvature of the path is second order.)"""
        len_cop = wp.length(cop - m)
        len_point = wp.length(point - m)
        u_c = (cop - m) / len_cop
        u_p = (point - m) / len_point
        g = mirror_gradient(m, A, B)
        len_g = wp.length(g)
        n = g / len_g
        d_u_c = -(e - u_c * wp.dot(u_c, e)) / len_cop
        d_u_p = -(e - u_p * wp.dot(u_p, e)) / len_point
        h_e = vec3(T(2.0) * e[0], T(2.0) * e[1], T(2.0) * A * e[2])
        d_n = (h_e - n * wp.dot(n, h_e)) / len_g
        d_reflected = T(2.0) * (wp.dot(d_u_c, n) + wp.dot(u_c, d_n)) * n + T(2.0) * wp.dot(u_c, n) * d_n - d_u_c
        return d_u_p - d_reflected

    @func
    def miss_jacobian(m: vec3, cop: vec3, point: vec3, A: T, B: T):
        """Tangent directions e1, e2 at M (tangent_basis), the miss's slopes j1, j2 along them
        (reflection_miss_slope), and the entries a11, a12, a22 of the 2x2 normal matrix [j1 j2]^T [j1 j2] with
        its determinant |j1 x j2|^2 (no cancellation)."""
        e1, e2 = tangent_basis(m, A, B)
        j1 = reflection_miss_slope(m, cop, point, A, B, e1)
        j2 = reflection_miss_slope(m, cop, point, A, B, e2)
        cross = wp.cross(j1, j2)
        return e1, e2, j1, j2, wp.dot(j1, j1), wp.dot(j1, j2), wp.dot(j2, j2), wp.dot(cross, cross)

    @func
    def weakest_miss_slope(m: vec3, cop: vec3, point: vec3, A: T, B: T):
        """The smallest singular value of the miss's tangent Jacobian [j1 j2] (miss_jacobian; radians per size):
        a residual r leaves M up to r / this from the reflection. Its square is det / lambda_max of the normal
        matrix."""
        e1, e2, j1, j2, a11, a12, a22, det = miss_jacobian(m, cop, point, A, B)
        half_trace = T(0.5) * (a11 + a22)
        largest = half_trace + wp.sqrt(wp.max(half_trace * half_trace - (a11 * a22 - a12 * a12), T(0.0)))
        if not (largest > T(0.0)):
            return T(0.0)
        return wp.sqrt(det / largest)

    @func
    def leaves_position_error(m: vec3, cop: vec3, point: vec3, A: T, B: T):
        """1 where M's miss (reflection_miss) over the miss's weakest slope (the position error it leaves, sizes)
        is above REFINE_ERROR: polish_reflection refines such a candidate, and the fast path does not certify one
        (issue 12, F48: near grazing its Newton stopped 2e-9..1e-8 sizes short)."""
        miss = wp.length(reflection_miss(m, cop, point, A, B))
        if miss > T(0.0) and miss > T(REFINE_ERROR) * weakest_miss_slope(m, cop, point, A, B):
            return int(1)
        return int(0)

    @func
    def tangent_step(e1: vec3, e2: vec3, j1: vec3, j2: vec3, a11: T, a12: T, a22: T, det: T, miss: vec3):
        """Tangent steps for the miss (miss_jacobian's terms): the least-squares step -[j1 j2]^+ miss, the step
        along the stronger direction alone (the normal matrix's leading eigenvector), and 1 (0 where the slopes
        vanish). Where the weaker slope is below RANK_TOL x the stronger one, rounding alone, the first is the
        second. With the COP and P (nearly) on the axis the miss hardly changes along a ring of reflections about
        it, and a least-squares step along that ring, 1 / slope long, overshoots: refine_reflection then falls
        back on the stronger direction (issue 12: the ring rule, tests/test_reliability.py)."""
        b1 = -wp.dot(j1, miss)
        b2 = -wp.dot(j2, miss)
        half_trace = T(0.5) * (a11 + a22)
        largest = half_trace + wp.sqrt(wp.max(half_trace * half_trace - det, T(0.0)))
        if not (largest > T(0.0)):
            return vec3(), vec3(), int(0)
        v1 = a12  # the normal matrix's eigenvector of eigenvalue ``largest``
        v2 = largest - a11
        if v1 * v1 + v2 * v2 < (largest - a22) * (largest - a22) + a12 * a12:
            v1 = largest - a22
            v2 = a12
        length = wp.sqrt(v1 * v1 + v2 * v2)
        strong = vec3()
        if length > T(0.0):
            along = (v1 * b1 + v2 * b2) / (largest * length * length)
            strong = (along * v1) * e1 + (along * v2) * e2
        if det > T(RANK_TOL * RANK_TOL) * largest * largest:
            return ((a22 * b1 - a12 * b2) / det) * e1 + ((a11 * b2 - a12 * b1) / det) * e2, strong, int(1)
        return strong, strong, int(1)

    @func
    def refine_reflection(m: vec3, cop: vec3, point: vec3, A: T, B: T, C: T):
        """Gauss-Newton on the miss vector of the reflected camera ray (reflection_miss), M kept on the mirror
        and moved in its tangent plane, with the miss's analytic Jacobian (reflection_miss_slope): unlike
        Fermat's equations it does not subtract nearly opposite unit vectors, so it reaches the point to ~1e-12
        sizes near grazing incidence where the polish stalls at 1e-9..5e-6 (numbers of
        tests/test_fuzz_findings.py F19, F23, F28). At most 24 steps; a step that does not shrink the miss is
        tried at a quarter of its length, then along the stronger tangent direction alone (tangent_step), then
        the refinement stops. (Finite differences of the miss, as before
        2026-12-16, were biased over long steps and rounding noise over short ones: on a very flat hyperboloid at
        cos 2.6e-6 from grazing the miss's weakest slope is 5e-5 rad per size, which the noise of differences
        over 1e4 ulps equalled, and M stayed 2.7e-7 sizes off: issue 12, F33.)"""
        m = onto_mirror(m, A, B, C)
        miss = reflection_miss(m, cop, point, A, B)
        for it in range(24):
            # least squares for the tangent step (s, t): the 2x2 normal equations
            e1, e2, j1, j2, a11, a12, a22, det = miss_jacobian(m, cop, point, A, B)
            step, strong, ok = tangent_step(e1, e2, j1, j2, a11, a12, a22, det, miss)
            if ok == 0:
                break
            trial = onto_mirror(m + step, A, B, C)
            trial_miss = reflection_miss(trial, cop, point, A, B)
            if not (wp.length(trial_miss) < wp.length(miss)):  # overshot where the miss bends: a quarter step
                trial = onto_mirror(m + T(0.25) * step, A, B, C)
                trial_miss = reflection_miss(trial, cop, point, A, B)
            if not (wp.length(trial_miss) < wp.length(miss)):  # the weak direction misleads: the strong one alone
                trial = onto_mirror(m + strong, A, B, C)
                trial_miss = reflection_miss(trial, cop, point, A, B)
            if wp.length(mirror_gradient(trial, A, B)) < T(1e-6) * (T(1.0) + wp.length(trial)):
                break  # a cone's apex, where the normal (and so the miss) means nothing: no step there
            if not (wp.length(trial_miss) < wp.length(miss)):
                break
            m = trial
            miss = trial_miss
        return m

    @func
    def polish_reflection(m: vec3, cop: vec3, point: vec3, A: T, B: T,
                          C: T, iterations: int):
        """Newton on the stationarity of the path length |M - COP| + |M - P| on the mirror (Fermat).

        Unknowns M and a Lagrange multiplier (re-estimated by least squares each step); equations
        grad L + lambda grad F = 0, F = 0. Stops early once the step is below the precision's polish_step x
        (1 + |M|) (quadproj.core.tables). A step is at most half the distance from M to the COP and to P: the
        path length bends on that scale (|M - P| is a cone at P), so that from a seed a few times |M - P| away
        (P within ~1e-8 sizes of the mirror, where a root's rounding moves its seed by more) an uncapped Newton
        step overshoots by |M - P|^-2 and the polish diverges (issue 12, F3). Near grazing incidence the KKT
        matrix is nearly singular and the rounding of unit(M - COP) + unit(M - P), two nearly opposite vectors,
        makes Newton walk at random around M (up to 5e-6 sizes away, reflection residual 1e-13..1e-11: issue 12,
        F19, F23, F28); a candidate whose miss (reflection_miss) is above 64 ulps, or whose miss over the miss's
        weakest slope (the position error it leaves) is above REFINE_ERROR sizes, is then finished by
        refine_reflection.
        Returns M.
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
        # the residual says whether this is a candidate at all (the miss is blind to a ray reflected away from P)
        candidate = reflection_residual(m, cop, point, A, B) < T(REFINE_UP_TO)
        near = wp.min(wp.length(cop - m), wp.length(point - m)) <= T(NEAR_DISTANCE)
        if candidate and wp.length(m) < T(1e6) and not near:
            miss = wp.length(reflection_miss(m, cop, point, A, B))
            if miss > T(REFINE_FROM) or leaves_position_error(m, cop, point, A, B) != 0:
                m = refine_reflection(m, cop, point, A, B, C)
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
                           polish_reflection=polish_reflection, refine_reflection=refine_reflection,
                           weakest_miss_slope=weakest_miss_slope, leaves_position_error=leaves_position_error,
                           reflection_jacobians=reflection_jacobians)


_float64 = make_reflection(FLOAT64)
mirror_value = _float64.mirror_value
mirror_gradient = _float64.mirror_gradient
reflection_residual = _float64.reflection_residual
reflection_tolerance = _float64.reflection_tolerance
segment_blocked = _float64.segment_blocked
seeds_on_circle = _float64.seeds_on_circle
fermat_system = _float64.fermat_system
polish_reflection = _float64.polish_reflection
refine_reflection = _float64.refine_reflection
weakest_miss_slope = _float64.weakest_miss_slope
reflection_jacobians = _float64.reflection_jacobians
