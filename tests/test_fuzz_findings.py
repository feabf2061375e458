"""Open findings of the fuzz suite (tests/test_fuzz.py, issue 12), one minimal reproducer each, as strict xfail
regression tests: each asserts the correct behaviour, judged independently (the checker of
tests/fuzz_strategies.py, or a backward-traced ground truth), and fails today. When a fix lands the test
XPASSes, strict turns that into a failure: drop the mark, and narrow the matching region in
fuzz_strategies.known_rows / known_scene (the Fn names match).

F1 normal incidence (fixed)                     F14 oblate band far up the axis, far P (fixed)
F2 COP and P on the axis (fixed)                F15 float32 near grazing (fixed)
F3 P within ~2e-9 sizes of the mirror (fixed)   F16 baseline: COP next to the surface (fixed)
F4 P near a cylinder (fixed)                    F17 unclipped cone in any unit (fixed)
F5 COP near a cylinder (fixed)                  F18 float32 on hyperboloids (fixed)
F6 COP just below a paraboloid's vertex (fixed) F19 flat hyperboloids: grazing (fixed)
F7 prolate ellipsoids (h/a >= 20) (fixed)       F20 COP within 1e-6 sizes of the surface (fixed)
F8 cylinders: COP far along the axis            F21 axial COP inside a concave mirror (fixed)
   (unclipped, one-sided clip: fixed)           F22 COP near a moved sphere (fixed)
F9 baseline: no seeds in a call (fixed)         F23 wide cones: grazing (fixed)
F10 sizes below ~1e-154 (fixed)                 F24 oblate ellipsoids: full solve (fixed)
F11 COP at a cone's apex (fixed)                F25 near ring of images (fixed)
F12 COP on the clipped-away quadric (fixed)      F26 full solve far up the axis (fixed)
F13 reflection points far out (fixed)           F27 COP next to a prolate ellipsoid (fixed)
                                                F28 COP next to a cone: grazing (fixed)
                                                F30 COP next to a cylinder: grazing (fixed)
                                                F31 cone, far COP: the checker's size (fixed)
                                                F32 needle hyperboloid, near-axial COP (fixed)
                                                F33 very flat hyperboloid near grazing (fixed)
                                                F34 COP just inside a concave hyperboloid (fixed)
                                                F35 paraboloid, far COP: full solve (fixed)
                                                F36 unclipped cylinder, far COP (fixed)
                                                F37 paraboloid, far COP, normal inc. (fixed)
                                                F38 COP on a hyperboloid's clip plane (fixed)
                                                F39 far P, COP next to an equator (fixed)
                                                F40 COP 1e-161 off the axis: subnormal (fixed)
                                                F41 QR, a COP 5e3 sizes away (fixed)
                                                F42 cylinder, COP and P far along the axis (fixed)
                                                F43 COP at a sphere's centre (fixed)
                                                F44 needle vertex far up the axis (fixed)
                                                F45 clipped cylinder, far COP (fixed)
                                                F46 COP at a clipped vertex (fixed)
                                                F47 QR: a root cluster beside a huge root (fixed)
                                                F48 near-paraboloid hyperboloid: fast path (fixed)
"""

import decimal
import importlib
import sys
from decimal import Decimal

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import quadproj
from quadproj import Mirror, Status
from quadproj.geometry.rays import first_hit, mirror_normals
from quadproj.reference.baseline import forward_project_numpy

from . import fuzz_strategies as fz
from .fuzz_strategies import ACCURACY, Frame, _unit, check_rows, own_crossing


def assert_reflects(mirror, cop, point, true_m=None, **options):
    """forward_project finds a valid M for ``point`` that passes the independent check (and, given ``true_m``,
    within 1e-9 sizes of it)."""
    result = quadproj.forward_project([point], cop, mirror, device="cpu", **options)
    assert result.valid[0], f"status {Status(result.status[0]).name}"
    frame = Frame(mirror, cop)
    checked = check_rows(frame, result.mirror_points, [point], cop)
    assert checked.ok[0], checked.failures()
    if true_m is not None:
        assert np.linalg.norm(result.mirror_points[0] - true_m) <= 2 * ACCURACY * frame.size


def assert_float32_close(mirror, cop, point):
    """float32 and float64 both valid, within 1e-4 sizes."""
    r64 = quadproj.forward_project([point], cop, mirror, device="cpu")
    r32 = quadproj.forward_project([point], cop, mirror, device="cpu", precision="float32")
    assert r64.valid[0] and r32.valid[0]
    assert np.linalg.norm(r32.mirror_points[0] - r64.mirror_points[0]) <= 1e-4 * Frame(mirror).size


def assert_true_reflection(mirror, cop, point, m):
    """The reproducer's M is a valid reflection by the independent check (so a miss is the solver's)."""
    assert check_rows(Frame(mirror), [m], [point], cop).ok[0]


# F1 ------------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (normal-incidence seeds of the full solve); it was F1:
# exact normal incidence (P on the normal line through the COP, a retro-reflection): the full solve gives
# NO_REAL_ROOT
def test_f1_normal_incidence_full_solve():
    mirror, cop = Mirror.sphere(1.0), np.array([0.3, 0.2, 3.0])
    m = cop / np.linalg.norm(cop)  # the foot of the normal through the COP
    point = m + 0.3 * (cop - m)
    assert_true_reflection(mirror, cop, point, m)
    assert quadproj.forward_project([point], cop, mirror, device="cpu").valid[0]  # the fast path finds it
    assert_reflects(mirror, cop, point, m, fast_path=False)


# fixed 2026-12-16 (normal-incidence seeds of the full solve); it was F1:
# a COP at a sphere's centre sees every point by retro-reflection; NO_REAL_ROOT for all of them
def test_f1_cop_at_the_centre_of_a_sphere():
    mirror, cop, point = Mirror.sphere(1.0), np.zeros(3), np.array([0.5, 0.2, 0.1])
    m = point / np.linalg.norm(point)
    assert_true_reflection(mirror, cop, point, m)
    assert_reflects(mirror, cop, point, m)


# F2 ------------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (normal-incidence seeds of the full solve); it was F2:
# COP and P on the axis of a convex mirror: DEGENERATE (fast path and full solve) though the vertex reflects P
def test_f2_cop_and_point_on_the_axis_of_a_convex_mirror():
    mirror, cop, point, vertex = Mirror.sphere(1.0), [0.0, 0.0, 3.0], [0.0, 0.0, 2.0], np.array([0.0, 0.0, 1.0])
    assert_true_reflection(mirror, cop, point, vertex)
    assert_reflects(mirror, cop, point, vertex)
    assert_reflects(mirror, cop, point, vertex, fast_path=False)


# F3 ------------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 twice over: the law of reflection's tolerance allows the rounding of the two unit directions,
# eps |X| / |X - M| (kernels/geometry.py: reflection_tolerance), and a prolate ellipsoid's size is its half height
# (Mirror.size); it was F3: an ellipsoid seen from inside, P 1.9e-9 sizes inside it: Aberth said NOT_A_REFLECTION
# where QR found a valid reflection (the exact M's residual is 1e-8..1e-7 in rounding)
def test_f3_ellipsoid_from_inside_aberth_misses_what_qr_finds():
    mirror = Mirror.ellipsoid(1.0, 1.3025845986285178, z_min=-1.0990911966453925)
    cop, point = [0.0, 0.0, 1.1199498899719376], [0.24595014928094852, 0.05224124172286262, 1.2607372906150756]
    assert_reflects(mirror, cop, point, solver="qr")
    assert_reflects(mirror, cop, point, solver="aberth")


# F8 ------------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 twice over: foot-point seeds next to the mirror and the polish's capped steps (made for F3), and
# a cylinder clipped on one side is centred at its rim (Mirror.centred); it was F8: a cylinder clipped on one side
# 1e6 up the axis took its size from the clip bound (1e6): NO_REAL_ROOT (62% of traced points)
def test_f8_cylinder_with_a_far_clip_bound():
    mirror = Mirror(0.0, 0.0, 1.0, z_min=1e6)
    assert mirror.centred() == (1e6, Mirror(0.0, 0.0, 1.0, z_min=0.0))  # the kernels' mirror: size 1
    cop = [2.5, 0.4, 1e6 + 0.3]
    point = np.array([4.6307675471547585, 2.8980942752994006, 1000003.114506136])
    m = np.array([0.9462014532240752, 0.32357813572095395, 1000001.0236432494])
    assert_reflects(mirror, cop, point)
    assert np.linalg.norm(quadproj.forward_project([point], cop, mirror).mirror_points[0] - m) <= 1e-9


# F3-F8, F19, F23, F27, F28: traced pairs (``fixed``: the reproducer passes; F19, F23, F28 since 2026-12-16: a
# polish that stalls near grazing incidence is refined on the reflection's miss vector, kernels/reflection.py:
# refine_reflection; F5's since an unclipped cylinder is solved at the COP's height, Mirror.working_frame; the
# fuzz keeps out F23 and F28 still, F19 and F5/F30's CYLINDER_NEAR_COP no longer: eighth session) -------------
def _traced(name, reason, mirror, cop, point, m, options=None, fixed=False):
    marks = () if fixed else pytest.mark.xfail(strict=True, reason=reason)
    return pytest.param(mirror, cop, np.array(point), np.array(m), options or {}, id=name, marks=marks)


TRACED_PAIRS = [
    _traced("f3_point_next_to_the_mirror",
            "F3: a point 1.4e-9 sizes from the mirror: its reflection (next to it) is missed by both solvers "
            "(CAMERA_RAY_BLOCKED); 42% of such traced points",
            Mirror.sphere(1.0), [0.3, 0.2, 3.0],
            [0.3270706161883419, -0.04377955737045071, 0.9439852567222456],
            [0.3270706153442533, -0.04377955709957629, 0.9439852556891428], dict(fast_path=False), fixed=True),
    _traced("f4_point_near_a_cylinder",
            "F4: a point 1.6e-4 sizes from a cylinder: CAMERA_RAY_BLOCKED (0.07-3% of traced points within 0.05 "
            "sizes)",
            Mirror(0.0, 0.0, 1.0, z_min=-1.0, z_max=1.0), [2.5, 0.4, 0.3],
            [0.9955812725128024, 0.09561082119442932, 0.30018092981560535],
            [0.9954186652435745, 0.09561213774778068, 0.30018091065133634], fixed=True),
    _traced("f5_cop_near_a_cylinder",
            "F5: a COP 4.4e-5 sizes outside a cylinder: CAMERA_RAY_BLOCKED (0.1-0.6% of traced points for COPs "
            "within 1e-3 sizes)",
            Mirror(0.0, 0.0, 1.0), [1.0000439963802876, 0.0, -0.4358386763657762],
            [1947.5505934625303, -8998.645076933246, -1.802450849290199],
            [0.9999999793781299, -0.0002030855479905478, -0.43583870721081897], fixed=True),
    # F6 passed since the fourth session (foot-point seeds, capped polish steps); its fuzz exclusion went on
    # 2026-12-16 (sixth session): tests/test_fuzz_scans.py's cop_just_outside_a_paraboloid misses none of 1e5 pairs
    _traced("f6_cop_just_below_a_paraboloid_vertex",
            "F6: a COP 1e-6 below a paraboloid's vertex: NOT_A_REFLECTION for a reflection next to the COP (3% of"
            " traced points)",
            Mirror.paraboloid(0.5, z_max=2.0), [0.0, 0.0, -1e-6],
            [0.13368884331375952, -0.34836272304915655, -0.18639049195980448],
            [7.172418166894196e-07, -1.8689690639348516e-06, 2.003740592776727e-12], fixed=True),
    _traced("f7_prolate_ellipsoid",
            "F7: a prolate ellipsoid (h/a = 50) seen from beyond its tip: NOT_A_REFLECTION, fast path included "
            "(26% of traced points; 49% full solve)",
            Mirror.ellipsoid(1.0, 50.0), [1.5, 0.2, 100.0],
            [0.4488995746760104, -0.7265921842318792, 32.112484490505686],
            [0.41822210478266675, -0.5597566052564547, 35.768799740238904], fixed=True),
    _traced("f8_cylinder_scene_far_along_the_axis",
            "F8: an unclipped cylinder with the scene 1e3 sizes up the axis (never moved): 37% of traced points "
            "valid, 0% at 1e4",
            Mirror(0.0, 0.0, 1.0), [2.5, 0.4, 1000.3],
            [4.087400898829051, 3.1315560789567702, 1000.2804680666821],
            [0.9316895492161743, 0.363255535238435, 1000.2946865477342], fixed=True),
    _traced("f19_flat_hyperboloid_grazing_accuracy",
            "F19: a flat hyperboloid (b/a = 10) seen from its centre: a grazing answer 2.2e-9 sizes from the "
            "traced truth (up to 1e-3 sizes; 1% of traced points)",
            Mirror.hyperboloid(1.0, 10.0), [0.0, 0.0, 0.0],
            [-189.9104444957622, 91.64911543560201, 21.10443104460112],
            [-170.9624940790887, 82.50500069448506, 19.009273926517928], fixed=True),
    _traced("f23_wide_cone_grazing_accuracy",
            "F23: a wide cone (half angle 1.5 rad, A = -199): grazing answers up to 4.2e-7 sizes from the traced "
            "truth (16 of 400 traced points over 1e-9)",
            Mirror.cone(1.4999999999999998, nappe="lower", z_rim=-1.8836084673959108), [0.20027120807835802, 0.0, 0.0],
            [-0.5074173537882195, 119.61508817326197, -8.482140323851265],
            [0.0688240616190151, 22.217480132252025, -1.575556703855771], fixed=True),
    _traced("f28_cop_next_to_a_cone_grazing_along_a_generator",
            "F28: a COP 1.2e-4 sizes from a cone's surface, a ray grazing along a generator (cos 4.6e-6): a valid "
            "answer 4.3e-6 sizes from the traced one (the law of reflection holds to 1e-8 there, the point only to "
            "~1e-8 / cos)",
            Mirror(-1.0, 0.0, 0.0, z_max=0.8203126285661853),
            [-1.2410300266556393, -2.7038515428521372, -2.975035267752313],
            [-0.01776411006297085, -0.03870294462624413, -0.04258042378748328],
            [-0.22423932421162396, -0.4885537253047942, -0.5375574546335286], fixed=True),
    _traced("f27_cop_next_to_a_prolate_ellipsoid",
            "F27: a COP 1e-5 sizes outside a prolate ellipsoid (h/a = 3.7) next to its pole: CAMERA_RAY_BLOCKED, "
            "fast path and full solve (67% of traced points; 22% at 1e-3 sizes, none at 3e-3)",
            Mirror.ellipsoid(1.2256151764169738, 4.5283119593981835), [0.0006000819058663112, 0.0, -4.528356699817691],
            [0.45211366263449204, -0.2126519582458658, -7.606323814383362],
            [0.0006065570028471312, -3.1267533698214246e-06, -4.528311404832627], fixed=True),
    _traced("f30_cop_next_to_a_cylinder_grazing_along_a_generator",
            "F30: a COP 1.3e-6 sizes outside a cylinder, a ray in its plane grazing along the generator (cos 2.8e-7): a "
            "valid answer 5.6e-4 sizes from the traced one (the path length is that flat along the generator; 29% of "
            "such traced pairs over 1e-8)",
            Mirror(0.0, 0.0, 1.0), [1.0000012589254117, 0.0, -3.0], [1.0000001218542345, 0.0, 1.9140175953851273],
            [1.0, 0.0, 1.4803540094189112], fixed=True),  # by refine_reflection (merged after F30 was named)
]


