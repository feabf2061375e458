"""Property-based fuzzing of forward_project (issue 12): random mirrors of every family, COPs and points
(tests/fuzz_strategies.py), checked independently of the solvers.

Properties: (a) every valid row obeys every rule of docs/conventions.md (the checker re-derives them), NaN rows
and status codes match valid; (b) backward-traced ground truth is recovered; (c) the options (fast path, solver,
float32, all_solutions, split schedule) agree; (d) scaling, rotating about the axis and shifting along it
commute with the projection; (e) the float64 numpy baseline agrees with the kernel.

Profiles: ``quick`` (default, CI: derandomized, 100 examples a test, the whole file in ~15 s on the 2-core CI
machine) and ``long`` (``QUADPROJ_FUZZ=long``, ``QUADPROJ_FUZZ_EXAMPLES`` a test, default 1500: a random seed,
printed with each failure as a reproduce_failure blob). With
``QUADPROJ_FUZZ_SURVEY=path`` failures are logged there as JSON lines instead of raised, so that a long run
counts them all; ``QUADPROJ_FUZZ_STATS=path`` writes the counts (examples, rows, wrong-valid rows, recovered).

Regions known to fail are excluded by ``known_finding`` below, each with its regression test (xfail, strict)
in tests/test_fuzz_findings.py; nothing excludes a whole family.
"""
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import quadproj
from quadproj import Status
from quadproj.reference.baseline import forward_project_numpy

from . import fuzz_strategies as fz
from .fuzz_strategies import Frame, agreement_tolerance, check_rows, fail, make_points, scenes, traced_pairs

_COMMON = dict(deadline=None, print_blob=True, database=None,
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                      HealthCheck.data_too_large])
settings.register_profile("quadproj-fuzz-quick", max_examples=100, derandomize=True, **_COMMON)
settings.register_profile("quadproj-fuzz-long", max_examples=int(os.environ.get("QUADPROJ_FUZZ_EXAMPLES", 1500)),
                          derandomize=False, **_COMMON)
MODE = "long" if os.environ.get("QUADPROJ_FUZZ") == "long" else "quick"
FUZZ = settings(settings.get_profile(f"quadproj-fuzz-{MODE}"))
PER_KIND = fz.POINT_COUNT[MODE]
TRACED = {"quick": 120, "long": 400}[MODE]


@pytest.fixture(scope="module", autouse=True)
def _write_stats():
    yield
    fz.dump_stats()


# ---------------------------------------------------------------------------------------------------------------
# known findings: the regions excluded from the properties, each with an xfail regression test in
# tests/test_fuzz_findings.py. Keep them as narrow as the reproducers allow.
def known_finding(scene, frame, points, mirror_points, valid, what):
    """Rows in a known failing region (fuzz_strategies.known_rows); ``what`` names the property."""
    known = fz.known_rows(scene, frame, points, mirror_points, valid)
    fz.count(f"known_{what}", rows=int(known.sum()))
    return known


def _known_either(scene, frame, points, a, b, what):
    """Rows where a valid answer of ``a`` or of ``b`` lies in a known failing region."""
    return (known_finding(scene, frame, points, a.mirror_points, a.valid, what)
            | known_finding(scene, frame, points, b.mirror_points, b.valid, what))


def _near_cone_apex(frame, mirror_points, valid):
    """Rows whose valid M (N, 3) lies within 1e-3 sizes of a cone's apex (none for other mirrors)."""
    if not frame.mirror.is_cone or frame.working is None:
        return np.zeros(len(valid), bool)
    with np.errstate(invalid="ignore"):
        distance = np.linalg.norm(frame.to_frame(mirror_points) - [0, 0, frame.working.apex_z], axis=1)
    return valid & (distance <= 1e-3)


# ---------------------------------------------------------------------------------------------------------------
def _project(points, scene, **options):
    return quadproj.forward_project(points, scene.cop(), scene.mirror(), device="cpu", **options)


