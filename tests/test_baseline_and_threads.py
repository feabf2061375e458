"""The Warp kernel and the numpy baseline agree point by point; threaded CPU launches equal one launch."""
import numpy as np
import pytest

import quadproj
from quadproj.reference.baseline import forward_project_numpy
from quadproj.reference.groundtruth import trace_backward

from .conftest import CONFIGURATIONS, IDS


def random_points(mirror, cop, n, seed):
    """Half anywhere in a box around the mirror (many without reflection), half near ground-truth points."""
    rng = np.random.default_rng(seed)
    s = mirror.size
    box = rng.uniform(-3 * s, 3 * s, size=(n - n // 2, 3))
    seen, _ = trace_backward(mirror, cop, n // 2, seed=seed, distance=(0.02, 2.0))
    return np.concatenate([box, seen + rng.normal(scale=0.05 * s, size=seen.shape)])


@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS, ids=IDS)
def test_kernel_equals_numpy_baseline(name, mirror, cop, convex):
    points = random_points(mirror, cop, 3000, seed=7)
    points[::97] = np.nan
    # the numpy baseline is the full solve's twin (the fast path's own equivalence: tests/test_fast_path.py)
    warp_result = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=True, fast_path=False)
    numpy_result = forward_project_numpy(points, cop, mirror, all_solutions=True)
    same_count = warp_result.count == numpy_result.count
    assert same_count.mean() >= 0.999
    both = warp_result.valid & numpy_result.valid & same_count[:, None]
    assert both.sum() > 100
    np.testing.assert_allclose(warp_result.mirror_points[both], numpy_result.mirror_points[both],
                               atol=1e-9 * mirror.size)
    assert (warp_result.status == numpy_result.status).mean() >= 0.99


def test_threaded_cpu_launches_equal_one_launch():
    name, mirror, cop, convex = CONFIGURATIONS[4]
    points = random_points(mirror, cop, 40000, seed=8)
    one = quadproj.forward_project(points, cop, mirror, device="cpu", threads=1, all_solutions=True)
    two = quadproj.forward_project(points, cop, mirror, device="cpu", threads=2, all_solutions=True)
    three = quadproj.forward_project(points, cop, mirror, device="cpu", threads=3, all_solutions=True)
    for other in (two, three):
        np.testing.assert_array_equal(one.mirror_points, other.mirror_points)  # bit-identical, NaN included
        np.testing.assert_array_equal(one.valid, other.valid)
        np.testing.assert_array_equal(one.status, other.status)


def test_numpy_baseline_input_checks():
    with pytest.raises(ValueError, match="points must have shape"):
        forward_project_numpy(np.zeros((2, 2)), (0, 0, 3.0), quadproj.Mirror.sphere(1.0))
    result = forward_project_numpy(np.zeros((0, 3)), (0, 0, 3.0), quadproj.Mirror.sphere(1.0))
    assert result.mirror_points.shape == (0, 3)


def test_warp_array_entry_point_equals_numpy_entry_point():
    import warp as wp

    from quadproj.engine.forward import forward_project_warp

    name, mirror, cop, convex = CONFIGURATIONS[0]
    points = random_points(mirror, cop, 2000, seed=9)
    out = forward_project_warp(wp.array(points, dtype=wp.vec3d, device="cpu"), cop, mirror, all_solutions=True)
    best, flag, code, many, many_flag = (out[k] for k in ("mirror_points", "valid", "status", "all_points",
                                                          "all_valid"))
    reference = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=True)
    np.testing.assert_array_equal(many.numpy(), reference.mirror_points)
    np.testing.assert_array_equal(code.numpy(), reference.status)
    np.testing.assert_array_equal(flag.numpy().astype(bool), reference.valid[:, 0])
    assert best.shape == (2000,) and many_flag.shape == (2000, quadproj.MAX_SOLUTIONS)