@pytest.mark.parametrize("mirror, cop, point, m, options", TRACED_PAIRS)
def test_traced_pair_is_recovered(mirror, cop, point, m, options):
    """The backward-traced pair (P, M) passes the independent check, and forward_project finds M."""
    assert_true_reflection(mirror, cop, point, m)
    assert_reflects(mirror, cop, point, m, **options)


# F9 ------------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (a reduction with an initial value); it was F9: the numpy baseline raised 'zero-size array to
# reduction operation maximum' when no point of the call had a seed
# (its other two calls, COP and P on the axis and a COP at a sphere's centre, have seeds since F9b was fixed)
@pytest.mark.parametrize("points, cop", [([[np.nan, 0.0, 0.0]], [0.3, 0.2, 3.0])], ids=["nan_point"])
def test_f9_numpy_baseline_without_seeds(points, cop):
    result = forward_project_numpy(points, cop, Mirror.sphere(1.0))
    assert result.status.shape == (1,) and not result.valid[0]
    assert result.status[0] == Status.INVALID_POINT


# F9b -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (the baseline has the kernel's normal-incidence seeds and ring rule; more cases in
# tests/test_baseline_and_threads.py); it was F9b: the numpy baseline had no normal-incidence seeds (the kernel's
# seeds_at_normal_incidence and ring_reflects): COP and P on the axis said DEGENERATE, a COP at a sphere's centre
# NO_REAL_ROOT, where the kernel finds the reflection
@pytest.mark.parametrize("points, cop", [([[0.0, 0.0, 2.0]], [0.0, 0.0, 3.0]),
                                         ([[0.5, 0.2, 0.1]], [0.0, 0.0, 0.0])],
                         ids=["both_on_the_axis", "cop_at_the_centre"])
def test_f9b_numpy_baseline_at_normal_incidence(points, cop):
    result = forward_project_numpy(points, cop, Mirror.sphere(1.0))
    kernel = quadproj.forward_project(points, cop, Mirror.sphere(1.0), device="cpu", fast_path=False)
    assert kernel.valid[0]
    np.testing.assert_array_equal(result.status, kernel.status)
    np.testing.assert_allclose(result.mirror_points, kernel.mirror_points, atol=1e-12)
    assert check_rows(Frame(Mirror.sphere(1.0)), result.mirror_points, points, cop).ok.all()


# F10 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (forward_project refuses sizes outside 1e-150..1e150 with a ValueError); it was F10: a size
# below ~1e-154 (its square underflows) raised ZeroDivisionError in check_cop
@pytest.mark.parametrize("mirror", [Mirror(-0.3, 0.0, 0.0, z_min=1e-320), Mirror(0.0, 1.6e-261, 0.0)],
                         ids=["cone_clipped_at_a_subnormal_height", "paraboloid_of_focal_length_4e-262"])
def test_f10_tiny_sizes(mirror):
    with pytest.raises(ValueError, match="size"):
        quadproj.forward_project([[1.0, 0.0, 1.0]], [0.0, 0.0, 1.0], mirror, device="cpu")


# F11 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (the reflection residual is the angle by which the reflected camera ray misses P, which does
# not vanish at grazing); it was F11: a COP 3.6e-6 sizes from a cone's apex gave a grazing answer, valid, whose
# incidence (7.4e-7) and reflection (3.8e-7) angles differ
def test_f11_cop_at_a_cone_apex_wrong_valid():
    cone = Mirror.cone(0.9115396838580517, nappe="lower")
    mirror = Mirror(cone.A, cone.B, cone.C, -2.0009922877140154, cone.z_max)
    cop, point = [3.6155170866934586e-06, 0.0, 0.0], [4.037686166586401, -3.7492218645011137, -4.2697395380995395]
    result = quadproj.forward_project([point], cop, mirror, device="cpu")
    assert not result.valid[0] or check_rows(Frame(mirror), result.mirror_points, [point], cop).ok[0]


# F12, F21 ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("mirror, cop, point", [
    pytest.param(Mirror.sphere(1.0, z_max=-0.16715929911051353), [0.0, 0.0, 1.0],  # COP at the cut-off pole
                 [-0.6490356735096128, -0.611578938531369, -0.4524627126053315],  # 7e-7 sizes inside the sphere
                 id="F12_cop_on_the_clipped_away_quadric"),  # fixed 2026-12-16 by the F3 changes: QR said CAMERA_RAY_BLOCKED
    pytest.param(Mirror(0.0, 0.16750383753098674, 0.16750383753098674),  # x^2 + y^2 = -0.1675 (z - 1)
                 [2.996765803618564e-08, 0.0, -1.6694168633244328], [0.0, 0.0, -1.6056100243725027],
                 id="F21_axial_cop_inside_a_paraboloid"),  # fixed 2026-12-16: QR said SOLVER_FAILED
])
def test_qr_misses_what_aberth_finds(mirror, cop, point):
    assert_reflects(mirror, cop, point, solver="aberth")
    assert_reflects(mirror, cop, point, solver="qr")


# fixed 2026-12-16 (sixth session): cause: kernels/geometry.py: segment_blocked took the branch meant for a crossing
# merged with M (a grazing segment) for every crossing it did not count, including one at the target's end (t ~ 1):
# with the COP on the quadric (its cut-away part) the camera ray's other crossing is the COP itself, F(COP) = lin + q
# = 0 up to rounding, and its sign blocked about half of the reflections (the numpy baseline had the branch's
# distance condition and found them). Fix: that branch only for a crossing within blocking_tol of M. It was F12's
# remainder: a COP exactly on the cut-away part (a paraboloid's vertex, clipped away; or off the axis) missed ~20%
# of the traced pairs with CAMERA_RAY_BLOCKED (tests/test_fuzz_scans.py: cop_on_the_cut_away_quadric, 34% before)
@pytest.mark.parametrize("cop, point, m", [
    pytest.param([0.0, 0.0, 0.0], [1.4784786875563645, -1.0909625849541584, 5.05846742210791],
                 [0.6245427580713778, -0.4608472124045917, 0.6024338098404867], id="cop_at_the_cut_away_vertex"),
    pytest.param([0.4272394662141687, 0.13216065416390826, 0.2],
                 [-0.5829956008790846, -0.11154777703513075, 9.310709473327826],
                 [-1.329655800683124, -0.5695785020639, 2.0924042183036358], id="cop_on_the_cut_away_side"),
])
def test_f12_cop_exactly_on_the_cut_away_quadric(cop, point, m):
    mirror = Mirror.paraboloid(0.25, z_min=0.5, z_max=3.0)  # x^2 + y^2 = z, its vertex clipped away
    assert abs(cop[0] ** 2 + cop[1] ** 2 - cop[2]) <= 1e-16  # the COP on the quadric, up to rounding
    assert_true_reflection(mirror, cop, point, m)
    for options in ({}, dict(fast_path=False), dict(fast_path=False, solver="qr")):
        assert_reflects(mirror, cop, point, m, **options)
    baseline = forward_project_numpy([point], cop, mirror)
    assert baseline.valid[0] and np.linalg.norm(baseline.mirror_points[0] - m) <= 2 * ACCURACY * Frame(mirror).size


# F13 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (sixth session): cause, the solvers' degree: coefficients below 1e-12 x the largest were dropped
# (z^5..z^7 here, 2e-16..6e-31), though over the scene's extent (|z| ~ 1e5 sizes) their terms are 1e-1..1e-5 of
# the largest: the two close roots at z = -22612 and -22100 moved and the seed polished to a reflection whose camera
# ray the mirror blocks (CAMERA_RAY_BLOCKED from every solver and, since its F35-like Newton steps do not reach
# there either, the numpy baseline, whatever the old comment said); fix: the degree is taken where the terms
# matter, |z| <= 1 + max(|COP|, |P|) (kernels/polynomial.py: relevant_degree; the baseline's polynomial_roots)
def test_f13_far_reflection_point():
    mirror = Mirror(0.0, 6.119998903037714, 611.9999742975592)  # x^2 + y^2 = -6.12 (z - 100), unclipped
    cop = [731716.9202748394, 529663.5435587837, 429107.1720957578]
    point = [-180949.4468228876, -922012.0145747142, -725308.3448598672]
    baseline = forward_project_numpy([point], cop, mirror)
    assert baseline.valid[0] and check_rows(Frame(mirror), baseline.mirror_points, [point], cop).ok[0]
    assert_reflects(mirror, cop, point)


# F14 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (Mirror.centred moves an ellipsoid to its centre, not a vertex, where |B| = 2 a^2/h is no length
# of it); it was F14: a thin band of an oblate ellipsoid (A = 158) 100 up the axis, P 1.1e6 sizes away: NO_REAL_ROOT
# (valid with the same scene at the origin)
def test_f14_oblate_band_far_point():
    mirror = Mirror(158.48931924611142, -31697.863849222285, -1584892.272976076, z_min=100.02412291864763,
                    z_max=100.06099079149313)
    cop = [0.0, -0.698324627225209, 99.66062120451059]
    point = np.array([545665.0783744516, 1206.416293036231, -999530.8094938748])
    m = np.array([0.2691482988766994, -0.8236122941972355, 100.03262620628162])
    assert_true_reflection(mirror, cop, point, m)
    shifted = Mirror(mirror.A, 0.0, mirror.C - mirror.A * 100.0 ** 2 - mirror.B * 100.0, mirror.z_min - 100.0,
                     mirror.z_max - 100.0)
    assert quadproj.forward_project([point - [0, 0, 100.0]], np.subtract(cop, [0, 0, 100.0]), shifted).valid[0]
    assert_reflects(mirror, cop, point)


# F15 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (float32 hands answers within ~86 degrees of grazing to float64); it was F15: float32 at 89
# degrees incidence on a hyperboloid (b/a = 1) was 5.9e-4 sizes from float64
def test_f15_float32_near_grazing():
    mirror = Mirror.hyperboloid(1.2924758823074631, 1.2924758823074631, center_z=-0.6379543883898426, sheet="lower")
    cop = [1.2924758823074631e-10, 0.0, -0.6379543883898426]
    point = [435.09253257444504, -247.94170054087414, -476.1591543193435]
    assert_float32_close(mirror, cop, point)


# F16 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 twice over: the changes made for F3 (kernels and baseline alike), and a clipped band of a
# hyperboloid is centred where its size is smallest (the middle of its clip range); it was F16: the numpy baseline
# with a COP 4e-7 sizes from a hyperboloid called a valid reflection CAMERA_RAY_BLOCKED (the kernel found it)
def test_f16_baseline_with_a_cop_next_to_the_surface():
    mirror = Mirror(-0.046349527186367215, 0.0, -9010.533820372535, z_min=-4714.825906663544,
                    z_max=-1199.93167290558)
    cop = [-706.9713978714233, -613.8783905980033, -4371.307054143012]
    point = [-1736.702028947926, -492.72373145516224, -4227.8753163214205]
    assert_reflects(mirror, cop, point)
    baseline = forward_project_numpy([point], cop, mirror)
    assert baseline.valid[0]


# F17 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (a mirror with no length of its own takes the COP's distance from the apex as its length
# scale: quadproj.engine.parameters.kernel_frame); it was F17: an unclipped cone has no length: its size is 1.0 in
# any unit, so at 1000x the scale 39% of traced points were NOT_A_REFLECTION (81% at 1e6x), and at 1e-3x answers
# were only 5e-8 relative accurate
def test_f17_unclipped_cone_in_other_units():
    mirror = Mirror.cone(0.5, nappe="lower")
    assert mirror.size == 1.0 and mirror.is_scale_free
    cop = [300.0, 200.0, 1500.0]
    point = np.array([1928.34766335105, -1783.7789109289038, -3511.6026305429423])
    m = np.array([744.4382331850303, -565.8756515723123, -1711.6807745607325])
    assert quadproj.forward_project([point / 1e3], np.divide(cop, 1e3), mirror).valid[0]  # in other units
    assert_reflects(mirror, cop, point)
    assert np.linalg.norm(quadproj.forward_project([point], cop, mirror).mirror_points[0] - m) <= 1e-9 * 1e3


# F18 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (float32 hands answers within ~86 degrees of grazing to float64); it was F18: float32 on a flat
# hyperboloid (b/a = 10) from its centre was 1.1e-3 sizes from float64 (up to 0.8 sizes at b/a = 0.8), valid
def test_f18_float32_on_a_flat_hyperboloid():
    mirror, cop = Mirror.hyperboloid(1.0, 10.0), [0.0, 0.0, 0.0]
    point = [33.035807296082574, -45.06562275066573, 5.569437327346143]
    assert_float32_close(mirror, cop, point)


