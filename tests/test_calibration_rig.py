"""quadproj.calibration with a CatadioptricRig: every mirror's hidden pose recovered from exactly projected
corners plus noise (boards seen by one mirror or several), the rig's analytic Jacobian against finite
differences, the shared pinhole's entries packed once, the projection uncertainty against Monte Carlo, and
unusable rig observations refused."""
import numpy as np
import pytest

pytest.importorskip("scipy")

from quadproj.calibration import Checkerboard, calibrate, projection_uncertainty
from quadproj.calibration.calibrate import _rig_problem
from quadproj.calibration.problem import project_unbounded
from quadproj.calibration.rig import RigLayout
from quadproj.calibration.rotations import rotation_between
from quadproj.calibration.scenes import board_poses_seen, moved_mirror
from quadproj.calibration.uncertainty import pixel_std, save_uncertainty_picture
from quadproj.camera.rig import CatadioptricRig
from quadproj.core.errors import ShapeError
from quadproj.stereo.rigs import off_axis_hyperboloids

BOARD = Checkerboard(6, 5, 0.1)
NOISE_PX = 0.1
_CACHE = {}


def scene():
    """(nominal 3-hyperboloid rig, hidden truth: each mirror 3 degrees and 3% of its size off, board poses: 4 per
    mirror that it sees whole; the other mirrors show them in part or not at all)."""
    if "scene" not in _CACHE:
        nominal = off_axis_hyperboloids(count=3)
        truth = CatadioptricRig([moved_mirror(c, tilt_deg=3.0, shift=0.03 * c.mirror.size, seed=5 + m)
                                 for m, c in enumerate(nominal.mirrors)])
        poses = [p for m in range(3) for p in board_poses_seen(truth.mirrors[m], BOARD, 4, seed=m, distance=(3, 8))]
        _CACHE["scene"] = nominal, truth, poses
    return _CACHE["scene"]


def observe_rig(rig, poses, noise_px=0.0, seed=3):
    """Per view one (rows * columns, 2) array per mirror: the corners projected exactly by ``rig`` plus noise."""
    rng = np.random.default_rng(seed)
    views = []
    for R, t in poses:
        pixels = rig.project(BOARD.corners @ R.T + t, device="cpu").pixels  # (mirrors, corners, 2), NaN: not shown
        views.append(list(pixels + rng.normal(scale=noise_px, size=pixels.shape)))
    return views


def calibrated():
    if "result" not in _CACHE:
        nominal, _, poses = scene()
        _CACHE["observations"] = observe_rig(scene()[1], poses, NOISE_PX)
        _CACHE["result"] = calibrate(nominal, BOARD, _CACHE["observations"], device="cpu")
    return _CACHE["result"], _CACHE["observations"]


def test_rig_mirror_poses_recovered_from_noisy_corners():
    nominal, truth, _ = scene()
    result, observations = calibrated()
    shown = np.array([[np.isfinite(o[:, 0]).sum() for o in view] for view in observations])  # (views, mirrors)
    assert np.any((shown > 0).sum(axis=1) == 1), "the scene must have views where only one mirror shows the board"
    assert np.any((shown > 0).sum(axis=1) >= 2), "and views where several do"
    assert isinstance(result.camera, CatadioptricRig) and len(result.camera.mirrors) == 3
    for m, (estimated, hidden, start) in enumerate(zip(result.camera.mirrors, truth.mirrors, nominal.mirrors)):
        size = hidden.mirror.size
        axis_error = np.degrees(np.linalg.norm(rotation_between(estimated.mirror_R[:, 2], hidden.mirror_R[:, 2])))
        start_error = np.degrees(np.linalg.norm(rotation_between(start.mirror_R[:, 2], hidden.mirror_R[:, 2])))
        assert start_error > 2.5  # the start is several degrees off: the solve did the work
        assert axis_error < 0.1, f"mirror {m}: axis {axis_error:.4f} deg off"
        assert np.linalg.norm(estimated.mirror_t - hidden.mirror_t) < 0.005 * size, f"mirror {m}: origin off"
        np.testing.assert_array_equal(estimated.camera.K, nominal.camera.K)  # the pinhole was not estimated
    # the errors agree with the standard deviations, entry by entry (5 sigma)
    errors = result.parameters - result.layout.coordinates_of(truth)
    std = np.array([result.std[name] for name in result.names])
    assert np.all(np.abs(errors) < 5 * std), dict(zip(result.names, (errors / std).round(2)))
    # the RMS is at the noise level: |r| of 2D noise of s px per coordinate has RMS s sqrt(2)
    assert 0.85 * NOISE_PX * np.sqrt(2) < result.rms_px < 1.15 * NOISE_PX * np.sqrt(2)
    assert result.rms_px < 0.1 * result.initial_rms_px


def test_rig_result_rows_follow_the_observations():
    result, observations = calibrated()
    assert result.names[:5] == ("mirror_0_tilt_1", "mirror_0_tilt_2", "mirror_0_shift_1", "mirror_0_shift_2",
                                "mirror_0_shift_axis") and len(result.names) == 15
    assert len(result.residuals) == len(observations) == len(result.board_poses)
    for view, residual, outlier in zip(observations, result.residuals, result.outliers):
        assert residual.shape == (3, BOARD.count, 2) and outlier.shape == (3, BOARD.count)
        np.testing.assert_array_equal(np.isfinite(residual[..., 0]), np.isfinite(np.array(view)[..., 0]))
        assert np.nanmax(np.abs(residual)) < 1.0  # 0.1 px noise: no residual near a pixel
    assert "mirror 2 tilt/shift directions" in result.report()


