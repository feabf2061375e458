"""`quadproj calibrate`: rendered checkerboard images and the nominal design's camera file -> a calibrated camera
file near the hidden truth and a report folder; bad input exits 2 with one line and no traceback, writing
nothing."""
import numpy as np
import pytest

pytest.importorskip("scipy")
pytest.importorskip("cv2")
pytest.importorskip("matplotlib")

from quadproj.calibration import Checkerboard
from quadproj.calibration.rotations import rotation_between
from quadproj.calibration.scenes import board_poses_seen, design_camera, moved_mirror
from quadproj.calibration.synthetic import render_checkerboard
from quadproj.camera.catadioptric import CatadioptricCamera
from quadproj.camera.files import load_camera, save_camera
from quadproj.cli import main
from quadproj.geometry.pinhole import PinholeCamera
from quadproj.io.images import read_image, write_image

BOARD = Checkerboard(9, 6, 0.4)


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    """(folder, truth): the on-axis design camera's file and three 8-bit PNGs of the board through the mirror
    moved by 3 degrees and 3% of its size."""
    folder = tmp_path_factory.mktemp("calibrate")
    nominal = design_camera("on_axis")
    truth = moved_mirror(nominal, tilt_deg=3.0, shift=0.03 * nominal.mirror.size, seed=1)
    save_camera(folder / "nominal.toml", nominal)
    for k, pose in enumerate(board_poses_seen(truth, BOARD, 3, distance=(0.6, 1.0), seed=2)):
        image = render_checkerboard(truth, BOARD, pose, samples=3, device="cpu")
        write_image(folder / f"shot{k}.png", (image * 255 + 0.5).astype(np.uint8))
    return folder, truth


def test_calibrate_writes_a_camera_near_the_truth_and_a_report(shots, capsys):
    folder, truth = shots
    out, report = folder / "calibrated.toml", folder / "report"
    code = main(["calibrate", *(str(folder / f"shot{k}.png") for k in range(3)), "--board", "9x6x0.4",
                 "--initial", str(folder / "nominal.toml"), "--estimate", "mirror_pose", "--loss", "soft_l1",
                 "--f-scale", "0.5", "--out", str(out), "--report", str(report), "--device", "cpu"])
    printed = capsys.readouterr().out
    assert code == 0 and "board found in 3 of 3 images" in printed
    camera = load_camera(out)
    axis_error = np.degrees(np.linalg.norm(rotation_between(camera.mirror_R[:, 2], truth.mirror_R[:, 2])))
    assert axis_error < 0.1, f"mirror axis {axis_error:.3f} deg off (the nominal: 3 deg)"
    assert np.linalg.norm(camera.mirror_t - truth.mirror_t) < 0.005 * truth.mirror.size
    summary = (report / "summary.txt").read_text()
    for needed in ("residual RMS", "mirror_tilt_1 (deg)", "mirror_shift_axis", "1-sigma", "shot0.png", "shot2.png",
                   "outliers"):
        assert needed in summary, needed
    for picture in ("residuals.png", "uncertainty.png"):
        pixels = read_image(report / picture)
        assert pixels.shape[0] > 300 and pixels.shape[1] > 400, picture  # a figure, not a grid of sigmas
        assert np.unique(pixels.reshape(-1, pixels.shape[2]), axis=0).shape[0] > 50, f"{picture} is (nearly) blank"


def _tiny_camera_file(folder):
    """The design camera shrunk to an 80 x 60 image (f = 50 px): tiny images of its size hold no board."""
    nominal = design_camera("on_axis")
    pin = nominal.camera
    K = np.array([[50.0, 0, 39.5], [0, 50.0, 29.5], [0, 0, 1]])
    save_camera(folder / "tiny.toml", CatadioptricCamera(nominal.mirror, PinholeCamera(K, 80, 60, pin.dist, pin.R,
                                                                                       pin.t)))
    return folder / "tiny.toml"


@pytest.mark.parametrize("change, message", [
    (dict(images=["missing.png"]), "missing.png: no such file"),
    (dict(board="8x6"), "--board must be COLSxROWSxSQUARE"),
    (dict(board="nine by six"), "--board must be COLSxROWSxSQUARE"),
    (dict(board="9x6x-0.1"), "square must be a positive length"),
    (dict(board="8x6x0.04"), "looks the same after a half turn"),
    (dict(board="1x3x0.04"), "at least 4 inner corners"),
    (dict(initial="notes.txt"), "notes.txt: not valid TOML"),
    (dict(initial="absent.toml"), "absent.toml: no such file"),
    (dict(images=["plain0.png", "plain1.png"]), "found in 0 of 2 images; calibration needs at least 2"),
    (dict(images=["big.png", "plain0.png"]), "big.png: 120 x 90 pixels; the initial camera's image is 80 x 60"),
    (dict(images=["notes.txt", "plain0.png"]), "notes.txt: cannot be read as an image"),
    (dict(out="calibrated.json"), "--out must end in .toml"),
    (dict(report="notes.txt"), "--report notes.txt: is a file"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, change, message, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _tiny_camera_file(tmp_path)
    (tmp_path / "notes.txt").write_text("not a camera, not an image\n")
    for k in range(2):
        write_image(tmp_path / f"plain{k}.png", np.full((60, 80), 128, np.uint8))
    write_image(tmp_path / "big.png", np.full((90, 120), 128, np.uint8))
    options = dict(images=["plain0.png", "plain1.png"], board="9x6x0.04", initial="tiny.toml",
                   out="calibrated.toml", report="report") | change
    code = main(["calibrate", *options["images"], "--board", options["board"], "--initial", options["initial"],
                 "--out", options["out"], "--report", options["report"], "--device", "cpu"])
    error = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(error) == 1 and error[0].startswith("quadproj calibrate: error: "), error
    assert message in error[0] and "Traceback" not in error[0]
    assert not (tmp_path / "calibrated.toml").exists() and not (tmp_path / "report").exists()