# F20 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (normal-incidence seeds of the full solve); it was F20:
# a COP 3e-8 sizes inside a paraboloid, on its axis: NO_REAL_ROOT, where the same scene 3x or 10x larger is valid
# (2x, 100x: NO_REAL_ROOT)
def test_f20_cop_very_near_the_surface():
    mirror, cop = Mirror.paraboloid(1.0), np.array([0.0, 0.0, 1.1920929e-07])
    point = np.array([-1.4504170934144127, 0.9398107176008175, 1.238266731833165])
    s = 10.0
    larger = quadproj.forward_project([point * s], cop * s, Mirror.paraboloid(s))
    assert larger.valid[0]
    assert_reflects(mirror, cop, point, larger.mirror_points[0] / s)


# F21 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (sixth session): a COP d_y off the axis inside a concave mirror has pairs of images ~sqrt(d_y)
# apart (here 2.7e-9 sizes off the axis, images 4.2e-5 sizes apart, P near the caustic) that are one root of the
# axial equation (taken within 1e-7 sizes of the axis); its seeds polished into one of them. Within that band a COP
# that is not on the axis is now solved by both equations, their valid images merged (kernels/forward.py:
# reflections_near_axis; the numpy baseline alike), so the axial branch keeps the seeds that a COP within rounding
# of a sphere's centre needs (tests/test_reliability.py)
def test_f21_axial_cop_inside_a_paraboloid_finds_both_images():
    mirror, cop = Mirror.paraboloid(0.40817894514043473), [4.452455842877518e-09, 0.0, 0.001]
    point = np.array([-1.0444035693496374, 1.2790254847128746e-16, 0.8681452250219439])
    m = np.array([-0.7825857798984622, 9.583911704108869e-17, 0.3751053981291051])
    other = np.array([-0.7826275002278368, 9.584422667876791e-17, 0.37514539358597915])  # traced by least squares
    assert_true_reflection(mirror, cop, point, m)
    assert_true_reflection(mirror, cop, point, other)
    frame = Frame(mirror)
    for solver in ("aberth", "qr"):
        result = quadproj.forward_project([point], cop, mirror, device="cpu", all_solutions=True, solver=solver)
        found = result.mirror_points[0][result.valid[0]]
        assert check_rows(frame, found, [point] * len(found), cop).ok.all()
        for image in (m, other):
            assert np.min(np.linalg.norm(found - image, axis=1)) <= 2 * ACCURACY * frame.size
        baseline = forward_project_numpy([point], cop, mirror, all_solutions=True)
        found = baseline.mirror_points[0][baseline.valid[0]]
        for image in (m, other):
            assert np.min(np.linalg.norm(found - image, axis=1)) <= 2 * ACCURACY * frame.size
    # the default is the shortest of them
    default = quadproj.forward_project([point], cop, mirror, device="cpu")
    paths = [check_rows(frame, [x], [point], cop).path[0] for x in (default.mirror_points[0], m, other)]
    assert paths[0] <= min(paths[1:]) + 2 * ACCURACY * frame.size


# F22 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 twice over: the changes made for F3, and Mirror.centred moves a sphere to its centre, not its
# nearer vertex; it was F22: a COP 6.3e-6 sizes outside a sphere moved 2.94 down the axis: CAMERA_RAY_BLOCKED, where
# the same scene at the origin was valid
def test_f22_cop_near_a_moved_sphere():
    mirror, offset = Mirror.sphere(1.0, center_z=-2.9364123791651546), np.array([0.0, 0.0, -2.9364123791651546])
    cop = np.array([0.9796465457586088, 0.1862042749952402, -2.8612741081937747])
    point = np.array([1.18633276010414, 0.4749980839229246, -2.841237740165615])
    m = np.array([0.979631993843738, 0.18621367816549306, -2.861275020269458])
    assert_true_reflection(mirror, cop, point, m)
    assert quadproj.forward_project([point - offset], cop - offset, Mirror.sphere(1.0)).valid[0]
    assert_reflects(mirror, cop, point, m)


# F24 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 twice over: the changes made for F3, and Mirror.centred moves an ellipsoid to its centre, not a
# vertex, where |B| = 2 a^2/h is no length of it; it was F24: an oblate ellipsoid (A = 36) moved 2 down the axis: the
# full solve said CAMERA_RAY_BLOCKED (QR: NOT_A_REFLECTION) where the fast path, and the full solve at the origin,
# found the reflection
def test_f24_oblate_ellipsoid_full_solve():
    mirror = Mirror.ellipsoid(1.218844008230277, 0.20249837270259946, center_z=-2.0, z_max=-1.8330612584865096)
    cop, point = [0.0, 3.5781936435435515, -2.0], [-1.152852018097282, 3.6177621170445526, -4.689506060411651]
    at_origin = Mirror.ellipsoid(1.218844008230277, 0.20249837270259946, z_max=0.16693874151349047)
    assert quadproj.forward_project([np.add(point, [0, 0, 2.0])], [0.0, 3.5781936435435515, 0.0], at_origin,
                                    fast_path=False).valid[0]
    assert_reflects(mirror, cop, point)  # the fast path
    assert_reflects(mirror, cop, point, fast_path=False)


# F25 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (a root with a neighbour within cluster_window polishes both of its seeds: the pair may hold images
# on either side of the circle; an unclipped cylinder is also solved at the COP's height, Mirror.working_frame); it
# was F25: a COP 1e-5 off the axis inside a cylinder, P on the axis: Aberth returned the image at x = -1 (path
# 2.0000833) and missed the shorter one at x = +1 (2.0000813) that QR found
def test_f25_near_ring_aberth_misses_the_nearest_image():
    mirror, cop, point = Mirror(0.0, 0.0, 1.0), [1e-5, 0.0, 4.75], [0.0, 0.0, 4.8073719980123855]
    qr = quadproj.forward_project([point], cop, mirror, device="cpu", solver="qr")
    assert qr.valid[0] and qr.mirror_points[0, 0] > 0.99
    assert_reflects(mirror, cop, point, qr.mirror_points[0], solver="aberth")


# F26 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (Mirror.centred moves an ellipsoid to its centre; a prolate one's size is its half height); it
# was F26: an ellipsoid (h/a = 4.5) 2.2e4 sizes up the axis, COP 100 canonical units above it: the full solve says
# CAMERA_RAY_BLOCKED where the fast path, the numpy baseline and the same scene at the origin find the reflection
# (not filtered)
def test_f26_full_solve_far_up_the_axis():
    mirror = Mirror(0.050419880750662456, -2.4619082397784404, -30.05259075800327, z_min=24.412975225644306)
    cop = [4.7996390137928663e-11, 0.0, 24.4384765625]
    point = np.array([4300.444205282844, 7934.124224551913, 7152.387058562812])
    m = np.array([1.2563587069127156e-05, 2.3179247353483764e-05, 24.41514341581087])
    assert_true_reflection(mirror, cop, point, m)
    assert_reflects(mirror, cop, point)  # the fast path
    assert_reflects(mirror, cop, point, fast_path=False)


