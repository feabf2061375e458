"""Images to a calibrated mirror: checkerboards rendered through a hidden mirror pose (backward tracing, no
solver), their corners detected (detect_boards: OpenCV directly and through the nominal model's search views),
calibrate() from the nominal design 3 degrees and 3% of the mirror's size off, and the estimated mirror pose
against the truth, for an on-axis and an off-axis design camera (docs/calibration.md, "End to end")."""
import numpy as np
import pytest

pytest.importorskip("scipy")
pytest.importorskip("cv2")

from quadproj.calibration import Checkerboard, calibrate
from quadproj.calibration.detect_boards import detect_boards
from quadproj.calibration.rotations import rotation_between
from quadproj.calibration.scenes import board_poses_seen, design_camera, moved_mirror
from quadproj.calibration.synthetic import render_checkerboard, true_corners

BOARD = Checkerboard(9, 6, 0.3)  # 3 x 2.1 units: 80-180 px across in the 800 x 600 image at 0.6-1 mirror sizes
VIEWS = 8


def _chain(kind):
    nominal = design_camera(kind)
    truth = moved_mirror(nominal, tilt_deg=3.0, shift=0.03 * nominal.mirror.size, seed=1)
    poses = board_poses_seen(truth, BOARD, VIEWS, distance=(0.6, 1.0), max_tilt_deg=60.0, seed=3)
    images = [render_checkerboard(truth, BOARD, pose, samples=3, device="cpu") for pose in poses]
    detections = detect_boards(images, BOARD, nominal, device="cpu")
    return nominal, truth, poses, detections


@pytest.mark.parametrize("kind", ["on_axis", "off_axis"])
def test_mirror_pose_from_rendered_images(kind):
    nominal, truth, poses, detections = _chain(kind)
    found = detections.found
    assert len(found) >= 6, f"{kind}: boards found in {len(found)} of {VIEWS} images ({detections.methods})"
    for k in found:  # every kept grid in the board's order and close to the exact corners
        error = np.linalg.norm(detections.observations[k] - true_corners(truth, BOARD, poses[k]), axis=1)
        assert error.max() < 0.5, f"{kind}, image {k} ({detections.methods[k]}): corners up to {error.max():.2f} px off"
    if kind == "off_axis":  # the images the direct detector fails on or errs in are what the views are for
        assert "view" in detections.methods and "view (direct disagreed)" in detections.methods
    result = calibrate(nominal, BOARD, [detections.observations[k] for k in found], device="cpu")
    axis_error = np.degrees(np.linalg.norm(rotation_between(result.camera.mirror_R[:, 2], truth.mirror_R[:, 2])))
    shift_error = np.linalg.norm(result.camera.mirror_t - truth.mirror_t) / nominal.mirror.size
    start_error = np.degrees(np.linalg.norm(rotation_between(nominal.mirror_R[:, 2], truth.mirror_R[:, 2])))
    assert start_error == pytest.approx(3.0)
    assert axis_error < 0.1, f"{kind}: mirror axis {axis_error:.3f} deg off"
    assert shift_error < 0.005, f"{kind}: mirror origin {100 * shift_error:.3f}% of its size off"
    assert result.rms_px < 0.2 and result.initial_rms_px > 5 * result.rms_px  # corner errors: 0.1-0.4 px


def test_unfound_boards_are_dropped_not_guessed():
    """An image with no board gives NaN corners and "none", never a made-up grid; a wrong size is refused."""
    nominal = design_camera("on_axis")
    plain = np.full((600, 800), 0.5, np.float32)
    detections = detect_boards([plain], BOARD, nominal, device="cpu")
    assert detections.methods == ["none"] and np.isnan(detections.observations[0]).all()
    with pytest.raises(ValueError, match="800 x 600"):
        detect_boards([np.zeros((60, 80), np.float32)], BOARD, nominal, device="cpu")


def test_of_two_disagreeing_grids_the_one_the_nominal_model_explains_is_kept():
    """A few corners misplaced by several pixels (what OpenCV's detector did on bent squares near the rim) stand
    out against the smooth error of the nominal model 3 degrees off; whichever detection holds them loses."""
    from quadproj.calibration.detect_boards import _choose

    nominal = design_camera("off_axis")
    truth = moved_mirror(nominal, tilt_deg=3.0, shift=0.03 * nominal.mirror.size, seed=1)
    exact = true_corners(truth, BOARD, board_poses_seen(truth, BOARD, 1, distance=(0.6, 1.0), seed=3)[0])
    wrong = exact.copy()
    wrong[1:4] += [4.0, -5.0]
    kept, method = _choose(wrong, exact, nominal, BOARD, "cpu")
    assert method == "view (direct disagreed)" and kept is exact
    kept, method = _choose(exact, wrong, nominal, BOARD, "cpu")
    assert method == "direct (view disagreed)" and kept is exact
    kept, method = _choose(exact, exact + 0.3, nominal, BOARD, "cpu")
    assert method == "direct" and kept is exact
    kept, method = _choose(np.full_like(exact, np.nan), None, nominal, BOARD, "cpu")
    assert method == "none" and np.isnan(kept).all()
