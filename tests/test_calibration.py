"""quadproj.calibration: a hidden mirror pose recovered from exact corners plus noise, the standard deviations
against the actual errors, the analytic Jacobian against finite differences, the uncertainty against Monte Carlo,
and unusable input refused."""
import numpy as np
import pytest

pytest.importorskip("scipy")

from quadproj.calibration import Checkerboard, ParameterLayout, calibrate, projection_uncertainty
from quadproj.calibration.poses import fit_pose_to_rays
from quadproj.calibration.problem import CalibrationProblem, project_unbounded
from quadproj.calibration.rotations import exp_rotation, rotation_between
from quadproj.calibration.scenes import board_poses_seen, design_camera, moved_mirror, observe
from quadproj.calibration.uncertainty import parameter_covariance, pixel_std, save_uncertainty_picture
from quadproj.core.errors import ShapeError
from quadproj.geometry.rays import first_hit, mirror_normals
from quadproj.reference.groundtruth import trace_backward

from .conftest import check_reflections

BOARD = Checkerboard(8, 6, 0.6)
NOISE_PX = 0.1
KINDS = ["on_axis", "off_axis"]
_SCENES = {}


def scene(kind):
    """(nominal design, hidden truth: 3 degrees and 3% of the mirror size off, 12 board poses) per camera kind."""
    if kind not in _SCENES:
        nominal = design_camera(kind)
        truth = moved_mirror(nominal, tilt_deg=3.0, shift=0.03 * nominal.mirror.size, seed=1)
        _SCENES[kind] = nominal, truth, board_poses_seen(truth, BOARD, 12, seed=2)
    return _SCENES[kind]


_RESULTS = {}


def calibrated(kind, seed=10):
    if (kind, seed) not in _RESULTS:
        nominal, truth, poses = scene(kind)
        _RESULTS[kind, seed] = calibrate(nominal, BOARD, observe(truth, BOARD, poses, noise_px=NOISE_PX, seed=seed),
                                         device="cpu")
    return _RESULTS[kind, seed]


def axis_error_deg(a, b):
    return np.degrees(np.linalg.norm(rotation_between(a.mirror_R[:, 2], b.mirror_R[:, 2])))


def test_checkerboard_corners_and_checks():
    board = Checkerboard(5, 3, 0.25)
    corners = board.corners
    assert corners.shape == (15, 3)
    i, j = 3, 2
    np.testing.assert_array_equal(corners[j * 5 + i], [i * 0.25, j * 0.25, 0.0])
    for bad in (dict(columns=0), dict(columns=2.5), dict(columns=True), dict(square=0.0), dict(square=-1.0),
                dict(square=float("nan")), dict(columns=1, rows=3)):
        with pytest.raises(ValueError):
            Checkerboard(**{**dict(columns=5, rows=3, square=0.25), **bad})


@pytest.mark.parametrize("kind", KINDS)
def test_synthetic_corners_are_exact_against_backward_tracing(kind):
    """The corners calibrate() is tested on: each pixel traced backwards (numpy pinhole ray, first hit, law of
    reflection; no solver) reflects to its corner; and ground-truth pairs (P, M) traced backwards project to M's
    pixel."""
    _, truth, poses = scene(kind)
    pixels = np.concatenate(observe(truth, BOARD, poses))
    corners = np.concatenate([BOARD.corners @ R.T + t for R, t in poses])
    assert np.isfinite(pixels).all()
    cop = truth.center_in_mirror_frame()
    directions = truth.camera.pixel_rays(pixels) @ truth.mirror_R  # world -> mirror frame
    hits = cop + first_hit(np.broadcast_to(cop, directions.shape), directions, truth.mirror)[:, None] * directions
    normals = mirror_normals(hits, truth.mirror)
    reflected = directions - 2 * np.einsum("ij,ij->i", directions, normals)[:, None] * normals
    offset = truth.to_mirror(corners) - hits
    miss = np.linalg.norm(offset - np.einsum("ij,ij->i", offset, reflected)[:, None] * reflected, axis=1)
    assert miss.max() <= 1e-7 * truth.mirror.size
    projection = truth.project(corners)
    assert check_reflections(truth.to_mirror(projection.mirror_points), truth.to_mirror(corners), cop,
                             truth.mirror).all()
    points, mirror_points = trace_backward(truth.mirror, cop, 300, seed=4, distance=(1.0, 3.0))
    got = truth.project(truth.to_world(points))
    expected, _ = truth.camera.project(truth.to_world(mirror_points))
    assert got.valid.sum() > 100
    np.testing.assert_allclose(got.pixels[got.valid], expected[got.valid], atol=1e-6)