def _basic_contract(test, scene, points, result, all_solutions):
    """NaN rows exactly where invalid, status 0 exactly where valid, non-finite points invalid."""
    valid = result.valid if all_solutions else result.valid[:, None]
    m = result.mirror_points if all_solutions else result.mirror_points[:, None]
    finite_rows = np.all(np.isfinite(m), axis=2)
    nan_rows = np.all(np.isnan(m), axis=2)
    bad = np.flatnonzero(np.any(valid != finite_rows, axis=1) | np.any(~valid & ~nan_rows, axis=1))
    if len(bad):
        fail(test, "nan_rows", scene, "mirror_points rows are not NaN exactly where invalid", bad, points)
    any_valid = valid.any(axis=1)
    bad = np.flatnonzero(any_valid != (result.status == Status.VALID))
    if len(bad):
        fail(test, "status", scene, f"status 0 not exactly where valid: {result.status[bad[:5]]}", bad, points)
    nonfinite = ~np.all(np.isfinite(points), axis=1)
    bad = np.flatnonzero(nonfinite & ((result.status != Status.INVALID_POINT) | any_valid))
    if len(bad):
        fail(test, "invalid_point", scene, "a non-finite point is not INVALID_POINT", bad, points)
    if all_solutions:  # valid slots first, shortest path first
        order = np.flatnonzero(np.any(valid[:, 1:] & ~valid[:, :-1], axis=1))
        if len(order):
            fail(test, "slots", scene, "a valid slot after an empty one", order, points)
        with np.errstate(invalid="ignore"):
            path = (np.linalg.norm(m - scene.cop(), axis=2) + np.linalg.norm(points[:, None] - m, axis=2))
            longer = np.where(valid[:, 1:], np.diff(path, axis=1) < -agreement_tolerance(
                Frame(scene.mirror(), scene.cop()), points)[:, None], False)
        order = np.flatnonzero(np.any(longer, axis=1))
        if len(order):
            fail(test, "slots_order", scene, "all_solutions not shortest path first", order, points)


