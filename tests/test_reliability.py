"""Regression tests for the fuzz findings (issue 12): each reproducer, fixed at its root, checked independently
(the surface equation, the law of reflection, the backward-traced ground truth), never by its own output."""
import math

import numpy as np
import pytest

import quadproj
from quadproj import Mirror, Status
from quadproj.geometry.rays import first_hit, mirror_normals

from .fuzz_strategies import Frame, check_rows


def reflection_error(m, cop, point, mirror):
    """(distance of M to the surface / size, sine of the angle between the ray bisector and the normal)."""
    m, cop, point = (np.asarray(v, dtype=np.float64) for v in (m, cop, point))
    value = m[0] ** 2 + m[1] ** 2 + mirror.A * m[2] ** 2 + mirror.B * m[2] - mirror.C
    gradient = np.hypot(np.hypot(2 * m[0], 2 * m[1]), 2 * mirror.A * m[2] + mirror.B)
    normal = mirror_normals(m[None], mirror)[0]
    bisector = (cop - m) / np.linalg.norm(cop - m) + (point - m) / np.linalg.norm(point - m)
    sine = np.linalg.norm(np.cross(bisector / np.linalg.norm(bisector), normal))
    return abs(value) / gradient, sine


def test_a_hyperboloid_far_along_its_axis_is_not_taken_for_its_cone():
    mirror = Mirror.hyperboloid(1.0, 1.0, center_z=1e6, sheet="lower", z_rim=1e6 - 3)
    assert mirror.kind == "hyperboloid" and not mirror.is_cone
    assert Mirror.cone(0.5, apex_z=1e6).is_cone and Mirror.cone(0.5, apex_z=-3e4).is_cone
    cop, point = [0.2, 0.1, 1e6 + 2], [3.0, 0.0, 1e6 - 1]
    result = quadproj.forward_project([point], cop, mirror)
    assert result.valid[0]
    distance, sine = reflection_error(result.mirror_points[0], cop, point, mirror)
    # C ~ 1e12 holds the surface to ~1e-4 (its ulp): the answer is on it to that, not b^2 = 1 off (the cone)
    assert distance < 1e-3 and sine < 1e-6


@pytest.mark.parametrize("z_max", [1e8, 1e10, 1e154, 1e300])
def test_a_clip_bound_that_cuts_nothing_sets_no_size(z_max):
    clipped, whole = Mirror.sphere(1.0, z_max=z_max), Mirror.sphere(1.0)
    assert clipped.size == whole.size == 1.0
    assert clipped.effective_bounds() == (-math.inf, math.inf)
    rng = np.random.default_rng(0)
    points = rng.uniform(-4, 4, (2000, 3))
    points = points[np.linalg.norm(points, axis=1) > 1.5]
    cop = [0.3, 0.2, 3.0]
    a = quadproj.forward_project(points, cop, clipped)
    b = quadproj.forward_project(points, cop, whole)
    np.testing.assert_array_equal(a.valid, b.valid)
    np.testing.assert_array_equal(a.status, b.status)
    np.testing.assert_allclose(a.mirror_points[a.valid], b.mirror_points[b.valid], atol=1e-12)
    assert not np.any(a.status == Status.DEGENERATE)
    # a COP 1e-3 above the pole is a good COP whatever the bound
    assert quadproj.forward_project([[3.0, 0.0, 3.0]], [0.0, 0.0, 1.001], clipped).valid[0]


def test_a_bound_that_cuts_keeps_its_effect():
    lower_sheet = Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0)  # z_max at the centre: cuts the upper
    assert lower_sheet.effective_bounds() == (lower_sheet.z_min, lower_sheet.z_max)
    band = Mirror.sphere(1.0, z_min=-0.5, z_max=0.5)
    assert band.effective_bounds() == (-0.5, 0.5)
    assert Mirror.paraboloid(0.5, z_min=-1e6, z_max=1.0).effective_bounds() == (-math.inf, 1.0)


def test_check_cop_uses_the_centred_mirror():
    # the same mirror and COP, 1e6 along the axis: a COP 1e-3 above the pole is accepted both times
    for shift in (0.0, 1e6):
        mirror = Mirror.sphere(1.0, center_z=shift)
        result = quadproj.forward_project([[3.0, 0.0, shift + 3.0]], [0.0, 0.0, shift + 1.001], mirror)
        assert result.valid[0]
    with pytest.raises(ValueError, match="must not lie on the mirror surface"):
        quadproj.forward_project([[3.0, 0.0, 0.5]], [0.0, 0.0, 1.0], Mirror.sphere(1.0, center_z=0.0))


