"""The forward projection kernel: for each 3D point, every valid reflection point on a quadric mirror.

Host wrappers: quadproj/engine/forward.py (forward_project) and quadproj/engine/rig.py. Lengths inside the kernel
are normalised by the mirror size (kernels/parameters.py: the host passes the mirror and COP already divided by
it, and ``inv_scale`` for the points). The
per-point solve (reflections_of_point and its helpers) is built per precision by make_forward; the kernels here
are float64, kernels/forward_float32.py holds the float32 one.
"""
from functools import lru_cache
from types import SimpleNamespace

import warp as wp

# Constant loops up to 16 trips are unrolled by default; here that copies the polish-and-validate code 12x
# (cluster seeds) and made the CUDA build take over a minute (NVRTC, sm_90). Four keeps the small loops unrolled.
wp.set_module_options({"max_unroll": 4})

from ..core import tables  # noqa: E402
from ..core.tables import Solver, Status  # noqa: E402
from .fast_path import (CERTIFIED_BEYOND_RIM, CERTIFIED_REFLECTION, CERTIFIED_SEGMENT_CROSSES_SOLID,  # noqa: E402
                        NOT_CERTIFIED, certified_reflection)
from .polynomial import make_polynomial  # noqa: E402
from .parameters import ProjectionParameters  # noqa: E402
from .precision import FLOAT64, func_decorator  # noqa: E402
from .reflection import make_reflection, reflection_jacobians  # noqa: E402
from .roots import make_roots  # noqa: E402
from .types import mat83d  # noqa: E402

MAX_SOLUTIONS = wp.constant(tables.MAX_SOLUTIONS)

# status codes, one per point (quadproj.core.tables.Status)
STATUS_VALID = wp.constant(int(Status.VALID))
STATUS_INVALID_POINT = wp.constant(int(Status.INVALID_POINT))
STATUS_NO_REAL_ROOT = wp.constant(int(Status.NO_REAL_ROOT))
STATUS_OFF_MIRROR = wp.constant(int(Status.OFF_MIRROR))
STATUS_NOT_A_REFLECTION = wp.constant(int(Status.NOT_A_REFLECTION))
STATUS_CAMERA_RAY_BLOCKED = wp.constant(int(Status.CAMERA_RAY_BLOCKED))
STATUS_POINT_RAY_BLOCKED = wp.constant(int(Status.POINT_RAY_BLOCKED))
STATUS_DEGENERATE = wp.constant(int(Status.DEGENERATE))
STATUS_SOLVER_FAILED = wp.constant(int(Status.SOLVER_FAILED))

SOLVER_COMPANION_QR = wp.constant(int(Solver.QR))
SOLVER_ABERTH = wp.constant(int(Solver.ABERTH))
SOLVER_REAL_ROOTS = wp.constant(int(Solver.REAL_ROOTS))

POLISH_ITERATIONS = wp.constant(tables.POLISH_ITERATIONS)
FOLD_WINDOW = tables.FOLD_WINDOW  # seeds_from_every_root: only roots near a fold (core/tables.py)
NORMAL_INCIDENCE_SINE = 1e-6  # found_at_normal_incidence: COP, M and P on one line to this sine
CLUSTER_SEEDS = wp.constant(tables.CLUSTER_SEEDS)
NEAR_FRACTION = tables.NEAR_FRACTION  # seeds_next_to_surface: P this near the mirror, x |P - COP|


