"""The numpy baseline: the same mathematics as the Warp kernel, vectorised over points with numpy.

Coefficients of FP(z) = c1^2 F8(z) by batched polynomial products, deflation of the known factors,
``numpy.linalg.eigvals`` on stacked companion matrices (grouped by degree), then vectorised seeds, the same
geometric polish and the same validity rules. It is the correctness reference of the tests and the speed
baseline of bench/. Mirror frame, float64; lengths normalised by ``mirror.size`` internally.
"""
import math

import numpy as np

from ..core.array_types import ArrayLike
from ..core.errors import as_finite_vector3, as_points
from ..core.results import ForwardProjection
from ..core.tables import CLUSTER_SEEDS, FLOAT64, FOLD_WINDOW, MAX_SOLUTIONS, NEAR_FRACTION, POLISH_ITERATIONS, Status
from ..geometry.mirror import Mirror
from .baseline_polynomial import (_evaluate, _normalise, deflate_linear, e3_coefficients, foot_point_quartic,
                                  forward_polynomial, plane_coefficients, polynomial_roots, ring_quartic)

__all__ = ["forward_project_numpy", "reflection_jacobians", "forward_polynomial", "deflate_linear",
           "e3_coefficients", "plane_coefficients", "polynomial_roots"]

# the kernels' float64 table (quadproj.core.tables), so that the reference cannot drift from them
_IMAG_TOL, _PAIR_WINDOW, _CLIP_MARGIN = FLOAT64.imag, FLOAT64.pair_window, FLOAT64.clip_margin
_CLUSTER_WINDOW, _CLUSTER_SEEDS, _NEAR_DISTANCE = FLOAT64.cluster_window, CLUSTER_SEEDS, FLOAT64.near_distance
_SURFACE_TOL, _REFLECTION_TOL, _CLIP_TOL = FLOAT64.surface, FLOAT64.reflection, FLOAT64.clip
_DUPLICATE_TOL, _SIDE_TOL, _SEED_TOL = FLOAT64.duplicate, FLOAT64.side, FLOAT64.seed
_BLOCKING_TOL, _TINY, _RIM_SLACK = FLOAT64.blocking, FLOAT64.tiny, FLOAT64.rim_slack
_POLISH_STEP = FLOAT64.polish_step
_POLISH_ITERATIONS = POLISH_ITERATIONS
# when the polish's answer is refined (as kernels/reflection.py: polish_reflection)
_REFINE_FROM, _REFINE_UP_TO = 64.0 * FLOAT64.eps, 100.0 * FLOAT64.reflection
_REFINE_ERROR = 0.01 * FLOAT64.eps ** 0.5
AXIAL_TOLERANCE, PLANE_TOLERANCE = FLOAT64.axial, FLOAT64.plane
_NORMAL_INCIDENCE_SINE = 1e-6  # kernels/forward.py: found_at_normal_incidence
_FARTHEST_ROOT = 1e6  # |M| below this (mirror sizes) is a candidate (kernels/forward.py: check_and_insert)


# geometry ------------------------------------------------------------------------------------------------------
def _gradient(m, A, B):
    return np.stack([2 * m[..., 0], 2 * m[..., 1], 2 * A * m[..., 2] + B], axis=-1)


def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def reflection_residual(m, cop, point, A, B):
    """|unit(P - M) - reflect(unit(COP - M))| (radians, to first order; as kernels/geometry.py), broadcasting
    over leading axes."""
    to_cop, n = _unit(cop - m), _unit(_gradient(m, A, B))
    reflected = 2 * _dot(to_cop, n)[..., None] * n - to_cop
    return np.linalg.norm(_unit(point - m) - reflected, axis=-1)


DIRECTION_ROUNDING, MAX_DIRECTION_ROUNDING = 8.0, 1e-2  # as kernels/geometry.py