@pytest.mark.parametrize("value", [0.5, "yes", "no", 1, None, np.array([True])])
@pytest.mark.parametrize("flag", ["all_solutions", "jacobians"])
def test_flags_must_be_booleans(flag, value):
    with pytest.raises(ValueError, match=f"{flag} must be True or False"):
        quadproj.forward_project([[3.0, 0.5, 0.2]], [0.0, 0.0, 4.0], Mirror.sphere(1.0), **{flag: value})


@pytest.mark.parametrize("distance", [1e150, 1e155, 1e200, 1e300])
def test_no_certificate_for_points_whose_squares_overflow(distance):
    # the fast path used to certify the mirror point facing the COP (unit vectors to P had vanished)
    for fast_path in (None, False):
        result = quadproj.forward_project([[distance, 0.0, 0.0]], [0.3, 0.2, 3.0], Mirror.sphere(1.0),
                                          fast_path=fast_path)
        assert not result.valid[0] and result.status[0] == Status.SOLVER_FAILED
        assert np.all(np.isnan(result.mirror_points[0]))


def test_far_points_below_the_limit_keep_their_reflection():
    near = quadproj.forward_project([[1e6, 0.0, 0.0]], [0.3, 0.2, 3.0], Mirror.sphere(1.0))
    far = quadproj.forward_project([[1e140, 0.0, 0.0]], [0.3, 0.2, 3.0], Mirror.sphere(1.0))
    assert far.valid[0]
    distance, sine = reflection_error(far.mirror_points[0], [0.3, 0.2, 3.0], [1e140, 0.0, 0.0], Mirror.sphere(1.0))
    assert distance < 1e-12 and sine < 1e-8
    np.testing.assert_allclose(far.mirror_points, near.mirror_points, atol=1e-5)  # the direction to P barely turns


@pytest.mark.parametrize("points", [[[3.0, 0.0, 0.0]], [[1e10, 0.0, 0.0]], [[1e19, 0.0, 0.0]], [[np.nan, 0, 0]]])
def test_float32_single_points_are_consistent(points):
    # with one point, the float32 full solve used to overwrite what the fast path had certified
    r32 = quadproj.forward_project(points, [0.3, 0.2, 3.0], Mirror.sphere(1.0), precision="float32")
    r64 = quadproj.forward_project(points, [0.3, 0.2, 3.0], Mirror.sphere(1.0))
    assert r32.valid[0] == np.all(np.isfinite(r32.mirror_points[0])) == (r32.status[0] == Status.VALID)
    if r64.valid[0] and abs(points[0][0]) < 1e18:
        assert r32.valid[0]
        np.testing.assert_allclose(r32.mirror_points[0], r64.mirror_points[0], atol=1e-5)


def _float32_errors(offset):
    mirror = Mirror.sphere(1.0, center_z=offset)
    cop = [0.3, 0.2, offset + 3.0]
    rng = np.random.default_rng(3)
    points = rng.uniform(-4, 4, (3000, 3)) + [0.0, 0.0, offset]
    r32 = quadproj.forward_project(points, cop, mirror, precision="float32")
    r64 = quadproj.forward_project(points, cop, mirror)
    both = r32.valid & r64.valid
    assert both.sum() > 1000 and r32.mirror_points.dtype == np.float64
    return np.linalg.norm(r32.mirror_points[both] - r64.mirror_points[both], axis=1)


@pytest.mark.parametrize("offset", [1e3, 1e5, 1e7])
def test_float32_error_does_not_grow_with_the_mirror_offset(offset):
    # measured before: 2.8e-5 radii at 1e3, 5.2e-4 at 1e5, 0.29 at 1e7 (float32 in the caller's frame)
    at_origin, moved = _float32_errors(0.0), _float32_errors(offset)
    assert np.percentile(moved, 99) <= 2 * np.percentile(at_origin, 99) + 1e-15 * offset
    assert moved.max() <= 2 * at_origin.max() + 1e-15 * offset and moved.max() < 5e-4


def test_chunked_projection_equals_the_whole(tmp_path):
    mirror = Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0)
    cop = [0.05, 0.02, 2.0]
    points = np.random.default_rng(5).uniform(-5, 5, (5003, 3)).astype(np.float32)
    points[7] = np.nan
    np.save(tmp_path / "points.npy", points)
    on_disk = np.load(tmp_path / "points.npy", mmap_mode="r")
    whole = quadproj.forward_project(points, cop, mirror, jacobians=True)
    seen = 0
    for start, stop, part in quadproj.forward_project_chunks(on_disk, cop, mirror, chunk_points=1000,
                                                             jacobians=True):
        assert start == seen and stop - start == len(part.valid) <= 1000
        np.testing.assert_array_equal(part.valid, whole.valid[start:stop])
        np.testing.assert_array_equal(part.status, whole.status[start:stop])
        np.testing.assert_array_equal(part.mirror_points, whole.mirror_points[start:stop])
        np.testing.assert_array_equal(part.d_m_d_points, whole.d_m_d_points[start:stop])
        seen = stop
    assert seen == len(points)


