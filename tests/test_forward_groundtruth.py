"""Forward projection against ground truth traced backwards, for every mirror family and camera placement."""
import math

import numpy as np
import pytest

import quadproj
from quadproj.reference.groundtruth import trace_backward

from .conftest import AXIAL_CONCAVE, AXIAL_Z, CONFIGURATIONS, GRAZING_COP, IDS, check_reflections

TARGET_RECOVERED = 0.9999
N_POINTS = 12000


def recovered_fraction(result, true_m, mirror, all_solutions):
    """Fraction of ground-truth M found within 1e-9 x mirror size.

    Within 1e-3 x size of a cone's apex the reflection point is ill-conditioned (measured: two points 4e-9
    apart both satisfy the reflection law to 1e-16 in exact arithmetic), so those ground-truth points are left
    out of the fraction; their outputs are still checked against every validity rule.
    """
    if all_solutions:
        err = np.linalg.norm(result.mirror_points - true_m[:, None], axis=2)
        err = np.nanmin(np.where(result.valid, err, np.inf), axis=1)
    else:
        err = np.where(result.valid, np.linalg.norm(result.mirror_points - true_m, axis=1), np.inf)
    counted = np.ones(len(true_m), bool)
    if mirror.is_cone:
        counted = np.linalg.norm(true_m - [0.0, 0.0, mirror.apex_z], axis=1) > 1e-3 * mirror.size
    return np.mean(err[counted] <= 1e-9 * mirror.size)


def assert_recovers(mirror, cop, convex, seed, solver="aberth", fast_path=None, **trace):
    # inside a concave mirror most reflected rays hit the mirror again: keep P close to M there
    trace.setdefault("distance", (0.5, 5.0) if convex else (0.02, 0.5))
    points, true_m = trace_backward(mirror, cop, N_POINTS, seed=seed, **trace)
    assert len(points) > N_POINTS // 20, "ground truth generator produced too few points"
    result = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=not convex, solver=solver,
                                      fast_path=fast_path)
    assert recovered_fraction(result, true_m, mirror, not convex) >= TARGET_RECOVERED
    # no valid output breaks the law of reflection (or any other rule)
    flat_m = result.mirror_points.reshape(-1, 3)
    flat_valid = result.valid.reshape(-1)
    flat_p = np.repeat(points, flat_m.shape[0] // len(points), axis=0)
    assert np.all(check_reflections(flat_m[flat_valid], flat_p[flat_valid], cop, mirror))
    assert np.all(np.isnan(flat_m[~flat_valid]))
    if convex:  # seen from outside a convex mirror there is at most one reflection
        many = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=True)
        assert many.count.max() == 1
    return result


@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS, ids=IDS)
@pytest.mark.parametrize("solver", ["aberth", "qr"])
@pytest.mark.parametrize("fast_path", [None, False], ids=["fast_path", "full_solve"])
def test_off_axis_camera(name, mirror, cop, convex, solver, fast_path):
    assert_recovers(mirror, cop, convex, seed=1, solver=solver, fast_path=fast_path)


@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS, ids=IDS)
@pytest.mark.parametrize("offset", [0.0, 1e-9, 1e-6])
def test_camera_on_or_near_the_axis(name, mirror, cop, convex, offset):
    cop_axial = (offset * mirror.size, 0.0, AXIAL_Z.get(name, cop[2]))
    assert_recovers(mirror, cop_axial, convex and name not in AXIAL_CONCAVE, seed=2)


@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS, ids=IDS)
@pytest.mark.parametrize("twist", [0.0, 1e-9, 1e-6])
@pytest.mark.parametrize("solver", ["aberth", "qr"])
def test_points_in_or_near_the_plane_of_cop_and_axis(name, mirror, cop, convex, twist, solver):
    phi = math.atan2(cop[1], cop[0])  # aim at the COP's azimuth and the opposite one (then twisted)
    assert_recovers(mirror, cop, convex, seed=3, solver=solver, azimuths=[phi + twist, phi + math.pi + twist])


@pytest.mark.parametrize("name, mirror, cop, convex", [c for c in CONFIGURATIONS if c[3]], ids=[c[0] for c in CONFIGURATIONS if c[3]])
def test_near_grazing(name, mirror, cop, convex):
    cop = GRAZING_COP.get(name, cop)
    assert_recovers(mirror, cop, convex, seed=4, min_incidence_deg=80.0, max_incidence_deg=89.5)