# Order ---------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (tests/conftest.py pins Hypothesis's pool of local constants empty): test_fuzz.py failed after
# test_fuzz_findings.py and test_reliability.py and passed alone. Hypothesis (>= 6.131) also draws literals found
# in the source of every local module in sys.modules, so the derandomized examples changed with the modules the
# other test files had imported (test_metamorphic drew factor=1.75, a literal of quadproj, only then)
def test_fuzz_examples_do_not_depend_on_imported_modules(tmp_path, monkeypatch):
    def examples():
        seen = []

        @settings(max_examples=300, derandomize=True, database=None, deadline=None)
        @given(st.floats(0.1, 5.0), st.integers(-30, 30))
        def draw(x, k):
            seen.append((x, k))

        draw()
        return seen

    before = examples()
    name = "fuzz_order_constants"  # a local module full of literals in the strategies' ranges
    (tmp_path / f"{name}.py").write_text("VALUES = (" + ", ".join(
        [repr(0.1 + 0.0123 * i) for i in range(300)] + [str(k) for k in range(-30, 31)]) + ")\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        importlib.import_module(name)
        after = examples()
    finally:
        sys.modules.pop(name, None)
    assert after == before


# Grazing far up the axis ---------------------------------------------------------------------------------------
# the checker, not the engine (2026-12-16): a unit sphere 1e6 radii up the axis, scaled by 10^1.75, COP on the axis
# 3 radii above its centre, a reflection 0.35 degrees from grazing. C ~ 3e15 holds the surface to ~1e-4 sizes only
# (docs/reliability.md); the library solves on its centred mirror, 1.2e-4 sizes inside the caller's coefficients'
# exact sphere, and its answer is exact there. The camera ray leaves M almost along the surface and crosses the
# exact sphere 1.04e-2 sizes along: M's own crossing, which the checker took for a block (it excused 1e-2 at most)
def test_grazing_reflection_far_up_the_axis_is_not_blocked():
    scale = 10.0 ** 1.75
    mirror = Mirror.sphere(scale, center_z=1e6 * scale)
    cop = np.array([0.0, 0.0, 1e6 * scale + 3 * scale])
    point = np.array([73.39776100397721, 53.285251857235195, 56234048.62982767])
    result = quadproj.forward_project([point], cop, mirror, device="cpu")
    assert result.valid[0]
    frame = Frame(mirror)
    assert frame.allow_C > 1e-4  # the coefficients' exact sphere is that far from the library's centred one
    m = frame.to_frame(result.mirror_points)
    c, p = frame.to_frame(cop[None])[0], frame.to_frame(point[None])
    # exact on the library's surface: the unit sphere (the centred mirror, normalised)
    _, centred = mirror.centred()
    assert centred.C / frame.size ** 2 == 1.0
    on_library = quadproj.forward_project(p, c, Mirror.sphere(1.0), device="cpu")
    assert np.linalg.norm(on_library.mirror_points - m) <= 2 * ACCURACY
    # the reflection on the coefficients' exact sphere, traced backwards from the COP, lies within the centring
    # shift the suite allows (and is 1.2e-4 sizes from the library's)
    exact = Mirror(1.0, frame.B, frame.C)
    aim = quadproj.forward_project(p, c, exact, device="cpu").mirror_points[0]
    d = (aim - c) / np.linalg.norm(aim - c)
    traced = c + first_hit(c[None], d[None], exact)[:, None] * d
    n = mirror_normals(traced, exact)[0]
    reflected = d - 2 * (d @ n) * n
    assert np.linalg.norm(np.cross(p[0] - traced[0], reflected)) <= 1e-12  # P is on the traced reflected ray
    shift = np.linalg.norm(traced - m)
    assert 1e-5 < shift <= fz.centring_shift(frame, result.mirror_points, cop)[0] / frame.size
    checked = check_rows(frame, result.mirror_points, [point], cop)
    assert checked.ok[0], checked.failures()
    assert own_crossing(frame, m, _unit(c - m))[0] > 1e-2  # the crossing the checker now steps past


def test_checker_still_sees_a_blocked_camera_ray_far_up_the_axis():
    """The same scene: a point on the far side of the sphere (hidden from the COP by the sphere itself) with P
    placed on its reflected ray, so that only the camera ray's first hit is wrong, is still caught."""
    scale = 10.0 ** 1.75
    mirror = Mirror.sphere(scale, center_z=1e6 * scale)
    cop = np.array([0.0, 0.0, 1e6 * scale + 3 * scale])
    frame = Frame(mirror)
    for z in (0.0, 0.25, 0.3):  # the silhouette seen from the COP is at z = 1/3
        m = np.array([np.sqrt(1 - z * z), 0.0, z])
        c = frame.to_frame(cop[None])[0]
        d = (m - c) / np.linalg.norm(m - c)
        p = m + 0.5 * (d - 2 * (d @ m) * m)  # the unit sphere's normal at m is m
        checked = check_rows(frame, frame.to_caller(m[None]), frame.to_caller(p[None]), cop)
        assert checked.reflection[0] and checked.same_side[0]
        assert not checked.camera_ray[0], z


# F31 -----------------------------------------------------------------------------------------------------------
# the checker, not the engine (2026-12-16): an unclipped cone seen from 1e3 away has the COP's distance as its size
# (F17); test_options_agree held Aberth and QR to 2e-9 of size 1.0 there and failed on 1.3e-8 units
def test_f31_unclipped_cone_far_cop_aberth_and_qr_agree_within_the_call_size():
    mirror = Mirror(-2.42551882081476, 0.0, 0.0, z_min=0.0)
    cop = [0.0, 707.1067811865474, 707.1067811865474]
    point = [-2.496701138675366, -3.4573512216204234, 2.7382667339959603]
    results = [quadproj.forward_project([point], cop, mirror, device="cpu", fast_path=False, solver=solver)
               for solver in ("aberth", "qr")]
    frame = Frame(mirror, cop)
    assert frame.size == pytest.approx(1e3)
    for result in results:
        assert check_rows(frame, result.mirror_points, [point], cop).ok[0]
    assert np.linalg.norm(results[0].mirror_points - results[1].mirror_points) <= 2 * ACCURACY * frame.size


# F32 -----------------------------------------------------------------------------------------------------------
# fixed 2026-12-16 (sixth session): the reflection lies 1.5e-4 sizes from the tip of a needle-like hyperboloid
# (b/a = 0.03), whose radius of curvature there is ~3e-4 sizes; its root (one of a close pair) is known to ~5e-6 only,
# which turns the seed's normal by ~1e-2 rad, so the seed's residual (0.0125 unrotated, 0.0067 rotated by 1 rad: the
# rounding of the rotation) fell on either side of the pre-polish check's SEED_TOL (1e-2): NOT_A_REFLECTION or valid.
# The pre-check now trusts a seed's angles only where the mirror's radius of curvature, like the distances to the COP
# and P, exceeds NEAR_DISTANCE (kernels/forward.py: seed_angles_trusted; the numpy baseline alike)
@pytest.mark.parametrize("angle", [0.0, 0.5, 1.0, 2.0, 3.0])
def test_f32_needle_hyperboloid_near_axial_cop_images_do_not_depend_on_azimuth(angle):
    mirror = Mirror(-0.0009999999999999998, 0.0, -0.0001, z_min=0.3162278852261275, z_max=2.316227766016838)
    cop = np.array([1e-05, 0.0, 0.0])
    points = np.array([[1.4425060163286902, 0.5566259534420839, 0.4513778288034489],
                       [1.170823056014377, -0.8185272193998608, 0.36956143405812725]])
    turn = np.array([[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0], [0.0, 0.0, 1.0]])
    for solver in ("aberth", "qr"):
        rotated = quadproj.forward_project(points @ turn.T, turn @ cop, mirror, device="cpu", solver=solver)
        assert rotated.valid.all()
        assert check_rows(Frame(mirror), rotated.mirror_points, points @ turn.T, turn @ cop).ok.all()
        unrotated = quadproj.forward_project(points, cop, mirror, device="cpu", solver=solver)
        np.testing.assert_allclose(rotated.mirror_points @ turn, unrotated.mirror_points, rtol=0,
                                   atol=2 * ACCURACY * Frame(mirror).size)
    baseline = forward_project_numpy(points @ turn.T, turn @ cop, mirror)
    assert baseline.valid.all()
    assert check_rows(Frame(mirror), baseline.mirror_points, points @ turn.T, turn @ cop).ok.all()


# F33, F34 (tests/test_fuzz_scans.py, 2026-12-16) -------------------------------------------------------------
# fixed 2026-12-16 (sixth session): cause, a refine_reflection whose Jacobian, finite differences of the miss, was
# biased over its first (long) step and rounding noise over the 1e4-ulp steps it then shrank to: on this very flat
# hyperboloid at cos 2.6e-6 from grazing the miss's weakest slope is 5.5e-5 rad per size, as small as that noise,
# and the Gauss-Newton steps went astray (stuck at a residual of 1.5e-11, M 2.7e-7 sizes off; the rounding floor,
# 8 eps x path / cos, is 5e-8 sizes); fix, the miss's analytic Jacobian (kernels/reflection.py:
# reflection_miss_slope): M within 4e-11 sizes of a long-double solve. It was F33: 0.064% of traced pairs on very
# flat hyperboloids (b/a = 3..100, seen near grazing, cos 5e-7..8e-5), 3 in 1e5 after the shorter differences
def test_f33_very_flat_hyperboloid_near_grazing_accuracy():
    mirror = Mirror(-4548.672879181183, 0.0, -4548.672879181183, z_min=0.0)
    cop = [20.37128681685011, -28.174755338047564, -0.447477802649082]
    point = [-538.3618613062266, 5168.737479794604, 77.05871006285166]
    m = np.array([-538.0144457849701, 5165.506083942144, 77.01053441920229])
    assert_true_reflection(mirror, cop, point, m)
    result = quadproj.forward_project([point], cop, mirror, device="cpu", all_solutions=True)
    error = np.nanmin(np.linalg.norm(result.mirror_points[0] - m, axis=1)) / Frame(mirror, cop).size
    assert error <= 5.5e-8  # the scan's tolerance for this pair (rounding floor included)
    assert error <= 2 * ACCURACY  # and the documented accuracy (the traced M is 1e-10 sizes from the exact one)


# fixed 2026-12-16 (sixth session): cause, the polish refined a candidate only when its reflection residual was
# above 64 eps, and here a residual of 18 eps (after the Fermat polish) is 2.5e-9 sizes off: the miss's weakest
# slope is 1.6e-6 rad per size (the third image lies 1.2e-3 sizes away, near a fold); fix, polish_reflection also
# refines where the residual over that slope (kernels/reflection.py: weakest_miss_slope), the position error it
# leaves, exceeds REFINE_ERROR (0.01 sqrt(eps) sizes): M within 7e-11 sizes of a long-double solve. It was F34: a
# COP ~1e-8 sizes inside a concave hyperboloid, a ray 0.75 degrees from grazing, a valid answer 3.8e-9 sizes from
# the traced M with a residual of 5.7e-15 (1 pair in 1e5)
def test_f34_cop_just_inside_a_concave_hyperboloid_accuracy():
    mirror = Mirror(-6.5257828232280035, 0.0, -6.5257828232280035, z_min=0.0)
    cop = [0.1450005707676315, 5.0468090086843755, 2.2150052301730163]
    point = [6.557253992903784, 22.830079746504484, 9.463970736383162]
    m = np.array([2.780432759104155, 12.372532318799527, 5.0638236387595335])
    assert_true_reflection(mirror, cop, point, m)
    result = quadproj.forward_project([point], cop, mirror, device="cpu", all_solutions=True)
    error = np.nanmin(np.linalg.norm(result.mirror_points[0] - m, axis=1)) / Frame(mirror, cop).size
    assert error <= 2e-9


# F35 (long fuzz run, 2026-12-16; fixed the same day): an unclipped paraboloid seen from 1.1e5 sizes: the fast path
# finds a reflection 86 sizes out (the check passes), the full solve said NOT_A_REFLECTION (Aberth and QR; F13's
# kind, just inside its 100-size exclusion): the solvers drop coefficients below 1e-12 x the largest, which moved
# the root 0.2 sizes (seed residual 0.02, rejected before the polish); the Newton steps on the roots now take the
# whole polynomial, as the numpy baseline did
@pytest.mark.parametrize("solver", ["aberth", "qr"])
def test_f35_far_cop_paraboloid_full_solve(solver):
    mirror = Mirror(0.0, 4.0, -8.770908132840614)
    cop = [0.0, -108617.32767419824, -2.1927270332101534]
    point = [-20441.548193191567, 36510.370037740475, 672.4101062126944]
    fast = quadproj.forward_project([point], cop, mirror, device="cpu")
    assert fast.valid[0] and check_rows(Frame(mirror, cop), fast.mirror_points, [point], cop).ok[0]
    assert_reflects(mirror, cop, point, fast.mirror_points[0], fast_path=False, solver=solver)


# F36 (long fuzz run, 2026-12-16; fixed the same day): an unclipped cylinder seen from 1e5 sizes away. The kernels
# worked at the COP's height (F8's fix), 7.5e4 sizes from these points just off the surface, so M and P were known
# to 1.7e-11 sizes only: the law of reflection for P 3.7e-7 from M missed by up to 1.9e-5 rad (the checker allows
# ~1e-7). Now each point is solved at its reflection's height (kernels/forward.py: cylinder_height)
def test_f36_unclipped_cylinder_far_cop_wrong_valid():
    mirror = Mirror(0.0, 0.0, 1.0)
    cop = [0.0, -72242.26306283343, 75480.71132242942]
    points = np.array([[-0.9337029174363637, -0.35804894491111194, 1.0314168208661432],
                       [0.9960054858494184, -0.08929293946498823, -1.2793868073087888],
                       [-0.9954686781590135, -0.09511160379199635, 2.0646658094342554]])
    result = quadproj.forward_project(points, cop, mirror, device="cpu")
    assert result.valid.all()
    assert check_rows(Frame(mirror, cop), result.mirror_points, points, cop).ok.all()


# F37 (tests/test_fuzz_scans.py: paraboloid_far_cop, 2026-12-16): a paraboloid seen from 1.5e3 sizes below its
# vertex, near normal incidence (cos 0.99), M 27 sizes out: fast path, full solve (Aberth and QR) and the numpy
# baseline all said NOT_A_REFLECTION for a traced pair that passes the independent check; 5 pairs of one scene in 3e4.
# fixed 2026-12-16 (sixth session): cause, the solvers dropped the z^7 coefficient (4e-13 x the largest; its term is
# 1e-5 of the largest at z = 27), which turned the real roots 26.635 (M) and 26.850 into the pair 26.79 +- 0.45i, and
# the bottom-up deflation by c1 left the remainder's rounding as a z^8 coefficient (a root at -2.7e10); fix: the
# degree is taken where the terms matter (kernels/polynomial.py: relevant_degree, reach 1 + max(|COP|, |P|)) and
# deflate_linear leaves p's exact leading zeros zero (the numpy baseline likewise)
def test_f37_far_cop_paraboloid_near_normal_incidence():
    mirror = Mirror(0.0, -4.166939111903586, 0.0)
    cop = [-3027.1766348792758, -5398.5346415154045, -421.70741283612074]
    point = [-35.425161963157976, -141.72119805630126, 97.83411021888841]
    m = [-7.73278439652361, -20.066842049251285, 110.98652798443365]
    assert_true_reflection(mirror, cop, point, m)
    assert_reflects(mirror, cop, point, m)


# fixed 2026-12-16 (sixth session): cause: not the COP on the clip plane (z_max is the hyperboloid's centre, in the
# gap between the sheets), but a needle-like lower sheet (b/a = 0.2) clipped 13 a along, centred at the middle of its
# clip range: its vertex (radius of curvature b^2/a = 0.006 sizes) 0.85 sizes from the origin, where the degree-8
# polynomial's coefficients are differences of large terms; the roots near the vertex came out 1e-4..8e-4 off (a
# nearly real pair 0.84707 +- 5e-4 i for the true 0.846807), the seeds' residual 0.046 failed the 1e-2 pre-check
# (kernels and numpy baseline alike; 0.25% of the traced pairs near the vertex, with the COP anywhere above it).
# Fix: Mirror.centred takes such a kept vertex as the origin (Mirror._sharp_kept_vertex): roots 1e-15 off there.
# It was F38 (long fuzz on main 4447e62, 2026-12-16): an off-axis COP exactly on the clip plane z_max of a clipped
# lower-sheet hyperboloid (at the rim's height, 0.73 sizes from the axis); the fast path finds the traced M, the full
# solve (Aberth and QR) says NOT_A_REFLECTION for it
def test_f38_cop_on_clip_plane_full_solve():
    mirror = Mirror(-0.039810717055349755, 0.22393060899210523, 0.31331095240269285,
                    z_min=0.1283820898254029, z_max=2.8124412916347294)
    cop = [-0.2144245703541232, -0.6999999999999998, 2.8124412916347294]
    point = [-0.04168839318376795, -0.02139604503617145, 2.6676651608621196]
    m = [-0.005691716147233554, -0.008086934934437889, 2.6068514207186375]
    assert_true_reflection(mirror, cop, point, m)
    assert_reflects(mirror, cop, point, m)  # the default (fast path) passes
    assert_reflects(mirror, cop, point, m, fast_path=False)
    assert_reflects(mirror, cop, point, m, fast_path=False, solver="qr")
    baseline = forward_project_numpy([point], cop, mirror)  # the numpy baseline had the same flaw
    assert baseline.valid[0] and np.linalg.norm(baseline.mirror_points[0] - m) <= 2 * ACCURACY * Frame(mirror).size


# F39 (long fuzz on main 4447e62, 2026-12-16): an unclipped ellipsoid x^2 + y^2 + 51.6 z^2 = 1 with B ~ 7e-51 (a
# shift of 7e-53), the COP just outside its equator (0.0173 radii out), P 3e4 radii away: NO_REAL_ROOT with every
# solver, fast path or not, and the numpy baseline.
# fixed 2026-12-16 (sixth session): cause, the COP lies near the centre of curvature of the meridian at the equator
# (radius 1/51.6 = 0.019), next to a fold where two reflections merge: FP's real roots -0.01134 (M) and -0.00864 lie
# so close to a double root that the coefficients' rounding (1e-14 of them, P that far) made them the complex pair
# -0.0115 +- 0.0048i (and the pair 0.0087, 0.0109 likewise): no real root, no seed. The geometric polish from the
# pair's real part converges to M; fix: where no real root led to a candidate, the real parts of the complex roots
# within the cluster window of the real axis are seeds, polished without the precheck (kernels/forward.py:
# seeds_from_every_root; the numpy baseline's _every_root_seeds). Seventh session: only roots near a fold (a complex
# pair, or a neighbour within core/tables.py: FOLD_WINDOW), which took back most of the fallback's cost
@pytest.mark.parametrize("options", [dict(), dict(fast_path=False), dict(fast_path=False, solver="qr")])
def test_f39_far_point_cop_next_to_equator(options):
    mirror = Mirror(51.63292736393318, 7.163866483206722e-51, 1.0)
    cop = [-0.18902705180500345, -0.99999, -1.3874608411629306e-52]
    point = [-25206.38030355085, 5288.669621497649, -22865.28836893825]
    m = [-0.21062027990464305, -0.9741658825955718, -0.011340139709385404]
    assert_true_reflection(mirror, cop, point, m)
    assert_reflects(mirror, cop, point, m, **options)
    baseline = forward_project_numpy([point], cop, mirror)
    assert baseline.valid[0] and np.linalg.norm(baseline.mirror_points[0] - m) <= 2 * ACCURACY * Frame(mirror).size


# F40 (the long fuzz on the merged main, 2026-12-16, sixth session; fixed the same day): a COP 2.5e-161 sizes off
# the axis. Since a COP within the axial switch is solved by both equations (F21's fix), the general one rotated the
# scene about z by cop / |cop|, with |cop| = sqrt(x^2 + y^2) of a subnormal square several percent off: no rotation,
# and every valid row (13,616 of 13,616 here) off the mirror and breaking the law of reflection. Now the distance
# from the axis is taken without squaring underflow (kernels/forward.py: axis_distance, as numpy's hypot)
@pytest.mark.parametrize("cop", [[2.4582496092307536e-161, 0.0, 0.0], [0.0, 2.4582496092307536e-161, 2.7e-161],
                                 [3e-170, -4e-170, 0.1], [1e-300, 1e-300, 0.0]])
@pytest.mark.parametrize("fast_path", [None, False])
def test_f40_cop_a_subnormal_square_off_the_axis(cop, fast_path):
    mirror = Mirror(-2.0432987764435357, -1.1744990004243792, -1.1744990004243792, z_min=-3.0)
    points = np.random.default_rng(1).uniform(-2, 2, (2000, 3))
    result = quadproj.forward_project(points, cop, mirror, device="cpu", fast_path=fast_path)
    on_axis = quadproj.forward_project(points, [0.0, 0.0, cop[2]], mirror, device="cpu", fast_path=fast_path)
    assert result.valid.sum() > 1000
    np.testing.assert_array_equal(result.valid, on_axis.valid)  # the offset is far below every tolerance
    assert fz.check_rows(fz.Frame(mirror), result.mirror_points[result.valid], points[result.valid], cop).ok.all()


# F41 (the long fuzz on the merged main, 2026-12-16, sixth session; fixed in the seventh): solver="qr" with the
# COP 5.2e3 sizes from a clipped sphere (330 sizes up the axis): NOT_A_REFLECTION for points whose reflections
# Aberth-Ehrlich, the real-roots solver and the numpy baseline all find. The polynomial kept its full degree (F37's
# reach) and so a root of 5e15 beside four of 0.1; its balanced companion matrix has zeros on the diagonal, where
# EISPACK hqr's deflation test compares a subdiagonal 1 with the whole matrix's norm (5e15) and split it off: a
# root 0.0 and the others 0.01-0.05 off. Fix: LAPACK dlahqr's test (kernels/roots.py: subdiagonal_negligible).
def test_f41_qr_far_cop_loses_reflections():
    mirror = Mirror(1.0, 660.502595807206, -109064.91976701435, z_max=-330.3031585446047)
    cop = [-3004.5455886662285, 4251.319970302914, -330.25079618506004]
    points = np.array([[0.2136193552099788, 1.3374923542570736, -330.41333267015744],
                       [0.6928370763207297, 0.7244798244633542, -330.32196260394824]])
    aberth = quadproj.forward_project(points, cop, mirror, device="cpu")
    assert aberth.valid.all() and fz.check_rows(fz.Frame(mirror, cop), aberth.mirror_points, points, cop).ok.all()
    qr = quadproj.forward_project(points, cop, mirror, device="cpu", solver="qr")
    assert qr.valid.all()
    np.testing.assert_allclose(qr.mirror_points, aberth.mirror_points, rtol=0, atol=1e-9 * fz.Frame(mirror, cop).size)



# F42 (found 2026-12-17, seventh session; the long fuzz on main 963fdf1): an unclipped cylinder of radius 4.96e5 seen
# from inside, the COP 4.3e4 sizes up the axis, points traced "far" (1e3..1e5 sizes along the reflected ray): 46-60
# of ~340 traced pairs a configuration came back valid but 2e-9..3e-6 sizes from the traced M, all along the
# generator: a loss of accuracy, no wrong answer (the law of reflection holds to the checker's 1e-8 rad), in or out
# of the plane of COP and axis. Cause: camera and reflected rays lie ~1e-5 rad from the axis, so the reflected
# ray's miss changes by only ~1e-9 rad per size along the generator; the Fermat polish stopped with a miss of
# 1e-18..1e-16 there, and the refinement was skipped below 4 eps (REFINE_NOISE), because the whole miss has an ulp
# of 1 of rounding along the rays. Kernels and numpy baseline alike. Fix: kernels/reflection.py: reflection_miss
# drops its component along unit(P - M) (two unit vectors differ along them only to second order: rounding alone),
# and the refinement runs wherever that miss over its weakest slope exceeds REFINE_ERROR, with no floor; across
# the rays the miss errs by eps times their components across the axis (1e-21 here): 5e-13..8e-11 sizes from the
# exact reflection since. (The rest of the fuzz's misses in such scenes were the tracer's: pairs whose float64 P and
# COP do not determine M to 1e-9 sizes; fuzz_strategies.traced_pairs drops them, rounding_shift.)
F42_MIRROR = Mirror(0.0, 0.0, 245783081601.50458)
F42_COP = [91874.0773788881, -62730.02643651412, 21432400414.451817]
F42_PAIRS = [  # (P, the traced M), caller's units; the first two in the plane of COP and axis
    ([-197927.16685994505, 135141.23639495493, -40991602405.402916],
     [409430.83496968064, -279552.2723526581, -22118.986180600838]),
    ([-213007.69042130464, 145437.95630408954, -42007215489.386856],
     [409430.83496968064, -279552.27235265815, 719751.8385165288]),
    ([-93061.8201822516, 38523.892657631084, -16004824957.241158],
     [-469379.4080656271, -159580.86628874435, -824922.7783983595]),
    ([-54083.368097770945, 110255.63593162759, -15991006924.88246],
     [110177.84054423081, 483367.27760008187, -234368.45222792713]),
]


def exact_cylinder_reflection(radius_squared, cop, point, guess, digits=60):
    """The reflection of ``point`` on the cylinder x^2 + y^2 = radius_squared nearest ``guess``, in decimal
    arithmetic of ``digits`` digits (no solver of the library): the normal is horizontal, so the horizontal
    projections obey the law of reflection on the circle (unit(COP - M) + unit(P - M) along M: bisection on
    t = tan(azimuth / 2) near the guess's), and a ray keeps its slope to the axis, so M's height divides COP -> P
    in the ratio of the horizontal lengths COP -> M and M -> P."""
    with decimal.localcontext() as context:
        context.prec = digits
        radius = Decimal(float(radius_squared)).sqrt()
        cx, cy, cz = (Decimal(float(v)) for v in cop)
        px, py, pz = (Decimal(float(v)) for v in point)

        def on_circle(t):
            return radius * (1 - t * t) / (1 + t * t), radius * 2 * t / (1 + t * t)

        def bisector_across_normal(t):
            x, y = on_circle(t)
            to_cop, to_point = (cx - x) ** 2 + (cy - y) ** 2, (px - x) ** 2 + (py - y) ** 2
            sx = (cx - x) / to_cop.sqrt() + (px - x) / to_point.sqrt()
            sy = (cy - y) / to_cop.sqrt() + (py - y) / to_point.sqrt()
            return sx * y - sy * x

        t0 = Decimal(float(np.tan(np.arctan2(guess[1], guess[0]) / 2)))
        lo, hi = t0 - Decimal("1e-6") * (1 + abs(t0)), t0 + Decimal("1e-6") * (1 + abs(t0))
        f_lo = bisector_across_normal(lo)
        assert f_lo * bisector_across_normal(hi) < 0, "no reflection within 1e-6 rad of the guess"
        for _ in range(200):
            mid = (lo + hi) / 2
            f_mid = bisector_across_normal(mid)
            if (f_mid < 0) == (f_lo < 0):
                lo, f_lo = mid, f_mid
            else:
                hi = mid
        x, y = on_circle((lo + hi) / 2)
        to_cop, to_point = ((cx - x) ** 2 + (cy - y) ** 2).sqrt(), ((px - x) ** 2 + (py - y) ** 2).sqrt()
        return np.array([float(x), float(y), float(cz + (pz - cz) * to_cop / (to_cop + to_point))])


def test_f42_cylinder_far_along_the_axis_accuracy():
    points, traced = (np.array(rows) for rows in zip(*F42_PAIRS))
    frame = Frame(F42_MIRROR, F42_COP)
    exact = np.array([exact_cylinder_reflection(F42_MIRROR.C, F42_COP, p, m) for p, m in zip(points, traced)])
    np.testing.assert_allclose(traced, exact, rtol=0, atol=1e-10 * frame.size)
    assert check_rows(frame, exact, points, F42_COP).ok.all()
    for result in (quadproj.forward_project(points, F42_COP, F42_MIRROR, device="cpu", all_solutions=True),
                   forward_project_numpy(points, F42_COP, F42_MIRROR, all_solutions=True)):
        error = np.nanmin(np.linalg.norm(result.mirror_points - exact[:, None], axis=2), axis=1) / frame.size
        assert np.all(error <= ACCURACY), error  # before the fix: 1.6e-7, 1.5e-7, 3.0e-6, 3.4e-7


def test_f42_rounding_shift_bounds_how_far_rounding_the_inputs_moves_the_reflection():
    """fuzz_strategies.rounding_shift, by which traced_pairs drops pairs that float64 does not hold to ACCURACY: at
    least as far as the exact reflection moves when P and the COP move by an ulp per coordinate, and not 10x more
    (the F42 pairs, and a cylinder of the fuzz seen from 2.2e5 sizes up its axis, where it reaches ~1e-9: measured
    1.7..3.4x the largest move of six such perturbations)."""
    rng = np.random.default_rng(42)
    cases = [(F42_MIRROR, np.array(F42_COP), np.array(p), np.array(m)) for p, m in F42_PAIRS[:2]]
    far = fz.Scene("cylinder", (1.0,), (-np.inf, np.inf), 2.1666955223361976e5, 46945694865.11728, "off_axis",
                   (0.9287888610967387, -0.6341609240902875, 0.9287888610967387))  # a survey line of the run
    points, traced = fz.traced_pairs(far, 4, 3, distance=(0.5, 5.0))
    cases += [(far.mirror(), far.cop(), p, m) for p, m in zip(points, traced)]
    for mirror, cop, point, m in cases:
        frame = Frame(mirror, cop)
        exact = exact_cylinder_reflection(mirror.C, cop, point, m)
        moved = max(np.linalg.norm(exact_cylinder_reflection(
            mirror.C, cop + rng.choice([-1.0, 1.0], 3) * np.spacing(cop),
            point + rng.choice([-1.0, 1.0], 3) * np.spacing(point), m) - exact) for _ in range(6)) / frame.size
        bound = fz.rounding_shift(frame, exact[None], point[None], cop)[0]
        assert moved <= bound <= 10 * moved + 1e-12, (moved, bound)


# F43 (the long fuzz, 2026-12-17, seventh session; fixed the same hour): a COP at the centre of a sphere (every
# normal passes through it), P 2.7e-4 sizes inside the surface: of the two reflections, the crossings of the line
# COP-P with the sphere (both at normal incidence), all_solutions found only the one beyond P, by the seeds next to
# the surface; FP vanishes at normal incidence, and the normal-incidence seeds ran only where nothing had been
# found. Fix: they run also where an image found is at normal incidence (kernels/forward.py:
# found_at_normal_incidence; the numpy baseline likewise)
@pytest.mark.parametrize("options", [dict(), dict(fast_path=False), dict(fast_path=False, solver="qr")])
def test_f43_cop_at_a_sphere_centre_both_normal_images(options):
    mirror = Mirror(1.0, -200.0, -9999.0)  # radius 1, centre z = 100
    cop = [0.0, 0.0, 100.0]
    point = np.array([-0.3897488988949783, 0.0, 99.07939797695016])
    direction = (point - cop) / np.linalg.norm(point - cop)
    beyond, antipode = cop + direction, cop - direction
    result = quadproj.forward_project([point], cop, mirror, device="cpu", all_solutions=True, **options)
    found = result.mirror_points[0][result.valid[0]]
    assert len(found) == 2
    for truth in (beyond, antipode):
        assert np.linalg.norm(found - truth, axis=1).min() <= 1e-9
    assert fz.check_rows(fz.Frame(mirror, cop), found, np.repeat([point], 2, axis=0), cop).ok.all()
    shortest = quadproj.forward_project([point], cop, mirror, device="cpu", **options)
    assert np.linalg.norm(shortest.mirror_points[0] - beyond) <= 1e-9  # the shorter path
    baseline = forward_project_numpy([point], cop, mirror, all_solutions=True)
    assert np.linalg.norm(baseline.mirror_points[0][baseline.valid[0]] - antipode, axis=1).min() <= 1e-9


# F44 (found 2026-12-17, seventh session; long fuzz on main 9c82e17, c_options mask_fast_vs_full): a two-sheet
# hyperboloid (A = -1e-9) whose bound z_min lies between its sheets, so it keeps only the upper sheet, a needle
# (b/a = 3e-5) whose vertex lies 9.26e5 up the axis, seen from the COP at the origin: the fast path found M at the
# vertex (1e-11 sizes off the axis, where the radius of curvature is 9e-10 sizes), the full solve said OFF_MIRROR
# (every solver), all_solutions found nothing, the numpy baseline kept 2 of 8. Cause: not the frame (Mirror.centred
# takes that vertex as the origin, F38), nor the reach, the roots or the clip tests, but the deflation of FP by
# c1^2: it ran from the top for a factor root |r| <= 1 (here -0.99998), and near that sharp vertex FP's constant
# coefficient is 1e-20 of the largest (the root 1.0e-12 is -p0 / p1), while the top-down carry leaves it the
# rounding of the terms above, 1e-16: the two roots near the vertex came out 1e-7 +- 6e-8 i (or 2.5e-6), 1e-8 sizes
# off the axis, too far for the polish. Fix: each quotient coefficient from the top or the bottom, whichever sums the
# smaller terms (composite deflation; kernels/polynomial.py: deflate_linear, the baseline's likewise)
@pytest.mark.parametrize("options", [dict(fast_path=False), dict(fast_path=False, solver="qr"),
                                     dict(fast_path=False, solver="realroots"), dict()])
def test_f44_needle_vertex_far_up_the_axis_full_solve(options):
    mirror = Mirror(-1e-09, 0.00016, -709.3944342760215, z_min=-47.290370445357894)
    cop = np.array([0.0, 22.555762986658536, 0.0])
    z0, centred = mirror.centred()
    assert centred.C == 0.0 and z0 > 9e5  # the kernels' frame is the vertex (F38's rule): not the cause
    # a traced pair: M on the library's surface 4e-5 off the axis (3 radii of curvature), its camera ray reflected
    rho = 4e-5
    z = 2 * rho * rho / (-centred.B + np.sqrt(centred.B ** 2 - 4 * centred.A * rho * rho))  # A z^2 + B z + rho^2 = 0
    m = np.array([0.6 * rho, -0.8 * rho, z0 + z])
    normal = np.array([2 * m[0], 2 * m[1], 2 * centred.A * z + centred.B])
    normal /= np.linalg.norm(normal)
    down = (m - cop) / np.linalg.norm(m - cop)
    point = m + 1e5 * (down - 2 * (down @ normal) * normal)
    assert_true_reflection(mirror, cop, point, m)
    survey = np.array([[8902.818257728246, 23807.805575666294, -4652.751381555823],  # 2 of the survey's 8 rows
                       [60402.34431220809, -72586.46800499786, -79315.88487845293]])
    points = np.vstack([point, survey])
    result = quadproj.forward_project(points, cop, mirror, device="cpu", **options)
    frame = Frame(mirror, cop)
    assert result.valid.all(), result.status
    assert check_rows(frame, result.mirror_points, points, cop).ok.all()
    assert np.linalg.norm(result.mirror_points[0] - m) <= 2 * ACCURACY * frame.size
    every = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=True, **options)
    assert every.valid.any(axis=1).all()
    baseline = forward_project_numpy(points, cop, mirror)
    assert baseline.valid.all() and np.linalg.norm(baseline.mirror_points[0] - m) <= 2 * ACCURACY * frame.size