def test_chunked_camera_projection_equals_the_whole():
    from quadproj.cli.demo import default_camera

    camera = default_camera()
    points = np.random.default_rng(6).uniform(-5, 5, (3001, 3))
    whole = camera.project(points, jacobians=True)
    parts = list(camera.project_chunks(points, chunk_points=700, jacobians=True))
    assert [p[0] for p in parts] == list(range(0, 3001, 700))
    np.testing.assert_array_equal(np.concatenate([p[2].pixels for p in parts]), whole.pixels)
    np.testing.assert_array_equal(np.concatenate([p[2].d_pixels_d_params for p in parts]), whole.d_pixels_d_params)


@pytest.mark.parametrize("bad, match", [(np.ones((4, 2)), "shape"), (np.ones((4, 3)), "chunk_points")])
def test_chunked_projection_checks_before_the_first_chunk(bad, match):
    chunk = 0 if match == "chunk_points" else 10
    with pytest.raises(ValueError, match=match):
        next(quadproj.forward_project_chunks(bad, [0.3, 0.2, 3.0], Mirror.sphere(1.0), chunk_points=chunk))
    with pytest.raises(ValueError, match="solver"):
        next(quadproj.forward_project_chunks(np.ones((4, 3)), [0.3, 0.2, 3.0], Mirror.sphere(1.0), solver="x"))


def test_centring_keeps_a_thin_cap_that_the_move_would_round_away():
    # fuzz, 2026-12-16: a cap one ulp above a sphere's bottom vertex, centred on the top vertex (the candidate
    # nearest the origin), rounded to a single point: Mirror.centred raised "no real point"
    c = -0.6024701235061752
    mirror = Mirror.sphere(1.0, center_z=c, z_max=float(np.nextafter(c - 1.0, np.inf)))
    z0, centred = mirror.centred()
    assert centred.max_radius_squared() > 0.0
    # the same surface: the centred mirror's points, moved back, satisfy the original equation
    z = np.array([centred.z_max, centred.z_max - 1e-17])
    rho = np.sqrt(np.maximum(centred.C - centred.A * z * z - centred.B * z, 0.0))
    original = rho ** 2 + mirror.A * (z + z0) ** 2 + mirror.B * (z + z0) - mirror.C
    assert np.all(np.abs(original) < 1e-12)
    result = quadproj.forward_project([[0.5, 0.0, -5.0]], [0.1, 0.0, -3.0], mirror, device="cpu")
    assert result.status.shape == (1,)


# F17 (fixed 2026-12-16): a cone clipped nowhere but at its apex has no length of its own (Mirror.size is 1.0 in
# any unit); the call's length scale is then the COP's distance from the apex (engine.parameters.kernel_frame)
@pytest.mark.parametrize("apex_z", [0.0, -0.7])
@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e3, 1e6])
def test_scaling_an_unclipped_cone_scene_scales_the_answers(scale, apex_z):
    from quadproj.reference.groundtruth import trace_backward

    unit_cone, cop = Mirror.cone(0.5, apex_z=apex_z, nappe="lower"), np.array([0.3, 0.2, 1.5])
    traced, truth = trace_backward(unit_cone, cop, 300, seed=3, max_incidence_deg=80.0)
    others = np.random.default_rng(4).uniform(-4.0, 4.0, (300, 3))  # some with no reflection
    points = np.concatenate([traced, others])
    unit = quadproj.forward_project(points, cop, unit_cone, device="cpu")
    cone = Mirror.cone(0.5, apex_z=apex_z * scale, nappe="lower")
    assert cone.is_scale_free and cone.centred()[1].size == 1.0  # the size the kernels used before F17
    scaled = quadproj.forward_project(points * scale, cop * scale, cone, device="cpu")
    assert len(traced) > 200 and scaled.valid[:len(traced)].all()
    np.testing.assert_array_equal(scaled.valid, unit.valid)
    assert 0 < unit.valid[len(traced):].sum() < len(others)
    length = np.linalg.norm(cop - [0.0, 0.0, apex_z])  # the scene's length scale, before scaling
    # the 1e-9 target away from the apex, a singular point where M is ill-conditioned at any scale (1.6e-4 from
    # it: 4.6e-8 off for a reflection residual of 5e-13 rad)
    smooth = np.linalg.norm(truth - [0.0, 0.0, apex_z], axis=1) > 1e-2 * length
    errors = np.linalg.norm(scaled.mirror_points[:len(traced)] / scale - truth, axis=1)
    assert smooth.sum() > 200 and errors[smooth].max() <= 1e-9 * length
    both = unit.valid & scaled.valid
    assert np.linalg.norm(scaled.mirror_points[both] / scale - unit.mirror_points[both], axis=1).max() \
        <= 2e-9 * length
    assert np.isnan(scaled.mirror_points[~scaled.valid]).all()


