"""The certified fast path: same answers as the full solve everywhere, and it does certify convex mirrors."""
import math

import numpy as np
import pytest

import quadproj
from quadproj.benchmark.cases import CASES
from quadproj.engine.forward import forward_project_warp
from quadproj.reference.groundtruth import trace_backward

from .conftest import AXIAL_Z, CONFIGURATIONS, GRAZING_COP, IDS, check_reflections

CERTIFIABLE = {"sphere", "sphere_shifted", "ellipsoid", "paraboloid_convex", "hyperboloid_convex", "near_sphere",
               "near_paraboloid", "cylinder"}


def scene_points(mirror, cop, seed, **trace):
    """Traced ground-truth points plus random points in a box around the mirror (many have no reflection,
    some lie inside the mirror's solid) and a few non-finite rows."""
    rng = np.random.default_rng(seed)
    traced, _ = trace_backward(mirror, cop, 3000, seed=seed, **trace)
    box = rng.uniform(-4.0, 4.0, (3000, 3)) * mirror.size
    bad = np.array([[np.nan, 0.0, 1.0], [np.inf, 1.0, 0.0]])
    return np.concatenate([traced, box, bad])


def assert_same_as_full_solve(points, cop, mirror, **options):
    full = quadproj.forward_project(points, cop, mirror, device="cpu", fast_path=False, **options)
    fast = quadproj.forward_project(points, cop, mirror, device="cpu", fast_path=True, **options)
    np.testing.assert_array_equal(fast.valid, full.valid)
    # where the fast path proves that there is no reflection it says OFF_MIRROR (beyond the rim) or
    # NOT_A_REFLECTION (segment COP-P through the solid); the full solve may name another reason (the largest
    # code among its rejected roots)
    same_status = fast.status == full.status
    proved_none = np.isin(fast.status, [quadproj.Status.OFF_MIRROR, quadproj.Status.NOT_A_REFLECTION])
    assert np.all(same_status | (proved_none & (full.count == 0)))
    np.testing.assert_allclose(fast.mirror_points, full.mirror_points, atol=1e-9 * mirror.size, rtol=0)
    return fast, full


@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS, ids=IDS)
def test_same_answers_as_the_full_solve_off_axis(name, mirror, cop, convex):
    points = scene_points(mirror, cop, seed=11, distance=(0.5, 5.0) if convex else (0.02, 0.5))
    fast, _ = assert_same_as_full_solve(points, cop, mirror)
    assert np.all(check_reflections(fast.mirror_points[fast.valid], points[fast.valid], cop, mirror))


@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS, ids=IDS)
def test_same_answers_on_the_axis_and_in_the_plane_of_cop_and_axis(name, mirror, cop, convex):
    axial = (0.0, 0.0, AXIAL_Z.get(name, cop[2]))
    assert_same_as_full_solve(scene_points(mirror, axial, seed=12), axial, mirror)
    phi = math.atan2(cop[1], cop[0])
    in_plane = scene_points(mirror, cop, seed=13, azimuths=[phi, phi + math.pi])
    assert_same_as_full_solve(in_plane, cop, mirror)


@pytest.mark.parametrize("name, mirror, cop, convex", [c for c in CONFIGURATIONS if c[3]],
                         ids=[c[0] for c in CONFIGURATIONS if c[3]])
def test_same_answers_near_grazing(name, mirror, cop, convex):
    cop = GRAZING_COP.get(name, cop)
    points, _ = trace_backward(mirror, cop, 3000, seed=14, min_incidence_deg=80.0, max_incidence_deg=89.5)
    assert_same_as_full_solve(points, cop, mirror)