def test_single_answer_is_the_shortest_path_of_all_answers():
    name, mirror, cop, convex = CONFIGURATIONS[4]  # concave paraboloid: up to 5 images of one point
    points, _ = trace_backward(mirror, cop, 5000, seed=5)
    one = quadproj.forward_project(points, cop, mirror, device="cpu")
    many = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=True)
    assert many.count.max() > 1
    np.testing.assert_array_equal(one.valid, many.valid[:, 0])
    np.testing.assert_allclose(one.mirror_points[one.valid], many.mirror_points[one.valid, 0], atol=1e-12)
    path = (np.linalg.norm(many.mirror_points - np.asarray(cop), axis=2)
            + np.linalg.norm(points[:, None] - many.mirror_points, axis=2))
    ordered = np.where(many.valid[:, 1:], np.diff(path, axis=1) >= -1e-12, True)
    assert ordered.all()
    assert many.mirror_points.shape == (len(points), quadproj.MAX_SOLUTIONS, 3)


def test_cylinder_with_points_at_the_camera_height():
    # every reflection is horizontal: the four roots of F4 coincide, so seeds come from all around the circle
    mirror = quadproj.Mirror(0.0, 0.0, 1.0, z_min=-1.0, z_max=1.0)
    cop = (2.5, 0.4, 0.3)
    for z_range in [(0.3, 0.3), (0.2999, 0.3001)]:
        assert_recovers(mirror, cop, True, seed=6, z_range=z_range)


@pytest.mark.parametrize("make, cop", [
    (lambda c: quadproj.Mirror.ellipsoid(1, 0.5, center_z=c), (0.4, -0.3, 1.5)),
    (lambda c: quadproj.Mirror.hyperboloid(1.0, 0.8, center_z=c, sheet="lower", z_rim=c - 3.0), (0.2, 0.3, 2.0)),
    (lambda c: quadproj.Mirror.paraboloid(-0.5, vertex_z=c, z_min=c - 2.0), (0.3, 0.1, 3.0)),
    (lambda c: quadproj.Mirror.cone(0.5, apex_z=c, nappe="lower", z_rim=c - 2.0), (0.3, 0.2, 1.5)),
], ids=["ellipsoid", "hyperboloid", "paraboloid", "cone"])
def test_mirror_far_along_the_axis(make, cop):
    # the same scene 1000 mirror sizes up the axis: the kernels move to the mirror's centre first
    points, true_m = trace_backward(make(0.0), cop, 4000, seed=7)
    shift = np.array([0.0, 0.0, 1000.0])
    mirror = make(1000.0)
    result = quadproj.forward_project(points + shift, np.add(cop, shift), mirror, device="cpu")
    err = np.where(result.valid, np.linalg.norm(result.mirror_points - true_m - shift, axis=1), np.inf)
    assert np.mean(err <= 1e-9 * make(0.0).size) >= 0.999
    assert np.all(check_reflections(result.mirror_points[result.valid], (points + shift)[result.valid],
                                    np.add(cop, shift), mirror))


def test_far_points_are_not_seen_through_the_mirror():
    mirror, cop = quadproj.Mirror.paraboloid(0.5, z_max=2.0), (0.3, 0.1, 4.0)
    rng = np.random.default_rng(8)
    d = rng.normal(size=(3000, 3))
    points = d / np.linalg.norm(d, axis=1, keepdims=True) * 3e10
    result = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=True)
    m = result.mirror_points.reshape(-1, 3)
    v = result.valid.reshape(-1)
    p = np.repeat(points, quadproj.MAX_SOLUTIONS, axis=0)
    assert v.sum() > 100
    assert np.all(check_reflections(m[v], p[v], cop, mirror))


@pytest.mark.parametrize("mirror, cop", [
    (quadproj.Mirror.paraboloid(-0.5, z_min=-2.0), (0.0, 0.0, 1e-6)),
    (quadproj.Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0), (0.0, 0.0, -1.0 + 1e-6)),
    (quadproj.Mirror.sphere(1.0), (0.0, 0.0, 1.0 + 1e-6)),
], ids=["paraboloid", "hyperboloid", "sphere"])
def test_camera_a_micrometre_above_the_vertex(mirror, cop):
    # seeds' angles err by (seed error / distance): near the COP they are not used to reject seeds
    assert_recovers(mirror, cop, True, seed=9)