def test_board_pose_from_exact_rays():
    _, truth, poses = scene("off_axis")
    R, t = poses[0]
    rays = truth.backproject(truth.project(BOARD.corners @ R.T + t).pixels)
    R_fit, t_fit = fit_pose_to_rays(BOARD.corners, rays.origins, rays.directions)
    np.testing.assert_allclose(R_fit, R, atol=1e-7)
    np.testing.assert_allclose(t_fit, t, atol=1e-7 * truth.mirror.size)


@pytest.mark.parametrize("kind", KINDS)
def test_hidden_mirror_pose_recovered(kind):
    nominal, truth, poses = scene(kind)
    size = nominal.mirror.size
    assert axis_error_deg(nominal, truth) == pytest.approx(3.0)
    result = calibrated(kind)
    assert axis_error_deg(result.camera, truth) <= 0.1
    assert np.linalg.norm(result.camera.mirror_t - truth.mirror_t) <= 0.005 * size
    assert result.initial_rms_px > 3 * result.rms_px  # the start was really off
    expected_rms = NOISE_PX * np.sqrt(2)  # a corner's residual length, noise NOISE_PX per coordinate
    assert 0.85 * expected_rms <= result.rms_px <= 1.15 * expected_rms
    assert result.sigma_px == pytest.approx(NOISE_PX, rel=0.15)
    for (R, t), (R_true, t_true) in zip(result.board_poses, poses):
        assert np.degrees(np.linalg.norm(rotation_between(R[:, 2], R_true[:, 2]))) < 0.5
        assert np.linalg.norm(t - t_true) < 0.01 * np.linalg.norm(t_true)  # 1% of its distance
    report = result.report()
    assert "mirror_tilt_1 (deg)" in report and "12 views" in report


@pytest.mark.parametrize("groups", [("mirror_pose",), ("mirror_pose", "mirror_shape")])
def test_the_gauges_change_no_pixel(groups):
    """The truth turned about its axis (and, with the shape, slid along it) is the camera of its coordinates."""
    nominal, truth, poses = scene("off_axis")
    layout = ParameterLayout(nominal, groups)
    points = np.concatenate([BOARD.corners @ R.T + t for R, t in poses])
    same = layout.camera(layout.coordinates_of(truth))
    assert not np.allclose(same.mirror_R, truth.mirror_R, atol=1e-3)  # the truth's turn about the axis
    np.testing.assert_allclose(same.project(points).pixels, truth.project(points).pixels, atol=1e-9)


@pytest.mark.parametrize("groups", [("mirror_pose", "mirror_shape"), ("mirror_pose", "intrinsics", "distortion")])
def test_more_groups_reach_the_noise_floor(groups):
    """With the mirror's shape, or the pinhole's intrinsics and distortion, estimated too (from the nominal
    values, which are the truth here): the fit at the noise level and each entry within 4 sigma of the truth."""
    nominal, truth, poses = scene("off_axis")
    result = calibrate(nominal, BOARD, observe(truth, BOARD, poses, noise_px=NOISE_PX, seed=10), estimate=groups,
                       device="cpu")
    assert result.rms_px <= 1.15 * NOISE_PX * np.sqrt(2)
    z = (result.parameters - result.layout.coordinates_of(truth)) / np.array([result.std[n] for n in result.names])
    assert np.all(np.abs(z) < 4), dict(zip(result.names, z.round(2)))


def test_std_consistent_with_the_actual_error():
    """z = (estimate - truth) / std over 4 noise draws x 5 entries: mean z^2 near 1 (chi-square, 20 dof)."""
    nominal, truth, _ = scene("on_axis")
    z = []
    for seed in (10, 11, 12, 13):
        result = calibrated("on_axis", seed)
        truth_x = result.layout.coordinates_of(truth)
        z.append((result.parameters - truth_x) / np.array([result.std[n] for n in result.names]))
    mean_square = np.mean(np.square(z))
    assert 0.3 <= mean_square <= 2.5, mean_square


