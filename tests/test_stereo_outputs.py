"""quadproj.stereo's outputs (depth EXR with the view in its header, PLY), the `quadproj stereo` command and the
central approximation of a mirror."""
import json

import numpy as np
import pytest

import quadproj
from quadproj.cli.main import main
from quadproj.camera.files import save_camera
from quadproj.io.images import read_image, write_image
from quadproj.io.points import read_coloured_points
from quadproj.maps.views import PerspectiveView
from quadproj.stereo import plane_sweep, rigs, scenes
from quadproj.stereo.central import CentralApproximation, closest_point_to_lines
from quadproj.stereo.outputs import read_depth_exr, write_depth_exr, write_point_cloud


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A small four-ball rig, its image of the test scene written with its camera file, and a sweep of it."""
    folder = tmp_path_factory.mktemp("stereo")
    rig = rigs.four_balls(width=320, height=240, focal=220.0)
    view = rigs.view_behind(rig, width=24, height=18)
    scene = scenes.tilted_wall_and_ball(view.center, view.R[2])
    image = scene.render(rig, samples=2)
    write_image(folder / "rig.exr", image)
    save_camera(folder / "rig.toml", rig)
    result = plane_sweep(rig, image, view, 1.0 / np.linspace(2.0, 0.5, 48), device="cpu")
    return folder, rig, view, scene, result


def test_depth_exr_holds_depth_confidence_and_view(small, tmp_path):
    _folder, _rig, view, _scene, result = small
    write_depth_exr(tmp_path / "d.exr", result, view)
    pixels = read_image(tmp_path / "d.exr")  # any EXR reader: two float32 channels
    assert pixels.dtype == np.float32 and pixels.shape == (view.height, view.width, 2)
    np.testing.assert_array_equal(np.isnan(pixels[..., 0]), ~result.valid)
    np.testing.assert_allclose(pixels[..., 0][result.valid], result.depth[result.valid], rtol=1e-7)
    np.testing.assert_allclose(pixels[..., 1], result.confidence)
    depth, confidence, meta = read_depth_exr(tmp_path / "d.exr")
    np.testing.assert_array_equal(depth, pixels[..., 0])
    np.testing.assert_array_equal(confidence, pixels[..., 1])
    assert meta["type"] == "PerspectiveView" and (meta["width"], meta["height"]) == (view.width, view.height)
    np.testing.assert_allclose(meta["K"], view.K)
    np.testing.assert_allclose(meta["R"], view.R)
    np.testing.assert_allclose(meta["center"], view.center)
    assert "z in the view" in meta["depth"]


def test_reading_another_exr_as_depth_is_refused(tmp_path):
    write_image(tmp_path / "other.exr", np.zeros((3, 4, 2), np.float32))
    with pytest.raises(ValueError, match="channels|quadproj"):
        read_depth_exr(tmp_path / "other.exr")


def test_point_cloud_has_the_determined_points(small, tmp_path):
    _folder, _rig, _view, _scene, result = small
    count = write_point_cloud(tmp_path / "p.ply", result)
    points, colours = read_coloured_points(tmp_path / "p.ply")
    assert count == result.valid.sum() == len(points)
    np.testing.assert_allclose(points, result.points[result.valid])
    np.testing.assert_allclose(colours, result.colors[result.valid], atol=0.5 / 255 + 1e-6)


def test_stereo_command_writes_depth_near_the_truth(small, capsys):
    folder, rig, _view, scene, _result = small
    code = main(["stereo", str(folder / "rig.exr"), "--camera", str(folder / "rig.toml"), "--width", "24",
                 "--height", "18", "--depths", "0.5:2:48", "--out", str(folder / "out"), "--device", "cpu"])
    assert code == 0
    assert "determined" in capsys.readouterr().out
    for name in ("depth.exr", "points.ply", "depth.png"):
        assert (folder / "out" / name).stat().st_size > 0
    depth, _confidence, meta = read_depth_exr(folder / "out" / "depth.exr")
    view = PerspectiveView(meta["width"], meta["height"], R=np.array(meta["R"]),
                                          center=meta["center"], K=np.array(meta["K"]))
    truth = scene.depth(view)
    kept = np.isfinite(depth)
    assert kept.mean() >= 0.6
    assert np.median(np.abs(depth[kept] - truth[kept]) / truth[kept]) <= 0.03


@pytest.mark.parametrize("options, message", [
    (["--depths", "2:1:10"], "0 < A < B"),
    (["--depths", "1:2"], "A:B:N"),
    (["--depths", "1:2:10", "--window", "4"], "odd"),
    (["--depths", "1:2:10", "--fov", "60", "40"], "one horizontal angle"),
])
def test_stereo_command_refuses_bad_options(small, capsys, options, message):
    folder = small[0]
    code = main(["stereo", str(folder / "rig.exr"), "--camera", str(folder / "rig.toml"), "--out",
                 str(folder / "bad")] + options)
    assert code == 2
    assert message in capsys.readouterr().err


def test_closest_point_of_lines_through_one_point():
    rng = np.random.default_rng(1)
    directions = rng.normal(size=(20, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    point = np.array([0.3, -0.2, 1.5])
    origins = point + rng.uniform(-2, 2, size=(20, 1)) * directions
    np.testing.assert_allclose(closest_point_to_lines(origins, directions), point, atol=1e-12)


def test_central_approximation_of_a_central_mirror_is_exact():
    """A hyperbolic mirror seen from its outer focus is central (its rays meet at the inner focus): the fit finds
    that focus, and the central projection is the exact one."""
    a, b = 0.1, 0.12
    focus = np.sqrt(a * a + b * b)
    mirror = quadproj.Mirror.hyperboloid(a, b, center_z=0.0, sheet="upper", z_rim=0.2)
    K = np.array([[200.0, 0, 159.5], [0, 200.0, 119.5], [0, 0, 1]])
    pinhole = quadproj.PinholeCamera(K, 320, 240)
    # the camera at the world origin looking along +z; the mirror's outer focus (0, 0, -focus) put there
    camera = quadproj.CatadioptricCamera(mirror, pinhole, mirror_t=(0.0, 0.0, focus))
    model = CentralApproximation.fit(camera, device="cpu")
    assert model.rms_offset < 1e-6
    np.testing.assert_allclose(model.viewpoint, [0.0, 0.0, 2 * focus], atol=1e-6)
    rng = np.random.default_rng(2)
    points = rng.uniform([-3, -3, -3], [3, 3, 0.0], size=(200, 3))
    exact = camera.project(points)
    pixels, valid = model.project(points, device="cpu")
    both = valid & exact.valid
    assert both.sum() >= 50 and (valid == exact.valid).mean() >= 0.95
    np.testing.assert_allclose(pixels[both], exact.pixels[both], atol=1e-3)
