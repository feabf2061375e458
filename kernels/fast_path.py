"""The certified fast path: for a mirror that bounds a convex solid, Newton from an approximate start, then every
validity rule. A point that passes is the only valid reflection there is (docs/fast_path.md proves it), so the
polynomial solve is skipped. Two certificates prove that a point has no reflection at all (the segment from the
COP crosses the solid; the reflection on the whole sheet lies beyond the rim). Any other point goes on to the
full solve.

Frame and units as in kernels/geometry.py: the mirror x^2 + y^2 + A z^2 + B z - C = 0, lengths divided by the
mirror size. The convex solid is K = {F <= 0} (ellipsoid, paraboloid), or for a two-sheet hyperboloid the part of
it on the mirror's side of the centre z0 = -B / 2A (``sheet_side`` +1 above, -1 below, 0 when A >= 0).
Built per precision (kernels/precision.py): float64 inside the forward kernel, float32 as its own kernel.
"""
from functools import lru_cache
from types import SimpleNamespace

import warp as wp

from ..core import tables
from .geometry import make_geometry
from .parameters import make_projection_parameters
from .precision import FLOAT32, FLOAT64, func_decorator, kernel_decorator
from .reflection import make_reflection

FAST_POLISH_ITERATIONS = wp.constant(tables.FAST_POLISH_ITERATIONS)
# the ``certified`` outcomes (quadproj.core.tables.Certified)
NOT_CERTIFIED = wp.constant(int(tables.Certified.NOT_CERTIFIED))
CERTIFIED_REFLECTION = wp.constant(int(tables.Certified.REFLECTION))
CERTIFIED_BEYOND_RIM = wp.constant(int(tables.Certified.BEYOND_RIM))
CERTIFIED_SEGMENT_CROSSES_SOLID = wp.constant(int(tables.Certified.SEGMENT_CROSSES_SOLID))