@lru_cache(maxsize=None)
def make_forward(precision):
    """The @wp.func s of this module in ``precision`` (kernels/precision.py), as a namespace."""
    T = precision.scalar
    vec3, vec8, mat83 = precision.vec3, precision.vec8, precision.mat83
    func = func_decorator(precision)
    RIM_SLACK, POLISH_STEP = precision.tolerances.rim_slack, precision.tolerances.polish_step
    tol = precision.tolerances
    DUPLICATE_TOL, IMAG_TOL, PAIR_WINDOW = tol.duplicate, tol.imag, tol.pair_window
    CLIP_MARGIN, CLUSTER_WINDOW, SIDE_TOL = tol.clip_margin, tol.cluster_window, tol.side
    SEED_TOL, NEAR_DISTANCE, DEGREE_TOL = tol.seed, tol.near_distance, tol.degree
    SURFACE_TOL, CLIP_TOL = tol.surface, tol.clip
    TINY = tol.tiny
    # relevant_degree's largest reach: |M| < 1e6 sizes is a candidate (check_and_insert); float32 stops at 1e3,
    # where reach^10 still fits
    FARTHEST_ROOT = 1e6 if precision.scalar == wp.float64 else 1e3
    polynomial, roots, reflection = make_polynomial(precision), make_roots(precision), make_reflection(precision)
    deflate_linear, e3_coefficients = polynomial.deflate_linear, polynomial.e3_coefficients
    poly_eval = polynomial.poly_eval
    effective_degree, forward_polynomial = polynomial.effective_degree, polynomial.forward_polynomial
    relevant_degree = polynomial.relevant_degree
    normalise, plane_coefficients = polynomial.normalise, polynomial.plane_coefficients
    poly1, poly2, poly_mul = polynomial.poly1, polynomial.poly2, polynomial.poly_mul
    aberth_roots, companion_qr_roots, real_roots = roots.aberth_roots, roots.companion_qr_roots, roots.real_roots
    roots_match_coefficients = roots.roots_match_coefficients
    mirror_gradient, mirror_value = reflection.mirror_gradient, reflection.mirror_value
    polish_reflection, reflection_residual = reflection.polish_reflection, reflection.reflection_residual
    reflection_tolerance = reflection.reflection_tolerance
    seeds_on_circle, segment_blocked = reflection.seeds_on_circle, reflection.segment_blocked

    @func
    def insert_by_path(m: vec3, cop: vec3, point: vec3, sols: mat83, lens: vec8, count: int):
        """Insert a valid M into the list of ``count`` solutions sorted by path length |M - COP| + |P - M| (lens),
        unless one lies within DUPLICATE_TOL of it or the list is full of shorter paths."""
        for j in range(count):
            if wp.length(m - vec3(sols[j, 0], sols[j, 1], sols[j, 2])) <= T(DUPLICATE_TOL):
                return sols, lens, count
        path = wp.length(m - cop) + wp.length(point - m)
        if count == MAX_SOLUTIONS and path >= lens[MAX_SOLUTIONS - 1]:
            return sols, lens, count
        # insertion: shift longer paths one slot down
        slot = wp.min(count, MAX_SOLUTIONS - 1)
        while slot > 0 and lens[slot - 1] > path:
            lens[slot] = lens[slot - 1]
            for c in range(3):
                sols[slot, c] = sols[slot - 1, c]
            slot -= 1
        lens[slot] = path
        for c2 in range(3):
            sols[slot, c2] = m[c2]
        return sols, lens, wp.min(count + 1, MAX_SOLUTIONS)

    @func
    def seed_angles_trusted(m0: vec3, g0: vec3, cop: vec3, point: vec3, A: T):
        """1 where the angles at a seed m0 (gradient g0) can reject it before the polish, else 0. A seed errs by
        its root's rounding times a condition number; its directions to the COP and P then err by that error
        over their distances, and its normal by that error times the mirror's curvature, at most
        2 max(1, |A|) / |grad F| (the Hessian diag(2, 2, 2A) over the gradient). So both the distances and the
        radius of curvature must exceed NEAR_DISTANCE (issue 12, F32: at the tip of a needle-like hyperboloid,
        radius 3e-4 sizes, a root 5e-6 off gave a seed residual of 0.0125 or 0.0067 by the scene's rotation
        about the axis: rejected by SEED_TOL or polished into a valid reflection)."""
        far = wp.min(wp.length(cop - m0), wp.length(point - m0)) > T(NEAR_DISTANCE)
        flat = wp.length(g0) > T(2.0 * NEAR_DISTANCE) * wp.max(T(1.0), wp.abs(A))
        if far and flat:
            return int(1)
        return int(0)

    @func
    def check_and_insert(m0: vec3, cop: vec3, point: vec3, A: T, B: T,
                         C: T, z_min: T, z_max: T,
                         sols: mat83, lens: vec8, count: int, fail: int, precheck: int):
        """Polish a seed, apply every validity rule, and insert a new valid M into the list sorted by path length.

        ``fail`` is the largest status code among rejected seeds (how far the best candidate got). ``precheck`` 1
        rejects seeds that are clearly no reflection before polishing them (for seeds from accurate roots).
        """
        # refraction-like roots (COP and P on opposite sides) and roots of the reflected ray pointing away from P
        # (residual O(1)) are no reflections; no polish repairs them
        g0 = mirror_gradient(m0, A, B)
        side0 = wp.dot(g0, wp.normalize(cop - m0)) * wp.dot(g0, wp.normalize(point - m0)) / wp.dot(g0, g0)
        far = seed_angles_trusted(m0, g0, cop, point, A) != 0
        if precheck != 0 and far and (side0 < -T(SIDE_TOL) or reflection_residual(m0, cop, point, A, B) > T(SEED_TOL)):
            return sols, lens, count, wp.max(fail, STATUS_NOT_A_REFLECTION)
        m = polish_reflection(m0, cop, point, A, B, C, POLISH_ITERATIONS)
        # a diverged polish (far away, or non-finite) is no candidate; |M| < 1e6 mirror sizes also keeps F finite
        if not (wp.length(m) < T(1e6)):
            return sols, lens, count, wp.max(fail, STATUS_NO_REAL_ROOT)
        # each test fails on a NaN (an overflow), so that no NaN passes as a reflection
        grad = mirror_gradient(m, A, B)
        if not (wp.abs(mirror_value(m, A, B, C)) <= T(SURFACE_TOL) * wp.length(grad)):
            return sols, lens, count, wp.max(fail, STATUS_NO_REAL_ROOT)
        if m[2] < z_min - T(CLIP_TOL) or m[2] > z_max + T(CLIP_TOL):
            return sols, lens, count, wp.max(fail, STATUS_OFF_MIRROR)
        side_cop = wp.dot(grad, cop - m)
        side_point = wp.dot(grad, point - m)
        if not (side_cop * side_point > T(0.0)
                and reflection_residual(m, cop, point, A, B) <= reflection_tolerance(m, cop, point)):
            return sols, lens, count, wp.max(fail, STATUS_NOT_A_REFLECTION)
        if segment_blocked(m, cop, A, B, z_min, z_max) != 0:
            return sols, lens, count, wp.max(fail, STATUS_CAMERA_RAY_BLOCKED)
        if segment_blocked(m, point, A, B, z_min, z_max) != 0:
            return sols, lens, count, wp.max(fail, STATUS_POINT_RAY_BLOCKED)
        sols, lens, count = insert_by_path(m, cop, point, sols, lens, count)
        return sols, lens, count, fail

    @func
    def seeds_from_e3(z: T, A: T, B: T, C: T, d_y: T,
                      d_z: T, v: T, w: T, cop: vec3, point: vec3,
                      z_min: T, z_max: T, sols: mat83, lens: vec8, count: int, fail: int):
        """Seeds at height z when the plane of reflection is undetermined: y from E3, x = +-sqrt(rho2 - y^2)."""
        k31, k32, k33 = e3_coefficients(A, B, C, d_y, d_z, v, w)
        qa, _da = poly_eval(k31, 1, z)
        qb, _db = poly_eval(k32, 3, z)
        qc, _dc = poly_eval(k33, 3, z)
        rho2 = C - A * z * z - B * z
        disc = qb * qb - T(4.0) * qa * qc
        if wp.abs(qa) <= T(POLISH_STEP) or disc < T(0.0):
            return sols, lens, count, fail
        root_disc = wp.sqrt(disc)
        for k in range(2):
            y = (-qb + T(2 * k - 1) * root_disc) / (T(2.0) * qa)
            x2 = rho2 - y * y
            if x2 >= T(-RIM_SLACK):
                x = wp.sqrt(wp.max(x2, T(0.0)))
                sols, lens, count, fail = check_and_insert(vec3(x, y, z), cop, point, A, B, C, z_min, z_max,
                                                           sols, lens, count, fail, 1)
                sols, lens, count, fail = check_and_insert(vec3(-x, y, z), cop, point, A, B, C, z_min, z_max,
                                                           sols, lens, count, fail, 1)
        return sols, lens, count, fail

    @func
    def root_gets_seeds(z: T, imag: T, A: T, B: T, C: T, z_min: T, z_max: T):
        """True where an unrefined root z (imaginary part ``imag``; cluster members are not refined) gets seeds:
        real to IMAG_TOL, on a real circle of the quadric (rho2 >= -RIM_SLACK), within CLIP_MARGIN of the clip
        range."""
        rho2 = C - A * z * z - B * z
        return (wp.abs(imag) <= T(IMAG_TOL) * (T(1.0) + wp.abs(z)) and rho2 >= T(-RIM_SLACK)
                and z >= z_min - T(CLIP_MARGIN) and z <= z_max + T(CLIP_MARGIN))

    @func
    def seeds_from_every_root(roots_re: vec8, roots_im: vec8, root_count: int, A: T, B: T, C: T, d_y: T, d_z: T,
                                 u: T, v: T, w: T, cop: vec3, point: vec3, z_min: T, z_max: T,
                                 sols: mat83, lens: vec8, count: int, fail: int):
        """Seeds at the real roots with a neighbour within FOLD_WINDOW and the real parts of the complex roots
        within CLUSTER_WINDOW of the real axis, polished without the precheck: for a point where no root led to
        a valid reflection. Near a fold of the reflection map (two reflections about to merge) the rounding of
        FP's coefficients (1e-14..1e-13 of them) moves the roots by up to 20% of their spacing or splits two
        real roots into a complex pair; where the meridian is that curved, a seed 1e-3 sizes off errs by 0.2
        rad, far beyond the precheck's SEED_TOL, and may lie 1e-2 on the wrong side of the tangent plane, but
        the geometric polish from it converges to the reflection (issue 12, F39: P 3e4 radii away, the COP
        0.0177 radii outside an oblate ellipsoid's equator, near the meridian's centre of curvature; roots
        -0.01134 and -0.00864 came out as -0.0115 +- 0.0048i).
        One seed per root or pair (imaginary part >= 0): the better of the plane's two points on the circle at
        that z or, where the plane misses the circle, the circle's point nearest it. One check_and_insert call
        site (stack space)."""
        pc1, pc2, pc3 = plane_coefficients(A, B, d_y, d_z, u, v, w)
        for k in range(root_count):
            z = roots_re[k]
            rho2 = C - A * z * z - B * z
            near_axis = roots_im[k] >= T(0.0) and roots_im[k] <= T(CLUSTER_WINDOW) * (T(1.0) + wp.abs(z))
            # only where a fold may be: a complex pair (not seeded as real) or a root with a neighbour within
            # FOLD_WINDOW; an isolated real root is accurate, and the main loop has judged its seeds
            near_fold = wp.abs(roots_im[k]) > T(IMAG_TOL) * (T(1.0) + wp.abs(z))
            for j in range(root_count):
                gap = wp.abs(roots_re[j] - z) + wp.abs(roots_im[j] - roots_im[k])
                if j != k and gap <= T(FOLD_WINDOW) * (T(1.0) + wp.abs(z)):
                    near_fold = True
            if (near_axis and near_fold and rho2 >= T(-RIM_SLACK) and z >= z_min - T(CLIP_MARGIN)
                    and z <= z_max + T(CLIP_MARGIN)):
                e1, _s1 = poly_eval(pc1, 1, z)
                e2, _s2 = poly_eval(pc2, 1, z)
                e3, _s3 = poly_eval(pc3, 1, z)
                best, other, seed_ok = seeds_on_circle(z, rho2, e1, e2, e3, cop, point, A, B)
                norm = wp.sqrt(e1 * e1 + e2 * e2)
                if seed_ok == 0 and norm > T(TINY) * (wp.abs(e3) + T(1.0)):
                    # the plane at an inaccurate z misses the circle: its point nearest the plane
                    scale = wp.sqrt(wp.max(rho2, T(0.0))) / norm
                    if e3 > T(0.0):
                        scale = -scale
                    best = vec3(e1 * scale, e2 * scale, z)
                    seed_ok = 1
                if seed_ok != 0:
                    sols, lens, count, fail = check_and_insert(best, cop, point, A, B, C, z_min, z_max, sols, lens,
                                                               count, fail, 0)
        return sols, lens, count, fail

    @func
    def seeds_around_circle(z: T, rho2: T, cop: vec3, point: vec3, A: T,
                            B: T, C: T, z_min: T, z_max: T,
                            sols: mat83, lens: vec8, count: int, fail: int):
        """Multi-start for a cluster of roots (their z and plane are inaccurate): seeds all around the circle at z."""
        radius = wp.sqrt(wp.max(rho2, T(0.0)))
        for k in range(CLUSTER_SEEDS):
            angle = T(6.283185307179586) * T(k) / T(CLUSTER_SEEDS)
            seed = vec3(radius * wp.cos(angle), radius * wp.sin(angle), z)
            sols, lens, count, fail = check_and_insert(seed, cop, point, A, B, C, z_min, z_max, sols, lens, count,
                                                       fail, 0)
        return sols, lens, count, fail

    @func
    def seeds_next_to_surface(cop: vec3, point: vec3, A: T, B: T, C: T,
                              z_min: T, z_max: T, sols: mat83, lens: vec8, count: int, fail: int):
        """A reflection right next to a point or COP X within NEAR_DISTANCE of the mirror lies within about
        |X - M| of X's foot point on the mirror, X - F(X) grad F / |grad F|^2 (first order: off by O(F^2)); the
        polish converges from there. The seeds of the roots do not reach it: they err by the root's rounding
        times a large condition number, and from a seed many times |X - M| away the polish heads away from X,
        where the mirror's curvature outweighs the path length's (issue 12, F3: P 1e-10..1e-8 sizes from the
        mirror; the COP's side by the symmetry of COP and P). P is also seeded where it lies within NEAR_FRACTION
        of |P - COP| of the mirror (F54: a COP far inside a slim unbounded mirror, P next to the wall, the roots
        of its reflections one inaccurate cluster), and the midpoint of COP and P where both lie within that
        distance of the mirror (but beyond NEAR_DISTANCE: F57) and the midpoint within NEAR_FRACTION of
        |grad F| / 2, the scale of the mirror's radius of curvature, so that the mirror is nearly flat between them
        (F55: the COP next to that wall too, the reflection between them; a cylinder seen from 5e5 radii down its
        axis, where COP and P are "near" only against their distance, gave grazing answers 5e-5 radii off without
        that bound). The loop is not unrolled (its trip count is a variable): one check_and_insert call site, for
        stack space and compile time."""
        reach_of_point = wp.max(T(NEAR_DISTANCE), T(NEAR_FRACTION) * wp.length(point - cop))
        along = int(1)  # P and the COP both within reach_of_point of the mirror, beyond NEAR_DISTANCE
        trips = int(3)
        for k in range(trips):
            x = point
            reach = reach_of_point
            if k == 1:
                x = cop
                reach = T(NEAR_DISTANCE)
            if k == 2:
                x = T(0.5) * (point + cop)
            g = mirror_gradient(x, A, B)
            g2 = wp.dot(g, g)
            value = mirror_value(x, A, B, C)
            seed = int(0)
            if g2 > T(0.0):
                offset = wp.abs(value)
                root = wp.sqrt(g2)
                if k < 2:
                    # beyond NEAR_DISTANCE too: nearer, the foot point's polish finds the image next to X, and
                    # the midpoint's polish finds rounding-level variants of it whose validity is a coin toss
                    if offset > reach_of_point * root or offset <= T(NEAR_DISTANCE) * root:
                        along = int(0)
                    if offset <= reach * root:
                        seed = int(1)
                elif along == 1 and T(2.0) * offset <= T(NEAR_FRACTION) * g2:
                    seed = int(1)  # the midpoint within NEAR_FRACTION of |grad F| / 2 (the radius of curvature)
            else:
                along = int(0)
            if seed == 1:
                sols, lens, count, fail = check_and_insert(x - (value / g2) * g, cop, point, A, B, C, z_min, z_max,
                                                           sols, lens, count, fail, 0)
        return sols, lens, count, fail

    @func
    def found_at_normal_incidence(sols: mat83, count: int, cop: vec3, point: vec3):
        """1 where one of the ``count`` images in ``sols`` has COP, M and P on one line (normal incidence, to
        NORMAL_INCIDENCE_SINE), else 0: the other crossing of that line may be an image too, which FP does not
        hold (it vanishes there) and the polish from other seeds does not reach (issue 12 long fuzz, seventh session,
        F43: a COP at a sphere's centre, P near the surface: the image beyond P found, its antipode missed)."""
        for j in range(count):
            m = vec3(sols[j, 0], sols[j, 1], sols[j, 2])
            to_cop = cop - m
            to_point = point - m
            across = wp.length(wp.cross(to_cop, to_point))
            if across <= T(NORMAL_INCIDENCE_SINE) * wp.length(to_cop) * wp.length(to_point):
                return int(1)
        return int(0)

    @func
    def has_sharp_vertex(A: T, B: T, C: T):
        """1 where a vertex of the quadric (on the axis, A z^2 + B z - C = 0) has a radius of curvature
        |2 A z + B| / 2 of at most NEAR_DISTANCE max(1, |A|), the bound of seed_angles_trusted, else 0: the tip of a
        needle-like sheet. There the roots of a reflection next to the tip are a near double pair whose rounding
        puts their seed circle several radii of curvature out, and the polish from there diverges (F56: a COP on
        the axis between two needle sheets, the nearer tip's reflection lost by the QR solver and the numpy
        baseline); from the vertex itself it converges."""
        bound = T(2.0 * NEAR_DISTANCE) * wp.max(T(1.0), wp.abs(A))
        if A == T(0.0):
            if B != T(0.0) and wp.abs(B) <= bound:
                return int(1)
            return int(0)
        disc = B * B + T(4.0) * A * C
        if disc < T(0.0):
            return int(0)
        # |2 A z + B| at the two vertices z = (-B -+ sqrt(disc)) / (2 A) is sqrt(disc) for both
        if wp.sqrt(disc) <= bound:
            return int(1)
        return int(0)

    @func
    def seeds_at_normal_incidence(cop: vec3, point: vec3, A: T, B: T, C: T,
                                  z_min: T, z_max: T, sols: mat83, lens: vec8, count: int, fail: int):
        """Reflections where the camera ray meets the mirror along its normal, so that COP, M and P lie on one
        normal line (P = COP, a retro-reflection; P on a line through a sphere's centre; COP and P on the axis).
        There the plane of reflection is undetermined and FP vanishes. M then lies on the line through COP and P
        (where P != COP: the line's two crossings of the quadric seed it), and it is a foot point of the COP
        (rotated frame, COP = (0, d, d_z)): COP - M = t n(M) with n = (x, y, A z + B/2) gives M = (0, d / s,
        (d_z - t B/2) / q), s = 1 + t, q = 1 + A t, on the mirror where the quartic
        d^2 q^2 + s^2 (A g^2 + B g q - C q^2) = 0, g = d_z - t B/2. Each real t seeds check_and_insert. With the
        COP on the axis (d = 0) the foot points are the vertices, A z^2 + B z - C = 0, in closed form. Stack space
        is every thread's cost here, so the quartic goes to Aberth-Ehrlich alone (no second inlined QR) and there
        is one check_and_insert call site: the forward kernel's frame on sm_90 is 3240 bytes a thread, against
        3008 without these seeds and 3832-4272 with a QR or more call sites (NVRTC, 2026-12-16)."""
        half = T(0.5)
        on_axis = wp.abs(cop[1]) <= T(TINY)
        roots_re = vec8()
        roots_im = vec8()
        candidates = int(0)
        if on_axis:  # z of the vertices, rho2(z) = 0
            if A == T(0.0):
                if B != T(0.0):
                    roots_re[0] = C / B
                    candidates = 1
            else:
                disc = B * B + T(4.0) * A * C
                if disc >= T(0.0):
                    roots_re[0] = (-B - wp.sqrt(disc)) / (T(2.0) * A)
                    roots_re[1] = (-B + wp.sqrt(disc)) / (T(2.0) * A)
                    candidates = 2
        else:  # t of the foot points
            s = poly1(T(1.0), T(1.0))
            q = poly1(T(1.0), A)
            g = poly1(cop[2], -half * B)
            q2 = poly_mul(q, 1, q, 1)
            inner = A * poly_mul(g, 1, g, 1) + B * poly_mul(g, 1, q, 1) - C * q2
            poly = normalise(cop[1] * cop[1] * q2 + poly_mul(poly_mul(s, 1, s, 1), 2, inner, 2), 4)
            degree = effective_degree(poly, 4, T(DEGREE_TOL))
            if degree >= 1:
                solver_ok = int(0)
                roots_re, roots_im, solver_ok = aberth_roots(poly, degree)
                if solver_ok != 0:
                    candidates = degree
        # with P != COP, M also lies on the line through both: its two crossings of the quadric (closed form)
        line = point - cop
        qa = line[0] * line[0] + line[1] * line[1] + A * line[2] * line[2]
        qb = T(2.0) * (cop[0] * line[0] + cop[1] * line[1] + A * cop[2] * line[2]) + B * line[2]
        qc = mirror_value(cop, A, B, C)
        crossings = int(0)
        line_disc = qb * qb - T(4.0) * qa * qc
        if wp.abs(qa) > T(TINY) * wp.dot(line, line) and line_disc >= T(0.0):
            crossings = 2
        for k in range(crossings + candidates):  # one check_and_insert call site: inlined copies cost stack
            usable = k < crossings
            seed = cop + (-qb + T(2 * k - 1) * wp.sqrt(wp.max(line_disc, T(0.0)))) / (T(2.0) * qa) * line
            j = k - crossings
            t = roots_re[wp.max(j, 0)]
            if j >= 0 and on_axis:
                seed = vec3(T(0.0), T(0.0), t)
                usable = True
            if j >= 0 and not on_axis and wp.abs(roots_im[j]) <= T(IMAG_TOL) * (T(1.0) + wp.abs(t)):
                s_k = T(1.0) + t
                q_k = T(1.0) + A * t
                if wp.abs(s_k) > T(POLISH_STEP) and wp.abs(q_k) > T(POLISH_STEP):  # s = 0: the ring
                    seed = vec3(T(0.0), cop[1] / s_k, (cop[2] - half * B * t) / q_k)
                    usable = True
            if usable:
                sols, lens, count, fail = check_and_insert(seed, cop, point, A, B, C, z_min, z_max, sols, lens,
                                                           count, fail, 0)
        return sols, lens, count, fail

    @func
    def ring_reflects(cop: vec3, point: vec3, A: T, B: T, C: T, z_min: T, z_max: T):
        """1 when, with COP = (0, 0, a) and P = (0, 0, b) on the axis, a whole ring of the mirror reflects P (each
        point of a circle about the axis; a concave mirror), else 0. On the meridian x = 0 a ring point
        M = (0, y, z) has its normal meet the axis at q = (1 - A) z - B/2; the normal bisects the angle COP-M-P
        when q lies between a and b and (a - q)^2 |M - P|^2 = (q - b)^2 |M - COP|^2, a quartic in z with
        y^2 = rho2(z) = C - A z^2 - B z. Aberth-Ehrlich alone, as in seeds_at_normal_incidence."""
        a = cop[2]
        b = point[2]
        q = poly1(-T(0.5) * B, T(1.0) - A)
        rho2 = poly2(C, -B, -A)
        a_q = poly1(a, T(0.0)) - q
        q_b = q - poly1(b, T(0.0))
        to_p = rho2 + poly_mul(poly1(-b, T(1.0)), 1, poly1(-b, T(1.0)), 1)
        to_cop = rho2 + poly_mul(poly1(-a, T(1.0)), 1, poly1(-a, T(1.0)), 1)
        quartic = poly_mul(poly_mul(a_q, 1, a_q, 1), 2, to_p, 2) - poly_mul(poly_mul(q_b, 1, q_b, 1), 2, to_cop, 2)
        poly = normalise(quartic, 4)
        degree = effective_degree(poly, 4, T(DEGREE_TOL))
        if degree < 1:
            return int(0)
        roots_re, roots_im, solver_ok = aberth_roots(poly, degree)
        if solver_ok == 0:
            return int(0)
        for k in range(degree):
            z = roots_re[k]
            r2 = C - A * z * z - B * z
            qz = (T(1.0) - A) * z - T(0.5) * B
            between = (a - qz) * (qz - b) > T(0.0)
            if wp.abs(roots_im[k]) <= T(IMAG_TOL) * (T(1.0) + wp.abs(z)) and r2 > T(RIM_SLACK) and between:
                sols = mat83()
                lens = vec8()
                sols, lens, count, fail = check_and_insert(vec3(T(0.0), wp.sqrt(r2), z), cop, point, A, B, C, z_min,
                                                           z_max, sols, lens, int(0), int(0), 0)
                if count > 0 and wp.abs(sols[0, 0]) + wp.abs(sols[0, 1]) > T(RIM_SLACK):
                    return int(1)
        return int(0)

    @func
    def axis_distance(p: vec3):
        """sqrt(x^2 + y^2) of ``p`` without underflow of the squares (as numpy's hypot): for a COP 2.5e-161 sizes
        off the axis the square is subnormal, its root several percent off, and the rotation about z built by
        dividing by it was no rotation (issue 12: wrong valid rows in the long fuzz of the sixth session)."""
        big = wp.max(wp.abs(p[0]), wp.abs(p[1]))
        if not (big > T(0.0)):
            return T(0.0)
        x = p[0] / big
        y = p[1] / big
        return big * wp.sqrt(x * x + y * y)

    @func
    def rotate_z(p: vec3, cos_a: T, sin_a: T):
        """Rotation about z taking (sin_a, cos_a, .) * r to (0, r, .)."""
        return vec3(p[0] * cos_a - p[1] * sin_a, p[0] * sin_a + p[1] * cos_a, p[2])

    @func
    def unrotate_z(p: vec3, cos_a: T, sin_a: T):
        """Inverse of rotate_z."""
        return vec3(p[0] * cos_a + p[1] * sin_a, -p[0] * sin_a + p[1] * cos_a, p[2])

    @func
    def reflections_in_frame(p: vec3, cop: vec3, A: T, B: T, C: T,
                             z_min: T, z_max: T, is_cone: int,
                             apex_z: T, axial_tol: T, plane_tol: T,
                             solver: int):
        """reflections_of_point for a finite point ``p`` and the COP, both in the normalised frame."""
        # rotate about z so that the COP (or, for a camera on the axis, the point) has x = 0
        d_y = axis_distance(cop)
        axial = d_y <= axial_tol
        cos_a = T(1.0)
        sin_a = T(0.0)
        if not axial:
            cos_a = cop[1] / d_y
            sin_a = cop[0] / d_y
        else:
            r_point = axis_distance(p)
            if r_point <= axial_tol:
                # camera and point on the axis: the vertices reflect along the axis, unless a whole ring of the
                # mirror reflects the point (concave mirrors): then there is no single answer
                if ring_reflects(cop, p, A, B, C, z_min, z_max) != 0:
                    return mat83(), int(0), STATUS_DEGENERATE, T(1.0), T(0.0), cop, p
                sols0 = mat83()
                lens0 = vec8()
                sols0, lens0, count0, fail0 = seeds_at_normal_incidence(cop, p, A, B, C, z_min, z_max, sols0,
                                                                        lens0, int(0), int(STATUS_NO_REAL_ROOT))
                code0 = int(STATUS_VALID)
                if count0 == 0:
                    code0 = fail0
                return sols0, count0, code0, T(1.0), T(0.0), cop, p
            cos_a = p[1] / r_point
            sin_a = p[0] / r_point
        cop_r = rotate_z(cop, cos_a, sin_a)
        p_r = rotate_z(p, cos_a, sin_a)
        d_y_poly = cop_r[1]
        u_poly = p_r[0]
        in_plane = (not axial) and wp.abs(u_poly) <= plane_tol
        if axial:
            d_y_poly = T(0.0)
            u_poly = T(0.0)
        if in_plane:
            u_poly = T(0.0)
        d_z = cop_r[2]
        v = p_r[1]
        w = p_r[2]

        fp, c1 = forward_polynomial(A, B, C, d_y_poly, d_z, u_poly, v, w)
        poly = normalise(fp, 10)
        degree = int(10)
        deflations = int(2)
        if axial or in_plane:
            deflations = 4  # FP = c1^4 F6 there
        for k_def in range(deflations):
            poly = deflate_linear(poly, degree, c1[1], c1[0])
            degree -= 1
        if is_cone != 0:
            for k_apex in range(4):
                poly = deflate_linear(poly, degree, T(1.0), -apex_z)
                degree -= 1
        poly = normalise(poly, degree)
        full_degree = degree  # the Newton steps on the roots keep the terms the solvers drop (F35)
        # terms compared over |z| <= the scene's extent, where reflections lie (F37)
        reach = wp.min(T(1.0) + wp.max(wp.length(cop_r), wp.length(p_r)), T(FARTHEST_ROOT))
        degree = relevant_degree(poly, degree, T(DEGREE_TOL), reach)

        sols = mat83()
        lens = vec8()
        count = int(0)
        fail = int(STATUS_NO_REAL_ROOT)
        solver_ok = int(1)
        if degree >= 1:
            roots_re = vec8()
            roots_im = vec8()
            root_count = degree  # the candidates: all roots, or the certified real ones and nearly real pairs
            real_ok = int(0)
            if solver == SOLVER_REAL_ROOTS:
                roots_re, roots_im, root_count, real_ok = real_roots(poly, degree)
            if solver == SOLVER_ABERTH or (solver == SOLVER_REAL_ROOTS and real_ok == 0):
                root_count = degree
                roots_re, roots_im, solver_ok = aberth_roots(poly, degree)
                if solver_ok != 0:  # F52: converged, but not to the polynomial's roots
                    solver_ok = roots_match_coefficients(poly, degree, roots_re, roots_im)
            if solver == SOLVER_COMPANION_QR or solver_ok == 0:  # QR is also the fallback when Aberth did not converge
                roots_re, roots_im, solver_ok = companion_qr_roots(poly, degree)
            if solver_ok != 0:
                for k in range(root_count):
                    z = roots_re[k]
                    if wp.abs(roots_im[k]) <= T(IMAG_TOL) * (T(1.0) + wp.abs(z)):
                        # three or more roots within cluster_window: none is accurate (e.g. a cylinder seen at the
                        # height of the point), so the polish starts all around the circle, once per cluster: from
                        # its first member that gets seeds (one beyond a vertex, rho2 < 0, or off the rim does not)
                        neighbours = int(0)
                        first_of_cluster = int(1)
                        for j in range(root_count):
                            close = wp.abs(roots_re[j] - roots_re[k]) + wp.abs(roots_im[j])
                            if j != k and close <= T(CLUSTER_WINDOW) * (T(1.0) + wp.abs(roots_re[k])):
                                neighbours += 1
                                z_j = roots_re[j]
                                if j < k and root_gets_seeds(z_j, roots_im[j], A, B, C, z_min, z_max):
                                    first_of_cluster = 0
                        # Newton on the polynomial, kept only where it lowers |F|; not in a cluster, where |F| is
                        # rounding noise and a step can carry all members past a vertex (rho2 < 0: no seeds). On
                        # the whole polynomial: coefficients below DEGREE_TOL x the largest, which the solvers
                        # drop, still move a root 85 sizes out by 0.2 sizes (issue 12, F35: a COP 1.1e5 away)
                        for it in range(2):
                            value, slope = poly_eval(poly, full_degree, z)
                            if slope != T(0.0) and neighbours < 2:
                                z_new = z - value / slope
                                value_new, slope_new = poly_eval(poly, full_degree, z_new)
                                if wp.abs(value_new) < wp.abs(value):
                                    z = z_new
                        rho2 = C - A * z * z - B * z
                        off_rim = z < z_min - T(CLIP_MARGIN) or z > z_max + T(CLIP_MARGIN)
                        if rho2 >= T(-RIM_SLACK) and off_rim:
                            fail = wp.max(fail, STATUS_OFF_MIRROR)  # far outside the rim: not worth a polish
                        if rho2 >= T(-RIM_SLACK) and not off_rim:
                            pc1, pc2, pc3 = plane_coefficients(A, B, d_y_poly, d_z, u_poly, v, w)
                            e1, _s1 = poly_eval(pc1, 1, z)
                            e2, _s2 = poly_eval(pc2, 1, z)
                            e3, _s3 = poly_eval(pc3, 1, z)
                            best, other, seed_ok = seeds_on_circle(z, rho2, e1, e2, e3, cop_r, p_r, A, B)
                            if seed_ok != 0:
                                sols, lens, count, fail = check_and_insert(best, cop_r, p_r, A, B, C, z_min, z_max,
                                                                           sols, lens, count, fail, 1)
                                # a nearly real pair, or a root with a neighbour within cluster_window, may be two
                                # close roots of images on either side of the circle (a near ring: F25); and within
                                # NEAR_DISTANCE of the COP or P the residual that ranks the two seeds is the seed's
                                # error over that distance, not a sign of the better one (F3)
                                near = wp.min(wp.min(wp.length(best - p_r), wp.length(other - p_r)),
                                              wp.min(wp.length(best - cop_r), wp.length(other - cop_r)))
                                if roots_im[k] != T(0.0) or neighbours > 0 or near <= T(NEAR_DISTANCE):
                                    sols, lens, count, fail = check_and_insert(other, cop_r, p_r, A, B, C, z_min,
                                                                               z_max, sols, lens, count, fail, 1)
                            # near c1 = 0 the plane is ill-conditioned: E3 gives y without it
                            near_pair = c1[1] != T(0.0) and wp.abs(z + c1[0] / c1[1]) <= T(PAIR_WINDOW)
                            if seed_ok == 0 or near_pair:
                                sols, lens, count, fail = seeds_from_e3(z, A, B, C, d_y_poly, d_z, v, w, cop_r, p_r,
                                                                        z_min, z_max, sols, lens, count, fail)
                            if neighbours >= 2 and first_of_cluster != 0:
                                sols, lens, count, fail = seeds_around_circle(z, rho2, cop_r, p_r, A, B, C, z_min,
                                                                              z_max,
                                                                              sols, lens, count, fail)
                if count == 0:  # no root led to a reflection (F39)
                    sols, lens, count, fail = seeds_from_every_root(roots_re, roots_im, root_count, A, B, C,
                                                                       d_y_poly, d_z, u_poly, v, w, cop_r, p_r,
                                                                       z_min, z_max, sols, lens, count, fail)
        if in_plane and c1[1] != T(0.0):
            # the deflated factor c1^2 holds the mirror-symmetric pair of reflections off the plane
            z_pair = -c1[0] / c1[1]
            sols, lens, count, fail = seeds_from_e3(z_pair, A, B, C, d_y_poly, d_z, v, w, cop_r, p_r,
                                                    z_min, z_max, sols, lens, count, fail)

        sols, lens, count, fail = seeds_next_to_surface(cop_r, p_r, A, B, C, z_min, z_max, sols, lens, count, fail)
        sharp = axial and has_sharp_vertex(A, B, C) != 0
        if (count == 0 or found_at_normal_incidence(sols, count, cop_r, p_r) != 0 or sharp) and (in_plane or axial):
            # COP and P in one meridian plane: they may lie on one normal line (normal incidence), where FP vanishes;
            # where one image is there, so may be the other crossing of that line (F43: a COP at a sphere's centre);
            # a COP on the axis of a needle-like sheet: its tip's reflection is seeded at the vertex (F56)
            sols, lens, count, fail = seeds_at_normal_incidence(cop_r, p_r, A, B, C, z_min, z_max, sols, lens, count,
                                                                fail)
        code = int(STATUS_VALID)
        if count == 0:
            code = fail
            if solver_ok == 0:
                code = STATUS_SOLVER_FAILED
        return sols, count, code, cos_a, sin_a, cop_r, p_r

    @func
    def reflections_near_axis(p: vec3, cop: vec3, A: T, B: T, C: T,
                              z_min: T, z_max: T, is_cone: int,
                              apex_z: T, axial_tol: T, plane_tol: T,
                              solver: int):
        """reflections_in_frame, and for a COP off the axis by at most axial_tol (but not on it) both equations:
        the general one (the COP's offset d_y in the polynomial) and the axial one (d_y taken as 0), their valid
        images merged, shortest path first, in the general solve's frame. Each misses what the other finds: a
        COP d_y off the axis has pairs of images ~sqrt(d_y) apart that are one root of the axial equation, whose
        seeds polish into one of them (issue 12, F21: 2.7e-9 sizes off the axis inside a paraboloid, images
        4.2e-5 sizes apart); and where d_y is rounding (a COP 1e-17 from a sphere's centre, normal incidence
        everywhere) only the axial branch has the seeds. Where neither finds an image the status is the axial
        one's, as before the band was solved both ways. A point within axial_tol of the axis too keeps the axial
        solve alone: its ring rule (DEGENERATE, or the vertices) decides, where the general equation would split
        the ring into images placed by the rounding of the COP's offset (Aberth found them, QR not). One
        reflections_in_frame call site (stack space)."""
        d_y = axis_distance(cop)
        r_point = axis_distance(p)
        passes = int(1)
        if d_y > T(0.0) and d_y <= axial_tol and r_point > axial_tol:
            passes = 2
        sols = mat83()
        lens = vec8()
        count = int(0)
        code = int(STATUS_VALID)
        cos_a = T(1.0)
        sin_a = T(0.0)
        cop_r = cop
        p_r = p
        for k in range(passes):
            tol = axial_tol
            if passes == 2 and k == 0:
                tol = T(-1.0)  # the general equation (d_y > tol)
            sols_k, count_k, code_k, cos_k, sin_k, cop_k, p_k = reflections_in_frame(
                p, cop, A, B, C, z_min, z_max, is_cone, apex_z, tol, plane_tol, solver)
            code = code_k
            if k == 0:
                sols = sols_k
                count = count_k
                cos_a = cos_k
                sin_a = sin_k
                cop_r = cop_k
                p_r = p_k
                for j in range(count):
                    m0 = vec3(sols[j, 0], sols[j, 1], sols[j, 2])
                    lens[j] = wp.length(m0 - cop_r) + wp.length(p_r - m0)
            else:
                for j1 in range(count_k):  # from the axial frame (the point's azimuth) to the general one
                    m1 = rotate_z(unrotate_z(vec3(sols_k[j1, 0], sols_k[j1, 1], sols_k[j1, 2]), cos_k, sin_k),
                                  cos_a, sin_a)
                    sols, lens, count = insert_by_path(m1, cop_r, p_r, sols, lens, count)
        if count > 0:
            code = int(STATUS_VALID)
        return sols, count, code, cos_a, sin_a, cop_r, p_r

    @func
    def cylinder_height(cop: vec3, p: vec3, C: T):
        """Where along the axis (normalised) the reflection of ``p`` on the cylinder x^2 + y^2 = C lies, about:
        a camera ray keeps its slope to the axis on a cylinder, so M's height divides COP -> P in the ratio of
        the horizontal path lengths, taken here as the distances of COP and P from the cylinder."""
        radius = wp.sqrt(C)
        to_cop = wp.abs(wp.sqrt(cop[0] * cop[0] + cop[1] * cop[1]) - radius)
        to_p = wp.abs(wp.sqrt(p[0] * p[0] + p[1] * p[1]) - radius)
        if to_cop + to_p == T(0.0):
            return p[2]
        return cop[2] + (p[2] - cop[2]) * (to_cop / (to_cop + to_p))

    @func
    def reflections_of_point(p_in: vec3, cop: vec3, A: T, B: T, C: T,
                             z_min: T, z_max: T, inv_scale: T, is_cone: int,
                             apex_z: T, axial_tol: T, plane_tol: T, z_shift: T,
                             solver: int):
        """Every valid reflection of one point (mirror frame, caller's units), shortest path first.

        Returns (sols, count, status, cos_a, sin_a, cop_r, p_r): the solutions in the rotated, normalised frame
        (rows of sols, ``count`` of them), the status code, the rotation about z used and the COP and point in
        that frame (for the Jacobians). A cylinder clipped nowhere has no place along its axis: each point is
        solved at the height of its reflection (cylinder_height), where M, P and the COP are known to an ulp
        of their distances (issue 12, F36: solved at the COP's height, 1e5 sizes from P, the law of reflection
        for P next to the mirror missed by 1e-4 rad). A clipped cylinder too, its bounds moved with it (F45: at
        its rim's height, a COP 1e5 sizes away, FP's four roots, one for each of Alhazen's reflections, lay within
        5e-4 of one height and came out a complex cluster; at the reflection's height they are near 0 and keep
        their relative accuracy), where that height lies in the clip range (else it is no estimate of M's).
        """
        if not (wp.isfinite(p_in[0]) and wp.isfinite(p_in[1]) and wp.isfinite(p_in[2])):
            return mat83(), int(0), STATUS_INVALID_POINT, T(1.0), T(0.0), vec3(), vec3()
        p = (p_in - vec3(T(0.0), T(0.0), z_shift)) * inv_scale
        height = T(0.0)
        if A == T(0.0) and B == T(0.0):
            height = cylinder_height(cop, p, C)
            if height < z_min or height > z_max:  # no estimate of M's (a COP on the cut-away part: its own height)
                height = T(0.0)
        up = vec3(T(0.0), T(0.0), height)
        sols, count, code, cos_a, sin_a, cop_r, p_r = reflections_near_axis(
            p - up, cop - up, A, B, C, z_min - height, z_max - height, is_cone, apex_z, axial_tol, plane_tol,
            solver)
        for k in range(count):
            sols[k, 2] = sols[k, 2] + height
        return sols, count, code, cos_a, sin_a, cop_r + up, p_r + up

    return SimpleNamespace(check_and_insert=check_and_insert,
                           insert_by_path=insert_by_path,
                           seed_angles_trusted=seed_angles_trusted,
                           reflections_near_axis=reflections_near_axis,
                           seeds_from_e3=seeds_from_e3,
                           seeds_next_to_surface=seeds_next_to_surface,
                           seeds_at_normal_incidence=seeds_at_normal_incidence,
                           ring_reflects=ring_reflects,
                           seeds_around_circle=seeds_around_circle,
                           seeds_from_every_root=seeds_from_every_root,
                           rotate_z=rotate_z,
                           unrotate_z=unrotate_z,
                           reflections_of_point=reflections_of_point)


