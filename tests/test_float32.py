"""precision="float32": the float32 fast path against float64 on the same points."""
import numpy as np
import pytest

import quadproj
import quadproj.cli.demo
from quadproj.benchmark.cases import CASES
from quadproj.reference.groundtruth import trace_backward
from quadproj.core.tables import FLOAT32_TO_FLOAT64

from .conftest import CONFIGURATIONS, IDS

WIDTH_PX, FOCAL_PX = 2000, 825.0  # the demo camera's focal length scaled to a 2000 px wide image


def pinhole_pixels(mirror_points, cop, forward):
    """Pixels of an ideal pinhole at cop looking along ``forward`` (FOCAL_PX, principal point at 0)."""
    forward = forward / np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0] if abs(forward[2]) < 0.9 else [1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    d = np.asarray(mirror_points, dtype=np.float64) - np.asarray(cop)
    depth = d @ forward
    return FOCAL_PX * np.stack([d @ right / depth, d @ down / depth], axis=1)


@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS, ids=IDS)
def test_float32_agrees_with_float64(name, mirror, cop, convex):
    points, _ = trace_backward(mirror, cop, 4000, seed=21, distance=(0.5, 5.0) if convex else (0.02, 0.5))
    r64 = quadproj.forward_project(points, cop, mirror, device="cpu")
    r32 = quadproj.forward_project(points, cop, mirror, device="cpu", precision="float32")
    assert r32.mirror_points.dtype == np.float64  # float32 relative to the mirror, float64 in the caller's frame
    assert np.mean(r32.valid == r64.valid) >= 0.999
    both = r32.valid & r64.valid
    error = np.linalg.norm(r32.mirror_points[both] - r64.mirror_points[both], axis=1) / mirror.size
    assert error.max() <= 5e-4  # measured up to 1.3e-4 (sphere, near grazing); p99.9 <= 1.1e-5
    forward = np.mean(r64.mirror_points[both], axis=0) - cop  # aimed at the middle of the mirror's image
    pixels = pinhole_pixels(r64.mirror_points[both], cop, forward)
    in_view = np.all(np.abs(pixels) < WIDTH_PX / 2, axis=1)
    assert in_view.mean() > 0.5
    pixel_error = np.linalg.norm(pinhole_pixels(r32.mirror_points[both], cop, forward) - pixels, axis=1)[in_view]
    assert pixel_error.max() <= 1e-3  # the bound; measured <= 5e-4
    assert np.all(np.isnan(r32.mirror_points[~r32.valid]))


def test_float32_on_the_demo_camera_within_a_thousandth_of_a_pixel():
    camera = quadproj.cli.demo.default_camera()
    points = quadproj.cli.demo.demo_scene(20000, seed=3)
    p64 = camera.project(points, device="cpu")
    p32 = camera.project(points, device="cpu", precision="float32")
    assert np.mean(p64.valid == p32.valid) >= 0.999
    both = p64.valid & p32.valid
    scale = 2000 / camera.camera.width  # the same field of view on a 2000 px wide sensor
    assert np.max(np.abs(p32.pixels[both] - p64.pixels[both])) * scale <= 1e-3


def test_float32_handles_non_finite_points_and_misses():
    mirror, cop = CASES["sphere"].mirror_and_cop
    points = np.array([[np.nan, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.1, 0.1], [2.0, 0.5, 1.0]])
    r32 = quadproj.forward_project(points, cop, mirror, device="cpu", precision="float32")
    r64 = quadproj.forward_project(points, cop, mirror, device="cpu")
    np.testing.assert_array_equal(r32.valid, r64.valid)
    np.testing.assert_array_equal(r32.status, r64.status)


@pytest.mark.parametrize("options, message", [
    (dict(precision="float16"), "precision"),
    (dict(precision="float32", jacobians=True), "float32"),
    (dict(precision="float32", all_solutions=True), "float32"),
    (dict(precision="float32", fast_path=False), "float32"),
])
def test_float32_bad_options(options, message):
    with pytest.raises(ValueError, match=message):
        quadproj.forward_project([[1.0, 2.0, 3.0]], (0.3, 0.2, 3.0), quadproj.Mirror.sphere(1.0), **options)


