"""Bad input gets a clear error; points without a reflection come back invalid, never as plausible garbage."""
import math

import numpy as np
import pytest

import quadproj
from quadproj import Mirror, Status, forward_project
from quadproj.reference.groundtruth import trace_backward

SPHERE = Mirror.sphere(1.0)
COP = (0.3, 0.2, 3.0)


@pytest.mark.parametrize("points, message", [
    (np.zeros((5, 2)), r"points must have shape \(N, 3\); got \(5, 2\)"),
    (np.zeros(3), r"points must have shape \(N, 3\); got \(3,\)"),
    (np.zeros((2, 3, 1)), r"points must have shape \(N, 3\)"),
    ([["a", "b", "c"]], r"points must be real numbers"),
    (np.ones((2, 3), dtype=complex), r"points must be real numbers"),
    (np.ones((2, 3), dtype=bool), r"points must be real numbers"),
    (np.ma.masked_array(np.ones((2, 3)), mask=[[1, 0, 0], [0, 0, 0]]), "must not have masked entries"),
])
def test_wrong_point_shapes(points, message):
    with pytest.raises(ValueError, match=message):
        forward_project(points, COP, SPHERE, device="cpu")


def test_shape_error_carries_expected_and_actual():
    with pytest.raises(quadproj.core.errors.ShapeError) as info:
        forward_project(np.zeros((4, 4)), COP, SPHERE, device="cpu")
    assert info.value.expected == "(N, 3)" and info.value.actual == (4, 4)


@pytest.mark.parametrize("cop, message", [
    ((np.nan, 0.0, 3.0), "cop must be finite"),
    ((0.0, np.inf, 3.0), "cop must be finite"),
    ((0.0, 3.0), r"cop must have shape \(3,\)"),
    ((0.0, 0.0, 1.0), "cop must not lie on the mirror surface"),
    ((0.6, 0.0, 0.8), "cop must not lie on the mirror surface"),
])
def test_bad_cop(cop, message):
    with pytest.raises(ValueError, match=message):
        forward_project(np.zeros((1, 3)), cop, SPHERE, device="cpu")


def test_cop_on_the_unclipped_part_of_the_surface_is_allowed():
    mirror = Mirror.sphere(1.0, z_min=0.0)  # the lower half is not there
    result = forward_project([[2.0, 0.0, 0.5]], (0.0, 0.0, -1.0), mirror, device="cpu")
    assert result.status.shape == (1,)


@pytest.mark.parametrize("device", ["gpu", "cuda:x", "cuda:99", 3, "tpu"])
def test_bad_device(device):
    with pytest.raises(ValueError, match="device"):
        forward_project(np.zeros((1, 3)), COP, SPHERE, device=device)


def test_bad_mirror_argument_and_solver():
    with pytest.raises(ValueError, match="mirror must be a quadproj.Mirror"):
        forward_project(np.zeros((1, 3)), COP, (1.0, 0.0, 1.0), device="cpu")
    with pytest.raises(ValueError, match="solver must be one of"):
        forward_project(np.zeros((1, 3)), COP, SPHERE, device="cpu", solver="newton")


def test_empty_input():
    result = forward_project(np.zeros((0, 3)), COP, SPHERE, device="cpu")
    assert result.mirror_points.shape == (0, 3) and result.valid.shape == (0,) and result.status.shape == (0,)
    many = forward_project(np.zeros((0, 3)), COP, SPHERE, device="cpu", all_solutions=True)
    assert many.mirror_points.shape == (0, quadproj.MAX_SOLUTIONS, 3)


def test_non_finite_points_are_invalid_not_errors():
    points = np.array([[np.nan, 0, 0], [np.inf, 1, 1], [0, -np.inf, 0], [3.0, 0.5, 0.2]])
    result = forward_project(points, COP, SPHERE, device="cpu")
    np.testing.assert_array_equal(result.valid, [False, False, False, True])
    np.testing.assert_array_equal(result.status[:3], [Status.INVALID_POINT] * 3)
    assert np.all(np.isnan(result.mirror_points[:3]))


def test_points_inside_the_sphere_are_invalid():
    rng = np.random.default_rng(0)
    directions = rng.normal(size=(2000, 3))
    points = directions / np.linalg.norm(directions, axis=1, keepdims=True) * rng.uniform(0, 0.99, (2000, 1))
    result = forward_project(points, COP, SPHERE, device="cpu")
    assert not result.valid.any()
    assert np.all(np.isnan(result.mirror_points))


def test_points_in_the_shadow_are_invalid():
    # straight behind a convex sphere, close to it: no reflected ray of the visible cap gets there
    rng = np.random.default_rng(1)
    points = np.column_stack([rng.uniform(-0.3, 0.3, 500), rng.uniform(-0.3, 0.3, 500), rng.uniform(-2.0, -1.1, 500)])
    result = forward_project(points, (0.01, 0.0, 3.0), SPHERE, device="cpu")
    assert not result.valid.any()


def test_points_seen_only_beyond_the_rim_are_invalid():
    full = Mirror.hyperboloid(1.0, 0.8, sheet="lower")
    clipped = Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-2.0)
    cop = (0.2, 0.3, 2.0)
    points, true_m = trace_backward(full, cop, 4000, seed=3, z_range=(-4.0, -1.0))
    beyond = true_m[:, 2] < -2.0
    assert 100 < beyond.sum() < len(points) - 100
    result = forward_project(points, cop, clipped, device="cpu")
    assert not result.valid[beyond].any()
    assert set(result.status[beyond]) <= {Status.OFF_MIRROR, Status.NOT_A_REFLECTION, Status.NO_REAL_ROOT}
    assert result.valid[~beyond].mean() > 0.999