# F45 (found 2026-12-17, seventh session; long fuzz on main 9c82e17, e_baseline mask_baseline): a cylinder of
# radius 0.24 clipped above (z_max = 0.066), the COP 1.1e5 radii away at z = 0, P 1.2e-3 radii outside the
# mirror: the kernel (Aberth) found M, QR and the numpy baseline said CAMERA_RAY_BLOCKED. The kernel was right
# (the independent check passes, and the backward trace below: the camera ray enters the cylinder at M, well below
# the clip, and its reflection passes through P). Cause: a clipped cylinder was solved at its rim's height (F8's
# frame), 1.45 radii above M; FP's four roots, one per reflection of the circle's (Alhazen's) problem, all lie at
# nearly M's height when the COP is that far (within 5e-4), and with coefficients known to eps at |z| = 1.45 they
# came out as two complex pairs; Aberth's were real by luck, QR's and LAPACK's not, and the seeds polished into a
# reflection on the far side, behind the mirror. Fix: a clipped cylinder is solved at its reflection's height too,
# as an unclipped one (F36), its bounds moved with it (kernels/forward.py: reflections_of_point; the baseline alike)
@pytest.mark.parametrize("options", [dict(), dict(solver="qr"), dict(solver="realroots")])
def test_f45_clipped_cylinder_far_cop_point_next_to_it(options):
    mirror = Mirror(0.0, 0.0, 0.05878378214940255, z_max=0.0664292212106057)
    cop = np.array([-12040.898156903964, -24679.104045108066, 0.0])
    survey = np.array([0.10791428709714887, -0.21743998697248879, -0.2849380101020748])
    # a traced pair near the survey's: M on the cylinder, its camera ray reflected, P 5e-4 (2e-3 radii) along
    radius, azimuth = np.sqrt(mirror.C), np.arctan2(-0.2173457, 0.1074459)
    m = np.array([radius * np.cos(azimuth), radius * np.sin(azimuth), -0.28493800514])
    normal = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
    down = (m - cop) / np.linalg.norm(m - cop)
    reflected = down - 2 * (down @ normal) * normal
    point = m + 5e-4 * reflected
    frame = Frame(mirror, cop)
    # the camera ray's first crossing of the clipped mirror is M (first_hit from 1e5 radii: to ~1e-6 radii)
    assert first_hit(cop[None], down[None], mirror)[0] == pytest.approx(np.linalg.norm(m - cop), abs=1e-3 * radius)
    assert_true_reflection(mirror, cop, point, m)
    points = np.vstack([point, survey])
    result = quadproj.forward_project(points, cop, mirror, device="cpu", **options)
    assert result.valid.all(), result.status
    assert check_rows(frame, result.mirror_points, points, cop).ok.all()
    assert np.linalg.norm(result.mirror_points[0] - m) <= 2 * ACCURACY * frame.size
    baseline = forward_project_numpy(points, cop, mirror)
    assert baseline.valid.all(), baseline.status
    np.testing.assert_allclose(baseline.mirror_points, result.mirror_points, rtol=0, atol=2 * ACCURACY * frame.size)