def test_rig_jacobian_matches_finite_differences():
    """The sparse analytic Jacobian (shared pinhole columns, each mirror's own, the shared board poses) against
    central differences of the residuals, away from the start."""
    nominal, truth, poses = scene()
    observations = observe_rig(truth, poses[::3])
    problem, z0, _ = _rig_problem(nominal, BOARD, observations, ("mirror_pose", "intrinsics"), "cpu")
    rng = np.random.default_rng(0)
    steps = problem.typical_steps()
    z = z0 + rng.normal(size=z0.shape) * steps
    analytic = problem.jacobian(z).toarray()
    numeric = np.empty_like(analytic)
    for k in range(len(z)):
        dz = np.zeros_like(z)
        dz[k] = 0.01 * steps[k]
        numeric[:, k] = (problem.residuals(z + dz) - problem.residuals(z - dz)) / (2 * dz[k])
    scale = np.abs(numeric).max(axis=0)
    assert np.all(scale > 0)
    np.testing.assert_allclose(analytic / scale, numeric / scale, atol=1e-4)


def test_rig_layout_packs_the_pinhole_once():
    nominal = off_axis_hyperboloids(count=2)
    layout = RigLayout(nominal, ("intrinsics", "mirror_pose"))
    assert layout.names == ("fx", "fy", "cx", "cy", "mirror_0_tilt_1", "mirror_0_tilt_2", "mirror_0_shift_1",
                            "mirror_0_shift_2", "mirror_0_shift_axis", "mirror_1_tilt_1", "mirror_1_tilt_2",
                            "mirror_1_shift_1", "mirror_1_shift_2", "mirror_1_shift_axis")
    x = np.zeros(layout.size)
    x[0], x[layout.names.index("mirror_1_shift_axis")] = 5.0, 0.01
    rig = layout.camera(x)
    for before, after in zip(nominal.mirrors, rig.mirrors):
        assert after.camera.K[0, 0] == before.camera.K[0, 0] + 5.0  # one fx for both mirrors
    np.testing.assert_array_equal(rig.mirrors[0].mirror_t, nominal.mirrors[0].mirror_t)
    np.testing.assert_allclose(rig.mirrors[1].mirror_t - nominal.mirrors[1].mirror_t,
                               0.01 * nominal.mirrors[1].mirror_R[:, 2])
    np.testing.assert_allclose(layout.coordinates_of(rig), x, atol=1e-12)


def test_rig_observations_refused_with_clear_errors():
    nominal, truth, poses = scene()
    good = observe_rig(truth, poses[:5])
    with pytest.raises(ValueError, match="has 2 arrays; the rig has 3 mirrors"):
        calibrate(nominal, BOARD, [view[:2] for view in good], device="cpu")
    with pytest.raises(ValueError, match="the rig has 3 mirrors"):  # the single-camera form: one array per view
        calibrate(nominal, BOARD, [view[0] for view in good], device="cpu")
    with pytest.raises(ShapeError):
        calibrate(nominal, BOARD, [[o[:-1] for o in view] for view in good], device="cpu")
    unseen = [[o if m != 1 else np.full_like(o, np.nan) for m, o in enumerate(view)] for view in good]
    with pytest.raises(ValueError, match=r"mirrors \[1\] show the board in no view"):
        calibrate(nominal, BOARD, unseen, device="cpu")
    blank = [np.full((BOARD.count, 2), np.nan)] * 3
    with pytest.raises(ValueError, match="observations\\[1\\] sees 0 corners"):
        calibrate(nominal, BOARD, [good[0], blank] + good[2:], device="cpu")
    with pytest.raises(ValueError, match="at least 2 views"):
        calibrate(nominal, BOARD, good[:1], device="cpu")


def test_rig_projection_uncertainty_matches_monte_carlo(tmp_path):
    """pixel_std of a rig's calibration (each pixel through the mirror it sees) against the spread of the pixels
    with parameters drawn from the covariance."""
    result, _ = calibrated()
    rng = np.random.default_rng(4)
    pixels = rng.uniform([0, 0], [1023, 767], (400, 2))
    rays = result.camera.backproject(pixels)
    picked = np.concatenate([np.flatnonzero(rays.mirror_index == m)[:8] for m in range(3)])  # 8 per mirror
    assert len(picked) == 24
    pixels, mirror = pixels[picked], rays.mirror_index[picked]
    distance = 1.5
    analytic = pixel_std(result, pixels, distance, device="cpu")
    points = rays.origins[picked] + distance * rays.directions[picked]
    samples = rng.multivariate_normal(result.parameters, result.covariance, 200)
    moved = np.empty((len(samples), len(pixels), 2))
    for s, x in enumerate(samples):
        rig = result.layout.camera(x)
        for m in range(3):
            moved[s, mirror == m] = project_unbounded(rig.mirrors[m], points[mirror == m]).pixels
    deviation = moved - moved.mean(axis=0)
    covariance = np.einsum("sni,snj->nij", deviation, deviation) / (len(samples) - 1)
    np.testing.assert_allclose(analytic, np.sqrt(np.linalg.eigvalsh(covariance)[:, -1]), rtol=0.25)
    uncertainty = projection_uncertainty(result, distance=distance, step=64, device="cpu")
    assert uncertainty.std_px.shape == (12, 16) and np.isfinite(uncertainty.std_px).mean() > 0.1
    save_uncertainty_picture(uncertainty, tmp_path / "rig_uncertainty.png")
    assert (tmp_path / "rig_uncertainty.png").stat().st_size > 1000
