"""Bundle adjustment with the exact model (quadproj.calibration.bundle): recovery of points and poses to the noise
level (checked against the Jacobian's covariance, a chi-square test), a three-mirror rig, the analytic sparse
Jacobian against central differences, bad inputs."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import quadproj
from quadproj.calibration.bundle import Fix, Observations, _Problem, bundle_adjust, left_jacobian
from quadproj.calibration.synthetic import observe_points, seen_twice, sphere_camera
from quadproj.core.errors import ShapeError
from quadproj.geometry.pinhole import rodrigues

NOISE_PX = 0.1


def _scene(rng, count):
    """Points (count, 3) around the shipped camera's hyperbolic mirror, 3 to 5 m from its axis (its rim: 2.3 m)."""
    radius, azimuth = rng.uniform(3.0, 5.0, count), rng.uniform(0, 2 * np.pi, count)
    return np.column_stack([radius * np.cos(azimuth), radius * np.sin(azimuth), rng.uniform(-2.0, 0.0, count)])


def _sphere_scene(rng, count):
    """Points (count, 3) 1 to 2.5 m around the sphere."""
    radius, azimuth = rng.uniform(1.0, 2.5, count), rng.uniform(0, 2 * np.pi, count)
    return np.column_stack([radius * np.cos(azimuth), radius * np.sin(azimuth), rng.uniform(-1.0, 0.3, count)])


def _poses(count):
    """Scene -> world poses of a camera that turns and moves between views (pose 0 the identity)."""
    return [(rodrigues([0.02 * f, -0.01 * f, 0.15 * f]), np.array([0.3 * f, -0.2 * f, 0.05 * f]))
            for f in range(count)]


def _chi_square(result, points, poses, poses0):
    """(J e)^T (J e) / noise^2 for the error e = truth - estimate in the solver's parameters (free points, then
    free poses as rotation increments from poses0 and translations): chi-square with as many degrees of freedom
    as parameters when the errors are at the noise level."""
    error = [(points[result.free_points] - result.points[result.free_points]).ravel()]
    for f in result.free_poses:
        R0 = poses0[f][0]
        w_true = Rotation.from_matrix(poses[f][0] @ R0.T).as_rotvec()
        w_est = Rotation.from_matrix(result.poses[f][0] @ R0.T).as_rotvec()
        error.append(np.concatenate([w_true - w_est, poses[f][1] - result.poses[f][1]]))
    e = np.concatenate(error)
    return float(np.sum((result.jacobian @ e) ** 2) / NOISE_PX ** 2), len(e)


def test_points_recovered_to_the_noise_level():
    rng = np.random.default_rng(3)
    camera = quadproj.default_camera()
    points, poses = _scene(rng, 300), _poses(4)
    observations, points = seen_twice(observe_points([camera], points, poses, rng), points)
    start = points + rng.normal(0, 0.1, points.shape)
    result = bundle_adjust(camera, observations, start, poses, fix="poses")
    assert result.success and result.valid.all()
    dof = 2 * len(observations.pixels) - 3 * len(points)
    assert result.rms_px == pytest.approx(NOISE_PX * np.sqrt(dof / (2 * len(observations.pixels))), rel=0.1)
    chi2, n = _chi_square(result, points, poses, poses)
    assert 0.6 < chi2 / n < 1.5, f"chi-square {chi2:.0f} for {n} parameters: errors not at the noise level"
    assert np.median(np.linalg.norm(result.points - points, axis=1)) < 0.3 * np.median(
        np.linalg.norm(start - points, axis=1))
    assert "poses [0, 1, 2, 3]" in result.fixed


def test_points_and_poses_with_the_first_pose_fixed():
    rng = np.random.default_rng(4)
    camera = sphere_camera()
    points, poses = _sphere_scene(rng, 200), _poses(5)
    observations, points = seen_twice(observe_points([camera], points, poses, rng), points)
    poses0 = [poses[0]] + [(rodrigues(rng.normal(0, 0.01, 3)) @ R, t + rng.normal(0, 0.02, 3))
                           for R, t in poses[1:]]
    result = bundle_adjust(camera, observations, points + rng.normal(0, 0.03, points.shape), poses0)
    assert result.success
    chi2, n = _chi_square(result, points, poses, poses0)
    assert 0.6 < chi2 / n < 1.5, f"chi-square {chi2:.0f} for {n} parameters"
    for (R_true, t_true), (R, t) in zip(poses, result.poses):
        assert np.degrees(Rotation.from_matrix(R @ R_true.T).magnitude()) < 0.1
        assert np.linalg.norm(t - t_true) < 0.01
    np.testing.assert_array_equal(result.poses[0][0], poses[0][0])  # the gauge: pose 0 held