def test_f44_traced_pairs_at_needle_vertices():
    """F44's neighbourhood: needle-like upper sheets (A = -1e-9..-1e-2, the bound in the gap between the sheets),
    traced pairs with M 0.01..30 radii of curvature from the vertex, the COP near the origin: the full solve finds
    each traced M (all_solutions, 2e-9 sizes). Before the composite deflation it missed 42 of 2835 such pairs
    (60 mirrors; this test's 20: 20 of 952)."""
    rng = np.random.default_rng(11)
    pairs = 0
    for _ in range(20):
        A, a = -10 ** rng.uniform(-9, -2), 10 ** rng.uniform(2, 6)  # a: centre to vertex
        centre, b2 = rng.uniform(-0.9, -0.1) * a, -A * a * a
        mirror = Mirror(A, -2 * A * centre, -(A * centre * centre + b2), z_min=centre + rng.uniform(-0.5, 0.5) * a)
        z0, vertex_frame = mirror.centred()
        radius = abs(vertex_frame.B) / 2  # of curvature at the vertex, b^2 / a
        cop = np.array([0.0, rng.uniform(0.0, 30.0) * np.sqrt(b2), rng.uniform(-0.1, 0.1) * a])
        rho, phi = radius * 10 ** rng.uniform(-2, 1.5, 50), rng.uniform(0, 2 * np.pi, 50)
        z = 2 * rho ** 2 / (-vertex_frame.B + np.sqrt(vertex_frame.B ** 2 - 4 * A * rho ** 2))
        m = np.stack([rho * np.cos(phi), rho * np.sin(phi), z0 + z], axis=1)
        normal = _unit(np.stack([m[:, 0], m[:, 1], A * z + vertex_frame.B / 2], axis=1))
        down = _unit(m - cop)
        reflected = down - 2 * np.sum(down * normal, axis=1)[:, None] * normal
        points = m + (10 ** rng.uniform(-1, 5, 50) * np.sqrt(b2))[:, None] * reflected
        frame = Frame(mirror, cop)
        true = check_rows(frame, m, points, cop).ok  # the traced pairs the independent check accepts
        points, m = points[true], m[true]
        every = quadproj.forward_project(points, cop, mirror, device="cpu", fast_path=False, all_solutions=True)
        error = np.where(every.valid, np.linalg.norm(every.mirror_points - m[:, None], axis=2), np.inf).min(axis=1)
        assert np.all(error <= 2 * ACCURACY * frame.size), (mirror, cop, np.flatnonzero(error > 2 * ACCURACY * frame.size))
        pairs += len(points)
    assert pairs > 500


# F46 (the long fuzz, 2026-12-17, seventh session; fixed the same hour): a paraboloid clipped at its vertex
# (z_min = 0), the COP 1e-10 sizes off the vertex and 2.7e-127 below it, on the surface to first order but below the
# clip bound: check_cop took it (it refused only COPs within the clip heights), and the fast path and the full
# solve disagreed on every row. Fix: a COP within COP_ON_SURFACE of the surface and of the clip range is refused
# (quadproj/engine/parameters.py: check_cop)
def test_f46_cop_at_a_clipped_vertex_is_refused():
    mirror = Mirror(0.0, -4.0, 0.0, z_min=0.0, z_max=0.8292490450738932)
    with pytest.raises(ValueError, match="must not lie on the mirror surface"):
        quadproj.forward_project([[1.0, 2.0, 3.0]], [1e-10, 0.0, -2.7022169664406943e-127], mirror, device="cpu")
    # 1e-6 or 1e-3 sizes below the vertex (off the surface by far more than COP_ON_SURFACE): taken
    for cop in ([1e-10, 0.0, -1e-6], [0.0, 0.0, -1e-3]):
        result = quadproj.forward_project([[1.0, 2.0, 3.0]], cop, mirror, device="cpu")
        assert result.status[0] != Status.INVALID_POINT


# F47 (found 2026-12-17, eighth session; long fuzz, test (c) aberth_vs_qr): a sphere band seen from 7.4e4 sizes, P
# 0.7 sizes off the sphere at the COP's height: the four real roots of FP that matter lie within 3.4e-3 of one
# another (-0.15147 .. -0.15482), beside roots of ~2e12 and ~5e12 that the polynomial keeps out to the COP's
# distance (F37). The companion matrix's eigenvalues carry an error of ~eps x its norm: QR gave two complex pairs
# (-0.15188 +- 3e-4 i, -0.15437 +- 3e-4 i; numpy.roots on the same coefficients: 5e-4..1e-3 off), the cluster's
# seeds started 1.4e-3 off, and the one valid reflection was lost (CAMERA_RAY_BLOCKED). Aberth and the real-roots
# solver found it. Fix: kernels/roots.py: companion_qr_roots polishes the eigenvalues by the Aberth iteration
# (aberth_iterate, at most MAX_QR_POLISH sweeps): the cluster to 1e-11.
F47_MIRROR = Mirror(1.0, 0.17655464335357962, 4.555342982650535, z_min=-0.30893649463727724,
                    z_max=0.7830282705192344)
F47_COP = [1.1679685551340171e-39, 156692.36977650708, -0.1379572097305688]
F47_POINT = [-0.47698276227372816, 3.636723949525898, -0.08911081217561367]


def test_f47_qr_finds_a_root_cluster_beside_a_huge_root():
    points = np.array([F47_POINT])
    frame = fz.Frame(F47_MIRROR, F47_COP)
    results = {solver: quadproj.forward_project(points, F47_COP, F47_MIRROR, device="cpu", fast_path=False,
                                                solver=solver) for solver in ("aberth", "qr")}
    for solver, result in results.items():
        assert result.valid.all(), solver
        assert fz.check_rows(frame, result.mirror_points, points, F47_COP).ok.all(), solver
    np.testing.assert_allclose(results["qr"].mirror_points, results["aberth"].mirror_points, rtol=0,
                               atol=1e-9 * frame.size)


def test_f47_qr_roots_of_a_cluster_beside_a_huge_root():
    """The polynomial itself: four real roots within 3.4e-3 beside a root of -2.3e12 (degree 5: the shape of F47's
    FP kept out to the COP's distance); (z + 2.3e12) prod (z - r_k), expanded in float64."""
    cluster = [-0.15146787575, -0.15302439047, -0.15327469780, -0.15481919207]
    coeffs = np.polynomial.polynomial.polyfromroots(cluster + [-2.3e12])[None]
    from quadproj.engine.polynomial import polynomial_roots

    for solver in ("qr", "aberth"):
        roots = polynomial_roots(coeffs, solver=solver)[0]
        small = np.sort(roots[np.isfinite(roots) & (np.abs(roots) < 1.0)])
        assert len(small) == 4, (solver, roots)
        np.testing.assert_allclose(small.imag, 0.0, atol=1e-9)
        np.testing.assert_allclose(np.sort(small.real), np.sort(cluster), rtol=0, atol=1e-9)


# F48 (found 2026-12-17, eighth session; long fuzz on efe3834, test (b), the default call): a two-sheet hyperboloid
# that is nearly a paraboloid (raw A = -7e-9 at scale 4096: its size, 1.1e12 units, is set by the far vertex), the
# COP on the axis 8e3 units above the near vertex, points traced "mid" in a meridian plane: M ~1.2 sizes down the
# sheet, the camera ray 5e-5..9e-5 rad from grazing. The fast path certified answers (reflection residual 1e-12,
# within the validity tolerance) 2e-9..9.5e-9 sizes from the traced M (residual 1e-16): its Newton stops short near
# grazing, and unlike the full solve's polish it had no refinement (fast_path=False and the baseline: exact).
# Fix: kernels/fast_path.py: is_certified refuses (float64) an M whose miss over the miss's weakest slope leaves
# more than REFINE_ERROR sizes (kernels/reflection.py: leaves_position_error, polish_reflection's own rule); the
# full solve then refines it.
F48_MIRROR = Mirror(-6.9966669799536e-09, -7691.93445501998, -3177358150.4736896, z_max=401379.0716143659)
F48_COP = [0.0, 0.0, 409600.0]
F48_PAIRS = [([1127326214.7232664, 0.0, -6526493984922.876], [44196959.8428075, 0.0, -1312142638773.344]),
             ([-877139017.395995, 1.0741854900612598e-07, -6286507694746.744],
              [-60223742.34912227, 7.375281330052749e-09, -1455516733592.018]),
             ([503729773.1433177, 0.0, -3885874239299.7847], [54141458.86438473, 0.0, -1398868176876.1501])]


def test_f48_near_paraboloid_hyperboloid_axial_cop_grazing():
    points = np.array([p for p, _ in F48_PAIRS])
    truth = np.array([m for _, m in F48_PAIRS])
    frame = fz.Frame(F48_MIRROR, F48_COP)
    assert fz.check_rows(frame, truth, points, F48_COP).ok.all()  # the traced truth passes the independent check
    for options in ({}, {"all_solutions": True}, {"fast_path": False}):
        result = quadproj.forward_project(points, F48_COP, F48_MIRROR, device="cpu", **options)
        found = result.mirror_points if result.mirror_points.ndim == 3 else result.mirror_points[:, None]
        err = np.nanmin(np.linalg.norm(found - truth[:, None], axis=2), axis=1)
        assert np.all(err <= fz.agreement_tolerance(frame, truth)), (options, err / frame.size)


# The cone-apex lead of the eighth session (long fuzz, test (c) aberth_vs_qr, settled in the ninth with a 60-digit
# check): an upper nappe clipped at its apex, seen from 2.9e5 units (its size: the COP's distance), two points 13
# units from the apex and 2.3e-7 / 5.9e-7 units (8e-13 / 2e-12 sizes) *behind* the mirror as seen from the COP (the
# segment COP -> P crosses it; its only stationary path on the surface is that crossing). Exactly, no reflection:
# Aberth, realroots and the baseline say NOT_A_REFLECTION; QR's polished M lies 1.4e-12 sizes inside the surface,
# which puts P in front, and passes the checker. Both are right to the library's accuracy (1e-9 sizes): for a P
# that close to its M the side is decided at that accuracy, and check_rows calls such a row borderline (its margin
# is at most |P - M| in sizes). Test (c) used to leave out all answers within 1e-3 sizes of a cone's apex for it.
APEX_MIRROR = Mirror(-7.840551358604206, 3136.2927584198023, 313636.49750607525, z_min=200.0046052232054)
APEX_COP = [-118579.18555937072, 98714.96244845513, -247430.67563299913]
APEX_POINTS = [[-10.350806351303236, -6.967160063404994, 204.46059148561335],
               [4.669619686714638, 10.78135248882841, 204.20058904813249]]