def test_only_a_cone_clipped_at_its_apex_alone_is_scale_free():
    assert Mirror.cone(0.5, apex_z=2.0, nappe="upper").is_scale_free
    rimmed = Mirror.cone(0.5, apex_z=2.0, nappe="upper", z_rim=5.0)
    assert not rimmed.is_scale_free and rimmed.centred()[1].size == 3.0  # the rim's height above the apex
    assert not Mirror(-0.25, 0.0, 0.0, -1.0, 1.0).is_scale_free  # both nappes, clipped: it has a length
    assert not Mirror.sphere(1.0).is_scale_free and not Mirror.paraboloid(0.5).is_scale_free
    from quadproj.engine.parameters import kernel_frame

    assert kernel_frame([3.0, 0.0, 6.0], Mirror.cone(0.5, apex_z=2.0))[2] == 5.0  # |COP - apex|
    assert kernel_frame(None, rimmed)[2] == 3.0 and kernel_frame([3.0, 0.0, 6.0], rimmed)[2] == 3.0
    with pytest.raises(ValueError, match="takes its length scale from the COP"):
        kernel_frame(None, Mirror.cone(0.5))


def test_an_unclipped_paraboloid_seen_from_far_takes_its_scale_from_the_cop():
    """F51: at least FAR_COP_SCALE (1e-3) of the COP's distance from the vertex; its own size (|B| = 4f) within
    1e3 sizes, and wherever a clip bound gives it another length."""
    from quadproj.engine.parameters import kernel_frame
    from quadproj.core.tables import FAR_COP_SCALE

    mirror = Mirror(0.0, -4.0, 8.0)  # x^2 + y^2 = 4 (z + 2): f = 1, the vertex at z = -2
    assert mirror.reaches_infinity and mirror.centred()[1].size == 4.0
    assert kernel_frame([0.0, 0.0, 3.0], mirror)[2] == 4.0
    assert kernel_frame([3e5, 0.0, 4e5 - 2.0], mirror)[2] == pytest.approx(FAR_COP_SCALE * 5e5)
    assert kernel_frame(None, mirror)[2] == 4.0
    rimmed = Mirror(0.0, -4.0, 8.0, z_max=10.0)
    assert not rimmed.reaches_infinity and kernel_frame([3e5, 0.0, 4e5], rimmed)[2] == rimmed.centred()[1].size
    # clipped below only, it still opens upwards without end
    ring = Mirror(0.0, -4.0, 8.0, z_min=0.0)
    assert ring.reaches_infinity and kernel_frame([3e5, 0.0, 4e5 - 2.0], ring)[2] == pytest.approx(FAR_COP_SCALE * 5e5)
    # the mirror's own size is still checked: a focal length of 4e-262 has no square (F10)
    with pytest.raises(ValueError, match="size"):
        quadproj.forward_project([[1.0, 2.0, 3.0]], [0.0, 0.0, 1.0], Mirror(0.0, 1.6e-261, 0.0), device="cpu")
    # and so is the call's: a COP 1e200 away gives a scale of 1e197, which the error names as the call's
    with pytest.raises(ValueError, match="the call's length scale .* got 1e"):
        quadproj.forward_project([[1.0, 2.0, 3.0]], [0.0, 0.0, 1e200], Mirror.hyperboloid(1.0, 1.0), device="cpu")


@pytest.mark.parametrize("cop, match", [([0.0, 0.0, 2.0], "apex"), ([1e-200, 0.0, 2.0], "distance from the apex")])
def test_a_cop_at_the_apex_of_a_scale_free_cone_is_refused(cop, match):
    with pytest.raises(ValueError, match=match):
        quadproj.forward_project([[1.0, 0.0, 5.0]], cop, Mirror.cone(0.5, apex_z=2.0), device="cpu")


def test_the_rig_takes_a_scale_free_cone_length_from_each_cop():
    from quadproj.engine.rig import forward_project_mirrors

    scale = 1e3  # the rig's scene, in mm; each mirror alone in m
    angles, apexes = (0.5, 0.7), (0.0, 2.0)
    cops = np.array([[0.3, 0.2, 1.5], [-0.4, 0.1, 3.0]])
    points = np.random.default_rng(5).uniform(-4.0, 4.0, (2, 200, 3))
    cones = [Mirror.cone(a, apex_z=z * scale, nappe="lower") for a, z in zip(angles, apexes)]
    rig_points, rig_valid, _ = forward_project_mirrors(points * scale, cops * scale, cones, device="cpu")
    for m, (angle, apex) in enumerate(zip(angles, apexes)):
        alone = quadproj.forward_project(points[m], cops[m], Mirror.cone(angle, apex_z=apex, nappe="lower"),
                                         device="cpu")
        assert 0 < alone.valid.sum() < 200
        np.testing.assert_array_equal(rig_valid[m], alone.valid)
        np.testing.assert_allclose(rig_points[m][alone.valid] / scale, alone.mirror_points[alone.valid], rtol=0,
                                   atol=2e-9 * np.linalg.norm(cops[m] - [0.0, 0.0, apex]))