def test_three_mirror_rig_triangulates_one_shot():
    """One image of three spheres (a non-central stereo rig): points alone, from the views in two or three
    mirrors."""
    rng = np.random.default_rng(5)
    pinhole = quadproj.PinholeCamera([[700.0, 0, 499.5], [0, 700.0, 399.5], [0, 0, 1]], 1000, 800,
                                     R=np.diag([1.0, -1.0, -1.0]), t=[0.0, 0.0, 1.0])  # 1 m above, looking down
    centres = [(0.15, 0.0, 0.0), (-0.15, 0.0, 0.0), (0.0, 0.2, 0.0)]
    rig = quadproj.CatadioptricRig([quadproj.CatadioptricCamera(quadproj.Mirror.sphere(0.08), pinhole,
                                                                mirror_t=c) for c in centres])
    azimuth = rng.uniform(0, 2 * np.pi, 400)
    points = np.column_stack([1.5 * np.cos(azimuth), 1.5 * np.sin(azimuth), rng.uniform(-0.6, -0.1, 400)])
    one_shot = observe_points(rig.mirrors, points, [(np.eye(3), np.zeros(3))], rng)
    observations, truth = seen_twice(one_shot, points)
    counts = np.bincount(observations.point)
    assert len(truth) > 100 and (counts == 3).any()
    result = bundle_adjust(rig, observations, truth + rng.normal(0, 0.02, truth.shape))
    assert result.success
    chi2, n = _chi_square(result, truth, [], [])
    assert 0.6 < chi2 / n < 1.5, f"chi-square {chi2:.0f} for {n} parameters"
    assert "the cameras" in result.fixed


def test_analytic_jacobian_matches_central_differences():
    rng = np.random.default_rng(6)
    camera = quadproj.default_camera()
    points, poses = _scene(rng, 6), _poses(3)
    observations, points = seen_twice(observe_points([camera], points, poses, rng), points)
    problem = _Problem([camera], observations, points, np.stack([R for R, _ in poses]),
                       np.stack([t for _, t in poses]), Fix(poses=(0,)), "cpu")
    x = problem.x0() + rng.normal(0, 0.02, problem.size)  # rotation increments away from 0: J_l(w) matters
    analytic = problem.jacobian(x).toarray()
    step = 1e-6
    numeric = np.column_stack([(problem.residuals(x + step * e, False) - problem.residuals(x - step * e, False))
                               / (2 * step) for e in np.eye(problem.size)])
    assert np.abs(numeric).max() > 10  # pixels per metre or radian: not an empty comparison
    np.testing.assert_allclose(analytic, numeric, atol=1e-5 * np.abs(numeric).max())
    assert not np.any((numeric != 0) & (problem.sparsity().toarray() == 0))  # the pattern holds every dependence


def test_left_jacobian_is_the_derivative_of_the_exponential():
    w, d = np.array([0.3, -0.7, 0.4]), 1e-7 * np.array([1.0, 2.0, -1.5])
    exact = rodrigues(w + d) @ rodrigues(w).T
    np.testing.assert_allclose(exact, rodrigues(left_jacobian(w[None])[0] @ d), atol=1e-13)


def _small_problem():
    rng = np.random.default_rng(7)
    camera = quadproj.default_camera()
    points, poses = _scene(rng, 10), _poses(2)
    return camera, *seen_twice(observe_points([camera], points, poses, rng), points), poses


@pytest.mark.parametrize("change, error, message", [
    (lambda a: a.update(observations=Observations(point=[0], pixels=[[1.0, 2.0, 3.0]])), ShapeError, r"\(K, 2\)"),
    (lambda a: a.update(observations=Observations(point=[0, 1], pixels=[[1.0, 2.0]])), ShapeError, "like pixels"),
    (lambda a: a.update(observations=Observations(point=[0], pixels=[[np.nan, 2.0]])), ValueError, "finite"),
    (lambda a: a.update(observations=Observations(point=[-1], pixels=[[1.0, 2.0]])), ValueError, "non-negative"),
    (lambda a: a.update(observations=Observations(point=[99, 0], pixels=[[1.0, 2.0]] * 2)), ValueError,
     "refers to point 99"),
    (lambda a: a.update(points0=a["points0"][:, :2]), ShapeError, r"\(N, 3\)"),
    (lambda a: a.update(fix=Fix(poses=())), ValueError, "gauge"),
    (lambda a: a.update(fix="everything"), ValueError, "fix must be"),
    (lambda a: a.update(fix="everything", poses0=None), ValueError, "fix must be"),
    (lambda a: a.update(loss="l1"), ValueError, "loss must be one of"),
    (lambda a: a.update(jacobian="3-point"), ValueError, "jacobian must be"),
    (lambda a: a.update(cameras_or_rig="camera"), ValueError, "CatadioptricCamera"),
    (lambda a: a.update(poses0=[(np.eye(3) * 2, np.zeros(3))] * 2), ValueError, "rotation"),
    (lambda a: a.update(poses0=None), ValueError, "refers to pose 1"),
    (lambda a: a.update(points0=np.vstack([[[0.0, 0.0, -2.0]], a["points0"][1:]])), ValueError,  # in the mirror
     "do not project at the initial estimate"),
])
def test_bad_inputs_say_what_is_wrong(change, error, message):
    camera, observations, points, poses = _small_problem()
    arguments = dict(cameras_or_rig=camera, observations=observations, points0=points, poses0=poses)
    with pytest.raises(error, match=message):  # from Observations or from bundle_adjust
        change(arguments)
        bundle_adjust(arguments.pop("cameras_or_rig"), arguments.pop("observations"), arguments.pop("points0"),
                      arguments.pop("poses0"), **arguments)


def test_a_point_seen_once_is_refused():
    camera, observations, points, poses = _small_problem()
    once = np.ones(len(observations.pixels), bool)
    once[np.flatnonzero(observations.point == 3)[1:]] = False
    lonely = Observations(point=observations.point[once], pixels=observations.pixels[once],
                          pose=observations.pose[once])
    with pytest.raises(ValueError, match="fewer than 2 observations.*point \\[3\\]"):
        bundle_adjust(camera, lonely, points, poses)
