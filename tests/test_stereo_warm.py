"""The plane sweep's fast forms against independent references: the samples warm-started along each ray
(kernels/stereo_warm.py) against CatadioptricCamera.project at every depth, and the running-box-sum costs
(kernels/stereo_cost.py) against ZNCC and variance summed window by window in plain Python."""
import numpy as np
import pytest

import quadproj
from quadproj.engine.stereo import costs_of_samples, sweep_costs, sweep_samples
from quadproj.stereo import rigs
from quadproj.stereo.sweep import grey
from quadproj.stereo.view_rays import depth_rays

CAMERA = dict(width=640, height=480, focal=440.0)


def _ramps(pinhole):
    """Grey images (2, H, W) whose value is the pixel's u and v: a bilinear sample of them is the pixel."""
    v, u = np.mgrid[0:pinhole.height, 0:pinhole.width].astype(np.float32)
    return np.stack([u, v])


@pytest.mark.parametrize("make", [rigs.four_balls, rigs.off_axis_hyperboloids])
def test_warm_started_samples_are_the_exact_projection_at_every_depth(make):
    """Many close depths (each warm-started from the last two), rays that leave the hyperboloids' rims along the
    way (the certificate refuses or proves no reflection; the whole projection runs) and a cone (no fast path)."""
    rig = make(**CAMERA)
    pinhole = rig.camera
    cone = quadproj.CatadioptricCamera(quadproj.Mirror.cone(np.radians(60), nappe="upper", z_rim=0.05), pinhole,
                                       mirror_R=rigs.axis_rotation([0.1, -0.1, 1.0]), mirror_t=(0.0, 0.05, 0.5))
    cameras = list(rig.mirrors) + [cone]
    view = rigs.view_behind(rig, width=16, height=12, fov_degrees=110)
    rays, _ = depth_rays(view)
    depths = 1.0 / np.linspace(1 / 0.3, 1 / 3.0, 40)
    ramps = _ramps(pinhole)
    u = sweep_samples(view.center, rays, depths, cameras, np.zeros(len(cameras), np.int32), ramps, device="cpu")
    v = sweep_samples(view.center, rays, depths, cameras, np.ones(len(cameras), np.int32), ramps, device="cpu")
    points = (view.center + depths[None, :, None] * rays[:, None, :]).reshape(-1, 3)
    for m, camera in enumerate(cameras):
        expected = camera.project(points)
        got_valid = np.isfinite(u[:, :, m].ravel())
        np.testing.assert_array_equal(got_valid, expected.valid, err_msg=f"mirror {m}")
        inner = expected.valid & np.all((expected.pixels > 0) & (expected.pixels < [pinhole.width - 1,
                                                                                   pinhole.height - 1]), axis=1)
        assert inner.sum() > 100, f"mirror {m} shows too few of the test points"
        got = np.column_stack([u[:, :, m].ravel(), v[:, :, m].ravel()])[inner]
        np.testing.assert_allclose(got, expected.pixels[inner], atol=1e-3)  # float32 ramps: 6e-5 px at u = 640
    # the test must reach both sides of the hyperboloids' rims along a ray
    if make is rigs.off_axis_hyperboloids:
        seen = np.isfinite(u[:, :, : len(rig.mirrors)])
        assert np.any(seen.any(axis=1) & ~seen.all(axis=1))


def _python_costs(samples, height, width, window, cost):
    """The window costs of samples (P, D, M), one window at a time: 1 - mean ZNCC over the pairs whose common
    pixels number at least half the window (flat pairs left out), or the mean variance across mirrors."""
    half, need = window // 2, max(2, (window * window + 1) // 2)
    count, n_depths, mirrors = samples.shape
    out = np.full((count, n_depths), np.nan)
    grid = samples.reshape(height, width, n_depths, mirrors)
    for row in range(height):
        for col in range(width):
            patch = grid[max(row - half, 0):row + half + 1, max(col - half, 0):col + half + 1].reshape(
                -1, n_depths, mirrors)
            for d in range(n_depths):
                values = patch[:, d].astype(np.float64)
                if cost == "variance":
                    rows = [r[np.isfinite(r)] for r in values]
                    spreads = [np.var(r) for r in rows if len(r) >= 2]
                    if len(spreads) >= need:
                        out[row * width + col, d] = np.mean(spreads)
                    continue
                scores = []
                for i in range(mirrors):
                    for j in range(i + 1, mirrors):
                        both = np.isfinite(values[:, i]) & np.isfinite(values[:, j])
                        a, b = values[both, i], values[both, j]
                        if len(a) >= need and a.std() > 1e-6 and b.std() > 1e-6:
                            scores.append(np.corrcoef(a, b)[0, 1])
                if scores:
                    out[row * width + col, d] = 1.0 - np.mean(scores)
    return out


@pytest.mark.parametrize("cost", ["zncc", "variance"])
@pytest.mark.parametrize("window", [3, 5])
def test_box_sum_costs_equal_window_by_window_sums(cost, window):
    rng = np.random.default_rng(7)
    height, width, n_depths, mirrors = 9, 11, 4, 4
    samples = rng.random((height * width, n_depths, mirrors)).astype(np.float32)
    samples[rng.random(samples.shape) < 0.2] = np.nan  # mirrors that do not see a point
    samples[:, 1, 2] = 0.25  # a flat mirror at one depth: its pairs do not count there
    samples[: 3 * width, 3, :3] = np.nan  # top rows seen by one mirror only
    got, seen_by = costs_of_samples(samples, (height, width), window=window, cost=cost, device="cpu")
    expected = _python_costs(samples, height, width, window, cost)
    np.testing.assert_array_equal(np.isfinite(got), np.isfinite(expected))
    np.testing.assert_allclose(got[np.isfinite(got)], expected[np.isfinite(expected)], atol=2e-5)
    np.testing.assert_array_equal(seen_by, np.isfinite(samples).sum(axis=2))
    assert np.isfinite(got).mean() > 0.5


def test_cpu_threads_do_not_change_the_costs():
    """The CPU sweep cuts the pixels (samples) and the depths (costs) by thread: the answer is the same."""
    rig = rigs.off_axis_hyperboloids(**CAMERA)
    view = rigs.view_behind(rig, width=20, height=14)
    rays, _ = depth_rays(view)
    image = np.random.default_rng(3).random((1, 480, 640, 3)).astype(np.float32)
    depths = 1.0 / np.linspace(1 / 0.5, 1 / 2.0, 9)
    answers = [sweep_costs(view.center, rays, (view.height, view.width), depths, list(rig.mirrors),
                           np.zeros(3, np.int32), grey(image), window=5, cost="zncc", device="cpu", threads=threads)
               for threads in (1, 3)]
    np.testing.assert_array_equal(answers[0][0], answers[1][0])
    np.testing.assert_array_equal(answers[0][1], answers[1][1])