# issue 12, fourth session (F3, F21 and what their fixes found) ------------------------------------------------
def test_float32_hands_a_reflection_next_to_the_point_to_float64():
    """P 1.7e-6 sizes from a paraboloid: float32 knows the direction to P only to eps32 / 6e-6, and kept an M 5.8e-4
    sizes from the reflection (valid, by its rounding allowance) until such answers went to float64."""
    mirror = Mirror(0.0, -919.7956239262471, -21150599.744846854)
    cop, point = [0.0, 0.0, 22116.53903267705], [[815.7818321632826, 362.4331319471349, 23861.22932885378]]
    r64 = quadproj.forward_project(point, cop, mirror, device="cpu")
    r32 = quadproj.forward_project(point, cop, mirror, device="cpu", precision="float32")
    assert r64.valid[0] and r32.valid[0]
    distance, sine = reflection_error(r64.mirror_points[0], cop, point[0], mirror)
    assert distance < 1e-12 and sine < 1e-6
    assert np.linalg.norm(r32.mirror_points[0] - r64.mirror_points[0]) <= 1e-5 * mirror.centred()[1].size


# the kernels' frame (issue 12, F7, F8, F14, F22, F24, F26, F27; fixed 2026-12-16) ---------------------------------
def test_the_kernels_frame_is_where_the_mirror_is_smallest():
    """Mirror.centred takes the candidate origin with the smallest size: a sphere's centre, not its nearer vertex
    (size 2r there); a near-paraboloid's vertex, not its centre 5e8 away; a one-sided cylinder's rim. An
    ellipsoid's size counts its kept poles; an unclipped cylinder stays put."""
    z0, centred = Mirror.sphere(1.0, center_z=-2.9364123791651546).centred()
    assert z0 == -2.9364123791651546 and centred == Mirror(1.0, 0.0, 1.0) and centred.size == 1.0
    z0, centred = Mirror(1e-9, 1.0, 0.0, z_min=-2.0).centred()
    assert z0 == 0.0 and centred.size == 2.0  # the clip height below the vertex
    assert Mirror(0.0, 0.0, 1.0, z_min=1e6).centred() == (1e6, Mirror(0.0, 0.0, 1.0, z_min=0.0))
    assert Mirror.ellipsoid(1.0, 50.0).size == 50.0 and Mirror.ellipsoid(50.0, 1.0).size == 50.0
    assert Mirror.ellipsoid(1.0, 50.0, z_min=-1.0, z_max=1.0).size < 1.01  # a band about the equator: its rims
    z0, centred, scale = Mirror(0.0, 0.0, 4.0).working_frame(np.array([3.0, 0.0, 1e3]))
    assert z0 == 0.0 and scale == 2.0  # no place along its axis: each point solved at its own height (F36)


# F29 (fixed 2026-12-16): a clip bound within rounding of a pole opened a hole there (radius sqrt(2 R ulp)) that an
# axial camera ray went through; the reflection at the far vertex behind it came back valid. Such a bound cuts
# nothing (Mirror.effective_bounds allows the rounding of the poles, Mirror.extent_rounding).
@pytest.mark.parametrize("offset", [0.0, 1e6])
def test_a_bound_one_ulp_inside_a_pole_opens_no_hole(offset):
    a, h = 104.97393446424762, 41.116235474074934  # the long fuzz run's oblate ellipsoid, scaled
    bottom = offset - h
    mirror = Mirror.ellipsoid(a, h, center_z=offset, z_min=float(np.nextafter(bottom, np.inf)))
    assert mirror.effective_bounds() == (-math.inf, math.inf)
    cop = np.array([5.2e-8, 0.0, offset - 493.3])
    points = np.array([[0.0, 0.0, offset - 34.8], [0.0, 0.0, offset + 26.6], [0.0, 0.0, offset - 483.8]])
    result = quadproj.forward_project(points, cop, mirror, device="cpu")
    # the camera ray up the axis meets the closed ellipsoid first at its bottom vertex: no valid M above it
    t = first_hit(cop[None], np.array([[0.0, 0.0, 1.0]]), Mirror.ellipsoid(a, h, center_z=offset))[0]
    assert cop[2] + t == pytest.approx(bottom, abs=1e-6 * a)
    assert np.all(result.mirror_points[result.valid, 2] <= bottom + 1e-6 * a)
    assert not result.valid[:2].any()  # inside the ellipsoid: the bottom vertex reflects downwards only
    # (at an offset of 1e6 the coefficients hold the vertex only to ~1e-5: C ~ 1e16)
    vertex = mirror.extent()[0]
    assert result.valid[2] and result.mirror_points[2, 2] == pytest.approx(vertex, abs=1e-9 * a + 1e-10 * offset)