@pytest.mark.parametrize("solver", ["aberth", "qr", "realroots"])
def test_points_a_trillionth_behind_a_far_cone_are_never_placed_far_from_themselves(solver):
    points, cop = np.array(APEX_POINTS), np.array(APEX_COP)
    frame = Frame(APEX_MIRROR, cop)
    # behind: the straight segment COP -> P crosses the clipped mirror just short of P
    direction = _unit(points - cop)
    hit = first_hit(np.broadcast_to(cop, points.shape), direction, APEX_MIRROR)
    assert (hit < np.linalg.norm(points - cop, axis=1)).all()
    result = quadproj.forward_project(points, cop, APEX_MIRROR, device="cpu", fast_path=False, solver=solver)
    assert set(result.status[~result.valid]) <= {Status.NOT_A_REFLECTION}
    if result.valid.any():
        m, p = result.mirror_points[result.valid], points[result.valid]
        assert (np.linalg.norm(m - p, axis=1) <= 4e-12 * frame.size).all()
        check = check_rows(frame, m, p, cop)
        assert check.ok.all() and (check.margin < fz.BORDERLINE).all()


# F49 (ninth session, long fuzz, test (a)): a raw prolate ellipsoid (A = 6e-8 at scale 0.034: size 7e4 units, the
# kernels' frame at its centre, M and P 1 size from it), a near-axial COP, P 3.8e-11 / 1.4e-11 sizes from its M:
# the kernels' reflection residual (8e-5, 1.3e-4 rad) is within their own bound, 8 eps (|M| + |X|) / |X - M| in
# their frame (kernels/geometry.py: reflection_tolerance; 9.3e-5, 2.5e-4), but the checker allowed eps |X| only in
# the caller's frame, where P lies near the origin (4.7e-5, 1.3e-4). The checker was fixed, not the kernels: M is
# 9-14 ulps of its working coordinates from the exact reflection, as the numpy baseline's and QR's are.
F49_MIRROR = Mirror(5.960464477539063e-08, 0.008295157269701555, -0.000310346117541899)
F49_CASES = [([1.2874343594973917e-10, 0.0, -0.18886774767201736],
              [0.009067082725220395, 0.00718786253205699, -0.05355232724988996]),
             ([3.387037337633741e-12, 0.0, -0.18886774767201736],
              [0.0009957849260014485, -0.014632556297995876, -0.06333402740498965])]


@pytest.mark.parametrize("case", range(len(F49_CASES)))
def test_f49_point_next_to_a_far_centred_ellipsoid_passes_the_reflection_check(case):
    cop, point = (np.array(v) for v in F49_CASES[case])
    frame = Frame(F49_MIRROR, cop)
    result = quadproj.forward_project(point[None], cop, F49_MIRROR, device="cpu")
    assert result.valid[0]
    assert np.linalg.norm(result.mirror_points[0] - point) <= 1e-10 * frame.size  # P next to the mirror
    assert check_rows(frame, result.mirror_points, point[None], cop).ok.all()


# F50 (ninth session, long fuzz, test (c) fast_vs_full): an ellipsoid's lower cap (clipped at its pole and 0.8
# of the way up) 4.3e3 sizes up the axis (B = -3.5e9, C = -8.2e16), the COP 9.5e-9 sizes inside the solid at
# the pole. Mirror.solid_contains evaluated F in the caller's frame, |F(COP)| = 13 against a rounding of ~20:
# "outside", so the certified fast path ran for a camera inside the solid and certified NOT_A_REFLECTION for every
# point (20 of 20; fast_path=False, QR and the numpy baseline: all valid, M 6e-9 sizes from the COP). Fix:
# solid_contains decides in the kernels' frame (Mirror.centred).
F50_MIRROR = Mirror(37.693120623001995, -3505876798.265951, -8.15213220863706e+16, z_min=46503764.80000886,
                    z_max=46505110.173941866)
F50_COP = [9.590412109958626e-05, 5.7163310706368904e-12, 46503764.80000886]
F50_POINTS = [[8002.08103809919, 807.7895676866954, 46514057.09289016],
              [-4088.9754897717785, -2680.128067559793, 46512384.75221729],
              [1545.1509800067302, -6549.978056628999, 46511003.43256575]]


def test_f50_cop_just_inside_a_far_ellipsoid_is_inside_and_the_default_equals_the_full_solve():
    assert F50_MIRROR.solid_contains(F50_COP) and not F50_MIRROR.sees_only_the_outside(F50_COP)
    points = np.array(F50_POINTS)
    frame = Frame(F50_MIRROR, F50_COP)
    default = quadproj.forward_project(points, F50_COP, F50_MIRROR, device="cpu")
    full = quadproj.forward_project(points, F50_COP, F50_MIRROR, device="cpu", fast_path=False)
    assert full.valid.all() and check_rows(frame, full.mirror_points, points, F50_COP).ok.all()
    np.testing.assert_array_equal(default.valid, full.valid)
    np.testing.assert_allclose(default.mirror_points, full.mirror_points, rtol=0, atol=2 * ACCURACY * frame.size)


# F51 (ninth session, long fuzz, test (e); fixed): a slim paraboloid, rho^2 = 2.62 + 0.0026 z (its size |B| =
# 0.0026, the vertex 994 units = 3.8e5 sizes below; where the camera is it is nearly a cylinder of radius 1.62 =
# 614 sizes), the COP inside, points 0.6 sizes inside the wall. Each point has three images; the nearest (the
# shortest path, the default's answer) lies 1e-3 units from P. The kernels (every solver) missed it for one of
# these points and the numpy baseline for the other, so the default returned another true reflection with a
# longer path (5.68 for 4.09, 7.39 for 5.57). Clipped at z = -990 (size 4.1, the same vertex frame) every image
# was found: the length scale, not the frame, lost them. Fix: an unclipped paraboloid's call takes at least 1e-3
# of the COP's distance from its vertex as its length scale (Mirror.working_frame: FAR_COP_SCALE; here 0.99).
F51_MIRROR = Mirror(0.0, -0.0026378121098327156, 2.6223709705361142)
F51_COP = [-0.5656377045281724, 0.0, -1.7363243764153626]
F51_POINTS = [[-0.1606309297924181, 1.6142886572027964, 3.5741948902086476],
              [1.4921384206855068, -0.6288144347261646, 1.7456237537440358]]
# the kernels' answer for the first, the baseline's for the second
F51_NEAREST = [[-0.1606406359956424, 1.614308960744042, 3.574122698252836],
               [1.4935217087522012, -0.6295726767655537, 1.7430655089441416]]


def test_f51_slim_paraboloid_far_from_its_vertex_nearest_images():
    points, nearest = np.array(F51_POINTS), np.array(F51_NEAREST)
    frame = Frame(F51_MIRROR, F51_COP)
    assert check_rows(frame, nearest, points, F51_COP).ok.all()  # true reflections
    kernel = quadproj.forward_project(points, F51_COP, F51_MIRROR, device="cpu")
    baseline = forward_project_numpy(points, F51_COP, F51_MIRROR)
    for result in (kernel, baseline):
        assert result.valid.all()
        assert (np.linalg.norm(result.mirror_points - nearest, axis=1) <= fz.agreement_tolerance(frame, nearest)).all()


# F52 (ninth session, long fuzz, test (c) fast_vs_full and aberth_vs_qr; fixed): the lower sheet of a two-sheet
# hyperboloid that is nearly a paraboloid (raw A = -1e-9; the upper sheet's vertex at z = 101 is clipped away at
# z = 100), its kept vertex 3.2e8 units below, seen from 100 units up the axis (3e-7 sizes off it), points within
# 2e4 units of the COP (6e-5 sizes): every reflection lies at the far vertex, within 5e-15 sizes of the axis. The
# fast path, QR and the numpy baseline found it; Aberth said OFF_MIRROR for all 15 points of the example, the
# real-roots solver (falling back to Aberth) for 13. FP's roots: one at -3e-20 (the vertex), one at 1.96 and a
# cluster of six within 5e-3 of 1 (the COP's height); Aberth converged (every approximation at rounding level)
# with seven approximations in the cluster and none at 0. Fix: kernels/roots.py: roots_match_coefficients
# (Vieta: the roots' sum and product against the coefficients'; here the sum was 1.0 off) sends such a root set
# to the QR fallback (kernels/forward.py).
F52_MIRROR = Mirror(-1e-09, -0.3239894169643259, -32.723687335652706, z_max=100.02178498544554)
F52_COP = [0.0, 100.00195560391214, 99.73885809041042]
F52_POINTS = [[6295.036191240734, -3517.937834201462, -6364.75420591719],
              [98.36320158746864, -370.09608900812464, 2638.5870991190804]]


@pytest.mark.parametrize("options", [{}, {"fast_path": False}, {"fast_path": False, "solver": "qr"},
                                     {"fast_path": False, "solver": "realroots"}],
                         ids=["default", "aberth", "qr", "realroots"])
def test_f52_far_vertex_of_a_near_paraboloid_hyperboloid(options):
    points = np.array(F52_POINTS)
    frame = Frame(F52_MIRROR, F52_COP)
    result = quadproj.forward_project(points, F52_COP, F52_MIRROR, device="cpu", **options)
    assert result.valid.all(), result.status
    assert check_rows(frame, result.mirror_points, points, F52_COP).ok.all()
    baseline = forward_project_numpy(points, F52_COP, F52_MIRROR)
    np.testing.assert_allclose(result.mirror_points, baseline.mirror_points, rtol=0,
                               atol=fz.agreement_tolerance(frame, baseline.mirror_points).max())


def test_f52_a_root_set_that_lost_a_root_fails_the_vieta_check():
    """The F52 polynomial (the numpy baseline's coefficients for its first point): numpy's roots pass
    roots_match_coefficients, the same set with the root at 0 moved into the cluster fails it."""
    wp = quadproj.core.device.warp()
    from quadproj.kernels.roots import make_roots
    from quadproj.kernels.precision import FLOAT64

    check = make_roots(FLOAT64).roots_match_coefficients
    vec8, vec11 = FLOAT64.vec8, FLOAT64.vec11

    @wp.kernel(enable_backward=False)
    def run(c: wp.array(dtype=vec11), re: wp.array(dtype=vec8), im: wp.array(dtype=vec8), out: wp.array(dtype=int)):
        i = wp.tid()
        out[i] = check(c[0], 8, re[i], im[i])

    poly = [1.1040695416100646e-21, 0.036137750451194856, -0.235309502014973, 0.652964252886555, -1.0,
            0.9117262456420973, -0.49407149504233044, 0.14703574765707234, -0.01848299957961528]
    roots = np.roots(poly[::-1])
    lost = roots.copy()
    lost[np.argmin(np.abs(roots))] = 1.0
    c = wp.array([poly + [0.0, 0.0]], dtype=vec11, device="cpu")
    re = wp.array(np.stack([roots.real, lost.real]), dtype=vec8, device="cpu")
    im = wp.array(np.stack([roots.imag, lost.imag]), dtype=vec8, device="cpu")
    out = wp.zeros(2, dtype=int, device="cpu")
    wp.launch(run, 2, inputs=[c, re, im, out], device="cpu")
    assert out.numpy().tolist() == [1, 0]


# F54 (tenth session, a scan of the F51 geometry beyond paraboloids; fixed): a COP 1e6 sizes up inside an unbounded
# hyperboloid or a cone cut below its apex, 0.3 of the wall's radius off the axis, points 0.02-0.5 sizes from their
# reflections near the COP's height. In the mirror's own size the degree-8 polynomial's roots there (the heights of
# the reflections, all within a few sizes of one another 1e6 sizes from the frame's origin) came out as a cluster
# spread by the coefficients' rounding, and every solver and the numpy baseline lost the nearest reflection of
# 73-100% of the points (returning a reflection off the far wall, VALID). Fix: the F51 rule for every mirror that
# reaches infinity (Mirror.reaches_infinity): the call's length scale is at least 1e-3 of the COP's distance from
# the centred frame's origin. The scan (tests/test_fuzz_scans.py, docs/reliability.md F54): 703 of 100,238 pairs
# lost before, 185 after, mostly on slim sheets and paraboloids, points within ~1% of the wall's radius: none since
# P's foot point is seeded (the next test).
F54_MIRRORS = {  # raw (A, b, c): x^2 + y^2 + A z^2 + b z - c = 0, and its clip (canonical)
    "two_sheet_b_over_a_1": ((-1.0, 0.0, -1.0), (0.0, np.inf)),
    "two_sheet_b_over_a_0.1": ((-0.01, 0.0, -0.01), (0.0, np.inf)),
    "one_sheet": ((-1.0, 0.0, 1.0), (-np.inf, np.inf)),
    "cone_cut_below": ((-np.tan(0.5) ** 2, 0.0, 0.0), (1.0, np.inf)),
}