def reflection_tolerance(m, cop, point):
    """The largest residual that passes at M (as kernels/geometry.py): the reflection tolerance plus the rounding
    of the two unit directions, DIRECTION_ROUNDING eps |X| / |X - M| for X = COP and P; NaN where M is COP or P or
    that allowance exceeds MAX_DIRECTION_ROUNDING (the directions cannot test the law of reflection)."""
    size_m = np.linalg.norm(m, axis=-1)
    to_cop, to_point = np.linalg.norm(cop - m, axis=-1), np.linalg.norm(point - m, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        allowance = DIRECTION_ROUNDING * FLOAT64.eps * ((size_m + np.linalg.norm(cop, axis=-1)) / to_cop
                                                        + (size_m + np.linalg.norm(point, axis=-1)) / to_point)
        testable = (to_cop > 0) & (to_point > 0) & (allowance <= MAX_DIRECTION_ROUNDING)
    return np.where(testable, _REFLECTION_TOL + allowance, np.nan)


def polish_reflection(m, cop, point, A, B, C, iterations=_POLISH_ITERATIONS):
    """Newton on the Fermat (path length) stationarity with a least-squares multiplier; (M, 3) arrays."""
    eye = np.eye(3)
    hess_f = np.diag([2.0, 2.0, 2.0 * A])
    active = np.ones(len(m), bool)
    with np.errstate(all="ignore"):  # a diverging polish overflows; the validity rules reject what it gives
        m = _polish_steps(m, cop, point, A, B, C, iterations, eye, hess_f, active)
        # a stalled polish near grazing incidence, or one whose residual over the miss's weakest slope (the
        # position error it leaves) is large, is refined (kernels/reflection.py: polish_reflection)
        miss = np.linalg.norm(_reflection_miss(m, cop, point, A, B), axis=1)
        near = np.minimum(np.linalg.norm(cop - m, axis=1), np.linalg.norm(point - m, axis=1)) <= _NEAR_DISTANCE
        candidate = reflection_residual(m, cop, point, A, B) < _REFINE_UP_TO  # (the miss is blind to a ray
        refine = (miss > 0.0) & candidate & (np.linalg.norm(m, axis=1) < 1e6) & ~near  # reflected away from P)
        unstalled = np.nonzero(refine & ~(miss > _REFINE_FROM))[0]
        refine[unstalled] = miss[unstalled] > _REFINE_ERROR * weakest_miss_slope(
            m[unstalled], cop[unstalled], point[unstalled], A, B)
        rows = np.nonzero(refine)[0]
        if len(rows):
            m[rows] = refine_reflection(m[rows], cop[rows], point[rows], A, B, C)
    return m


def _onto_mirror(m, A, B, C):
    for _ in range(3):
        g = _gradient(m, A, B)
        m = m - (_mirror_value(m, A, B, C) / _dot(g, g))[:, None] * g
    return m


def _reflection_miss(m, cop, point, A, B):
    """unit(P - M) - reflect(unit(COP - M)) less its component along unit(P - M), rounding alone (as
    kernels/reflection.py: reflection_miss; F42)."""
    to_cop, to_point, n = _unit(cop - m), _unit(point - m), _unit(_gradient(m, A, B))
    miss = to_point - (2 * _dot(to_cop, n)[:, None] * n - to_cop)
    return miss - _dot(miss, to_point)[:, None] * to_point


def _tangent_basis(m, A, B):
    """Orthonormal tangent directions e1, e2 (K, 3) at M (as kernels/reflection.py: tangent_basis)."""
    n = _unit(_gradient(m, A, B))
    helper = np.where((np.abs(n[:, 0]) > 0.9)[:, None], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    e1 = _unit(np.cross(n, helper))
    return e1, np.cross(n, e1)


def _miss_slope(m, cop, point, A, B, e):
    """The derivative of the miss vector as M moves along tangent directions e (K, 3), analytic (as
    kernels/reflection.py: reflection_miss_slope)."""
    to_cop, to_point = cop - m, point - m
    len_cop = np.linalg.norm(to_cop, axis=1, keepdims=True)
    len_point = np.linalg.norm(to_point, axis=1, keepdims=True)
    u_c, u_p = to_cop / len_cop, to_point / len_point
    g = _gradient(m, A, B)
    len_g = np.linalg.norm(g, axis=1, keepdims=True)
    n = g / len_g
    d_u_c = -(e - u_c * _dot(u_c, e)[:, None]) / len_cop
    d_u_p = -(e - u_p * _dot(u_p, e)[:, None]) / len_point
    h_e = np.stack([2 * e[:, 0], 2 * e[:, 1], 2 * A * e[:, 2]], axis=1)
    d_n = (h_e - n * _dot(n, h_e)[:, None]) / len_g
    d_reflected = 2 * (_dot(d_u_c, n) + _dot(u_c, d_n))[:, None] * n + 2 * _dot(u_c, n)[:, None] * d_n - d_u_c
    return d_u_p - d_reflected


def _miss_jacobian(m, cop, point, A, B):
    """Tangent directions e1, e2 and the miss's slopes j1, j2 along them, and the normal matrix's entries
    a11, a12, a22 and det = |j1 x j2|^2 (K,) (as kernels/reflection.py: miss_jacobian)."""
    e1, e2 = _tangent_basis(m, A, B)
    j1, j2 = _miss_slope(m, cop, point, A, B, e1), _miss_slope(m, cop, point, A, B, e2)
    det = np.sum(np.cross(j1, j2) ** 2, axis=1)
    return e1, e2, j1, j2, _dot(j1, j1), _dot(j1, j2), _dot(j2, j2), det


def weakest_miss_slope(m, cop, point, A, B):
    """The smallest singular value of the miss's tangent Jacobian (radians per size; as kernels/reflection.py):
    a residual r leaves M up to r / this from the reflection."""
    _, _, _, _, a11, a12, a22, det = _miss_jacobian(m, cop, point, A, B)
    half_trace = 0.5 * (a11 + a22)
    largest = half_trace + np.sqrt(np.maximum(half_trace ** 2 - (a11 * a22 - a12 * a12), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(largest > 0, np.sqrt(det / largest), 0.0)


_RANK_TOL = 1e4 * FLOAT64.eps  # a tangent slope below this x the other one is rounding only (kernels/reflection.py)


def _tangent_step(e1, e2, j1, j2, a11, a12, a22, det, miss):
    """Tangent steps (K, 3) for the misses: least squares -[j1 j2]^+ miss, the stronger direction's alone, and
    where they exist (K,) (as kernels/reflection.py: tangent_step; the first is the second where the weaker slope
    is below _RANK_TOL x the stronger one: a ring of reflections about the axis, along which the miss hardly
    changes)."""
    b1, b2 = -_dot(j1, miss), -_dot(j2, miss)
    half_trace = 0.5 * (a11 + a22)
    largest = half_trace + np.sqrt(np.maximum(half_trace ** 2 - det, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        full = ((a22 * b1 - a12 * b2) / det)[:, None] * e1 + ((a11 * b2 - a12 * b1) / det)[:, None] * e2
        v1, v2 = a12, largest - a11
        swap = v1 * v1 + v2 * v2 < (largest - a22) ** 2 + a12 * a12
        v1, v2 = np.where(swap, largest - a22, v1), np.where(swap, a12, v2)
        along = (v1 * b1 + v2 * b2) / (largest * (v1 * v1 + v2 * v2))
        strong = np.where((v1 * v1 + v2 * v2 > 0)[:, None], along[:, None] * (v1[:, None] * e1 + v2[:, None] * e2),
                          0.0)
    ok = largest > 0
    step = np.where((det > _RANK_TOL ** 2 * largest ** 2)[:, None], full, strong)
    return np.where(ok[:, None], step, 0.0), np.where(ok[:, None], strong, 0.0), ok


def refine_reflection(m, cop, point, A, B, C):
    """Gauss-Newton on the miss vector of the reflected camera ray in the tangent plane, M kept on the mirror,
    with the miss's analytic Jacobian; at most 24 steps, a step that does not shrink the miss tried at a quarter
    of its length, then along the stronger tangent direction alone, then the refinement of that row stops, and
    no step onto a point where the gradient vanishes (a cone's apex) (as kernels/reflection.py:
    refine_reflection); (K, 3) arrays."""
    m = _onto_mirror(m, A, B, C)
    miss = _reflection_miss(m, cop, point, A, B)
    active = np.ones(len(m), bool)
    for _ in range(24):
        rows = np.nonzero(active)[0]
        if not len(rows):
            break
        mm, cc, pp, rr = m[rows], cop[rows], point[rows], miss[rows]
        step, strong, ok = _tangent_step(*_miss_jacobian(mm, cc, pp, A, B), rr)
        trial = _onto_mirror(mm + step, A, B, C)
        trial_miss = _reflection_miss(trial, cc, pp, A, B)
        for fallback in (0.25 * step, strong):  # a quarter step, then the stronger direction alone
            worse = ~(np.linalg.norm(trial_miss, axis=1) < np.linalg.norm(rr, axis=1))
            trial[worse] = _onto_mirror(mm[worse] + fallback[worse], A, B, C)
            trial_miss[worse] = _reflection_miss(trial[worse], cc[worse], pp[worse], A, B)
        apex = np.linalg.norm(_gradient(trial, A, B), axis=1) < 1e-6 * (1 + np.linalg.norm(trial, axis=1))
        better = ok & ~apex & (np.linalg.norm(trial_miss, axis=1) < np.linalg.norm(rr, axis=1))
        m[rows[better]], miss[rows[better]] = trial[better], trial_miss[better]
        active[rows[~better]] = False
    return m


def _polish_steps(m, cop, point, A, B, C, iterations, eye, hess_f, active):
    """The Newton steps of polish_reflection (seeds m (M, 3) updated in place while ``active``)."""
    for _ in range(iterations):
        if not active.any():
            break
        idx = np.nonzero(active)[0]
        mm, cc, pp = m[idx], cop[idx], point[idx]
        d_cop, d_point = mm - cc, mm - pp
        len_cop = np.linalg.norm(d_cop, axis=1)[:, None, None]
        len_point = np.linalg.norm(d_point, axis=1)[:, None, None]
        a, b = _unit(d_cop), _unit(d_point)
        g = _gradient(mm, A, B)
        grad_l = a + b
        with np.errstate(invalid="ignore", divide="ignore"):  # g = 0 (a seed at a centre): NaN, rejected later
            lam = -_dot(grad_l, g) / _dot(g, g)
        hess = (eye - a[:, :, None] * a[:, None, :]) / len_cop + (eye - b[:, :, None] * b[:, None, :]) / len_point
        hess = hess + lam[:, None, None] * hess_f
        kkt = np.zeros((len(idx), 4, 4))
        kkt[:, :3, :3], kkt[:, :3, 3], kkt[:, 3, :3] = hess, g, g
        rhs = np.concatenate([-(grad_l + lam[:, None] * g), -_mirror_value(mm, A, B, C)[:, None]], axis=1)
        with np.errstate(all="ignore"):
            singular = ~(np.abs(np.linalg.det(kkt)) > 1e-300)
            kkt[singular] = np.eye(4)
            step = np.linalg.solve(kkt, rhs[..., None])[..., 0]
            # as the kernel (Warp inverts a singular matrix to zero): no step, the seed stays and the validity
            # rules judge it (a ring point of a concave mirror: the path length is flat along the ring)
            step[singular] = 0.0 * rhs[singular].sum(axis=1, keepdims=True)  # NaN where the residual is not finite
            dm = step[:, :3]  # a diverging polish overflows here; the validity rules reject what it gives
            # at most half the distance to the COP and to P (kernels/reflection.py: polish_reflection)
            reach = 0.5 * np.minimum(len_cop[:, 0, 0], len_point[:, 0, 0])
            length = np.linalg.norm(dm, axis=1)
            dm = np.where((length > reach)[:, None], dm * (reach / length)[:, None], dm)
            m[idx] = mm + dm
            active[idx] = np.linalg.norm(dm, axis=1) > FLOAT64.polish_step * (1 + np.linalg.norm(m[idx], axis=1))
    return m


def _mirror_value(m, A, B, C):
    return m[..., 0] ** 2 + m[..., 1] ** 2 + A * m[..., 2] ** 2 + B * m[..., 2] - C


def segment_blocked(m, target, A, B, z_min, z_max):
    """True where the open segment M -> target meets the clipped mirror again."""
    d = target - m
    q = d[..., 0] ** 2 + d[..., 1] ** 2 + A * d[..., 2] ** 2
    lin = _dot(_gradient(m, A, B), d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(np.abs(q) <= 1e-14 * _dot(d, d), 0.0, -lin / q)
    z = m[..., 2] + t * d[..., 2]
    far_enough = t * np.linalg.norm(d, axis=-1) > _BLOCKING_TOL
    crossing = far_enough & (t < 1 - 1e-12) & (z >= z_min) & (z <= z_max)
    # a crossing merged with M: the segment enters F < 0 at M and ends where F > 0 (see kernels/geometry.py)
    merged = (~far_enough & (t > 0) & (lin < 0) & (lin + q > 0) & (m[..., 2] > z_min + _BLOCKING_TOL)
              & (m[..., 2] < z_max - _BLOCKING_TOL))
    return crossing | merged


def _seeds_on_circle(z, rho2, c1, c2, c3, cop, point, A, B):
    norm = np.sqrt(c1 * c1 + c2 * c2)
    ok = norm > _TINY * (np.abs(c3) + 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        n1, n2, offset = c1 / norm, c2 / norm, -c3 / norm
    chord2 = rho2 - offset * offset
    ok &= chord2 >= -_RIM_SLACK
    half = np.sqrt(np.maximum(chord2, 0.0))
    plus = np.stack([offset * n1 - half * n2, offset * n2 + half * n1, z], axis=-1)
    minus = np.stack([offset * n1 + half * n2, offset * n2 - half * n1, z], axis=-1)
    with np.errstate(invalid="ignore"):
        pick = (reflection_residual(plus, cop, point, A, B) <= reflection_residual(minus, cop, point, A, B))[..., None]
    return np.where(pick, plus, minus), np.where(pick, minus, plus), ok


def _seeds_from_e3(z, A, B, C, d_y, d_z, v, w):
    """Up to 4 seeds (N, 4, 3) at height z (N,) from E3's roots y and x = +-sqrt(rho2 - y^2)."""
    k31, k32, k33 = e3_coefficients(A, B, C, d_y, d_z, v, w)
    qa, qb, qc = _evaluate(k31, z)[0], _evaluate(k32, z)[0], _evaluate(k33, z)[0]
    disc = qb * qb - 4 * qa * qc
    ok = (np.abs(qa) > 1e-14) & (disc >= 0)
    rho2 = C - A * z * z - B * z
    seeds = np.full((len(z), 4, 3), np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        for k, sign in enumerate((-1.0, 1.0)):
            y = (-qb + sign * np.sqrt(disc)) / (2 * qa)
            x2 = rho2 - y * y
            good = ok & (x2 >= -_RIM_SLACK)
            x = np.sqrt(np.maximum(x2, 0.0))
            seeds[good, 2 * k] = np.stack([x, y, z], axis=1)[good]
            seeds[good, 2 * k + 1] = np.stack([-x, y, z], axis=1)[good]
    return seeds


def reflection_jacobians(m, cop, points, A, B):
    """dM/dP, dM/dCOP, dM/d(A, B, C) (each (N, 3, 3)) by the implicit function theorem, as the kernel does."""
    a, b = _unit(m - cop), _unit(m - points)
    len_cop = np.linalg.norm(m - cop, axis=1)[:, None, None]
    len_point = np.linalg.norm(m - points, axis=1)[:, None, None]
    g = _gradient(m, A, B)
    lam = -_dot(a + b, g) / _dot(g, g)
    eye = np.eye(3)
    proj_cop = (eye - a[:, :, None] * a[:, None, :]) / len_cop
    proj_point = (eye - b[:, :, None] * b[:, None, :]) / len_point
    kkt = np.zeros((len(m), 4, 4))
    kkt[:, :3, :3] = proj_cop + proj_point + lam[:, None, None] * np.diag([2.0, 2.0, 2.0 * A])
    kkt[:, :3, 3], kkt[:, 3, :3] = g, g
    # right-hand sides dG/dtheta for theta = P (3), COP (3), A, B, C
    rhs = np.zeros((len(m), 4, 9))
    rhs[:, :3, 0:3] = -proj_point
    rhs[:, :3, 3:6] = -proj_cop
    z = m[:, 2]
    rhs[:, 2, 6], rhs[:, 3, 6] = 2 * lam * z, z * z
    rhs[:, 2, 7], rhs[:, 3, 7] = lam, z
    rhs[:, 3, 8] = -1.0
    with np.errstate(all="ignore"):
        d = -np.linalg.solve(kkt, rhs)[:, :3]
    return d[:, :, 0:3], d[:, :, 3:6], d[:, :, 6:9]


def _check_seeds(seeds, precheck, cop_r, p_r, A, B, C, z_min, z_max):
    """Polish every seed (n, S, 3) (rotated, normalised frame; NaN rows: no seed) and apply the validity rules, as
    the kernel's check_and_insert. ``precheck`` (n, S) rejects clear non-reflections before the polish. Returns
    rows (K,) and polished points m (K, 3) of the polished seeds, their Status codes (K,), and per point the
    largest failure code (n,) (-1 where none failed)."""
    n = len(seeds)
    has_seed = np.all(np.isfinite(seeds), axis=2)
    g0 = _gradient(seeds, A, B)
    with np.errstate(invalid="ignore", divide="ignore"):
        side0 = _dot(g0, _unit(cop_r[:, None] - seeds)) * _dot(g0, _unit(p_r[:, None] - seeds)) / _dot(g0, g0)
        residual0 = reflection_residual(seeds, cop_r[:, None], p_r[:, None], A, B)
        # opposite sides (refraction-like) or a reflected ray pointing away from P: no polish repairs these
        far = np.minimum(np.linalg.norm(cop_r[:, None] - seeds, axis=2),
                         np.linalg.norm(p_r[:, None] - seeds, axis=2)) > _NEAR_DISTANCE
        # ... and where the mirror's radius of curvature, at least |grad F| / (2 max(1, |A|)), exceeds the near
        # distance: the normal errs by the seed's error times the curvature (kernels/forward.py:
        # seed_angles_trusted; F32, the tip of a needle-like hyperboloid)
        far &= np.linalg.norm(g0, axis=2) > 2 * _NEAR_DISTANCE * max(1.0, abs(A))
    refraction_like = has_seed & precheck & far & ((side0 < -_SIDE_TOL) | (residual0 > _SEED_TOL))
    has_seed &= ~refraction_like
    rows, cols = np.nonzero(has_seed)
    z_min, z_max = np.broadcast_to(z_min, (n,))[rows], np.broadcast_to(z_max, (n,))[rows]  # per point (n,)
    m = polish_reflection(seeds[rows, cols].copy(), cop_r[rows], p_r[rows], A, B, C)
    with np.errstate(invalid="ignore", over="ignore"):  # a diverged polish (|M| >= 1e6) fails on_surface
        grad = _gradient(m, A, B)
        on_surface = (np.linalg.norm(m, axis=1) < 1e6) & (
            np.abs(_mirror_value(m, A, B, C)) <= _SURFACE_TOL * np.linalg.norm(grad, axis=1))
        clipped = (m[:, 2] >= z_min - _CLIP_TOL) & (m[:, 2] <= z_max + _CLIP_TOL)
        same_side = _dot(grad, cop_r[rows] - m) * _dot(grad, p_r[rows] - m) > 0
        law = same_side & (reflection_residual(m, cop_r[rows], p_r[rows], A, B)
                           <= reflection_tolerance(m, cop_r[rows], p_r[rows]))
        cam_blocked = segment_blocked(m, cop_r[rows], A, B, z_min, z_max)
        pt_blocked = segment_blocked(m, p_r[rows], A, B, z_min, z_max)
    code = np.select([~on_surface, ~clipped, ~law, cam_blocked, pt_blocked],
                     [Status.NO_REAL_ROOT, Status.OFF_MIRROR, Status.NOT_A_REFLECTION,
                      Status.CAMERA_RAY_BLOCKED, Status.POINT_RAY_BLOCKED], Status.VALID)
    fail = np.full(seeds.shape[:2], -1)
    fail[rows, cols] = np.where(code == Status.VALID, -1, code)
    fail[refraction_like] = Status.NOT_A_REFLECTION
    return rows, m, code, fail.max(axis=1, initial=-1)


def _shortest_distinct(rows, m, cop_r, p_r):
    """The valid points m (K, 3) of points ``rows`` (K,) as (n, MAX_SOLUTIONS, 3): distinct ones only (within the
    duplicate tolerance), shortest path COP -> M -> P first, NaN padding."""
    n = len(cop_r)
    width = max(1, int(np.bincount(rows, minlength=n).max(initial=0)))
    order = np.argsort(rows, kind="stable")
    rows, m = rows[order], m[order]
    slot = np.arange(len(rows)) - np.searchsorted(rows, rows)
    accepted = np.full((n, width, 3), np.nan)
    accepted[rows, slot] = m
    path = np.linalg.norm(accepted - cop_r[:, None], axis=2) + np.linalg.norm(p_r[:, None] - accepted, axis=2)
    order = np.argsort(np.where(np.isfinite(path), path, np.inf), axis=1, kind="stable")
    accepted = np.take_along_axis(accepted, order[..., None], axis=1)
    for j in range(1, width):
        near = np.linalg.norm(accepted[:, :j] - accepted[:, j:j + 1], axis=2) <= _DUPLICATE_TOL
        accepted[near.any(axis=1), j] = np.nan
    keep = np.all(np.isfinite(accepted), axis=2)
    order = np.argsort(~keep, axis=1, kind="stable")
    accepted = np.take_along_axis(accepted, order[..., None], axis=1)[:, :MAX_SOLUTIONS]
    if accepted.shape[1] < MAX_SOLUTIONS:
        accepted = np.pad(accepted, ((0, 0), (0, MAX_SOLUTIONS - accepted.shape[1]), (0, 0)),
                          constant_values=np.nan)
    return accepted


def _real_roots(poly):
    """Real parts (N, 8) of the roots of rows of poly (N, <= 9 coefficients), NaN where a root is not real."""
    roots = polynomial_roots(_normalise(poly))
    with np.errstate(invalid="ignore"):
        real = np.abs(roots.imag) <= _IMAG_TOL * (1 + np.abs(roots.real))
    return np.where(real, roots.real, np.nan)


def _every_root_seeds(roots, lost, plane, cop_r, p_r, A, B, C, z_min, z_max):
    """Seeds (n, 8, 3) (NaN: none) for the rows ``lost`` (n,): at the real part z of each root (n, 8) near a fold
    (a complex pair, or another root within FOLD_WINDOW) on or within the cluster window above the real axis, on
    the mirror's circle and the clip range, the better point of the plane of reflection (``plane``: its
    coefficient polynomials c1, c2, c3) or, where the plane misses the circle, the circle's point nearest it."""
    z, imag = roots.real, roots.imag
    with np.errstate(invalid="ignore", divide="ignore"):
        rho2 = C - A * z * z - B * z
        # only near a fold: a complex pair, or another root within FOLD_WINDOW (core/tables.py)
        gaps = np.abs(z[:, :, None] - z[:, None, :]) + np.abs(imag[:, :, None] - imag[:, None, :])
        gaps[:, np.arange(z.shape[1]), np.arange(z.shape[1])] = np.inf
        near_fold = ((np.abs(imag) > _IMAG_TOL * (1 + np.abs(z)))
                     | (np.where(np.isnan(gaps), np.inf, gaps).min(axis=2) <= FOLD_WINDOW * (1 + np.abs(z))))
        near_axis = (lost[:, None] & near_fold & (imag >= 0) & (imag <= _CLUSTER_WINDOW * (1 + np.abs(z)))
                     & (rho2 >= -_RIM_SLACK) & (z >= z_min[:, None] - _CLIP_MARGIN)
                     & (z <= z_max[:, None] + _CLIP_MARGIN))
        e = [_evaluate(pc, np.where(near_axis, z, 0.0))[0] for pc in plane]
        best, _, ok = _seeds_on_circle(z, rho2, *e, cop_r[:, None], p_r[:, None], A, B)
        norm = np.hypot(e[0], e[1])
        scale = -np.sign(e[2]) * np.sqrt(np.maximum(rho2, 0.0)) / norm
        scale = np.where(e[2] == 0, np.sqrt(np.maximum(rho2, 0.0)) / norm, scale)
        nearest = np.stack([e[0] * scale, e[1] * scale, z], axis=-1)
        missed = ~ok & (norm > _TINY * (np.abs(e[2]) + 1.0))
    return np.where((near_axis & ok)[..., None], best, np.where((near_axis & missed)[..., None], nearest, np.nan))


def _seeds_next_to_surface(cop, point, A, B, C):
    """Seeds (n, 3, 3) (NaN: none): the foot points, to first order, of the point and of the COP where either lies
    within the near distance of the mirror, P also within NEAR_FRACTION of |P - COP| (kernels/forward.py:
    seeds_next_to_surface; F54), and of the midpoint of COP and P where both lie within NEAR_FRACTION of |P - COP|
    of the mirror (beyond the near distance) and the midpoint within NEAR_FRACTION of |grad F| / 2 (F55, F57).
    cop, point (n, 3). Polished without the precheck."""
    seeds = np.full((len(point), 3, 3), np.nan)
    p_reach = np.maximum(_NEAR_DISTANCE, NEAR_FRACTION * np.linalg.norm(point - cop, axis=1))
    along = np.ones(len(point), bool)  # P and the COP both within p_reach of the mirror (beyond the near distance)
    for k, x in enumerate((point, cop, 0.5 * (point + cop))):
        g = _gradient(x, A, B)
        g2 = _dot(g, g)
        value = _mirror_value(x, A, B, C)
        offset, root = np.abs(value), np.sqrt(g2)  # as the kernel compares: |F| against a distance x |grad F|
        with np.errstate(invalid="ignore", divide="ignore"):
            if k < 2:
                along &= (g2 > 0) & (offset <= p_reach * root) & (offset > _NEAR_DISTANCE * root)
                near = (g2 > 0) & (offset <= (p_reach if k == 0 else _NEAR_DISTANCE) * root)
            else:  # the midpoint: within NEAR_FRACTION of |grad F| / 2, the radius of curvature's scale
                near = (g2 > 0) & along & (2 * offset <= NEAR_FRACTION * g2)
            seeds[near, k] = (x - (value / g2)[:, None] * g)[near]
    return seeds


def _has_sharp_vertex(A, B, C):
    """True where a vertex of the quadric has a radius of curvature |2 A z + B| / 2 of at most NEAR_DISTANCE
    max(1, |A|) (kernels/forward.py: has_sharp_vertex; F56, the tip of a needle-like sheet)."""
    bound = 2 * _NEAR_DISTANCE * max(1.0, abs(A))
    if A == 0.0:
        return B != 0.0 and abs(B) <= bound
    disc = B * B + 4 * A * C
    return disc >= 0 and math.sqrt(disc) <= bound  # |2 A z + B| at either vertex


def _normal_incidence_seeds(cop, point, A, B, C):
    """Seeds (n, 6, 3) (NaN: none) of reflections at normal incidence, where COP, M and P lie on one normal line and
    FP vanishes (kernels/forward.py: seeds_at_normal_incidence). cop, point (n, 3) in the rotated frame (COP at
    x = 0): the two crossings of the quadric by the line COP-P (where P != COP), and the foot points of the COP
    (foot_point_quartic), or, for a COP on the axis, the vertices A z^2 + B z - C = 0 in closed form."""
    n = len(cop)
    seeds = np.full((n, 6, 3), np.nan)
    line = point - cop
    qa = line[:, 0] ** 2 + line[:, 1] ** 2 + A * line[:, 2] ** 2
    qb = 2 * (cop[:, 0] * line[:, 0] + cop[:, 1] * line[:, 1] + A * cop[:, 2] * line[:, 2]) + B * line[:, 2]
    disc = qb * qb - 4 * qa * _mirror_value(cop, A, B, C)
    crossing = (np.abs(qa) > _TINY * _dot(line, line)) & (disc >= 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        for k, sign in enumerate((-1.0, 1.0)):
            t = (-qb + sign * np.sqrt(np.maximum(disc, 0.0))) / (2 * qa)
            seeds[crossing, k] = (cop + t[:, None] * line)[crossing]
    on_axis = np.abs(cop[:, 1]) <= _TINY
    if A == 0.0:
        vertices = [C / B] if B != 0.0 else []
    else:
        root_disc = np.sqrt(B * B + 4 * A * C) if B * B + 4 * A * C >= 0 else np.nan
        vertices = [(-B - root_disc) / (2 * A), (-B + root_disc) / (2 * A)] if np.isfinite(root_disc) else []
    for k, z in enumerate(vertices):
        seeds[on_axis, 2 + k] = [0.0, 0.0, z]
    off = np.nonzero(~on_axis)[0]
    if len(off):
        d, d_z = cop[off, 1], cop[off, 2]
        t = _real_roots(foot_point_quartic(A, B, C, d, d_z))[:, :4]
        s, q = 1 + t, 1 + A * t
        usable = (np.abs(s) > _POLISH_STEP) & (np.abs(q) > _POLISH_STEP)  # s = 0: the ring
        with np.errstate(invalid="ignore", divide="ignore"):
            foot = np.stack([np.zeros_like(t), d[:, None] / s, (d_z[:, None] - B / 2 * t) / q], axis=-1)
        seeds[off, 2:] = np.where(usable[..., None], foot, np.nan)
    return seeds


def _ring_reflects(cop, point, A, B, C, z_min, z_max):
    """(n,) True where, with COP = (0, 0, a) (3,) and the points (n, 3) on the axis, a whole ring of the mirror
    reflects P (a concave mirror; kernels/forward.py: ring_reflects): a real root z of ring_quartic inside the
    circle, its normal meeting the axis between a and b, that polishes to a valid reflection off the axis."""
    n = len(point)
    a, b = np.full(n, cop[2]), point[:, 2]
    z = _real_roots(ring_quartic(A, B, C, a, b))[:, :4]
    with np.errstate(invalid="ignore"):
        r2 = C - A * z * z - B * z
        q = (1 - A) * z - B / 2
        candidate = (r2 > _RIM_SLACK) & ((a[:, None] - q) * (q - b[:, None]) > 0)
    seeds = np.stack([np.zeros_like(z), np.sqrt(np.where(candidate, r2, np.nan)), z], axis=-1)
    cops = np.broadcast_to(cop, point.shape)
    rows, m, code, _fail = _check_seeds(seeds, np.zeros(seeds.shape[:2], bool), cops, point, A, B, C, z_min, z_max)
    ring = np.zeros(n, bool)
    ring[rows[(code == Status.VALID) & (np.abs(m[:, 0]) + np.abs(m[:, 1]) > _RIM_SLACK)]] = True
    return ring


def forward_project_numpy(points: ArrayLike, cop: ArrayLike, mirror: Mirror, *, all_solutions: bool = False,
                          jacobians: bool = False) -> ForwardProjection:
    """Same contract as ``quadproj.forward_project`` (CPU, numpy only); returns a ForwardProjection."""
    result = _forward_project_near_axis(points, cop, mirror, all_solutions=all_solutions)
    if jacobians:
        if all_solutions:
            raise ValueError("jacobians=True needs all_solutions=False (derivatives are of the returned point)")
        jac = [np.full((len(result.status), 3, 3), np.nan) for _ in range(3)]
        ok = result.valid
        if ok.any():
            parts = reflection_jacobians(result.mirror_points[ok], np.asarray(cop, float),
                                         np.asarray(points, float)[ok], mirror.A, mirror.B)
            for target, part in zip(jac, parts):
                target[ok] = part
        result.d_m_d_points, result.d_m_d_cop, result.d_m_d_mirror = jac
    return result


def _forward_project_near_axis(points, cop, mirror, *, all_solutions=False):
    """_forward_project_numpy, and for a COP off the axis by at most AXIAL_TOLERANCE (but not on it) both the
    general and the axial equation, their valid images merged, shortest path first (kernels/forward.py:
    reflections_near_axis; issue 12, F21); where neither finds one, and for points within AXIAL_TOLERANCE of the axis
    too, the axial solve's answer."""
    if not isinstance(mirror, Mirror):
        raise ValueError(f"mirror must be a quadproj.Mirror; got {type(mirror).__name__}")
    cop = as_finite_vector3(cop, "cop")
    z_shift, _, size = mirror.working_frame(cop)
    if not (size > 0.0 and 0.0 < math.hypot(cop[0], cop[1]) / size <= AXIAL_TOLERANCE):
        return _forward_project_numpy(points, cop, mirror, all_solutions=all_solutions)
    points = as_points(points)
    general = _forward_project_numpy(points, cop, mirror, all_solutions=True, axial_tolerance=-1.0)
    axial = _forward_project_numpy(points, cop, mirror, all_solutions=True)
    normalised = lambda x: (np.asarray(x, float) - [0.0, 0.0, z_shift]) / size  # the duplicate tolerance's frame
    p_n = normalised(np.where(np.isfinite(points), points, 0.0))
    # a point within the switch of the axis too: the axial solve alone (its ring rule decides)
    on_axis = np.hypot(p_n[:, 0], p_n[:, 1]) <= AXIAL_TOLERANCE
    general.mirror_points[on_axis] = np.nan
    both = np.concatenate([general.mirror_points, axial.mirror_points], axis=1)  # (n, 2K, 3), NaN padded
    rows, slots = np.nonzero(np.all(np.isfinite(both), axis=2))
    accepted = _shortest_distinct(rows, normalised(both[rows, slots]), np.broadcast_to(normalised(cop), p_n.shape),
                                  p_n) * size + [0.0, 0.0, z_shift]
    valid = np.all(np.isfinite(accepted), axis=2)
    status = np.where(valid[:, 0], int(Status.VALID), axial.status).astype(np.int32)
    if all_solutions:
        return ForwardProjection(accepted, valid, status)
    return ForwardProjection(accepted[:, 0], valid[:, 0], status)


def _forward_project_numpy(points, cop, mirror, *, all_solutions=False, axial_tolerance=AXIAL_TOLERANCE):
    """The whole solve with one equation: the axial one where the COP is within ``axial_tolerance`` (sizes) of the
    axis (-1: never), else the general one."""
    if not isinstance(mirror, Mirror):
        raise ValueError(f"mirror must be a quadproj.Mirror; got {type(mirror).__name__}")
    points = as_points(points)
    cop = as_finite_vector3(cop, "cop")
    n = len(points)
    if n == 0:
        shape = (0, MAX_SOLUTIONS) if all_solutions else (0,)
        return ForwardProjection(np.zeros(shape + (3,)), np.zeros(shape, bool), np.zeros(0, np.int32))
    z_shift, mirror, size = mirror.working_frame(cop)  # work at the mirror's centre, in its size (the kernels' frame)
    if size == 0.0:
        raise ValueError(f"cop must not lie on the mirror surface (it is the cone's apex); got {cop.tolist()}")
    points = points - [0.0, 0.0, z_shift]
    cop = cop - [0.0, 0.0, z_shift]
    A, B, C = mirror.A, mirror.B / size, mirror.C / size ** 2
    z_min, z_max = mirror.z_min / size, mirror.z_max / size
    status = np.full(n, int(Status.NO_REAL_ROOT), dtype=np.int32)
    finite = np.all(np.isfinite(points), axis=1)
    status[~finite] = Status.INVALID_POINT
    p = np.where(finite[:, None], points, 0.0) / size
    c = cop / size

    # rotate about z: COP to x = 0 (or, for a camera on the axis, each point to x = 0)
    d_y = np.hypot(c[0], c[1])
    axial = d_y <= axial_tolerance
    degenerate = np.zeros(n, bool)
    if axial:
        r_point = np.hypot(p[:, 0], p[:, 1])
        # camera and point on the axis: no rotation, only the normal-incidence seeds (the vertices), unless a whole
        # ring of the mirror reflects the point (concave mirrors): then there is no single answer
        both_on_axis = finite & (r_point <= AXIAL_TOLERANCE)
        if both_on_axis.any():
            degenerate[both_on_axis] = _ring_reflects(c, p[both_on_axis], A, B, C, z_min, z_max)
        status[degenerate] = Status.DEGENERATE
        turn = ~both_on_axis & (r_point > 0)
        safe = np.where(turn, r_point, 1.0)
        cos_a, sin_a = np.where(turn, p[:, 1] / safe, 1.0), np.where(turn, p[:, 0] / safe, 0.0)
    else:
        both_on_axis = np.zeros(n, bool)
        cos_a, sin_a = np.full(n, c[1] / d_y), np.full(n, c[0] / d_y)
    rotate = lambda q: np.stack([q[..., 0] * cos_a - q[..., 1] * sin_a, q[..., 0] * sin_a + q[..., 1] * cos_a,
                                 q[..., 2]], axis=-1)
    # a cylinder: each point solved at its reflection's height, its clip bounds moved with it (kernels/forward.py:
    # reflections_of_point, F36, F45); z_min, z_max are per point from here on
    height = np.zeros(n)
    if A == 0.0 and B == 0.0:
        to_cop, to_p = np.abs(np.hypot(c[0], c[1]) - math.sqrt(C)), np.abs(np.hypot(p[:, 0], p[:, 1]) - math.sqrt(C))
        with np.errstate(invalid="ignore", divide="ignore"):
            height = np.where(to_cop + to_p > 0, c[2] + (p[:, 2] - c[2]) * (to_cop / (to_cop + to_p)), p[:, 2])
        height[both_on_axis | (height < z_min) | (height > z_max)] = 0.0  # outside the clip range: no estimate
    z_min, z_max = z_min - height, z_max - height
    p_r = rotate(p - height[:, None] * [0.0, 0.0, 1.0])
    cop_r = rotate(np.broadcast_to(c, p.shape) - height[:, None] * [0.0, 0.0, 1.0])
    u, v, w = p_r[:, 0], p_r[:, 1], p_r[:, 2]
    d_y_poly = np.zeros(n) if axial else cop_r[:, 1]
    d_z = cop_r[:, 2]
    in_plane = np.zeros(n, bool) if axial else np.abs(u) <= PLANE_TOLERANCE
    u_poly = np.where(in_plane | axial, 0.0, u)

    fp, c1 = forward_polynomial(A, B, C, d_y_poly, d_z, u_poly, v, w)
    poly = _normalise(fp)
    for _ in range(2):
        poly = deflate_linear(poly, c1[:, 1], c1[:, 0])
    reduced = in_plane | axial
    if reduced.any():
        extra = deflate_linear(deflate_linear(poly, c1[:, 1], c1[:, 0]), c1[:, 1], c1[:, 0])
        poly = np.where(reduced[:, None], np.pad(extra, ((0, 0), (0, 2))), poly)
    if mirror.is_cone:
        apex = mirror.apex_z / size
        for _ in range(4):
            poly = deflate_linear(poly, np.ones(n), np.full(n, -apex))
    poly = _normalise(poly)
    # terms are compared over |z| <= the scene's extent (F37: the z^7 term of a COP 1.5e3 sizes away, 4e-13 x the
    # largest coefficient, still held two roots 27 sizes out apart; kernels/forward.py: relevant_reach)
    reach = np.minimum(1.0 + np.maximum(np.linalg.norm(cop_r, axis=1), np.linalg.norm(p_r, axis=1)), _FARTHEST_ROOT)
    roots = polynomial_roots(poly, reach)

    # real roots -> polished z -> one seed each
    z = roots.real
    real = np.abs(roots.imag) <= _IMAG_TOL * (1 + np.abs(z))
    real &= ~both_on_axis[:, None]  # those rows have only the normal-incidence seeds
    # three or more roots within 1e-2 (a cluster): none is accurate, and none is refined (kernels/forward.py)
    close = (np.abs(roots.real[:, :, None] - roots.real[:, None, :]) + np.abs(roots.imag[:, None, :])
             <= _CLUSTER_WINDOW * (1 + np.abs(roots.real[:, :, None])))
    close &= ~np.eye(MAX_SOLUTIONS, dtype=bool)
    in_cluster = close.sum(axis=2) >= 2
    for _ in range(2):
        value, slope = _evaluate(poly, z)
        with np.errstate(divide="ignore", invalid="ignore"):
            z_new = z - value / slope
        better = np.abs(_evaluate(poly, z_new)[0]) < np.abs(value)
        z = np.where(better & np.isfinite(z_new) & ~in_cluster, z_new, z)
    rho2 = C - A * z * z - B * z
    real &= rho2 >= -_RIM_SLACK
    off_rim = real & ((z < z_min[:, None] - _CLIP_MARGIN) | (z > z_max[:, None] + _CLIP_MARGIN))
    real &= ~off_rim
    pc1, pc2, pc3 = plane_coefficients(A, B, d_y_poly, d_z, u_poly, v, w)
    e = [_evaluate(pc, z)[0] for pc in (pc1, pc2, pc3)]
    best, other, seed_ok = _seeds_on_circle(z, rho2, *e, cop_r[:, None], p_r[:, None], A, B)
    complex_pair = roots.imag != 0
    # both seeds are polished for a root with a neighbour (a near ring) or near the COP or P (kernels/forward.py)
    distance = lambda seed, x: np.linalg.norm(seed - x[:, None], axis=2)
    with np.errstate(invalid="ignore"):
        near = np.minimum(np.minimum(distance(best, p_r), distance(other, p_r)),
                          np.minimum(distance(best, cop_r), distance(other, cop_r))) <= _NEAR_DISTANCE
    with np.errstate(divide="ignore", invalid="ignore"):
        near_pair = (c1[:, 1:2] != 0) & (np.abs(z + c1[:, 0:1] / c1[:, 1:2]) <= _PAIR_WINDOW)
    groups = [np.where((real & seed_ok)[..., None], best, np.nan),
              np.where((real & seed_ok & (complex_pair | near | close.any(axis=2)))[..., None], other, np.nan)]
    fallback = real & (~seed_ok | near_pair)
    if fallback.any():
        rows, cols = np.nonzero(fallback)
        e3 = np.full((n, MAX_SOLUTIONS * 4, 3), np.nan)
        sub = _seeds_from_e3(z[rows, cols], A, B, C, d_y_poly[rows], d_z[rows], v[rows], w[rows])
        for j in range(4):
            e3[rows, cols * 4 + j] = sub[:, j]
        groups.append(e3)
    pair = in_plane & (c1[:, 1] != 0)
    if pair.any():
        rows = np.nonzero(pair)[0]
        extra = np.full((n, 4, 3), np.nan)
        extra[rows] = _seeds_from_e3(-c1[rows, 0] / c1[rows, 1], A, B, C, d_y_poly[rows], d_z[rows], v[rows],
                                      w[rows])
        groups.append(extra)
    next_to_surface = _seeds_next_to_surface(cop_r, p_r, A, B, C)  # no precheck (kernels/forward.py)
    groups.append(next_to_surface)
    # a cluster: start the polish all around the circle (no precheck),
    # led by its first member that is seeded (one beyond a vertex or off the rim is not; kernels/forward.py)
    first_of_cluster = ~np.any(np.tril(np.ones((MAX_SOLUTIONS, MAX_SOLUTIONS), bool), -1) & close & real[:, None, :],
                               axis=2)
    cluster = real & in_cluster & first_of_cluster
    if cluster.any():
        rows, cols = np.nonzero(cluster)
        angles = 2 * np.pi * np.arange(_CLUSTER_SEEDS) / _CLUSTER_SEEDS
        radius = np.sqrt(np.maximum(rho2[rows, cols], 0.0))[:, None]
        ring = np.full((n, MAX_SOLUTIONS * _CLUSTER_SEEDS, 3), np.nan)
        ring_seeds = np.stack([radius * np.cos(angles), radius * np.sin(angles),
                               np.broadcast_to(z[rows, cols][:, None], radius.shape[:1] + angles.shape)], axis=-1)
        for j in range(_CLUSTER_SEEDS):
            ring[rows, cols * _CLUSTER_SEEDS + j] = ring_seeds[:, j]
        groups.append(ring)
    precheck = np.concatenate([np.full(g.shape[:2], not ((cluster.any() and g is groups[-1]) or g is next_to_surface))
                               for g in groups], axis=1)
    seeds = np.concatenate(groups, axis=1)  # (n, S, 3)
    used = np.any(np.isfinite(seeds[..., 0]), axis=0)  # drop seed slots no point uses
    seeds, precheck = seeds[:, used], precheck[:, used]
    seeds[~finite | both_on_axis] = np.nan

    # polish every seed, then the validity rules
    rows, m, code, fail = _check_seeds(seeds, precheck, cop_r, p_r, A, B, C, z_min, z_max)
    fail = np.maximum(fail, np.where(off_rim.any(axis=1), int(Status.OFF_MIRROR), -1))

    # no root led to a reflection: seeds at the real roots and the real parts of the complex roots near the real
    # axis, no precheck (kernels/forward.py: seeds_from_every_root; F39, near a fold the
    # coefficients' rounding moves the roots or splits two real ones into a complex pair)
    found = np.zeros(n, bool)
    found[rows[code == Status.VALID]] = True
    lost = finite & ~both_on_axis & ~found
    if lost.any():
        rows_c, m_c, code_c, fail_c = _check_seeds(
            _every_root_seeds(roots, lost, (pc1, pc2, pc3), cop_r, p_r, A, B, C, z_min, z_max),
            np.zeros((n, MAX_SOLUTIONS), bool), cop_r, p_r, A, B, C, z_min, z_max)
        fail = np.maximum(fail, fail_c)
        rows, m, code = np.concatenate([rows, rows_c]), np.concatenate([m, m_c]), np.concatenate([code, code_c])

    # COP and P in one meridian plane with no reflection yet, or with one at normal incidence (its line's other
    # crossing may be one too, F43): they may lie on one normal line (kernels/forward.py: found_at_normal_incidence)
    found = np.zeros(n, bool)
    valid_rows, valid_m = rows[code == Status.VALID], m[code == Status.VALID]
    found[valid_rows] = True
    to_cop, to_point = cop_r[valid_rows] - valid_m, p_r[valid_rows] - valid_m
    across = np.linalg.norm(np.cross(to_cop, to_point), axis=1)
    normal_found = np.zeros(n, bool)
    normal_found[valid_rows[across <= _NORMAL_INCIDENCE_SINE * np.linalg.norm(to_cop, axis=1)
                            * np.linalg.norm(to_point, axis=1)]] = True
    sharp = axial and _has_sharp_vertex(A, B, C)  # F56: the vertex seeds a needle tip's reflection
    need = np.nonzero(finite & ~degenerate & (~found | normal_found | sharp) & (in_plane | axial))[0]
    if len(need):
        normal = _normal_incidence_seeds(cop_r[need], p_r[need], A, B, C)
        rows_n, m_n, code_n, fail_n = _check_seeds(normal, np.zeros(normal.shape[:2], bool), cop_r[need], p_r[need],
                                                   A, B, C, z_min[need], z_max[need])
        fail[need] = np.maximum(fail[need], fail_n)
        rows, m, code = np.concatenate([rows, need[rows_n]]), np.concatenate([m, m_n]), np.concatenate([code, code_n])
    status = np.where(status == Status.NO_REAL_ROOT, np.maximum(status, fail), status)

    accepted = _shortest_distinct(rows[code == Status.VALID], m[code == Status.VALID], cop_r, p_r)
    valid = np.all(np.isfinite(accepted), axis=2)
    status[valid[:, 0]] = Status.VALID
    status = np.where(status < 0, int(Status.NO_REAL_ROOT), status).astype(np.int32)
    unrotated = np.stack([accepted[..., 0] * cos_a[:, None] + accepted[..., 1] * sin_a[:, None],
                          -accepted[..., 0] * sin_a[:, None] + accepted[..., 1] * cos_a[:, None],
                          accepted[..., 2] + height[:, None]], axis=-1) * size + [0.0, 0.0, z_shift]
    if all_solutions:
        return ForwardProjection(unrotated, valid, status)
    return ForwardProjection(unrotated[:, 0], valid[:, 0], status)
