"""Adversarial differential checks of the certified fast path against the full solve (review of docs/fast_path.md):
clipped mirrors with the camera on a rim plane, mirrors far along the axis, two-sheet hyperboloids clipped near the
centre, near-degenerate A, cameras near the surface and on the axis, far and non-finite points. Known differences
(the full solve's) are kept out of the random part."""

import numpy as np
import pytest

import quadproj
from quadproj.engine.forward import forward_project_warp
from quadproj.reference.groundtruth import trace_backward

from .conftest import check_reflections

M = quadproj.Mirror
CASES = [
    # (mirror, cop)
    (M.sphere(1.0, z_min=0.0), (2.0, 0.3, 0.0)),                      # camera exactly on the rim plane
    (M.sphere(1.0, z_min=-0.3, z_max=0.4), (1.5, -0.7, 0.1)),         # band, camera level with it
    (M.sphere(1.0, z_min=-0.3, z_max=0.4), (1.5, -0.7, 2.0)),         # band seen from above: full solve alone
    (M.ellipsoid(1.0, 0.4, z_min=-0.2, z_max=0.3), (0.2, 1.6, 0.3)),  # both ends clipped, camera on the top rim
    (M.ellipsoid(0.5, 2.0, center_z=1e3), (0.4, 0.1, 1e3 + 2.5)),     # far along the axis
    (M.paraboloid(-0.5, vertex_z=-1e3, z_min=-1e3 - 2.0), (0.3, 0.1, -1e3 + 3.0)),   # opens down
    (M.paraboloid(0.5, vertex_z=50.0, z_max=52.0), (0.3, 0.1, 49.0)),  # opens up, camera below the vertex
    (M.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0), (0.0, 0.0, 2.0)),  # COP on the axis
    (M(M.hyperboloid(1.0, 0.8).A, 0.0, M.hyperboloid(1.0, 0.8).C, -0.5, 3.0), (0.2, 0.3, -2.0)),  # clip in the gap
    (M(1.0 + 1e-9, 0.0, 1.0, z_min=-0.5), (0.3, 0.2, 3.0)),
    (M(1e-9, 1.0, 0.0, z_min=-2.0), (0.3, 0.1, 3.0)),
    (M.sphere(1e-3), (1e-3, 2e-3, 5e-4)),                             # tiny
    (M.sphere(1e4, center_z=-2e4), (1e4, 3e3, -5e3)),                 # huge
    (M.sphere(1.0), (0.0, 1.0 + 1e-6, 0.0)),                          # camera 1e-6 from the surface
]


def points_for(mirror, cop, seed):
    rng = np.random.default_rng(seed)
    s = mirror.size
    z0 = mirror.centred()[0]
    parts = [rng.uniform(-4, 4, (400, 3)) * s + [0, 0, z0],
             np.stack([np.zeros(20), np.zeros(20), z0 + rng.uniform(-4, 4, 20) * s], 1),
             np.array([[np.nan, 0, 0], [np.inf, 1, 0], [0, -np.inf, 1]])]
    for kw in ({"distance": (0.05, 20.0)}, {"min_incidence_deg": 80.0}, {"distance": (1e3, 1e5)}):
        p, _ = trace_backward(mirror, cop, 300, seed=seed, **kw)
        parts.append(p)
    return np.concatenate(parts)


@pytest.mark.parametrize("k", range(len(CASES)))
def test_fast_path_matches_full_solve_adversarial(k):
    mirror, cop = CASES[k]
    pts = points_for(mirror, cop, seed=100 + k)
    full = quadproj.forward_project(pts, cop, mirror, device="cpu", fast_path=False)
    fast = quadproj.forward_project(pts, cop, mirror, device="cpu")
    axial = (full.status == quadproj.Status.DEGENERATE) & fast.valid  # documented difference
    np.testing.assert_array_equal(fast.valid[~axial], full.valid[~axial])
    both = fast.valid & full.valid
    np.testing.assert_allclose(fast.mirror_points[both], full.mirror_points[both], atol=1e-9 * mirror.size, rtol=0)
    proved = np.isin(fast.status, [quadproj.Status.OFF_MIRROR, quadproj.Status.NOT_A_REFLECTION])
    assert np.all((fast.status == full.status) | (proved & ~full.valid) | axial)
    assert np.all(check_reflections(fast.mirror_points[fast.valid], pts[fast.valid], cop, mirror))
    split = forward_project_warp(quadproj.core.device.warp().array(pts, dtype=quadproj.core.device.warp().vec3d, device="cpu"),
                                 cop, mirror, schedule="split")
    np.testing.assert_array_equal(split["valid"].numpy().astype(bool), fast.valid)
    np.testing.assert_array_equal(split["status"].numpy(), fast.status)


def test_certificates_are_used_on_the_clipped_cases():
    mirror, cop = CASES[0]  # camera on the rim plane: the fast path must run (and certify most traced points)
    assert mirror.sees_only_the_outside(cop)
    pts, _ = trace_backward(mirror, cop, 2000, seed=5)
    wp = quadproj.core.device.warp()
    cert = forward_project_warp(wp.array(pts, dtype=wp.vec3d, device="cpu"), cop, mirror)["certified"].numpy()
    assert np.mean(cert == 1) > 0.99
    assert not CASES[2][0].sees_only_the_outside(CASES[2][1])  # the band seen from above: concave inside visible


def test_point_at_the_cop():
    # a retro-reflection: the full solve's polynomial vanishes there, its normal-incidence seeds find the foot point
    mirror, cop = M.sphere(1.0), np.array([0.3, 0.2, 3.0])
    pts = np.array([cop, cop + [1e-12, 0, 0]])
    full = quadproj.forward_project(pts, cop, mirror, device="cpu", fast_path=False)
    fast = quadproj.forward_project(pts, cop, mirror, device="cpu")
    np.testing.assert_array_equal(fast.valid, full.valid)
    assert full.valid.all()
    np.testing.assert_allclose(full.mirror_points, np.tile(cop / np.linalg.norm(cop), (2, 1)), atol=1e-9)


@pytest.mark.parametrize("mirror, cop, point", [
    (M.ellipsoid(1.0, 0.03), (0.5, 0.0, 1e8), (0.0, 0.0, -0.97e8)),
    (M.sphere(1.0), (0.5, 0.0, 1e11), (0.0, 0.0, -1e11)),
])
def test_far_points_through_the_solid(mirror, cop, point):
    # the camera ray grazes the solid and enters it within blocking_tol of M (COP and P both just behind the
    # tangent plane): segment_blocked now counts such a merged crossing, so the full solve rejects it too
    pts = np.array([point])
    full = quadproj.forward_project(pts, cop, mirror, device="cpu", fast_path=False)
    fast = quadproj.forward_project(pts, cop, mirror, device="cpu")
    assert not fast.valid[0] and not full.valid[0]