def test_same_all_solutions_and_jacobians():
    mirror, cop = CASES["hyperboloid_convex"].mirror_and_cop
    points = scene_points(mirror, cop, seed=15)
    assert_same_as_full_solve(points, cop, mirror, all_solutions=True)
    fast, full = assert_same_as_full_solve(points, cop, mirror, jacobians=True)
    for name in ("d_m_d_points", "d_m_d_cop", "d_m_d_mirror"):
        np.testing.assert_allclose(getattr(fast, name), getattr(full, name), rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("name, mirror, cop, convex", [c for c in CONFIGURATIONS if c[0] in CERTIFIABLE],
                         ids=[c[0] for c in CONFIGURATIONS if c[0] in CERTIFIABLE])
def test_fast_path_certifies_convex_mirrors(name, mirror, cop, convex):
    points, _ = trace_backward(mirror, cop, 5000, seed=16)
    out = forward_project_warp(quadproj.core.device.warp().array(points, dtype=quadproj.core.device.warp().vec3d,
                                                            device="cpu"), cop, mirror, fast_path=True)
    certified = out["certified"].numpy().astype(bool)
    if mirror.convex_solid_side() is None:  # the cylinder: no point has a given normal; the full solve runs
        assert out["certified"].shape == (1,)
        return
    assert certified.mean() >= 0.999  # measured 99.975-99.998%
    assert np.all(out["valid"].numpy()[certified] == 1)


def test_concave_views_skip_the_fast_path():
    mirror, cop = CASES["paraboloid_concave"].mirror_and_cop  # camera inside the solid
    assert mirror.convex_solid_side() == 0.0 and mirror.solid_contains(cop)
    wp = quadproj.core.device.warp()
    out = forward_project_warp(wp.array(np.ones((10, 3)), dtype=wp.vec3d, device="cpu"), cop, mirror,
                               fast_path=True)
    assert out["certified"].shape == (1,)


@pytest.mark.parametrize("mirror, side", [
    (quadproj.Mirror.sphere(1.0), 0.0),
    (quadproj.Mirror.ellipsoid(1.0, 0.6), 0.0),
    (quadproj.Mirror.paraboloid(0.5), 0.0),
    (quadproj.Mirror.paraboloid(-0.5, z_min=-2.0), 0.0),
    (quadproj.Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0), -1.0),
    (quadproj.Mirror.hyperboloid(1.0, 0.8, sheet="upper", z_rim=3.0), 1.0),
    (quadproj.Mirror(-0.64, 0.0, -0.64), None),  # both sheets (no clip range)
    (quadproj.Mirror(-0.5, 0.0, 1.0), None),  # one sheet
    (quadproj.Mirror.cone(0.5, nappe="lower", z_rim=-2.0), None),
    (quadproj.Mirror(0.0, 0.0, 1.0, z_min=-1.0, z_max=1.0), None),  # cylinder
])
def test_convex_solid_side_and_inner_focus(mirror, side):
    assert mirror.convex_solid_side() == side
    focus = mirror.inner_focus_z()
    if side is None:
        assert focus is None and not mirror.solid_contains((0.0, 0.0, 0.0))
        return
    assert mirror.solid_contains((0.0, 0.0, focus))  # the start's reference point lies inside the solid
    assert not mirror.solid_contains((10.0 * mirror.size, 0.0, focus))


def test_paraboloid_focus_is_its_focus():
    mirror = quadproj.Mirror.paraboloid(0.5, vertex_z=1.0)  # focal length 0.5
    vertex_z = mirror.C / mirror.B
    assert abs(abs(mirror.inner_focus_z() - vertex_z) - 0.5) < 1e-12


@pytest.mark.parametrize("value", ["yes", 1, 0.0])
def test_bad_fast_path_argument(value):
    with pytest.raises(ValueError, match="fast_path"):
        quadproj.forward_project([[1.0, 2.0, 3.0]], (0.3, 0.2, 3.0), quadproj.Mirror.sphere(1.0), fast_path=value)


def test_a_band_seen_through_its_openings_takes_the_full_solve():
    # a spherical band -0.5 <= z <= 0.5 seen from below it: the camera sees the outside and, through the lower
    # opening, the concave inside, so a point can have two valid reflections and the uniqueness proof fails
    mirror, cop = quadproj.Mirror.sphere(1.0, z_min=-0.5, z_max=0.5), (2.0, 0.1, -1.5)
    assert not mirror.sees_only_the_outside(cop)
    assert mirror.sees_only_the_outside((2.0, 0.1, 0.3))
    points = np.array([[2.0, -0.1, 1.5], [1.8, 0.3, 1.4]])
    many = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=True, fast_path=False)
    np.testing.assert_array_equal(many.count, [2, 2])  # outside (x > 0) and inside (x < 0)
    assert np.all(many.mirror_points[:, 0, 0] > 0.9) and np.all(many.mirror_points[:, 1, 0] < -0.9)
    assert_same_as_full_solve(points, cop, mirror, all_solutions=True)
    rng = np.random.default_rng(17)
    assert_same_as_full_solve(rng.uniform(-3.0, 3.0, (5000, 3)), cop, mirror, all_solutions=True)