def _problem(groups, kind="off_axis", views=3):
    nominal, truth, poses = scene(kind)
    observed = observe(truth, BOARD, poses[:views])
    layout = ParameterLayout(nominal, groups)
    rng = np.random.default_rng(7)
    problem = CalibrationProblem(layout, [BOARD.corners] * views, observed,
                                 [exp_rotation(rng.normal(scale=0.1, size=3)) @ R for R, _ in poses[:views]],
                                 lost_px=1000.0, device="cpu")
    z = problem.start([t for _, t in poses[:views]])
    z[:layout.size] = 0.3 * layout.typical_steps() * rng.normal(size=layout.size)
    z[layout.size:] += np.tile([0.05, -0.04, 0.03, 0.0, 0.0, 0.0], views)  # w != 0: J_l matters
    return problem, z


@pytest.mark.parametrize("groups", [("mirror_pose", "intrinsics", "distortion"), ("mirror_pose", "mirror_shape")])
def test_analytic_jacobian_matches_finite_differences(groups):
    problem, z = _problem(groups)
    analytic = problem.jacobian(z).toarray()
    assert np.all(problem.residuals(z) != problem.lost_px)
    steps = np.concatenate([problem.layout.typical_steps() * 1e-2, np.tile([1e-6] * 3 + [1e-6] * 3,
                                                                            problem.view_count)])
    for k, h in enumerate(steps):
        e = np.zeros_like(z)
        e[k] = h
        numeric = (problem.residuals(z + e) - problem.residuals(z - e)) / (2 * h)
        scale = max(np.abs(numeric).max(), 1e-3 / h)
        assert np.abs(analytic[:, k] - numeric).max() <= 1e-5 * scale, (k, problem.layout.names[k:k + 1])
    pattern = problem.sparsity().toarray()
    assert np.all(pattern[analytic != 0])


def test_projection_uncertainty_matches_monte_carlo(tmp_path):
    result = calibrated("on_axis")
    rng = np.random.default_rng(3)
    pixels = rng.uniform([150, 50], [650, 550], (40, 2))
    distance = 3.0
    analytic = pixel_std(result, pixels, distance, device="cpu")
    rays = result.camera.backproject(pixels)
    ok = rays.valid
    assert ok.sum() > 25
    points = rays.origins[ok] + distance * rays.directions[ok]
    samples = rng.multivariate_normal(result.parameters, result.covariance, 200)
    moved = np.stack([project_unbounded(result.layout.camera(x), points).pixels for x in samples])  # (S, n, 2)
    deviation = moved - moved.mean(axis=0)
    covariance = np.einsum("sni,snj->nij", deviation, deviation) / (len(samples) - 1)
    sampled = np.sqrt(np.linalg.eigvalsh(covariance)[:, -1])
    np.testing.assert_allclose(analytic[ok], sampled, rtol=0.25)  # 200 samples: ~5% per std
    uncertainty = projection_uncertainty(result, distance=distance, step=40, device="cpu")
    assert uncertainty.std_px.shape == (15, 20) and uncertainty.pixels.shape == (15, 20, 2)
    assert np.isfinite(uncertainty.std_px).mean() > 0.3
    library = save_uncertainty_picture(uncertainty, tmp_path / "uncertainty.png")
    assert library in ("matplotlib", "OpenImageIO") and (tmp_path / "uncertainty.png").stat().st_size > 1000