_float64 = make_forward(FLOAT64)
check_and_insert = _float64.check_and_insert
insert_by_path = _float64.insert_by_path
seed_angles_trusted = _float64.seed_angles_trusted
reflections_near_axis = _float64.reflections_near_axis
seeds_from_e3 = _float64.seeds_from_e3
seeds_next_to_surface = _float64.seeds_next_to_surface
seeds_at_normal_incidence = _float64.seeds_at_normal_incidence
ring_reflects = _float64.ring_reflects
seeds_around_circle = _float64.seeds_around_circle
rotate_z = _float64.rotate_z
unrotate_z = _float64.unrotate_z
reflections_of_point = _float64.reflections_of_point


@wp.kernel(enable_backward=False)
def forward_project_kernel(
    points: wp.array(dtype=wp.vec3d),
    params: ProjectionParameters,
    solver: int,
    all_solutions: int,
    jacobians: int,
    # outputs
    mirror_points: wp.array(dtype=wp.vec3d),
    valid: wp.array(dtype=wp.uint8),
    status: wp.array(dtype=wp.int32),
    all_points: wp.array2d(dtype=wp.vec3d),
    all_valid: wp.array2d(dtype=wp.uint8),
    d_m_d_points: wp.array(dtype=wp.mat33d),
    d_m_d_cop: wp.array(dtype=wp.mat33d),
    d_m_d_mirror: wp.array(dtype=wp.mat33d),
    certified: wp.array(dtype=wp.uint8),
):
    """points: (N,) mirror frame, caller's unit; ``params`` the mirror and COP (kernels/parameters.py).

    Writes the valid reflection with the shortest path |COP - M| + |M - P| (NaN when none), its flag and a
    status code; with all_solutions != 0 also every valid reflection (up to MAX_SOLUTIONS, shortest first);
    with jacobians != 0 the derivatives of that M by P, COP and (A, B, C), in the caller's units and frame.
    With params.fast_path != 0 (only for a mirror that bounds a convex solid seen from outside) a point is first tried by the certified fast path: certified[i] = 1 where it gave the reflection, 2 or 3 where
    it proved that there is none on the clipped mirror (status OFF_MIRROR: beyond the rim; NOT_A_REFLECTION:
    the segment COP-P crosses the solid), 0 where the full solve ran.
    """
    i = wp.tid()
    cop, A, B, C, z_min, z_max = params.cop, params.A, params.B, params.C, params.z_min, params.z_max
    inv_scale, z_shift = params.inv_scale, params.z_shift
    nan = wp.float64(wp.nan)
    nan3 = wp.vec3d(nan, nan, nan)
    mirror_points[i] = nan3
    valid[i] = wp.uint8(0)
    if all_solutions != 0:
        for s0 in range(MAX_SOLUTIONS):
            all_points[i, s0] = nan3
            all_valid[i, s0] = wp.uint8(0)
    shift = wp.vec3d(wp.float64(0.0), wp.float64(0.0), z_shift)
    fast_m = wp.vec3d()
    outcome = int(NOT_CERTIFIED)
    if params.fast_path != 0:
        p = points[i]
        if wp.isfinite(p[0]) and wp.isfinite(p[1]) and wp.isfinite(p[2]):
            fast_m, outcome = certified_reflection(cop, (p - shift) * inv_scale, A, B, C, z_min, z_max,
                                                   params.fast_args)
        certified[i] = wp.uint8(outcome)
    sols = mat83d()
    count = int(0)
    code = int(STATUS_VALID)
    cos_a = wp.float64(1.0)
    sin_a = wp.float64(0.0)
    cop_r = cop
    p_r = (points[i] - shift) * inv_scale
    if outcome == CERTIFIED_REFLECTION:
        count = 1
        for c in range(3):
            sols[0, c] = fast_m[c]
    elif outcome == CERTIFIED_BEYOND_RIM:  # its only reflection lies beyond the rim
        code = STATUS_OFF_MIRROR
    elif outcome == CERTIFIED_SEGMENT_CROSSES_SOLID:  # the segment COP-P passes through the mirror's solid
        code = STATUS_NOT_A_REFLECTION
    else:
        sols, count, code, cos_a, sin_a, cop_r, p_r = reflections_of_point(
            points[i], cop, A, B, C, z_min, z_max, inv_scale, params.is_cone, params.apex_z, params.axial_tol,
            params.plane_tol, z_shift, solver)
    status[i] = code
    if count == 0:
        return
    scale = wp.float64(1.0) / inv_scale
    best = wp.vec3d(sols[0, 0], sols[0, 1], sols[0, 2])
    mirror_points[i] = unrotate_z(best, cos_a, sin_a) * scale + shift
    valid[i] = wp.uint8(1)
    if jacobians != 0:
        jp, jc, jm = reflection_jacobians(best, cop_r, p_r, A, B)
        # back from the rotated, normalised frame: M = s Rz^T M_r(Rz P / s, Rz COP / s, A, B / s, C / s^2)
        rz = wp.mat33d(cos_a, -sin_a, wp.float64(0.0), sin_a, cos_a, wp.float64(0.0),
                       wp.float64(0.0), wp.float64(0.0), wp.float64(1.0))
        d_m_d_points[i] = wp.transpose(rz) * jp * rz
        d_m_d_cop[i] = wp.transpose(rz) * jc * rz
        units = wp.mat33d(scale, wp.float64(0.0), wp.float64(0.0), wp.float64(0.0), wp.float64(1.0),
                          wp.float64(0.0), wp.float64(0.0), wp.float64(0.0), inv_scale)
        # the moved mirror's (A, B', C') depend on (A, B, C): B' = B + 2 A z0, C' = C - A z0^2 - B z0 (z0 fixed)
        moved = wp.mat33d(wp.float64(1.0), wp.float64(0.0), wp.float64(0.0), wp.float64(2.0) * z_shift,
                          wp.float64(1.0), wp.float64(0.0), -z_shift * z_shift, -z_shift, wp.float64(1.0))
        d_m_d_mirror[i] = wp.transpose(rz) * jm * units * moved
    if all_solutions != 0:
        for s1 in range(count):
            m = wp.vec3d(sols[s1, 0], sols[s1, 1], sols[s1, 2])
            all_points[i, s1] = unrotate_z(m, cos_a, sin_a) * scale + shift
            all_valid[i, s1] = wp.uint8(1)


