"""Implicit-function Jacobians of the reflection point against central finite differences of the solver."""
import numpy as np
import pytest

from quadproj.reference.baseline_camera import project_numpy

import quadproj
from quadproj.reference.groundtruth import trace_backward

from .conftest import CONFIGURATIONS, IDS


def solve(points, cop, mirror):
    return quadproj.forward_project(points, cop, mirror, device="cpu").mirror_points


@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS, ids=IDS)
def test_reflection_point_jacobians_match_finite_differences(name, mirror, cop, convex):
    points, _ = trace_backward(mirror, cop, 400, seed=21, max_incidence_deg=70.0,
                               distance=(0.5, 3.0) if convex else (0.05, 0.5))
    result = quadproj.forward_project(points, cop, mirror, device="cpu", jacobians=True)
    ok = result.valid
    assert ok.sum() > 50
    h = 1e-6 * mirror.size
    numeric_p = np.stack([(solve(points + h * e, cop, mirror) - solve(points - h * e, cop, mirror)) / (2 * h)
                          for e in np.eye(3)], axis=2)
    numeric_c = np.stack([(solve(points, np.asarray(cop) + h * e, mirror) - solve(points, np.asarray(cop) - h * e,
                                                                                   mirror)) / (2 * h)
                          for e in np.eye(3)], axis=2)
    numeric_m = []
    for k, step in enumerate((1e-7, 1e-7 * mirror.size, 1e-7 * mirror.size ** 2)):
        coeffs = np.array([mirror.A, mirror.B, mirror.C])
        up, down = coeffs.copy(), coeffs.copy()
        up[k] += step
        down[k] -= step
        plus = solve(points, cop, quadproj.Mirror(*up, mirror.z_min, mirror.z_max))
        minus = solve(points, cop, quadproj.Mirror(*down, mirror.z_min, mirror.z_max))
        numeric_m.append((plus - minus) / (2 * step))
    numeric_m = np.stack(numeric_m, axis=2)
    # compare where the finite differences themselves are trustworthy (all four solves valid and smooth)
    smooth = ok & np.all(np.isfinite(numeric_p), axis=(1, 2)) & np.all(np.isfinite(numeric_c), axis=(1, 2)) \
        & np.all(np.isfinite(numeric_m), axis=(1, 2))
    if mirror.is_cone:  # the apex is a singular point of the surface: derivatives blow up next to it
        smooth &= np.linalg.norm(result.mirror_points - [0, 0, mirror.apex_z], axis=1) > 0.05 * mirror.size
    assert smooth.sum() > 0.8 * ok.sum()
    for which, analytic, numeric in (("P", result.d_m_d_points, numeric_p), ("COP", result.d_m_d_cop, numeric_c),
                                     ("ABC", result.d_m_d_mirror, numeric_m)):
        scale = np.abs(numeric[smooth]).max(axis=(1, 2), keepdims=True) + 1e-12
        rel = np.abs(analytic[smooth] - numeric[smooth]) / scale
        assert np.percentile(rel, 99) <= 1e-5, (name, which)
        assert np.all(np.isnan(analytic[~ok]))


def test_jacobians_need_single_solutions():
    name, mirror, cop, convex = CONFIGURATIONS[0]
    with pytest.raises(ValueError, match="jacobians=True needs all_solutions=False"):
        quadproj.forward_project(np.zeros((1, 3)), cop, mirror, device="cpu", jacobians=True, all_solutions=True)


def _perturbed(cat, k, step):
    """A copy of the catadioptric camera with parameter k (PARAMETER_NAMES order) moved by step."""
    from quadproj import CatadioptricCamera, Mirror, PinholeCamera
    from quadproj.geometry.pinhole import rodrigues

    cam, mirror = cat.camera, cat.mirror
    R, t, K, dist = cam.R.copy(), cam.t.copy(), cam.K.copy(), cam.dist.copy()
    Rm, tm = cat.mirror_R.copy(), cat.mirror_t.copy()
    coeffs = np.array([mirror.A, mirror.B, mirror.C])
    e = np.eye(3)
    if k < 3:
        R = rodrigues(step * e[k]) @ R
    elif k < 6:
        t = t + step * e[k - 3]
    elif k < 10:
        index = [(0, 0), (1, 1), (0, 2), (1, 2)][k - 6]
        K[index] += step
    elif k < 15:
        dist[k - 10] += step
    elif k < 18:
        Rm = rodrigues(step * e[k - 15]) @ Rm
    elif k < 21:
        tm = tm + step * e[k - 18]
    else:
        coeffs[k - 21] += step
    return CatadioptricCamera(Mirror(*coeffs, mirror.z_min, mirror.z_max),
                              PinholeCamera(K, cam.width, cam.height, dist, R, t), Rm, tm)