@pytest.mark.parametrize("name", sorted(F54_MIRRORS))
def test_f54_a_cop_far_inside_an_unbounded_mirror_keeps_the_nearest_reflection(name):
    params, clip = F54_MIRRORS[name]
    scene = fz.Scene("raw", params, clip, 1.0, 0.0, "inside", (0.0, 0.0, 0.0))
    mirror = scene.mirror()
    assert mirror.reaches_infinity
    size = mirror.centred()[1].size  # the unit of traced_pairs (the mirror's own size)
    height = 1e6 * size
    scene = scene.replace(cop_canonical=(0.3 * np.sqrt(mirror.radius_squared(height)), 0.0, height))
    frame = Frame(mirror, scene.cop())
    assert frame.size == pytest.approx(1e-3 * np.linalg.norm(scene.cop() - [0.0, 0.0, mirror.centred()[0]]))
    points, truth = fz.traced_pairs(scene, 100, 0, distance=(0.02, 0.5),
                                    z_range=(0.9 * height / size, 1.1 * height / size))
    assert len(points) >= 50
    assert check_rows(frame, truth, points, scene.cop()).ok.all()
    tol = fz.agreement_tolerance(frame, truth)
    every = quadproj.forward_project(points, scene.cop(), mirror, device="cpu", all_solutions=True)
    error = np.where(every.valid, np.linalg.norm(every.mirror_points - truth[:, None], axis=2), np.inf).min(axis=1)
    assert (error <= tol).all(), f"{(error > tol).sum()} of {len(points)} lost"
    # the default's answer is the shortest path: the traced one or another no longer
    default = quadproj.forward_project(points, scene.cop(), mirror, device="cpu")
    assert default.valid.all()
    checked = check_rows(frame, default.mirror_points, points, scene.cop())
    assert checked.ok.all()
    assert (checked.path <= check_rows(frame, truth, points, scene.cop()).path + tol).all()


# F54's rest (fixed by a seed): a paraboloid (f = 0.25) seen from 1e3 sizes up inside it, 9.5 units off the axis
# (the wall's radius there: 31.6), P 0.42 units inside the wall. The polynomial's roots near the COP's height came
# out as six on a circle of radius 2.7 around z = 999.3 (the traced reflection at 999.44), and the kernels and the
# numpy baseline returned only the far wall's two reflections (60 and 1000 units away). Fix: P's foot point on the
# mirror is seeded where P lies within NEAR_FRACTION of |P - COP| of it (kernels/forward.py: seeds_next_to_surface).
F54_PARABOLOID = Mirror(0.0, -1.0, 0.0)
F54_COP = [0.3 * np.sqrt(1000.0), 0.0, 1000.0]
F54_POINT = [-20.238321159305457, 23.737258986097004, 999.4921078216647]
F54_NEAREST = [-20.44910962427863, 24.11054654444314, 999.4845390975238]


@pytest.mark.parametrize("project", ["kernels", "baseline"])
def test_f54_a_point_next_to_the_wall_far_inside_a_paraboloid_keeps_its_reflection(project):
    frame = Frame(F54_PARABOLOID, F54_COP)
    points, nearest = np.array([F54_POINT]), np.array([F54_NEAREST])
    assert check_rows(frame, nearest, points, F54_COP).ok.all()  # a true reflection, the shortest path
    if project == "kernels":
        result = quadproj.forward_project(points, F54_COP, F54_PARABOLOID, device="cpu")
    else:
        result = forward_project_numpy(points, F54_COP, F54_PARABOLOID)
    assert result.valid.all()
    assert np.linalg.norm(result.mirror_points - nearest) <= fz.agreement_tolerance(frame, nearest)[0]


# F55 (F54's other side): a paraboloid seen from 300 sizes up inside it, the COP 0.1 units from the wall (radius
# 80), P 1.1% of |P - COP| from the wall. Of its five images the kernels and the numpy baseline found four (one next
# to the COP and one next to P, from their foot points), not the one between them (the roots near the COP's height
# one cluster again). Fix: where P and the COP both lie within NEAR_FRACTION of |P - COP| of the mirror, the
# midpoint's foot point is seeded too (kernels/forward.py: seeds_next_to_surface).
F55_PARABOLOID = Mirror(0.0, -4.642229296853912, 0.0)
F55_COP = [-0.9276938964743362, 79.89846435828836, 1379.915618759037]
F55_POINT = [41.16417537302087, 68.04899779145315, 1379.657225244761]
F55_BETWEEN = [22.468676214634716, 76.81113199882878, 1379.680106305862]


@pytest.mark.parametrize("project", ["kernels", "baseline"])
def test_f55_all_solutions_finds_the_reflection_between_a_cop_and_a_point_next_to_the_wall(project):
    frame = Frame(F55_PARABOLOID, F55_COP)
    points, between = np.array([F55_POINT]), np.array([F55_BETWEEN])
    assert check_rows(frame, between, points, F55_COP).ok.all()  # a true reflection
    if project == "kernels":
        every = quadproj.forward_project(points, F55_COP, F55_PARABOLOID, device="cpu", all_solutions=True)
    else:
        every = forward_project_numpy(points, F55_COP, F55_PARABOLOID, all_solutions=True)
    found = every.mirror_points[every.valid]
    assert len(found) == 5
    assert np.linalg.norm(found - between, axis=1).min() <= fz.agreement_tolerance(frame, between)[0]
    assert check_rows(frame, found, np.repeat(points, len(found), axis=0), F55_COP).ok.all()


# F56 (eleventh session's long fuzz, test (e)): a two-sheet hyperboloid of needle-like sheets (A = -1e-9; the tips
# 1698 units either side of the centre, radius of curvature 1.7e-6 units) seen from a COP on the axis near the
# centre. Each point reflects at both tips; the lower one is the shorter path. The roots of its reflection are a near
# double pair whose rounding (QR's, and numpy's in the baseline) put their seed circle four radii of curvature out,
# and the polish diverged: the QR solver and the numpy baseline returned the upper tip (the longer path) as the
# answer. Fix: a COP on the axis of a mirror with a sharp vertex (kernels/forward.py: has_sharp_vertex) also gets
# the vertices as seeds (seeds_at_normal_incidence).
F56_NEEDLES = Mirror(-1e-09, 0.0, -0.0028835084509394324)
F56_COP = [0.0, 0.0, -0.09518501646705887]
F56_POINTS = [[-79.38417874243204, 547.4919488437744, -236.33818388590228],
              [247.19790333972534, 578.5047398439827, -65.93002426031042],
              [-179.36020646608225, -353.3005857667792, -113.66640180816977]]


@pytest.mark.parametrize("project", ["aberth", "qr", "realroots", "baseline"])
def test_f56_a_cop_on_the_axis_between_needle_tips_sees_the_nearer_tip(project):
    points = np.array(F56_POINTS)
    frame = Frame(F56_NEEDLES, F56_COP)
    if project == "baseline":
        every = forward_project_numpy(points, F56_COP, F56_NEEDLES, all_solutions=True)
        default = forward_project_numpy(points, F56_COP, F56_NEEDLES)
    else:
        every = quadproj.forward_project(points, F56_COP, F56_NEEDLES, device="cpu", all_solutions=True,
                                         solver=project, fast_path=False)
        default = quadproj.forward_project(points, F56_COP, F56_NEEDLES, device="cpu", solver=project,
                                           fast_path=False)
    assert every.valid.sum(axis=1).tolist() == [2, 2, 2]  # one reflection at each tip
    tips = every.mirror_points[:, :2, 2]
    assert np.allclose(np.sort(tips, axis=1), [[-1698.0896475, 1698.0896475]] * 3, rtol=1e-9)
    assert default.valid.all() and np.allclose(default.mirror_points[:, 2], -1698.0896475, rtol=1e-9)
    assert check_rows(frame, default.mirror_points, points, F56_COP).ok.all()


# F57 (eleventh session's long fuzz, test (a), found before it landed): the midpoint seed of F55 polished, next to a
# point 1e-8 from the mirror, into rounding-level variants of the image at P whose validity is a coin toss. Here a
# hyperboloid's upper sheet, its vertex cut away by 1e-15, seen from a COP 5.6e-5 below the vertex: the camera ray
# to the image next to P enters the sheet 7e-4 units from the COP (CAMERA_RAY_BLOCKED before the midpoint seed),
# and the midpoint's variant came out VALID with its camera ray blocked. Fix: COP and P must also lie beyond
# NEAR_DISTANCE from the mirror for the midpoint to be seeded (their foot points cover what lies nearer).
F57_SHEET = Mirror(-111.56737100582788, 0.0, -111.56737100582788, z_min=1.000000000000001, z_max=5.935184206157977)
F57_COP = [5.057624379356062e-07, 0.0, 0.9999435713488933]
F57_POINTS = [[38.25019634426566, -27.19378496345405, 4.554354749168974],
              [-35.55445434178908, -18.74600569164807, 3.934504597008972]]


@pytest.mark.parametrize("project", ["fast_path", "aberth", "qr", "baseline"])
def test_f57_no_valid_answer_with_a_blocked_camera_ray_next_to_a_point_on_the_mirror(project):
    points = np.array(F57_POINTS)
    if project == "baseline":
        result = forward_project_numpy(points, F57_COP, F57_SHEET, all_solutions=True)
    else:
        options = dict(fast_path=True) if project == "fast_path" else dict(fast_path=False, solver=project)
        result = quadproj.forward_project(points, F57_COP, F57_SHEET, device="cpu", all_solutions=True, **options)
    rows, slots = np.nonzero(result.valid)
    checked = check_rows(Frame(F57_SHEET, F57_COP), result.mirror_points[rows, slots], points[rows], F57_COP)
    assert checked.ok.all(), checked.failures()
    assert (result.status == Status.CAMERA_RAY_BLOCKED).all()  # as before the midpoint seed


# F58 (open, eleventh session's long fuzz, test (b)): a raw prolate ellipsoid 1.08e9 units long and ~1.7e4 wide
# (A = 1e-9; the call's size 5.4e8 units, the wall ~1e-5 sizes from the axis) seen from its upper vertex's end, P
# near the lower vertex: the traced reflection on the wall 9.9e8 units down is lost by every solver and the numpy
# baseline alike (all_solutions finds the two near the vertices only). A slim mirror seen lengthwise, F54's kind.
F58_ELLIPSOID = Mirror(1e-09, 1.0785772010008345, 3.150345227099357)
F58_COP = [0.0, 0.0, 1.9208342403722352]
F58_POINT = [-1.9905998117706079, 2.5662503623892965, -1078545946.387045]
F58_TRACED = [-5822.904891217937, 7506.798553320893, -987143433.9986541]


@pytest.mark.xfail(strict=True, reason="F58: a slim ellipsoid seen lengthwise, its wall's reflection lost")
def test_f58_all_solutions_finds_the_wall_of_a_slim_ellipsoid_seen_lengthwise():
    frame = Frame(F58_ELLIPSOID, F58_COP)
    points, traced = np.array([F58_POINT]), np.array([F58_TRACED])
    assert check_rows(frame, traced, points, F58_COP).ok.all()  # a true reflection
    every = quadproj.forward_project(points, F58_COP, F58_ELLIPSOID, device="cpu", all_solutions=True)
    error = np.linalg.norm(every.mirror_points[0][every.valid[0]] - traced, axis=1)
    assert error.min() <= fz.agreement_tolerance(frame, traced)[0]


# F59 (open, the same kind as F58; a 3000-example run on 305f6f5, test (b)): a raw two-sheet hyperboloid whose lower
# sheet is a tube narrowing over 1.7e4 units from radius 0.87 to a needle tip (A = -1e-9), seen from a COP on its
# axis at the open end, P 2.7e-4 units off the axis 35 units short of the tip: every solver and the baseline (on
# the kernels of 38ff6a0 too) return the tip's reflection, a path of 17,220 units, where the traced one on the wall
# 596 units before P is 17,149: the shortest-path rule broken because the wall's reflection is lost.
F59_TUBE = Mirror(-1e-09, 6.103213757513969e-05, 0.7535687467322921, z_min=-3.604722970294277)
F59_COP = [0.0, 0.0, 2.4832891812875277]
F59_POINT = [-0.00024401025881865476, 0.0001096524824733301, 17151.822402471407]
F59_TRACED = [0.11974888124922292, -0.05381233627616052, 16555.507566353077]


@pytest.mark.xfail(strict=True, reason="F59: a slim tube seen lengthwise from its axis, its wall's reflection lost")
def test_f59_the_default_is_no_longer_than_the_wall_reflection_of_a_slim_tube():
    frame = Frame(F59_TUBE, F59_COP)
    points, traced = np.array([F59_POINT]), np.array([F59_TRACED])
    truth = check_rows(frame, traced, points, F59_COP)
    assert truth.ok.all()  # a true reflection
    default = quadproj.forward_project(points, F59_COP, F59_TUBE, device="cpu")
    assert default.valid.all()
    answer = check_rows(frame, default.mirror_points, points, F59_COP)
    assert answer.ok.all()
    assert answer.path[0] <= truth.path[0] + fz.agreement_tolerance(frame, traced)[0]


# F60 (open, minor; the last 3000-example run, test (d)): a cone whose coefficients sit near underflow (B = -6.3e-154,
# C = 5.2e-306: B^2 + 4 A C is 0 to rounding, a cone) stops being one when every length is scaled by 2^-18: C s^2 is
# subnormal (7.6e-317), B^2 + 4 A C no longer cancels, is_cone turns False, and a point with no reflection changes
# status, NOT_A_REFLECTION -> OFF_MIRROR. Only the status of a point with no valid reflection changes.
F60_CONE = (-0.018866333896361265, -6.275838361396401e-154, 5.219104484572256e-306, -2868.3631146496386,
            -78.71610652658362)
F60_COP = [0.0, -4261.265975153585, -9534.351065555615]
F60_POINT = [54297.04392032836, 63843.8323501742, -73771.68253212137]


@pytest.mark.xfail(strict=True, reason="F60: a cone's coefficients made subnormal by a scaling: no longer a cone")
def test_f60_a_scaling_near_underflow_keeps_a_cone_a_cone():
    A, B, C, z_min, z_max = F60_CONE
    statuses = []
    for s in (1.0, 2.0 ** -18):
        mirror = Mirror(A, B * s, C * s * s, z_min=z_min * s, z_max=z_max * s)
        assert mirror.is_cone
        result = quadproj.forward_project(np.array([F60_POINT]) * s, np.array(F60_COP) * s, mirror, device="cpu")
        statuses.append(int(result.status[0]))
    assert statuses[0] == statuses[1]