@wp.kernel(enable_backward=False)
def forward_project_rig_kernel(
    points: wp.array2d(dtype=wp.vec3d),
    mirrors: wp.array(dtype=ProjectionParameters),
    solver: int,
    # outputs
    mirror_points: wp.array2d(dtype=wp.vec3d),
    valid: wp.array2d(dtype=wp.uint8),
    status: wp.array2d(dtype=wp.int32),
):
    """Several mirrors in one launch: points (M, N) in each mirror's frame, ``mirrors`` (M,) their parameters
    (as for forward_project_kernel). Writes the shortest-path reflection of point n in mirror m (NaN when none),
    its flag and status."""
    m, i = wp.tid()
    mirror = mirrors[m]
    shift = wp.vec3d(wp.float64(0.0), wp.float64(0.0), mirror.z_shift)
    nan = wp.float64(wp.nan)
    mirror_points[m, i] = wp.vec3d(nan, nan, nan)
    valid[m, i] = wp.uint8(0)
    p = points[m, i]
    if mirror.fast_path != 0 and wp.isfinite(p[0]) and wp.isfinite(p[1]) and wp.isfinite(p[2]):
        fast_m, outcome = certified_reflection(mirror.cop, (p - shift) * mirror.inv_scale, mirror.A, mirror.B,
                                               mirror.C, mirror.z_min, mirror.z_max, mirror.fast_args)
        if outcome == CERTIFIED_REFLECTION:
            mirror_points[m, i] = fast_m / mirror.inv_scale + shift
            valid[m, i] = wp.uint8(1)
            status[m, i] = STATUS_VALID
            return
        if outcome == CERTIFIED_BEYOND_RIM:
            status[m, i] = STATUS_OFF_MIRROR
            return
        if outcome == CERTIFIED_SEGMENT_CROSSES_SOLID:
            status[m, i] = STATUS_NOT_A_REFLECTION
            return
    sols, count, code, cos_a, sin_a, cop_r, p_r = reflections_of_point(
        p, mirror.cop, mirror.A, mirror.B, mirror.C, mirror.z_min, mirror.z_max, mirror.inv_scale, mirror.is_cone,
        mirror.apex_z, mirror.axial_tol, mirror.plane_tol, mirror.z_shift, solver)
    status[m, i] = code
    if count > 0:
        best = wp.vec3d(sols[0, 0], sols[0, 1], sols[0, 2])
        mirror_points[m, i] = unrotate_z(best, cos_a, sin_a) / mirror.inv_scale + shift
        valid[m, i] = wp.uint8(1)