@lru_cache(maxsize=None)
def make_fast_path(precision):
    """A namespace with certified_reflection (a ``@wp.func``) and ``kernel`` (fast_path_kernel) in
    ``precision``."""
    T = precision.scalar
    vec2, vec3 = precision.vec2, precision.vec3
    geometry = make_geometry(precision)
    parameters = make_projection_parameters(precision)
    mirror_value, mirror_gradient = geometry.mirror_value, geometry.mirror_gradient
    lagrange_system, least_squares_multiplier = geometry.lagrange_system, geometry.least_squares_multiplier
    reflection_residual, segment_blocked = geometry.reflection_residual, geometry.segment_blocked
    reflection_tolerance = geometry.reflection_tolerance
    tol = precision.tolerances
    surface_tol, clip_tol = tol.surface, tol.clip
    converged_step, rim_slack, farthest_point = tol.converged_step, tol.rim_slack, tol.farthest_point
    func = func_decorator(precision)
    leaves_position_error = make_reflection(precision).leaves_position_error
    # float64 certifies only answers the full solve's polish would not refine (F48); float32 keeps its own
    # accuracy (its answers near grazing go to float64 anyway: FLOAT32_MIN_STIFFNESS)
    CHECK_POSITION_ERROR = 1 if precision is FLOAT64 else 0
    GRAZING_COS = 1e-2  # ... checked where the camera ray's cosine to the normal is below this

    @func
    def point_with_normal(n: vec3, A: T, B: T, C: T):
        """The point M of the quadric whose gradient is t n with t > 0 (n the outward normal of K there).

        With grad F = (2x, 2y, 2Az + B) = t n: for A != 0, F = t^2 q / 4 - D with q = n_x^2 + n_y^2 + n_z^2 / A and
        D = C + B^2 / 4A, so t = 2 sqrt(D / q); for A = 0 (paraboloid), t = B / n_z. Returns (M, 1), or (0, 0)
        where no such point exists.
        """
        zero = T(0.0)
        half = T(0.5)
        if A != zero:
            q = n[0] * n[0] + n[1] * n[1] + n[2] * n[2] / A
            d = C + B * B / (T(4.0) * A)
            if q == zero or d / q <= zero:
                return vec3(), int(0)
            t = T(2.0) * wp.sqrt(d / q)
            return vec3(half * t * n[0], half * t * n[1], (half * t * n[2] - half * B) / A), int(1)
        if B == zero or n[2] == zero or B / n[2] <= zero:
            return vec3(), int(0)
        t = B / n[2]
        x = half * t * n[0]
        y = half * t * n[1]
        return vec3(x, y, (C - x * x - y * y) / B), int(1)

    @func
    def start_on_mirror(n: vec3, A: T, B: T, C: T, z_min: T,
                        z_max: T, far_z: T):
        """A start on the clipped mirror for normal n: point_with_normal, moved along the mirror to the nearest rim
        where it falls outside the clip range; where no point has that normal (too steep for a hyperboloid's or a
        paraboloid's normal cone), the rim at ``far_z`` in the azimuth of n. Returns (M, 1), or (0, 0)."""
        m, ok = point_with_normal(n, A, B, C)
        z = far_z
        azimuth = vec2(n[0], n[1])
        if ok != 0:
            if m[2] >= z_min and m[2] <= z_max:
                return m, int(1)
            z = wp.clamp(m[2], z_min, z_max)
            azimuth = vec2(m[0], m[1])
        rho2 = C - A * z * z - B * z
        if not (wp.isfinite(z) and rho2 >= T(0.0)):
            return m, int(0)
        length = wp.length(azimuth)
        if length == T(0.0):
            azimuth = vec2(T(1.0), T(0.0))
            length = T(1.0)
        r = wp.sqrt(rho2) / length
        return vec3(r * azimuth[0], r * azimuth[1], z), int(1)

    @func
    def inside_solid(x: vec3, A: T, B: T, C: T, sheet_side: T):
        """1 where x lies in the convex solid K (boundary included), else 0."""
        if mirror_value(x, A, B, C) > T(0.0):
            return int(0)
        if A < T(0.0) and sheet_side * (x[2] + B / (T(2.0) * A)) <= T(0.0):
            return int(0)
        return int(1)

    @func
    def deep_inside_solid(x: vec3, A: T, B: T, C: T, sheet_side: T):
        """1 where x lies in K by a margin (F(x) < -rim_slack: boundary cases are left undecided), else 0."""
        if not (mirror_value(x, A, B, C) < -T(rim_slack)):
            return int(0)
        if A < T(0.0) and sheet_side * (x[2] + B / (T(2.0) * A)) <= T(0.0):
            return int(0)
        return int(1)

    @func
    def segment_meets_solid(a: vec3, b: vec3, A: T, B: T, C: T, sheet_side: T):
        """1 where the segment a-b passes (by a margin) through K. F along a + t (b - a) is the quadratic
        q2 t^2 + q1 t + q0; K meets the line in one interval inside {F <= 0}, so the middle of each piece of
        {F <= 0} within 0 <= t <= 1 is tested."""
        zero = T(0.0)
        one = T(1.0)
        d = b - a
        q2 = d[0] * d[0] + d[1] * d[1] + A * d[2] * d[2]
        q1 = T(2.0) * (a[0] * d[0] + a[1] * d[1] + A * a[2] * d[2]) + B * d[2]
        q0 = mirror_value(a, A, B, C)
        if deep_inside_solid(a, A, B, C, sheet_side) != 0 or deep_inside_solid(b, A, B, C, sheet_side) != 0:
            return int(1)
        if q2 == zero:
            return int(0)
        disc = q1 * q1 - T(4.0) * q2 * q0
        if disc <= zero:
            return int(0)  # F keeps one sign on the line: both ends are outside, so all of it is
        root = wp.sqrt(disc)
        t1 = (-q1 - root) / (T(2.0) * q2)
        t2 = (-q1 + root) / (T(2.0) * q2)
        lo = wp.min(t1, t2)
        hi = wp.max(t1, t2)
        if q2 > zero:  # F <= 0 between the roots
            if lo < one and hi > zero:
                mid = T(0.5) * (wp.max(lo, zero) + wp.min(hi, one))
                return deep_inside_solid(a + mid * d, A, B, C, sheet_side)
            return int(0)
        # q2 < 0: F <= 0 outside the roots; both ends are outside K, so only a piece strictly inside (0, 1) on
        # either side could hold K: none does (each outer piece reaches an end, where F > 0 would contradict it)
        return int(0)

    @func
    def newton_on_mirror(m: vec3, cop: vec3, point: vec3, A: T, B: T, C: T):
        """Newton on the reflection constraints in (M, lambda) jointly (quadratic convergence; the full solve's
        polish re-estimates lambda instead). Returns (M, 1) once a step is below T(converged_step), else (M, 0)."""
        lam = least_squares_multiplier(m, cop, point, A, B)
        for it in range(FAST_POLISH_ITERATIONS):
            kkt, residual, proj_cop, proj_point = lagrange_system(m, lam, cop, point, A, B, C)
            step = wp.inverse(kkt) * (-residual)
            dm = vec3(step[0], step[1], step[2])
            m = m + dm
            lam = lam + step[3]
            if wp.length(dm) <= T(converged_step) * (T(1.0) + wp.length(m)):
                return m, int(1)
        return m, int(0)

    @func
    def is_certified(m: vec3, cop: vec3, point: vec3, A: T, B: T, C: T,
                     z_min: T, z_max: T, sheet_side: T):
        """1 when a converged M passes every validity rule with COP and point strictly in front of the tangent
        plane (K lies behind it), which makes it the only valid reflection (docs/fast_path.md); 2 when it passes
        them all but lies on the surface beyond the clip range (by more than rim_slack), which proves that the
        clipped mirror shows no reflection of the point; else 0."""
        zero = T(0.0)
        if not (wp.length(m) < T(1e6)):  # diverged or non-finite
            return int(NOT_CERTIFIED)
        # every test is written so that a NaN (an overflow, e.g. a point 1e155 sizes away) fails it
        grad = mirror_gradient(m, A, B)
        if not (wp.abs(mirror_value(m, A, B, C)) <= T(surface_tol) * wp.length(grad)):
            return int(NOT_CERTIFIED)
        if A < zero and not (sheet_side * (m[2] + B / (T(2.0) * A)) > zero):  # the other sheet
            return int(NOT_CERTIFIED)
        outside = m[2] < z_min - T(clip_tol) or m[2] > z_max + T(clip_tol)
        far_outside = m[2] < z_min - T(rim_slack) or m[2] > z_max + T(rim_slack)
        if outside and not far_outside:  # too close to the rim to decide here
            return int(NOT_CERTIFIED)
        if not (wp.dot(grad, cop - m) > zero and wp.dot(grad, point - m) > zero):
            return int(NOT_CERTIFIED)
        if not (reflection_residual(m, cop, point, A, B) <= reflection_tolerance(m, cop, point)):
            return int(NOT_CERTIFIED)
        if far_outside:
            return int(CERTIFIED_BEYOND_RIM)
        # the only reflection, but near grazing Newton may stop short of the accuracy target: the full solve then
        # (F48: cos 5e-5..9e-5; the test is skipped above cos 1e-2, where it cost the fast path 20-30%)
        grazing = wp.abs(wp.dot(grad, cop - m)) < T(GRAZING_COS) * wp.length(grad) * wp.length(cop - m)
        if CHECK_POSITION_ERROR != 0 and grazing and leaves_position_error(m, cop, point, A, B) != 0:
            return int(NOT_CERTIFIED)
        # implied by convexity (both segments lie in front of the tangent plane), kept so that the answer is the
        # full solve's to the last rule
        if segment_blocked(m, cop, A, B, z_min, z_max) != 0 or segment_blocked(m, point, A, B, z_min, z_max) != 0:
            return int(NOT_CERTIFIED)
        return int(CERTIFIED_REFLECTION)

    @func
    def certify_from(seen_from: vec3, cop: vec3, point: vec3, A: T, B: T,
                     C: T, z_min: T, z_max: T, fast_args: vec3):
        """One attempt: start where the normal bisects the directions from ``seen_from`` to COP and point, Newton,
        is_certified. Returns (start, M, certified)."""
        start, ok = start_on_mirror(wp.normalize(cop - seen_from) + wp.normalize(point - seen_from), A, B, C, z_min,
                                    z_max, fast_args[2])
        if ok == 0:
            return start, start, int(NOT_CERTIFIED)
        m, converged = newton_on_mirror(start, cop, point, A, B, C)
        if converged == 0:
            return start, m, int(NOT_CERTIFIED)
        return start, m, is_certified(m, cop, point, A, B, C, z_min, z_max, fast_args[0])

    @func
    def certified_reflection(cop: vec3, point: vec3, A: T, B: T, C: T,
                             z_min: T, z_max: T, fast_args: vec3):
        """(M, 1) when M is certified as the only valid reflection of ``point`` (normalised mirror frame), (M, 2)
        when the point is certified to have none on the clipped mirror because M, the reflection on the whole
        surface, lies beyond the rim, (P, 3) when it is certified to have none because the segment COP-P passes
        through the solid, else (M, 0). fast_args = (sheet_side, focus_z, far_z): the hyperboloid's sheet (module
        docstring), the height of a point inside K (Mirror.inner_focus_z) and the rim where normals turn
        sideways (z_min or z_max).

        Two starts, the second only where the first fails: the mirror point whose normal bisects the directions
        from (0, 0, focus_z) to COP and point, then the one whose normal bisects them as seen from that first start
        (one normal-matching step). From each, Newton to convergence, then is_certified.
        """
        zero = T(0.0)
        # beyond farthest_point sizes squared lengths overflow and unit vectors vanish: no certificate there
        if not (wp.max(wp.max(wp.abs(point[0]), wp.abs(point[1])), wp.abs(point[2])) < T(farthest_point)):
            return point, int(NOT_CERTIFIED)
        # a segment COP-P through the solid leaves no valid reflection (docs/fast_path.md); P in the solid too
        if segment_meets_solid(cop, point, A, B, C, fast_args[0]) != 0:
            return point, int(CERTIFIED_SEGMENT_CROSSES_SOLID)
        if inside_solid(point, A, B, C, fast_args[0]) != 0:  # on the boundary: undecided here
            return point, int(NOT_CERTIFIED)
        first, m, outcome = certify_from(vec3(zero, zero, fast_args[1]), cop, point, A, B, C, z_min, z_max,
                                         fast_args)
        if outcome == NOT_CERTIFIED:
            second, m, outcome = certify_from(first, cop, point, A, B, C, z_min, z_max, fast_args)
        return m, outcome

    @kernel_decorator(precision, enable_backward=False)
    def fast_path_kernel(points: wp.array(dtype=vec3), params: parameters,
                         mirror_points: wp.array(dtype=vec3), certified: wp.array(dtype=wp.uint8)):
        """The fast path alone: points (N,) in the mirror frame, caller's units; ``params`` as for
        forward_project_kernel. Writes M (caller's units and frame) where certified[i] = 1, else NaN;
        certified[i] = 2 or 3: certified to have no reflection on the clipped mirror (beyond the rim; segment
        COP-P through the solid); 0: left to the full solve."""
        i = wp.tid()
        nan = T(wp.nan)
        mirror_points[i] = vec3(nan, nan, nan)
        certified[i] = wp.uint8(0)
        p = points[i]
        if not (wp.isfinite(p[0]) and wp.isfinite(p[1]) and wp.isfinite(p[2])):
            return
        shift = vec3(T(0.0), T(0.0), params.z_shift)
        m, outcome = certified_reflection(params.cop, (p - shift) * params.inv_scale, params.A, params.B, params.C,
                                          params.z_min, params.z_max, params.fast_args)
        certified[i] = wp.uint8(outcome)
        if outcome == CERTIFIED_REFLECTION:
            mirror_points[i] = m / params.inv_scale + shift

    return SimpleNamespace(certified_reflection=certified_reflection, is_certified=is_certified,
                           kernel=fast_path_kernel)


_float64 = make_fast_path(FLOAT64)
certified_reflection = _float64.certified_reflection
"""float64, called by kernels/forward.forward_project_kernel."""
is_certified = _float64.is_certified
"""float64, the certificate of a converged M (kernels/stereo_warm.py certifies its warm-started Newton with it)."""
fast_path_kernel_float64 = _float64.kernel
fast_path_kernel_float32 = make_fast_path(FLOAT32).kernel