@pytest.mark.parametrize("mirror, inside, outside", [
    (quadproj.Mirror.sphere(1.0, z_min=0.0), (1.5, 0.0, -1.0), (1.5, 0.0, 0.5)),
    (quadproj.Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0), (0.5, 0.0, -4.0), (0.2, 0.3, 2.0)),
    (quadproj.Mirror.paraboloid(-0.5, z_min=-2.0), (3.0, 0.0, -3.0), (0.3, 0.1, 3.0)),
])
def test_sees_only_the_outside(mirror, inside, outside):
    assert not mirror.sees_only_the_outside(inside)
    assert mirror.sees_only_the_outside(outside)
    assert not mirror.sees_only_the_outside((0.0, 0.0, mirror.inner_focus_z()))  # inside the solid


@pytest.mark.parametrize("name", ["sphere", "ellipsoid", "hyperboloid_convex", "paraboloid_concave", "cylinder"])
def test_split_schedule_gives_the_fused_answers(name):
    _, mirror, cop, _ = next(c for c in CONFIGURATIONS if c[0] == name)
    points = scene_points(mirror, cop, seed=18)
    wp = quadproj.core.device.warp()
    on_device = wp.array(points, dtype=wp.vec3d, device="cpu")
    fused = forward_project_warp(on_device, cop, mirror)
    split = forward_project_warp(on_device, cop, mirror, schedule="split")
    for key in ("valid", "status", "certified"):
        np.testing.assert_array_equal(split[key].numpy(), fused[key].numpy(), err_msg=key)
    np.testing.assert_allclose(split["mirror_points"].numpy(), fused["mirror_points"].numpy(), atol=1e-12, rtol=0)


def test_split_schedule_refuses_what_it_cannot_give():
    mirror, cop = CASES["sphere"].mirror_and_cop
    for options in (dict(schedule="split", jacobians=True), dict(schedule="split", all_solutions=True),
                    dict(schedule="parallel")):
        with pytest.raises(ValueError, match="schedule"):
            forward_project_warp(np.ones((4, 3)), cop, mirror, **options)


def test_points_whose_reflection_lies_beyond_the_rim_are_certified_invalid():
    # the hyperboloid's lower sheet clipped at z = -3: points low enough reflect only below the rim
    mirror, cop = CASES["hyperboloid_convex"].mirror_and_cop
    whole, _ = trace_backward(quadproj.Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-30.0), cop, 4000, seed=19,
                              z_range=(-8.0, -3.5))
    wp = quadproj.core.device.warp()
    out = forward_project_warp(wp.array(whole, dtype=wp.vec3d, device="cpu"), cop, mirror)
    certified = out["certified"].numpy()
    assert np.mean(certified == 2) > 0.9
    assert not out["valid"].numpy()[certified == 2].any()
    assert np.all(out["status"].numpy()[certified == 2] == quadproj.Status.OFF_MIRROR)
    full = quadproj.forward_project(whole, cop, mirror, device="cpu", fast_path=False)
    assert not full.valid[certified == 2].any()


def test_points_hidden_behind_the_solid_are_certified_invalid():
    # the segment from the COP to these points passes through the sphere: no valid reflection can exist
    mirror, cop = CASES["sphere"].mirror_and_cop
    rng = np.random.default_rng(20)
    behind = np.asarray(cop) + rng.uniform(1.5, 3.0, (2000, 1)) * (
        -np.asarray(cop) + rng.normal(scale=0.05, size=(2000, 3)))  # through the centre, past it
    inside = rng.uniform(-0.5, 0.5, (500, 3))
    points = np.concatenate([behind, inside])
    wp = quadproj.core.device.warp()
    out = forward_project_warp(wp.array(points, dtype=wp.vec3d, device="cpu"), cop, mirror)
    certified = out["certified"].numpy()
    assert np.mean(certified == 3) > 0.95
    assert np.all(out["status"].numpy()[certified == 3] == quadproj.Status.NOT_A_REFLECTION)
    full = quadproj.forward_project(points, cop, mirror, device="cpu", fast_path=False)
    assert not full.valid.any()