def test_a_bound_just_inside_a_pole_still_cuts():
    mirror = Mirror.sphere(1.0, z_min=-1.0 + 1e-6)  # a real hole of radius 1.4e-3 at the bottom vertex
    assert mirror.effective_bounds()[0] == -1.0 + 1e-6
    result = quadproj.forward_project([[0.0, 0.0, 0.5]], [0.0, 0.0, -3.0], mirror, device="cpu")
    assert result.valid[0] and result.mirror_points[0, 2] == pytest.approx(1.0)  # seen from inside, through it
    paraboloid = Mirror.paraboloid(0.5, z_min=float(np.nextafter(0.0, 1.0)))
    assert paraboloid.effective_bounds() == (-math.inf, math.inf)


# fuzz long run, 2026-12-16: a COP 1.8e-10 (and 1e-10) from the apex of a cone clipped only there, 8e5 up the axis:
# the apex's height -B/2A is known to an ulp (1.2e-10), so the call's length (the COP's distance from the apex) is
# rounding; answers came back valid with the COP and the point on opposite sides of the exact cone
@pytest.mark.parametrize("apex_z, distance", [(816083.9944863783, 1.7554150257776934e-10), (816083.9944863783, 1e-3),
                                              (100.0, 1e-10)])
def test_a_cop_within_rounding_of_a_far_apex_is_refused(apex_z, distance):
    mirror = Mirror.cone(1.201504809638376, apex_z=apex_z, nappe="lower", z_rim=None)
    assert mirror.is_scale_free
    with pytest.raises(ValueError, match="farther from the cone's apex"):
        quadproj.forward_project([[-731.5, 0.0, apex_z + 1465.7]], [distance, 0.0, apex_z], mirror, device="cpu")


def test_a_cop_well_away_from_a_far_apex_is_projected():
    apex_z = 816083.9944863783
    mirror = Mirror.cone(1.201504809638376, apex_z=apex_z, nappe="lower", z_rim=None)
    result = quadproj.forward_project([[-7.3, 0.0, apex_z + 14.7], [3.0, 1.0, apex_z - 9.0]], [1.0, 0.0, apex_z],
                                      mirror, device="cpu")
    assert result.status.shape == (2,)
    for m, p, ok in zip(result.mirror_points, [[-7.3, 0.0, apex_z + 14.7], [3.0, 1.0, apex_z - 9.0]], result.valid):
        if ok:  # on the cone (to the rounding of its coefficients at 8e5) and obeying the law of reflection
            surface, sine = reflection_error(m, [1.0, 0.0, apex_z], p, mirror)
            assert surface <= 1e-6 and sine <= 1e-6


# fuzz long run, 2026-12-16: a needle-like hyperboloid (b/a = 0.06) far up the axis, centred at its centre, had
# size b^2/a (sqrt|C|), 16x less than its vertex's distance: the full solve said NOT_A_REFLECTION for the valid
# reflections the fast path found. Its size now counts its kept vertices (Mirror._own_length)
@pytest.mark.parametrize("offset", [0.0, 495.876642670329])
def test_a_needle_hyperboloid_is_sized_by_its_vertex(offset):
    a, b = 0.06262573709719371, 0.06262573709719371 * 0.0626257372958873
    mirror = Mirror.hyperboloid(a, b, center_z=offset)
    assert mirror.centred()[1].size == pytest.approx(a)
    cop = np.array([-0.05414319611123526, 0.19321988589554379, offset + 0.0395069376])
    points = np.array([[-0.013699086839194251, 0.14388621561561069, offset - 0.2368350],
                       [-0.04679061706369175, 0.2187042624215901, offset - 0.1884020],
                       [0.00776287193081448, -0.19881911789496906, offset - 0.0837402]])
    frame = Frame(mirror, cop)
    for options in ({}, dict(fast_path=False), dict(fast_path=False, solver="qr")):
        result = quadproj.forward_project(points, cop, mirror, device="cpu", **options)
        assert result.valid.all(), (options, result.status)
        assert check_rows(frame, result.mirror_points, points, cop).ok.all()