@pytest.mark.parametrize("loss", ["huber", "soft_l1", "cauchy"])
def test_robust_losses_flag_outliers_and_fit_the_inliers_at_the_noise_level(loss):
    """3% of the corners moved 5-20 px: each robust loss flags exactly those and leaves the inliers at the noise
    level (RMS 0.1 sqrt 2 px) and the axis within 0.1 degree; the linear loss, pulled by them, does neither."""
    nominal, truth, poses = scene("off_axis")
    observations = observe(truth, BOARD, poses[:6], noise_px=NOISE_PX, seed=10)
    rng = np.random.default_rng(5)
    bad = {(int(k) // BOARD.count, int(k) % BOARD.count) for k in rng.choice(6 * BOARD.count, 9, replace=False)}
    for view, corner in bad:
        step = rng.normal(size=2)
        observations[view][corner] += step / np.linalg.norm(step) * rng.uniform(5.0, 20.0)
    inlier = np.ones((6, BOARD.count), bool)
    inlier[tuple(np.array(sorted(bad)).T)] = False

    def check(result):
        flagged = {(v, int(c)) for v, o in enumerate(result.outliers) for c in np.flatnonzero(o)}
        residuals = np.stack(result.residuals)[inlier]
        return flagged, np.sqrt(np.mean(np.sum(residuals ** 2, axis=1))), axis_error_deg(result.camera, truth)

    flagged, inlier_rms, axis_error = check(calibrate(nominal, BOARD, observations, loss=loss, f_scale=0.3,
                                                      device="cpu"))
    assert flagged == bad
    assert inlier_rms <= 1.15 * NOISE_PX * np.sqrt(2) and axis_error <= 0.1
    if loss == "huber":  # the same data without a robust loss: the outliers pull the fit off
        flagged, inlier_rms, axis_error = check(calibrate(nominal, BOARD, observations, device="cpu"))
        assert inlier_rms > 2 * NOISE_PX * np.sqrt(2) and axis_error > 0.1


def test_unusable_input_is_refused():
    nominal, truth, poses = scene("on_axis")
    good = observe(truth, BOARD, poses[:3])
    cases = [
        (good[:1], ValueError, "at least 2 views"),
        ([good[0], np.full_like(good[1], np.nan)], ValueError, r"observations\[1\] sees 0 corners"),
        ([good[0], np.where((np.arange(BOARD.count) < BOARD.columns)[:, None], good[1], np.nan)], ValueError,
         "one line"),
        ([good[0], good[1][:-1]], ShapeError, r"observations\[1\] must have shape \(48, 2\)"),
        ([good[0], np.column_stack([good[1], good[1][:, :1]])], ShapeError, "shape"),
        (good[0], ValueError, "list"),
        ([good[0], np.where(np.arange(BOARD.count)[:, None] == [[3, -1]], np.nan, good[1])], ValueError,
         "both coordinates"),
    ]
    for observations, error, message in cases:
        with pytest.raises(error, match=message):
            calibrate(nominal, BOARD, observations, device="cpu")
    for options, message in [(dict(estimate=("mirror_pose", "focal")), "estimate must name"),
                             (dict(estimate=()), "estimate must name"), (dict(loss="l2"), "loss must be"),
                             (dict(jacobian="numeric"), "jacobian must be")]:
        with pytest.raises(ValueError, match=message):
            calibrate(nominal, BOARD, good, device="cpu", **options)
    with pytest.raises(ValueError, match="CatadioptricCamera"):
        calibrate(nominal.camera, BOARD, good)
    far = [o + [1500.0, 0.0] for o in good]  # every corner beside the mirror: no pose can be found
    with pytest.raises(ValueError, match="back-project onto the initial camera's mirror"):
        calibrate(nominal, BOARD, far, device="cpu")


def test_undetermined_parameters_are_named():
    rng = np.random.default_rng(0)
    jacobian = rng.normal(size=(40, 3))
    jacobian[:, 2] = 2.0 * jacobian[:, 0]  # the third column repeats the first
    with pytest.raises(ValueError, match="do not determine.*(alpha|gamma)"):
        parameter_covariance(jacobian, rng.normal(size=40), ["alpha", "beta", "gamma"], np.ones(3))
    covariance, sigma = parameter_covariance(jacobian[:, :2], np.ones(40), ["alpha", "beta"], np.ones(2))
    assert covariance.shape == (2, 2) and sigma == pytest.approx(np.sqrt(40 / 38))


def test_central_model_misses_the_off_axis_camera():
    """docs/calibration.md's comparison: on the same corners Mei's central model (OpenCV omnidir, refined) fits
    the off-axis camera an order of magnitude worse than the exact model, which sits at the noise level."""
    pytest.importorskip("cv2.omnidir", reason="opencv-contrib")
    from quadproj.calibration.central import fit_central

    nominal, truth, poses = scene("off_axis")
    observations = observe(truth, BOARD, poses, noise_px=NOISE_PX, seed=10)
    central = fit_central(BOARD, observations, (nominal.camera.width, nominal.camera.height))
    exact = calibrated("off_axis")
    assert exact.rms_px <= 1.15 * NOISE_PX * np.sqrt(2)
    assert central.rms_px > 4 * exact.rms_px
    assert all(np.isfinite(r[:, 0]).all() for r in central.residuals)
