"""Synthetic checkerboard images through a mirror (quadproj.calibration.synthetic) and corner detection
(quadproj.calibration.detect): the rendered corners agree with the exact forward projection, detected corners lie
within 0.2 px of the true ones and in the board's order, for an on-axis and an off-axis camera."""
import warnings

import numpy as np
import pytest

import quadproj
from quadproj.calibration.detect import detect_corners, handedness, order_as_board
from quadproj.calibration.synthetic import BLACK, WHITE, board_facing, render_checkerboard, true_corners
from quadproj.geometry.pinhole import rodrigues

from quadproj.calibration import Checkerboard

pytest.importorskip("cv2")
BOARD = Checkerboard(9, 6, 0.12)
VIEWPOINT = (0.0, 0.0, -1.28)  # the hyperboloid's inner focus


def _camera(cop, tilt=(0.0, 0.0, 0.0)):
    """An 800 x 800 pinhole looking down at the lower sheet of (z^2 - (x^2 + y^2) / 0.64 = 1), rim at z = -3 m,
    from ``cop``: on the axis at the outer focus (0, 0, 1.28) the camera is central."""
    mirror = quadproj.Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0)
    R = rodrigues(tilt) @ np.diag([1.0, -1.0, -1.0])
    pinhole = quadproj.PinholeCamera([[760.0, 0, 399.5], [0, 760.0, 399.5], [0, 0, 1]], 800, 800, R=R,
                                     t=-R @ np.asarray(cop))
    return quadproj.CatadioptricCamera(mirror, pinhole)


CAMERAS = {"on_axis": _camera((0.0, 0.0, 1.28)), "off_axis": _camera((0.15, -0.1, 1.2), (0.03, -0.02, 0.0))}
POSE = board_facing(BOARD, center=(2.4, 0.9, -2.3), facing_from=VIEWPOINT)


@pytest.fixture(scope="module")
def images():
    return {name: render_checkerboard(camera, BOARD, POSE, samples=4) for name, camera in CAMERAS.items()}


def _pose_guess(pose):
    """The pose a few degrees and centimetres off, as a nominal design would give it."""
    return rodrigues([0.03, -0.02, 0.04]) @ pose[0], pose[1] + np.array([0.03, -0.02, 0.02])


@pytest.mark.parametrize("name", CAMERAS)
def test_true_corners_lie_where_the_reflected_rays_meet_the_board(name):
    camera = CAMERAS[name]
    pixels = true_corners(camera, BOARD, POSE)
    assert np.all(np.isfinite(pixels))
    rays = camera.backproject(pixels)
    R, t = POSE
    distance = ((t - rays.origins) @ R[:, 2]) / (rays.directions @ R[:, 2])
    on_board = (rays.origins + distance[:, None] * rays.directions - t) @ R
    np.testing.assert_allclose(on_board, BOARD.corners, atol=1e-6 * BOARD.square)


@pytest.mark.parametrize("name", CAMERAS)
def test_render_shows_the_squares_where_the_corners_say(images, name):
    image = images[name]
    grid = true_corners(CAMERAS[name], BOARD, POSE).reshape(BOARD.rows, BOARD.columns, 2)
    centres = (grid[:-1, :-1] + grid[1:, 1:] + grid[:-1, 1:] + grid[1:, :-1]) / 4
    values = image[np.rint(centres[..., 1]).astype(int), np.rint(centres[..., 0]).astype(int)]
    j, i = np.mgrid[0:values.shape[0], 0:values.shape[1]]
    black = (i + j) % 2 == 0  # the square between corners (0, 0) and (1, 1) is black
    assert np.all(values[black] < BLACK + 0.1) and np.all(values[~black] > WHITE - 0.1)
    levels = np.unique(image)
    assert np.sum((levels > BLACK + 0.05) & (levels < WHITE - 0.05) & (np.abs(levels - 0.5) > 1e-6)) > 10, \
        "no anti-aliased edge pixels: supersampling did not run"
    assert handedness(grid) < 0  # a mirror image reverses the board's handedness


@pytest.mark.parametrize("method", ["direct", "view"])
@pytest.mark.parametrize("name", CAMERAS)
def test_detected_corners_within_a_fifth_of_a_pixel_in_board_order(images, name, method):
    camera = CAMERAS[name]
    detected = detect_corners(images[name], BOARD, camera, board_pose=_pose_guess(POSE), method=method)
    error = np.linalg.norm(detected - true_corners(camera, BOARD, POSE), axis=1)
    assert error.max() < 0.2, f"{name}, {method}: corner errors up to {error.max():.3f} px"


def test_order_as_board_undoes_every_flip_and_half_turn(images):
    """The classic silent error: OpenCV's grid reversed, mirrored or turned; each comes back in board order."""
    image = (images["off_axis"] * 255).astype(np.uint8)
    grid = true_corners(CAMERAS["off_axis"], BOARD, POSE).reshape(BOARD.rows, BOARD.columns, 2)
    for shuffled in (grid, grid[::-1, ::-1], grid[:, ::-1], grid[::-1, :]):
        np.testing.assert_array_equal(order_as_board(shuffled, image, BOARD, mirrored=True), grid)


def test_a_board_turned_by_a_half_turn_is_still_in_board_order():
    camera = CAMERAS["off_axis"]
    R, t = POSE
    turn = np.diag([-1.0, -1.0, 1.0])  # about the board's normal: same plane, corner 0 now at the other end
    turned = (R @ turn, t + R @ BOARD.center - R @ turn @ BOARD.center)
    image = render_checkerboard(camera, BOARD, turned, samples=3)
    detected = detect_corners(image, BOARD, camera)
    truth = true_corners(camera, BOARD, turned)
    assert np.linalg.norm(truth[0] - true_corners(camera, BOARD, POSE)[-1]) < 1.0
    assert np.linalg.norm(detected - truth, axis=1).max() < 0.2


def test_no_board_gives_nan_and_a_warning():
    with pytest.warns(UserWarning, match="no 9 x 6 checkerboard found"):
        corners = detect_corners(np.full((200, 300), 0.5, np.float32), BOARD)
    assert corners.shape == (54, 2) and np.isnan(corners).all()


@pytest.mark.parametrize("arguments, message", [
    (dict(board=Checkerboard(8, 6, 0.1)), "columns \\+ rows even"),
    (dict(method="view"), "needs a camera and a board_pose"),
    (dict(method="fast"), "method must be"),
    (dict(image=np.zeros((4, 5, 2))), "must have shape"),
    (dict(image=np.zeros((4, 5), dtype=np.int32)), "must be uint8"),
    (dict(camera="camera"), "CatadioptricCamera"),
    (dict(board=(9, 6)), "Checkerboard"),
])
def test_bad_inputs_say_what_is_wrong(arguments, message):
    call = dict(image=np.zeros((40, 50), np.uint8), board=BOARD) | arguments
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(ValueError, match=message):
            detect_corners(call.pop("image"), call.pop("board"), **call)