# long fuzz run on this branch, 2026-12-16: refine_reflection, given more and shorter steps, walked a candidate onto a
# cone's apex, where the gradient vanishes and the normal is arbitrary: a 'reflection' there came back valid with
# P and the COP on opposite sides of the cone. It takes no step onto a point where the gradient vanishes.
def test_no_reflection_is_valid_at_a_cone_apex():
    mirror = Mirror(-0.4090919389163404, -490.57731876589236, 147073.36101821135, z_min=-602.5929913278196,
                    z_max=-599.5929913278196)
    cop = np.array([9.959516461615258e-10, 0.0, -595.5726803502178])
    points = np.array([[0.0, 0.0, -602.191752606411], [0.0, 0.0, -603.3156947942763]])
    for options in ({}, dict(fast_path=False), dict(solver="qr")):
        result = quadproj.forward_project(points, cop, mirror, device="cpu", **options)
        if result.valid.any():
            assert check_rows(Frame(mirror, cop), result.mirror_points[result.valid], points[result.valid], cop).ok.all()
        apex = np.linalg.norm(result.mirror_points - [0.0, 0.0, mirror.apex_z], axis=1)
        assert not np.any(result.valid & (apex < 1e-6))


# issue 12, F33 / F34 (fixed 2026-12-16, sixth session): refine_reflection's Gauss-Newton takes the miss's analytic
# Jacobian, and polish_reflection refines where the residual over its weakest slope is large. The analytic slopes
# (here those of the numpy baseline, which mirrors kernels/reflection.py: reflection_miss_slope) against central
# differences of the miss itself, M kept on the mirror, at the traced M of both reproducers (normalised frame)
@pytest.mark.parametrize("A, m, cop, point, weakest", [
    (-4548.672879181183, [-538.0144457849701, 5165.506083942144, 77.01053441920229],
     [20.37128681685011, -28.174755338047564, -0.447477802649082],
     [-538.3618613062266, 5168.737479794604, 77.05871006285166], 5.45e-5),  # F33: size 67.44
    (-6.5257828232280035, [2.780432759104155, 12.372532318799527, 5.0638236387595335],
     [0.1450005707676315, 5.0468090086843755, 2.2150052301730163],
     [6.557253992903784, 22.830079746504484, 9.463970736383162], 1.56e-6),  # F34: size 2.5546
], ids=["F33", "F34"])
def test_the_miss_slopes_are_its_derivatives(A, m, cop, point, weakest):
    from quadproj.reference import baseline

    size = Mirror(A, 0.0, A, z_min=0.0).size  # x^2 + y^2 + A z^2 - A = 0: an upper sheet, vertex at z = 1
    m, cop, point = (np.array([x]) / size for x in (m, cop, point))
    C = A / size ** 2
    m = baseline._onto_mirror(m, A, 0.0, C)
    e1, e2 = baseline._tangent_basis(m, A, 0.0)
    columns = []
    for e in (e1, e2):
        h = 1e-6
        ahead = baseline._reflection_miss(baseline._onto_mirror(m + h * e, A, 0.0, C), cop, point, A, 0.0)
        behind = baseline._reflection_miss(baseline._onto_mirror(m - h * e, A, 0.0, C), cop, point, A, 0.0)
        difference = (ahead - behind) / (2 * h)
        slope = baseline._miss_slope(m, cop, point, A, 0.0, e)
        assert np.linalg.norm(slope - difference) <= 1e-6 * np.linalg.norm(difference)
        columns.append(difference[0])
    smallest = np.linalg.svd(np.stack(columns, axis=1), compute_uv=False)[-1]
    assert smallest == pytest.approx(weakest, rel=0.01)
    assert baseline.weakest_miss_slope(m, cop, point, A, 0.0)[0] == pytest.approx(smallest, rel=1e-4)


# issue 12, sixth session (F21): a COP within the axial switch (1e-7 sizes) but off the axis is solved by both the
# general and the axial equation (kernels/forward.py: reflections_near_axis). The axial one alone merged two images
# sqrt(offset) apart (F21, tests/test_fuzz_findings.py); the general one alone finds nothing for a COP within rounding
# of a sphere's centre, where every reflection is at normal incidence and only the axial branch has the seeds.
@pytest.mark.parametrize("offset", [0.0, 1e-20, 1e-17, 1e-12, 1e-8, 1e-7, 2e-7])
def test_a_cop_next_to_a_spheres_centre_sees_every_point_at_normal_incidence(offset):
    from quadproj.reference.baseline import forward_project_numpy

    mirror = Mirror.sphere(1.0)
    cop = np.array([offset * 0.6, offset * 0.8, 0.0])
    points = np.random.default_rng(7).uniform(-0.8, 0.8, (60, 3))
    points = points[np.linalg.norm(points, axis=1) < 0.95]  # inside: each one's M is its direction from the centre
    for result in (quadproj.forward_project(points, cop, mirror, device="cpu"),
                   quadproj.forward_project(points, cop, mirror, device="cpu", solver="qr"),
                   forward_project_numpy(points, cop, mirror)):
        assert result.valid.all()
        assert check_rows(Frame(mirror), result.mirror_points, points, cop).ok.all()
        expected = points / np.linalg.norm(points, axis=1, keepdims=True)
        np.testing.assert_allclose(result.mirror_points, expected, rtol=0, atol=1e-6)