@pytest.mark.parametrize("name", ["ellipsoid", "paraboloid_convex", "hyperboloid_convex", "cone_convex"])
def test_float32_full_solve_alone_on_convex_views(name):
    # the float32 polynomial solve (coefficients, roots, seeds, polish all float32) without the fast path
    from quadproj.engine.float32 import project_float32

    _, mirror, cop, _ = next(c for c in CONFIGURATIONS if c[0] == name)
    points, _ = trace_backward(mirror, cop, 4000, seed=22)
    r64 = quadproj.forward_project(points, cop, mirror, device="cpu", fast_path=False)
    m32, v32, s32 = project_float32(points, cop, mirror, None, "cpu")
    # answers float32 cannot hold (near grazing, nearly flat mirror parts) go to float64 (forward_project solves
    # them again): a few percent of these views (measured 1-4%)
    handed = s32 == FLOAT32_TO_FLOAT64
    assert np.mean(handed) < 0.1
    kept = ~handed
    assert np.mean(v32[kept] == r64.valid[kept]) >= 0.999  # measured 0.9999-1.0 on 20,000 points
    both = v32 & r64.valid
    assert np.max(np.linalg.norm(m32[both] - r64.mirror_points[both], axis=1)) / mirror.size <= 1e-4


def test_float32_takes_the_float64_solve_on_concave_views():
    # float32 roots pick the wrong image on concave mirrors (measured: 76-98% the same point), so "auto" does not
    # use them there: the answers are float64's
    _, mirror, cop, _ = next(c for c in CONFIGURATIONS if c[0] == "hyperboloid_concave")
    points, _ = trace_backward(mirror, cop, 2000, seed=23, distance=(0.02, 0.5))
    r64 = quadproj.forward_project(points, cop, mirror, device="cpu")
    r32 = quadproj.forward_project(points, cop, mirror, device="cpu", precision="float32")
    np.testing.assert_array_equal(r32.valid, r64.valid)
    np.testing.assert_array_equal(r32.mirror_points, r64.mirror_points)


def test_float32_with_the_camera_next_to_the_surface_takes_float64():
    # float32's blocking tolerance (1e-5 sizes) would call camera rays from 1e-6 above the surface blocked
    mirror, cop = quadproj.Mirror.sphere(1.0), (0.0, 1.0 + 1e-6, 0.0)
    points, _ = trace_backward(mirror, cop, 3000, seed=24)
    r64 = quadproj.forward_project(points, cop, mirror, device="cpu")
    r32 = quadproj.forward_project(points, cop, mirror, device="cpu", precision="float32")
    assert np.mean(r32.valid == r64.valid) >= 0.999


def test_float32_with_the_camera_far_from_the_mirror_takes_float64():
    """Long fuzz, ninth session: a paraboloid (f = 2, clipped below at z = 25.5: its size) seen from 2.9e5 sizes,
    float32 1.0e-3 sizes from float64 (17.7 float32 roundings of M's distance from the centre). Beyond
    FLOAT32_FARTHEST_COP (1e4 sizes) the answers are float64's; within it, float32's own (not bit for bit)."""
    from quadproj.core.tables import FLOAT32_FARTHEST_COP

    mirror = quadproj.Mirror(0.0, -7.980865491540717, -0.0, z_min=25.529295294459153)
    far = np.array([5817060.20656904, -3847780.730697111, 2507555.9961402114])
    assert np.linalg.norm(far) / mirror.size > 10 * FLOAT32_FARTHEST_COP
    for cop, same in ((far, True), (far * 3e3 / np.linalg.norm(far), False)):
        points, _ = trace_backward(mirror, cop, 500, seed=25)
        r64 = quadproj.forward_project(points, cop, mirror, device="cpu")
        r32 = quadproj.forward_project(points, cop, mirror, device="cpu", precision="float32")
        assert len(points) > 200 and r64.valid.all()
        assert np.array_equal(r32.mirror_points, r64.mirror_points, equal_nan=True) == same