@pytest.mark.parametrize("name", ["sphere", "hyperboloid_convex", "paraboloid_convex", "ellipsoid"])
@pytest.mark.parametrize("dist", [False, True], ids=["no-dist", "dist"])
def test_pixel_jacobians_match_finite_differences(name, dist):
    from quadproj.camera.catadioptric import PARAMETER_NAMES

    from .test_camera import make_camera

    _, mirror, cop, convex = next(c for c in CONFIGURATIONS if c[0] == name)
    cat = make_camera(mirror, cop, dist, posed=True)
    rng = np.random.default_rng(3)
    pixels = np.column_stack([rng.uniform(100, 700, 3000), rng.uniform(100, 500, 3000)])
    rays = cat.backproject(pixels)
    points = rays.origins[rays.valid] + rng.uniform(0.5, 3.0, (rays.valid.sum(), 1)) * rays.directions[rays.valid]
    points = points[:300]
    result = cat.project(points, jacobians=True)
    ok = result.valid
    assert ok.sum() > 100 and result.d_pixels_d_params.shape == (len(points), 2, len(PARAMETER_NAMES))
    h = 1e-6 * mirror.size
    numeric = np.stack([(cat.project(points + h * e).pixels - cat.project(points - h * e).pixels) / (2 * h)
                        for e in np.eye(3)], axis=2)
    both = ok & np.all(np.isfinite(numeric), axis=(1, 2))
    rel = np.abs(result.d_pixels_d_points[both] - numeric[both]) / np.abs(numeric[both]).max(axis=(1, 2),
                                                                                               keepdims=True)
    assert np.percentile(rel, 99) <= 1e-5
    steps = [1e-7] * 3 + [1e-7 * mirror.size] * 3 + [1e-4] * 4 + [1e-7] * 5 + [1e-7] * 3 + \
            [1e-7 * mirror.size] * 3 + [1e-7, 1e-7 * mirror.size, 1e-7 * mirror.size ** 2]
    for k, step in enumerate(steps):
        plus = _perturbed(cat, k, step).project(points).pixels
        minus = _perturbed(cat, k, -step).project(points).pixels
        fd = (plus - minus) / (2 * step)
        good = both & np.all(np.isfinite(fd), axis=1)
        analytic = result.d_pixels_d_params[good, :, k]
        scale = max(np.abs(fd[good]).max(), 1.0)  # px per unit; floors a zero derivative (a sphere turning in place)
        err = np.abs(analytic - fd[good]) / scale
        assert np.percentile(err, 99) <= 1e-5, PARAMETER_NAMES[k]


@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS[:6], ids=IDS[:6])
def test_numpy_baseline_jacobians_equal_the_kernel(name, mirror, cop, convex):
    from quadproj.reference.baseline import forward_project_numpy

    points, _ = trace_backward(mirror, cop, 500, seed=22, distance=(0.5, 3.0) if convex else (0.05, 0.5))
    warp_result = quadproj.forward_project(points, cop, mirror, device="cpu", jacobians=True)
    numpy_result = forward_project_numpy(points, cop, mirror, jacobians=True)
    both = warp_result.valid & numpy_result.valid
    assert both.mean() > 0.9
    for key in ("d_m_d_points", "d_m_d_cop", "d_m_d_mirror"):
        a, b = getattr(warp_result, key)[both], getattr(numpy_result, key)[both]
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-8 * np.abs(b).max())


def test_pixel_jacobian_kernel_equals_numpy_chain_rule():
    from .test_camera import make_camera

    _, mirror, cop, convex = CONFIGURATIONS[5]
    cat = make_camera(mirror, cop, True, True)
    rng = np.random.default_rng(8)
    pixels = np.column_stack([rng.uniform(0, 799, 4000), rng.uniform(0, 599, 4000)])
    rays = cat.backproject(pixels)
    points = rays.origins[rays.valid] + 2.0 * rays.directions[rays.valid]
    warp_result = cat.project(points, jacobians=True)
    numpy_result = project_numpy(cat, points, jacobians=True)
    ok = warp_result.valid & numpy_result.valid
    assert ok.sum() > 100
    np.testing.assert_allclose(warp_result.d_pixels_d_params[ok], numpy_result.d_pixels_d_params[ok],
                               rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(warp_result.d_pixels_d_points[ok], numpy_result.d_pixels_d_points[ok],
                               rtol=1e-6, atol=1e-6)