def _wrong_valid(test, scene, frame, points, result, all_solutions, label="", cop=None):
    """Every valid row through the independent check (COP: the scene's unless given); returns the Check."""
    cop = scene.cop() if cop is None else cop
    m = result.mirror_points.reshape(-1, 3)
    valid = result.valid.reshape(-1)
    p = np.repeat(points, m.shape[0] // max(len(points), 1), axis=0)
    checked = check_rows(frame, m[valid], p[valid], cop)
    failures = checked.failures()
    index = np.flatnonzero(valid)
    fz.count(test, rows_checked=int(valid.sum()), wrong_valid=int((~checked.ok).sum()))
    for rule, rows in failures.items():
        extra = ""
        if rule == "reflection":
            extra = f" residual {checked.details['residual'][rows[:3]]} > tol {checked.details['tol'][rows[:3]]}"
        if rule == "surface":
            extra = f" F {checked.details['f'][rows[:3]]}, |grad| {checked.details['grad'][rows[:3]]}"
        rows_p = index[rows] // (m.shape[0] // max(len(points), 1))
        fail(test, f"wrong_valid_{rule}", scene, f"{len(rows)} valid rows break '{rule}'{label}:{extra} "
             f"M={m[index[rows[:3]]].tolist()}", rows_p, points)
    return checked


# (a) -----------------------------------------------------------------------------------------------------------
@FUZZ
@given(scene=scenes(), spec=fz.point_specs(), fast_path=st.sampled_from([None, False]),
       solver=st.sampled_from(["aberth", "qr"]), all_solutions=st.booleans())
def test_valid_rows_are_reflections(scene, spec, fast_path, solver, all_solutions):
    test = "a_valid_rows"
    mirror, frame = scene.mirror(), Frame(scene.mirror(), scene.cop())  # a scale-free cone's size: the COP's distance
    if frame.allow_B > frame.centring_bound + 1e-300 or frame.allow_C > frame.centring_bound + 1e-300:
        fail(test, "centring", scene, f"Mirror.centred rounds beyond float64: {frame.allow_B}, {frame.allow_C} > "
             f"{frame.centring_bound}")
    points = make_points(scene, spec, PER_KIND)
    result = _project(points, scene, fast_path=fast_path, solver=solver, all_solutions=all_solutions)
    fz.count(test, examples=1, rows=len(points), configurations=1)
    _basic_contract(test, scene, points, result, all_solutions)
    _wrong_valid(test, scene, frame, points, result, all_solutions)


# (b) -----------------------------------------------------------------------------------------------------------
TRACE_KINDS = {
    "near": dict(distance=(0.02, 0.5)),
    "mid": dict(distance=(0.5, 5.0)),
    "far": dict(distance=(1e3, 1e5)),
    "grazing": dict(min_incidence_deg=80.0, max_incidence_deg=89.5),
    "normal": dict(max_incidence_deg=5.0),
}


@FUZZ
@given(scene=scenes(), trace=st.sampled_from(sorted(TRACE_KINDS)), in_plane=st.booleans(),
       seed=st.integers(0, 2 ** 31 - 1), fast_path=st.sampled_from([None, False]),
       solver=st.sampled_from(["aberth", "qr"]), all_solutions=st.booleans())
def test_ground_truth_is_recovered(scene, trace, in_plane, seed, fast_path, solver, all_solutions):
    test = "b_ground_truth"
    mirror, frame = scene.mirror(), Frame(scene.mirror(), scene.cop())  # a scale-free cone's size: the COP's distance
    options = dict(TRACE_KINDS[trace])
    if in_plane:
        c = scene.cop_canonical
        phi = math.atan2(c[1], c[0])
        options["azimuths"] = [phi, phi + math.pi]
    points, truth = traced_pairs(scene, TRACED, seed, **options)
    if len(points) == 0:
        return
    result = _project(points, scene, fast_path=fast_path, solver=solver, all_solutions=all_solutions)
    _basic_contract(test, scene, points, result, all_solutions)
    _wrong_valid(test, scene, frame, points, result, all_solutions)
    counted = ~known_finding(scene, frame, points, truth, np.ones(len(points), bool), "ground_truth")
    # a traced pair the independent checker itself rejects is not decidable in float64: a solver that returned it
    # would fail (a) (long fuzz, eighth session: a cone's COP beside its apex, M 1e8 of its distances down a
    # generator, the camera ray 1e-8 rad from the surface all along: "blocked" to the checker and the kernels alike)
    confirmed = check_rows(frame, truth, points, scene.cop()).ok
    fz.count(test, truth_unconfirmed=int((~confirmed).sum()))
    counted &= confirmed
    # within 1e-3 sizes of a cone's apex the reflection is ill-conditioned (test_forward_groundtruth)
    counted &= ~_near_cone_apex(frame, truth, np.ones(len(truth), bool))
    tol = agreement_tolerance(frame, truth) + fz.centring_shift(frame, truth, scene.cop())
    m = result.mirror_points if all_solutions else result.mirror_points[:, None]
    valid = result.valid if all_solutions else result.valid[:, None]
    err = np.where(valid, np.linalg.norm(m - truth[:, None], axis=2), np.inf).min(axis=1)
    found = err <= tol
    if not all_solutions:  # another valid M with a path no longer (concave mirrors: the shortest path wins)
        other = ~found & result.valid
        if other.any():
            ok = check_rows(frame, result.mirror_points[other], points[other], scene.cop())
            true_path = check_rows(frame, truth[other], points[other], scene.cop()).path
            found[other] = ok.ok & (ok.path <= true_path + tol[other])
    n = int(counted.sum())
    missed = np.flatnonzero(counted & ~found)
    fz.count(test, examples=1, configurations=1, pairs=n, recovered=n - len(missed))
    if len(missed) > math.floor(1e-4 * n):
        statuses = result.status[missed[:5]]
        fail(test, "not_recovered", scene, f"{len(missed)} of {n} traced pairs not recovered ({trace}, in_plane="
             f"{in_plane}, fast_path={fast_path}, {solver}, all_solutions={all_solutions}): status {statuses}, "
             f"error {err[missed[:3]]}, truth M={truth[missed[:3]].tolist()}", missed, points)


# (c) -----------------------------------------------------------------------------------------------------------
def _same_answers(test, kind, scene, frame, points, a, b, exempt=None, tol=None):
    exempt = np.zeros(len(points), bool) if exempt is None else exempt
    differ = np.flatnonzero((a.valid != b.valid) & ~exempt)
    if len(differ):  # valid in one only: allowed where that answer is borderline (its checker margin)
        valid_one = np.where(a.valid[differ][:, None], a.mirror_points[differ], b.mirror_points[differ])
        margin = check_rows(frame, valid_one, points[differ], scene.cop()).margin
        fz.count(test, borderline_flips=int((margin < fz.BORDERLINE).sum()))
        differ = differ[margin >= fz.BORDERLINE]
    if len(differ):
        fail(test, f"mask_{kind}", scene, f"valid masks differ ({kind}) on {len(differ)} rows: "
             f"{a.valid[differ[:5]]} / {b.valid[differ[:5]]}, status {a.status[differ[:5]]} / "
             f"{b.status[differ[:5]]}", differ, points)
    both = a.valid & b.valid
    tol = agreement_tolerance(frame, a.mirror_points[both]) if tol is None else tol[both]
    err = np.linalg.norm(a.mirror_points[both] - b.mirror_points[both], axis=1)
    far = np.flatnonzero(both)[(err > tol) & ~exempt[both]]
    if len(far):  # two valid images with paths equal to ACCURACY: a tie for the shortest path, either is right
        cop = scene.cop()
        check_a = check_rows(frame, a.mirror_points[far], points[far], cop)
        check_b = check_rows(frame, b.mirror_points[far], points[far], cop)
        tie = check_a.ok & check_b.ok & (np.abs(check_a.path - check_b.path) <= fz.ACCURACY * frame.size)
        fz.count(test, ties=int(tie.sum()))
        far = far[~tie]
    if len(far):
        fail(test, f"points_{kind}", scene, f"mirror points differ ({kind}) by {err[err > tol][:5] / frame.size} "
             f"sizes", far, points)
    return len(differ)


@FUZZ
@given(scene=scenes(), spec=fz.point_specs())
def test_options_agree(scene, spec):
    test = "c_options"
    frame = Frame(scene.mirror(), scene.cop())  # an unclipped cone's size is the COP's distance, as the library's
    points = make_points(scene, spec, PER_KIND)
    fast = _project(points, scene)
    full = _project(points, scene, fast_path=False)
    qr = _project(points, scene, fast_path=False, solver="qr")
    many = _project(points, scene, all_solutions=True)
    fz.count(test, examples=1, rows=len(points), valid_fast=int(fast.valid.sum()))
    # documented: COP and P both on the axis of a convex mirror, the full solve says DEGENERATE (the fast path
    # returns the vertex) -- tests/test_fast_path_adversarial.py
    axial = (full.status == Status.DEGENERATE) & fast.valid
    _same_answers(test, "fast_vs_full", scene, frame, points, fast, full,
                  exempt=axial | _known_either(scene, frame, points, fast, full, "fast_vs_full"))
    _same_answers(test, "aberth_vs_qr", scene, frame, points, full, qr,
                  exempt=_known_either(scene, frame, points, full, qr, "qr"))
    first = quadproj.core.results.ForwardProjection(many.mirror_points[:, 0], many.valid[:, 0], many.status)
    _same_answers(test, "all_solutions_first", scene, frame, points, fast, first)
    # the split schedule (fast-path kernel alone, then the full solve on the rest) gives the fused answers
    wp = quadproj.core.device.warp()
    from quadproj.engine.forward import forward_project_warp

    split = forward_project_warp(wp.array(points, dtype=wp.vec3d, device="cpu"), scene.cop(), scene.mirror(),
                                 schedule="split")
    split = quadproj.core.results.ForwardProjection(split["mirror_points"].numpy(),
                                                    split["valid"].numpy().astype(bool), split["status"].numpy())
    _same_answers(test, "split", scene, frame, points, fast, split)
    # float32: within FLOAT32_ACCURACY sizes where both are valid (masks may differ at float32's tolerances);
    # within 3 degrees of grazing up to FLOAT32_GRAZING (float32 hands answers beyond ~86 degrees to float64)
    f32 = _project(points, scene, precision="float32")
    _basic_contract(test, scene, points, f32, False)
    both = f32.valid & fast.valid
    err = np.linalg.norm(f32.mirror_points[both] - fast.mirror_points[both], axis=1) / frame.size
    grazing = fz.incidence_sine(frame, fast.mirror_points[both], scene.cop()) > math.cos(math.radians(87.0))
    fz.count(test, float32_rows=int(both.sum()), float32_mask_differs=int((f32.valid != fast.valid).sum()),
             float32_over_1e4=int((err > fz.FLOAT32_ACCURACY).sum()))
    # and float32's own rounding of M in the centred frame: a reflection 4.8e3 sizes up an unclipped paraboloid
    # is held to ~6e-4 sizes (long fuzz, eighth session: 5.6e-4..9.1e-4 sizes, 1-5 float32 ulps)
    held = 8 * np.finfo(np.float32).eps * np.linalg.norm(frame.to_frame(fast.mirror_points[both]), axis=1)
    tol = (np.where(grazing, fz.FLOAT32_GRAZING, fz.FLOAT32_ACCURACY) + 4 * frame.rounding(fast.mirror_points[both])
           + held)
    bad = np.flatnonzero(both)[err > tol]
    if len(bad):
        fail(test, "float32", scene, f"float32 differs by {err[err > tol][:5]} sizes", bad, points)


# (d) -----------------------------------------------------------------------------------------------------------
def _compare_transformed(test, kind, scene, frame, points, a, b_back, frame_b_check_a, check_b_back,
                         surface_rounding=0.0):
    """a: the original answers; b_back: the other problem's answers mapped back (or the baseline's). Rows valid
    in one only must be borderline (fuzz_strategies.BORDERLINE: a decision that the rounding of the transformed
    inputs may flip); rows valid in both agree within 4x agreement_tolerance (each answer is within ACCURACY of
    its own problem's, and the inputs differ by their rounding), or are two images with equal paths.
    ``surface_rounding``: how far (sizes) the two problems' quadrics may lie apart where the transformed scene is
    built anew (its coefficients rounded afresh); a point or COP within 10x that of the surface is on either side
    of it by that rounding (long fuzz, eighth session: spheres 4e4..4e5 sizes from the origin, points 1e-7 sizes
    off a surface whose coefficients hold it to 5e-7: NOT_A_REFLECTION in one problem, valid in the other)."""
    exempt = _known_either(scene, frame, points, a, b_back, kind)
    if surface_rounding > 0.0:
        sides = 10 * surface_rounding
        near = fz.surface_distance(frame, points) < sides
        if fz.surface_distance(frame, scene.cop()[None])[0] < sides:
            near[:] = True
        fz.count(test, within_surface_rounding=int(near.sum()))
        exempt |= near
    if kind == "baseline":  # F16: the baseline misses reflections of points next to the mirror (the kernel finds them)
        exempt |= fz.surface_distance(frame, points) < fz.BASELINE_NEAR_POINT
    # the caller's coefficients hold the surface to dist_allow sizes (far offsets): a reflection moves by about
    # dist_allow / |cos| with it, and a decision within that of its boundary may flip
    # (and the two quadrics lie up to surface_rounding apart: a raw quadric 1e5 sizes along its axis, answers
    # 1.2e-6 sizes apart, its coefficients' rounding 1e-5)
    moved = np.zeros(len(points))
    for check, valid in ((frame_b_check_a, a.valid), (check_b_back, b_back.valid)):
        moved[valid] += 10 * (check.details["dist_allow"] + surface_rounding) / np.maximum(
            np.abs(check.details["cos_c"]), 1e-2)
    border = np.zeros(len(points), bool)
    border[a.valid] |= frame_b_check_a.margin < fz.BORDERLINE + moved[a.valid]
    border[b_back.valid] |= check_b_back.margin < fz.BORDERLINE + moved[b_back.valid]
    differ = np.flatnonzero((a.valid != b_back.valid) & ~border & ~exempt)
    fz.count(test, rows=len(points), flips=int((a.valid != b_back.valid).sum()), borderline=int(border.sum()))
    if len(differ):
        fail(test, f"mask_{kind}", scene, f"valid masks differ under {kind} on {len(differ)} rows: status "
             f"{a.status[differ[:5]]} / {b_back.status[differ[:5]]}", differ, points)
    both = a.valid & b_back.valid
    tol = agreement_tolerance(frame, a.mirror_points[both]) * 4 + moved[both] * frame.size
    err = np.linalg.norm(a.mirror_points[both] - b_back.mirror_points[both], axis=1)
    path_a = np.zeros(len(points))
    path_b = np.zeros(len(points))
    path_a[a.valid] = frame_b_check_a.path
    path_b[b_back.valid] = check_b_back.path
    equal_paths = np.abs(path_a[both] - path_b[both]) <= 1e-8 * frame.size
    bad = np.flatnonzero(both)[(err > tol) & ~equal_paths & ~border[both] & ~exempt[both]]
    if len(bad):
        fail(test, f"points_{kind}", scene, f"answers differ under {kind} by "
             f"{np.linalg.norm(a.mirror_points[bad] - b_back.mirror_points[bad], axis=1)[:5] / frame.size} sizes",
             bad, points)


TRANSFORMS = ["scale_pow2", "scale", "quarter_turn", "flip_y", "rotate", "shift"]


@FUZZ
@given(scene=scenes(), spec=fz.point_specs(), transform=st.sampled_from(TRANSFORMS),
       k=st.integers(-30, 30), factor=st.floats(-3.0, 3.0), angle=st.floats(0.0, 2 * math.pi),
       shift=st.floats(-6.0, 6.0))
def test_metamorphic(scene, spec, transform, k, factor, angle, shift):
    test = "d_metamorphic"
    # the call's size (a scale-free cone's, an unclipped paraboloid's from far: set by the COP), as in (a)-(c) and
    # (e) (ninth session: a far cone's quarter turn judged in size 1.0 flagged a point 1.5e-15 call sizes off)
    mirror, frame = scene.mirror(), Frame(scene.mirror(), scene.cop())
    points = make_points(scene, spec, PER_KIND)
    a = _project(points, scene)
    fz.count(test, examples=1)
    cop = scene.cop()
    if transform in ("scale_pow2", "scale") and fz.scale_free(mirror):
        fz.count(test, known_F17=1)  # F17: an unclipped cone's size is 1.0 in any unit: scaling changes it
        return
    if transform in ("scale_pow2", "scale"):
        s = 2.0 ** k if transform == "scale_pow2" else 10.0 ** factor
        other = scene.replace(scale=scene.scale * s, offset=scene.offset * s)  # the mirror built anew at s
        forward = lambda x: np.asarray(x) * s
        back = lambda x: np.asarray(x) / s
        b_points, b_cop = forward(points), cop * s
    elif transform in ("quarter_turn", "flip_y", "rotate"):
        if transform == "quarter_turn":
            R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        elif transform == "flip_y":
            R = np.diag([1.0, -1.0, 1.0])
        else:
            R = np.array([[math.cos(angle), -math.sin(angle), 0.0], [math.sin(angle), math.cos(angle), 0.0],
                          [0.0, 0.0, 1.0]])
        other = scene

        def forward(x):
            with np.errstate(invalid="ignore"):  # NaN rows stay NaN
                return np.asarray(x) @ R.T

        def back(x):
            with np.errstate(invalid="ignore"):
                return np.asarray(x) @ R
        b_points, b_cop = forward(points), R @ cop
    else:  # shift mirror, COP and points along the axis by up to 1e6 sizes
        t = math.copysign(10.0 ** abs(shift), shift) * frame.size
        other = scene.replace(offset=scene.offset + t)
        try:
            moved = Frame(other.mirror(), other.cop())
        except ValueError:
            return
        cop_distance = fz.surface_distance(frame, cop[None])[0]
        if fz.known_scene(other, moved) or moved.allow_C + 5 * moved.allow_B > 1e-3 * cop_distance:
            fz.count(test, shift_skipped=1)  # the moved scene is a known finding (F8: a cylinder far along the
            return  # axis), or its coefficients hold the surface only to about the COP's distance from it
        forward = lambda x: np.asarray(x) + [0.0, 0.0, t]
        back = lambda x: np.asarray(x) - [0.0, 0.0, t]
        b_points, b_cop = forward(points), cop + [0.0, 0.0, t]
    try:
        b_mirror = other.mirror()
        b = quadproj.forward_project(b_points, b_cop, b_mirror, device="cpu")
    except ValueError:
        return  # the transformed COP came within 1e-9 sizes of the surface
    frame_b = Frame(b_mirror, b_cop)
    if transform == "scale_pow2" and abs(k) <= 30:
        # exact: every input scales by a power of two, so the normalised problem is bit for bit the same
        exact = np.flatnonzero((a.valid != b.valid) | (a.status != b.status))
        if len(exact):
            fail(test, "scale_pow2_status", scene, f"scaling by 2^{k} changes status {a.status[exact[:5]]} -> "
                 f"{b.status[exact[:5]]}", exact, points)
        scaled = a.mirror_points[a.valid] * 2.0 ** k
        same = np.array_equal(scaled, b.mirror_points[b.valid], equal_nan=True) or np.all(
            np.abs(scaled - b.mirror_points[b.valid]) <= 1e-300)  # subnormal coordinates do not scale exactly
        if not same and not len(exact):
            err = np.abs(a.mirror_points[a.valid] * 2.0 ** k - b.mirror_points[b.valid]).max() / frame_b.size
            fail(test, "scale_pow2_points", scene, f"scaling by 2^{k} is not exact: {err} sizes")
        return
    b_back = quadproj.core.results.ForwardProjection(back(b.mirror_points), b.valid, b.status)
    # each side's valid answers judged in the other's frame and its own (margins for the borderline rows)
    check_a = check_rows(frame_b, forward(a.mirror_points[a.valid]), b_points[a.valid], b_cop)
    check_b = check_rows(frame_b, b.mirror_points[b.valid], b_points[b.valid], b_cop)
    _wrong_valid(test, other, frame_b, b_points, b, False, label=f" (after {transform})", cop=b_cop)
    _compare_transformed(test, transform, scene, frame, points, a, b_back, check_a, check_b,
                         surface_rounding=0.0 if other is scene else
                         frame.coefficient_rounding + frame_b.coefficient_rounding)


# (e) -----------------------------------------------------------------------------------------------------------
@FUZZ
@given(scene=scenes(), spec=fz.point_specs())
def test_numpy_baseline_agrees(scene, spec):
    test = "e_baseline"
    # the call's size (a scale-free cone's: the COP's distance from its apex), as in (a)-(c): with size 1.0 a point
    # 1e-11 call sizes off a cone 9.4e5 units away measured 1e-5 "sizes", and F16's exemption missed it
    frame = Frame(scene.mirror(), scene.cop())
    if fz.surface_distance(frame, scene.cop()[None])[0] < fz.BASELINE_NEAR_COP:
        fz.count(test, known_F16=1)  # F16: the baseline calls reflections blocked for a COP this close
        return
    points = make_points(scene, spec, PER_KIND // 2)
    kernel = _project(points, scene, fast_path=False)
    numpy_result = forward_project_numpy(points, scene.cop(), scene.mirror())
    fz.count(test, examples=1, rows=len(points))
    check_k = check_rows(frame, kernel.mirror_points[kernel.valid], points[kernel.valid], scene.cop())
    check_n = check_rows(frame, numpy_result.mirror_points[numpy_result.valid], points[numpy_result.valid],
                         scene.cop())
    _compare_transformed(test, "baseline", scene, frame, points, kernel, numpy_result, check_k, check_n)