def _meridian_images(focal_length, cop_x, cop_z, point_xz, x_lo, x_hi, samples=4001):
    """Reflection points (x, 0, x^2 / 4f) on the paraboloid x^2 + y^2 = 4 f z in the plane y = 0 of a COP
    (cop_x, 0, cop_z) and a point P (x, 0, z), in x_lo..x_hi: the sign changes of the 2D law of reflection (the
    reflected camera ray crossed with the direction to P), bisected. Independent of the library's solver."""
    def miss(x):
        m = np.stack([x, x * x / (4 * focal_length)], -1)
        n = np.stack([-x / (2 * focal_length), np.ones_like(x)], -1)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        to_cop, to_p = np.array([cop_x, cop_z]) - m, np.asarray(point_xz) - m
        to_cop /= np.linalg.norm(to_cop, axis=-1, keepdims=True)
        to_p /= np.linalg.norm(to_p, axis=-1, keepdims=True)
        r = 2 * np.sum(to_cop * n, -1, keepdims=True) * n - to_cop
        return r[..., 0] * to_p[..., 1] - r[..., 1] * to_p[..., 0]

    xs = np.linspace(x_lo, x_hi, samples)
    values = miss(xs)
    images = []
    for i in np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:])):
        a, b = xs[i], xs[i + 1]
        for _ in range(60):
            c = 0.5 * (a + b)
            a, b = (c, b) if np.sign(miss(np.array(c))) == np.sign(miss(np.array(a))) else (a, c)
        x = 0.5 * (a + b)
        images.append(np.array([x, 0.0, x * x / (4 * focal_length)]))
    return images


@pytest.mark.parametrize("cop_x", [4.452455842877518e-09, 1e-8, 3e-8, 1e-7])
def test_a_cop_in_the_axial_band_keeps_the_images_of_both_equations(cop_x):
    """F21's scene with the COP 2.7e-9..6e-8 sizes off the axis: P lies next to the fold where two images are
    born, ~sqrt(offset) apart; both are found (kernel and numpy baseline), and no valid row fails the check."""
    from quadproj.reference.baseline import forward_project_numpy

    f = 0.40817894514043473
    mirror, cop = Mirror.paraboloid(f), np.array([cop_x, 0.0, 0.001])
    point = np.array([-1.0444035693496374, 0.0, 0.8681452250219439])
    images = _meridian_images(f, cop_x, 0.001, point[[0, 2]], -0.7840, -0.7810)
    assert len(images) == 2 and 2e-5 < np.linalg.norm(images[0] - images[1]) < 1e-3
    frame = Frame(mirror, cop)
    assert check_rows(frame, images, [point] * 2, cop).ok.all()
    for result in (quadproj.forward_project([point], cop, mirror, device="cpu", all_solutions=True),
                   quadproj.forward_project([point], cop, mirror, device="cpu", all_solutions=True, solver="qr"),
                   forward_project_numpy([point], cop, mirror, all_solutions=True)):
        found = result.mirror_points[0][result.valid[0]]
        assert check_rows(frame, found, [point] * len(found), cop).ok.all()
        for image in images:
            assert np.min(np.linalg.norm(found - image, axis=1)) <= 2e-9 * frame.size


def test_a_point_on_the_axis_with_a_cop_in_the_axial_band_keeps_the_ring_rule():
    """The long fuzz run on this branch (2026-12-16): a paraboloid-like quadric (A = 1e-9) 100 sizes down the axis,
    the COP 1.8e-9 sizes off it, points on the axis. Solved both ways, the general equation split the ring that
    reflects them into images that Aberth found and QR did not (0.65..1.1 sizes apart); with the point within the
    switch of the axis too, the axial solve alone decides (its ring rule): the same answers from every solver."""
    mirror = Mirror(1e-09, 2.0000002, -197.28184598707594, z_min=-100.56437411769018)
    cop = [3.6644200365061047e-09, 0.0, -102.00001]
    points = np.array([[0.0, 0.0, -99.59799363365049], [0.0, 0.0, -100.28608652226626], [0.0, 0.0, -100.5124713534425]])
    results = [quadproj.forward_project(points, cop, mirror, device="cpu", fast_path=False, solver=solver)
               for solver in ("aberth", "qr")]
    np.testing.assert_array_equal(results[0].status, results[1].status)
    np.testing.assert_array_equal(results[0].valid, results[1].valid)
    assert (results[0].status[:2] == Status.DEGENERATE).all()  # a whole ring reflects them
    valid = results[0].valid
    assert check_rows(Frame(mirror), results[0].mirror_points[valid], points[valid], cop).ok.all()
    np.testing.assert_allclose(results[0].mirror_points[valid], results[1].mirror_points[valid], rtol=0, atol=1e-9)
