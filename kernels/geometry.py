"""The mirror x^2 + y^2 + A z^2 + B z - C = 0 and the reflection constraints on it, built once per precision
(kernels/precision.py). Any frame in which the mirror has that equation; lengths normalised by its size."""
from functools import lru_cache
from types import SimpleNamespace

import warp as wp

from .precision import func_decorator

DIRECTION_ROUNDING = 8.0
"""A unit vector (X - M) / |X - M| computed in floating point errs by about eps |X| / |X - M| (the rounding of X and
of M, amplified by 1 / |X - M|); reflection_tolerance allows this many times that."""
MAX_DIRECTION_ROUNDING = 1e-2
"""Directions rounded by more than this (radians) cannot test the law of reflection: where that allowance would
exceed it (P or the COP within ~3.5e-13 sizes of M in float64, ~1e-4 in float32), nothing passes. Below it the
allowance moves M by at most ~DIRECTION_ROUNDING eps |X| (the angle times |X - M|)."""


@lru_cache(maxsize=None)
def make_geometry(precision):
    """A namespace of ``@wp.func`` s in ``precision``: mirror_value, mirror_gradient, reflection_residual,
    reflection_tolerance, lagrange_system, least_squares_multiplier, other_intersection, segment_blocked."""
    T = precision.scalar
    vec3, vec4, mat33, mat44 = precision.vec3, precision.vec4, precision.mat33, precision.mat44
    blocking_tol = precision.tolerances.blocking
    reflection_tol = precision.tolerances.reflection
    direction_rounding = DIRECTION_ROUNDING * precision.tolerances.eps
    func = func_decorator(precision)

    @func
    def mirror_value(m: vec3, A: T, B: T, C: T):
        """F(M) = x^2 + y^2 + A z^2 + B z - C."""
        return m[0] * m[0] + m[1] * m[1] + A * m[2] * m[2] + B * m[2] - C

    @func
    def mirror_gradient(m: vec3, A: T, B: T):
        """grad F = 2 (x, y, A z + B/2): along the outward normal of the solid F <= 0."""
        two = T(2.0)
        return vec3(two * m[0], two * m[1], two * A * m[2] + B)

    @func
    def reflection_residual(m: vec3, cop: vec3, point: vec3, A: T, B: T):
        """|unit(P - M) - reflect(unit(COP - M))|, the angle (radians, to first order) by which the camera ray
        reflected about the normal at M misses P. Unlike the bisector's residual |(u_c + u_p) x n| it does not
        vanish at grazing incidence, where u_c + u_p -> 0 whatever the two angles of incidence are."""
        to_cop = wp.normalize(cop - m)
        to_point = wp.normalize(point - m)
        n = wp.normalize(mirror_gradient(m, A, B))
        reflected = T(2.0) * wp.dot(to_cop, n) * n - to_cop
        return wp.length(to_point - reflected)

    @func
    def reflection_tolerance(m: vec3, cop: vec3, point: vec3):
        """The largest reflection_residual that passes at M: the precision's reflection tolerance (radians) plus
        the rounding of the two unit directions, DIRECTION_ROUNDING eps |X| / |X - M| for X = COP and P (it
        dominates for a point within ~1e-7 sizes of M: P 2e-9 sizes from the mirror puts the exact M's residual at
        ~1e-7, issue 12 F3). NaN (nothing passes) where M is COP or P, or that allowance exceeds
        MAX_DIRECTION_ROUNDING."""
        to_cop = wp.length(cop - m)
        to_point = wp.length(point - m)
        if not (to_cop > T(0.0) and to_point > T(0.0)):
            return T(wp.nan)
        size_m = wp.length(m)
        allowance = T(direction_rounding) * ((size_m + wp.length(cop)) / to_cop + (size_m + wp.length(point)) / to_point)
        if not (allowance <= T(MAX_DIRECTION_ROUNDING)):
            return T(wp.nan)
        return T(reflection_tol) + allowance

    @func
    def lagrange_system(m: vec3, lam: T, cop: vec3, point: vec3, A: T, B: T, C: T):
        """The reflection constraints G(M, lambda) = (grad |M - COP| + grad |M - P| + lambda grad F, F) and
        their 4x4 Jacobian dG/d(M, lambda). Returns (kkt, G, (I - a a^T)/|M - COP|, (I - b b^T)/|M - P|), the
        last two being minus dG/dCOP and dG/dP."""
        two = T(2.0)
        zero = T(0.0)
        d_cop = m - cop
        d_point = m - point
        len_cop = wp.length(d_cop)
        len_point = wp.length(d_point)
        a = d_cop / len_cop
        b = d_point / len_point
        g = mirror_gradient(m, A, B)
        eye = wp.identity(n=3, dtype=T)
        proj_cop = (eye - wp.outer(a, a)) / len_cop
        proj_point = (eye - wp.outer(b, b)) / len_point
        hess = proj_cop + proj_point + lam * mat33(two, zero, zero, zero, two, zero, zero, zero, two * A)
        kkt = mat44(hess[0, 0], hess[0, 1], hess[0, 2], g[0],
                    hess[1, 0], hess[1, 1], hess[1, 2], g[1],
                    hess[2, 0], hess[2, 1], hess[2, 2], g[2],
                    g[0], g[1], g[2], zero)
        r = a + b + lam * g
        return kkt, vec4(r[0], r[1], r[2], mirror_value(m, A, B, C)), proj_cop, proj_point

    @func
    def least_squares_multiplier(m: vec3, cop: vec3, point: vec3, A: T, B: T):
        """lambda minimising |unit(M - COP) + unit(M - P) + lambda grad F|."""
        g = mirror_gradient(m, A, B)
        return -wp.dot(wp.normalize(m - cop) + wp.normalize(m - point), g) / wp.dot(g, g)

    @func
    def other_intersection(m: vec3, d: vec3, A: T, B: T):
        """The parameter t != 0 where the line M + t d meets the quadric again (M on it); 0 when none."""
        q = d[0] * d[0] + d[1] * d[1] + A * d[2] * d[2]
        lin = wp.dot(mirror_gradient(m, A, B), d)
        if wp.abs(q) <= T(1e-14) * wp.dot(d, d):
            return T(0.0)
        return -lin / q

    @func
    def segment_blocked(m: vec3, target: vec3, A: T, B: T, z_min: T, z_max: T):
        """1 when the open segment from M to target crosses the clipped mirror again, else 0.

        The crossing must be more than blocking_tol mirror sizes from M (an absolute distance, so that a
        far-away target does not widen the tolerance) and short of the target; a closer one counts where the
        segment demonstrably enters the quadric's inside at M and ends outside it.
        """
        d = target - m
        t = other_intersection(m, d, A, B)
        if t * wp.length(d) > T(blocking_tol) and t < T(1.0) - T(1e-12):
            z = m[2] + t * d[2]
            if z >= z_min and z <= z_max:
                return int(1)
        elif t > T(0.0) and t * wp.length(d) <= T(blocking_tol):
            # the crossing is within blocking_tol of M (a grazing segment, e.g. to a target 1e8 sizes away):
            # the segment leaves M into F < 0 (lin < 0) and ends where F = lin + q > 0, so it does cross the
            # quadric right next to M, which is on the mirror when M is not at the rim. Not for a crossing at the
            # target's end (t ~ 1): a target on the quadric (a COP on its clipped-away part) has F = lin + q = 0
            # up to rounding, whose sign blocked half of its reflections (issue 12, F12; the numpy baseline had
            # this condition)
            lin = wp.dot(mirror_gradient(m, A, B), d)
            q = d[0] * d[0] + d[1] * d[1] + A * d[2] * d[2]
            if lin < T(0.0) and lin + q > T(0.0):
                if m[2] > z_min + T(blocking_tol) and m[2] < z_max - T(blocking_tol):
                    return int(1)
        return int(0)

    return SimpleNamespace(mirror_value=mirror_value, mirror_gradient=mirror_gradient,
                           reflection_residual=reflection_residual, reflection_tolerance=reflection_tolerance,
                           lagrange_system=lagrange_system,
                           least_squares_multiplier=least_squares_multiplier,
                           other_intersection=other_intersection, segment_blocked=segment_blocked)