def test_camera_and_point_on_the_axis_reflect_at_the_vertex():
    # normal incidence along the axis: the vertex (0, 0, 1) reflects P back up (it used to be DEGENERATE)
    on_axis = [[0.0, 0.0, 5.0], [0.0, 0.0, 2.0], [0.0, 0.0, 3.0]]
    for fast_path in (None, False):
        result = forward_project(on_axis, (0.0, 0.0, 3.0), SPHERE, device="cpu", fast_path=fast_path)
        assert result.valid.all()
        np.testing.assert_allclose(result.mirror_points, [[0.0, 0.0, 1.0]] * 3, atol=1e-12)
    # the focus of a concave paraboloid: its vertex reflects a point above it; no ring does (its normals meet
    # the axis at z + 2f, above the camera)
    concave = Mirror.paraboloid(0.5, z_max=2.0)
    result = forward_project([[0.0, 0.0, 1.0]], (0.0, 0.0, 0.5), concave, device="cpu")
    assert result.valid[0]
    np.testing.assert_allclose(result.mirror_points[0], [0.0, 0.0, 0.0], atol=1e-12)


def test_a_ring_that_reflects_is_degenerate():
    # inside a sphere, a camera ray to M reflects across the axis at P: by symmetry the whole ring through M does
    cop = np.array([0.0, 0.0, 0.3])
    m = np.array([np.sin(2.0), 0.0, np.cos(2.0)])
    d = (m - cop) / np.linalg.norm(m - cop)
    reflected = d - 2 * np.dot(d, m) * m
    point = m - m[0] / reflected[0] * reflected
    assert abs(point[0]) < 1e-12 and abs(point[1]) < 1e-12
    for fast_path in (None, False):
        result = forward_project([point], cop, SPHERE, device="cpu", fast_path=fast_path)
        assert result.status[0] == Status.DEGENERATE and not result.valid[0]


def test_fast_path_resolves_the_axial_case_of_a_convex_mirror():
    # outside a convex mirror the reflection is unique (docs/fast_path.md): the vertex, certified
    result = forward_project([[0.0, 0.0, 5.0], [0.0, 0.0, 2.0]], (0.0, 0.0, 3.0), SPHERE, device="cpu")
    np.testing.assert_array_equal(result.status, [Status.VALID, Status.VALID])
    np.testing.assert_allclose(result.mirror_points, [[0.0, 0.0, 1.0]] * 2, atol=1e-12)


def test_status_codes_match_the_kernel_constants():
    from quadproj.kernels import forward as kernel

    for status in Status:
        if status.value <= 8:  # 9 and 10 come from the camera model on the host
            assert getattr(kernel, f"STATUS_{status.name}") == status.value


@pytest.mark.parametrize("args, message", [
    ((math.nan, 0.0, 1.0), "A must be a finite number"),
    ((1.0, "x", 1.0), "B must be a finite number"),
    ((0.0, 0.0, 0.0), "must not all be zero"),
    ((1.0, 0.0, -1.0), "has no real point"),
    ((0.0, 0.0, -2.0), "has no real point"),
])
def test_invalid_mirror_coefficients(args, message):
    with pytest.raises(ValueError, match=message):
        Mirror(*args)


@pytest.mark.parametrize("kwargs, message", [
    (dict(z_min=1.0, z_max=1.0), "z_min must be below z_max"),
    (dict(z_min=2.0, z_max=1.0), "z_min must be below z_max"),
    (dict(z_min=math.nan), "z_min must be a number"),
    (dict(z_min=2.0, z_max=3.0), "has no real point"),
])
def test_invalid_mirror_range(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Mirror(1.0, 0.0, 1.0, **kwargs)


@pytest.mark.parametrize("call, message", [
    (lambda: Mirror.sphere(-1.0), "radius must be positive"),
    (lambda: Mirror.sphere(math.inf), "radius must be a finite number"),
    (lambda: Mirror.ellipsoid(1.0, 0.0), "half_height must be positive"),
    (lambda: Mirror.paraboloid(0.0), "focal_length must be non-zero"),
    (lambda: Mirror.hyperboloid(1.0, 1.0, sheet="middle"), "sheet must be"),
    (lambda: Mirror.cone(math.pi / 2), "half_angle must be in"),
    (lambda: Mirror.cone(0.3, nappe="side"), "nappe must be"),
])
def test_invalid_named_constructor_parameters(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_argument_types_are_checked():
    with pytest.raises(ValueError, match="solver must be one of"):
        forward_project(np.zeros((1, 3)), COP, SPHERE, device="cpu", solver=[])
    for threads in ("a", 2.5, -1, 0, True):
        with pytest.raises(ValueError, match="threads must be a positive integer"):
            forward_project(np.zeros((1, 3)), COP, SPHERE, device="cpu", threads=threads)
    with pytest.raises(ValueError, match="A must be a finite number"):
        Mirror("1", 0.0, 1.0)
    with pytest.raises(ValueError, match="has no real point"):
        Mirror.sphere(1e-200)  # C underflows to 0: the surface would be a single point
    with pytest.raises(ValueError, match="radius / half_height"):
        Mirror.ellipsoid(1.0, 1e-200)


def test_threads_environment_variable_is_checked(monkeypatch):
    monkeypatch.setenv("QUADPROJ_THREADS", "abc")
    with pytest.raises(ValueError, match="QUADPROJ_THREADS must be a positive integer"):
        quadproj.core.device.cpu_threads()


def test_count_of_an_empty_result():
    assert forward_project(np.zeros((0, 3)), COP, SPHERE, device="cpu").count.shape == (0,)
    assert forward_project(np.zeros((0, 3)), COP, SPHERE, device="cpu", all_solutions=True).count.shape == (0,)
