"""Checkerboard corners in a catadioptric image (OpenCV), in the board's own order.

OpenCV's findChessboardCornersSB finds the grid; its order is OpenCV's, which may be the board's turned by a
half turn or, in a mirror image (every catadioptric image is one), mirrored. detect_corners puts the corners in
the board's order (index j * columns + i for the corner at (i * square, j * square, 0)) from the image itself: the
handedness of the grid (seen from the board's front, its x axis to the right of its y axis, OpenCV's convention;
a mirror reverses that) and the colours (the square between corners (0, 0) and (1, 1) is black,
quadproj.calibration.synthetic.checker_grey). Where the mirror's distortion defeats the detector and a camera
model with a board pose estimate is given, the board is detected in a virtual perspective view of its plane
(quadproj.maps.remap_maps, ScenePlane, PerspectiveView), mapped back through the model and refined in the original
image by cv2.cornerSubPix.
"""
import warnings
from typing import Literal

import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..core.array_types import ArrayLike, FloatArray
from ..core.errors import ShapeError

VIEW_SIZE = 640
"""Width and height (pixels) of the virtual perspective view."""


def grey_u8(image):
    """``image`` (H, W[, C]; uint8, uint16 or float 0..1) as one uint8 grey channel (H, W)."""
    image = np.asarray(image)
    if image.ndim == 3 and image.shape[2] in (3, 4):
        image = image[..., :3].mean(axis=2)
    elif image.ndim == 3 and image.shape[2] == 1:
        image = image[..., 0]
    if image.ndim != 2:
        raise ShapeError("image", "(H, W), (H, W, 1), (H, W, 3) or (H, W, 4)", tuple(image.shape))
    if image.dtype == np.uint8:
        return image
    if image.dtype.kind == "f":
        return (np.clip(np.nan_to_num(image), 0.0, 1.0) * 255 + 0.5).astype(np.uint8)
    if image.dtype == np.uint16:
        return (image / 257 + 0.5).astype(np.uint8)
    raise ValueError(f"image must be uint8, uint16 or float in 0..1; got dtype {image.dtype}")


def _find(grey, board):
    """OpenCV's corners (rows, columns, 2) in OpenCV's order, or None."""
    import cv2

    flags = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_EXHAUSTIVE | cv2.CALIB_CB_ACCURACY
    found, corners = cv2.findChessboardCornersSB(grey, (board.columns, board.rows), flags=flags)
    if not found:
        return None
    return corners.reshape(board.rows, board.columns, 2).astype(np.float64)


def handedness(grid: FloatArray) -> float:
    """The mean sign of (p[j, i+1] - p[j, i]) x (p[j+1, i] - p[j, i]) over a grid (rows, columns, 2) of pixels:
    +1 where the grid's i axis lies to the right of its j axis as in a direct view (image x right, y down),
    -1 in a mirror image."""
    across, down = grid[:-1, 1:] - grid[:-1, :-1], grid[1:, :-1] - grid[:-1, :-1]
    return float(np.mean(np.sign(across[..., 0] * down[..., 1] - across[..., 1] * down[..., 0])))


def _darkness_order(grid, grey):
    """Mean grey of the squares that should be black ((i + j) even) minus that of the others: negative when the
    grid (rows, columns, 2) is in the board's order."""
    import cv2

    centres = (grid[:-1, :-1] + grid[1:, 1:] + grid[:-1, 1:] + grid[1:, :-1]) / 4
    values = np.array([cv2.getRectSubPix(grey, (3, 3), (float(u), float(v))).mean()
                       for u, v in centres.reshape(-1, 2)]).reshape(centres.shape[:2])
    j, i = np.mgrid[0:values.shape[0], 0:values.shape[1]]
    even = (i + j) % 2 == 0
    return values[even].mean() - values[~even].mean()


def order_as_board(grid: FloatArray, grey: np.ndarray, board, mirrored: bool) -> FloatArray:
    """OpenCV's grid (rows, columns, 2) put in the board's order: mirrored (the i axis reversed) where its
    handedness is not the expected one (negative for a ``mirrored`` image), then turned by a half turn where the
    squares that should be black are not the dark ones."""
    if handedness(grid) * (-1 if mirrored else 1) < 0:
        grid = grid[:, ::-1]
    if _darkness_order(grid, grey) > 0:
        grid = grid[::-1, ::-1]
    return grid


def _board_view(camera, board, pose):
    """A PerspectiveView square on to the board (its x, y the board's), at the distance of the mirror from it,
    with the board's sheet filling about 70 % of it, and the board's ScenePlane."""
    from ..maps import ScenePlane
    from ..maps.views import PerspectiveView

    R, t = np.asarray(pose[0], dtype=np.float64), np.asarray(pose[1], dtype=np.float64)
    middle = R @ np.array([(board.columns - 1) * board.square / 2, (board.rows - 1) * board.square / 2, 0.0]) + t
    distance = float(np.linalg.norm(middle - camera.mirror_t))
    f = 0.7 * VIEW_SIZE * distance / ((max(board.columns, board.rows) + 3) * board.square)
    K = np.array([[f, 0, (VIEW_SIZE - 1) / 2], [0, f, (VIEW_SIZE - 1) / 2], [0, 0, 1]])
    view = PerspectiveView(VIEW_SIZE, VIEW_SIZE, R=R.T, center=middle - distance * R[:, 2], K=K)
    return view, ScenePlane(t, R[:, 2])


def _detect_in_view(grey, board, camera, pose, device):
    """Corners (rows, columns, 2) in the original image from a detection in the virtual view of the board; None
    where the view shows none."""
    from ..maps import remap_maps

    view, plane = _board_view(camera, board, pose)
    return detect_in_virtual_view(grey, board, camera, view, plane, remap_maps(camera, view, plane, device=device),
                                  device)


def view_image(grey, maps):
    """The uint8 image ``grey`` resampled into a virtual view by its RemapMaps (grey 128 where the view sees no
    mirror)."""
    import cv2

    return cv2.remap(grey, np.nan_to_num(maps.map_x, nan=-1e4), np.nan_to_num(maps.map_y, nan=-1e4),
                     cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=128)


def detect_in_virtual_view(grey, board, camera, view, scene, maps, device, picture=None):
    """Corners (rows, columns, 2) in the original image from a detection in ``view`` (a PerspectiveView; maps:
    its RemapMaps for ``scene``, a ScenePlane or SceneSphere): the view's corners put in the board's order (a
    view is a direct view, never mirrored), their rays to ``scene`` projected back through ``camera``; None where
    the view shows no board. ``picture``: the view's image, when already resampled."""
    picture = view_image(grey, maps) if picture is None else picture
    grid = _find(picture, board)
    if grid is None:
        return None
    grid = order_as_board(grid, picture, board, mirrored=False)
    directions, _ = view.directions(grid.reshape(-1, 2))
    distance = scene.distance(view.center, directions)
    on_scene = view.center + distance[:, None] * directions
    pixels = camera.project(on_scene, device=device).pixels
    return pixels.reshape(board.rows, board.columns, 2)


def refine_corners(grey, grid):
    """cv2.cornerSubPix in the original image, its window a third of the smallest corner spacing (2 to 7 px)."""
    import cv2

    spacing = min(np.linalg.norm(np.diff(grid, axis=0), axis=-1).min(),
                  np.linalg.norm(np.diff(grid, axis=1), axis=-1).min())
    half = int(np.clip(spacing / 3, 2, 7))
    corners = grid.reshape(-1, 1, 2).astype(np.float32)
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    cv2.cornerSubPix(grey, corners, (half, half), (-1, -1), criteria)
    return corners.reshape(grid.shape).astype(np.float64)


def detect_corners(image: ArrayLike, board, camera: CatadioptricCamera | None = None, *,
                   board_pose: tuple[ArrayLike, ArrayLike] | None = None,
                   method: Literal["auto", "direct", "view"] = "auto", mirrored: bool = True,
                   device=None) -> FloatArray:
    """The board's inner corners in ``image`` (H, W[, C]; uint8, uint16 or float 0..1): (rows * columns, 2)
    OpenCV pixels in the board's order (index j * columns + i), all NaN (with a warning) where none are found.

    ``method`` "direct": OpenCV on the image itself; "view": in a virtual perspective view of the board's plane
    through ``camera`` at the estimate ``board_pose`` (R, t, board -> world; a few degrees and centimetres off
    is enough), mapped back and refined in the image; "auto": direct, then the view where that fails and a
    camera and pose are given. ``mirrored``: the image is seen in one mirror (a catadioptric image), which
    reverses the board's handedness. A board with columns + rows even looks the same after a half turn: refused
    (ValueError), as its order could not be told.
    """
    try:
        import cv2  # noqa: F401 (the helpers import it again)
    except ImportError as exc:
        raise ImportError("detect_corners needs OpenCV: pip install 'quadproj[calibration]'") from exc
    if method not in ("auto", "direct", "view"):
        raise ValueError(f"method must be 'auto', 'direct' or 'view'; got {method!r}")
    for name in ("columns", "rows", "square"):
        if not hasattr(board, name):
            raise ValueError(f"board must be a Checkerboard (columns, rows, square); got {type(board).__name__}")
    if board.columns < 2 or board.rows < 2:
        raise ValueError(f"board must have at least 2 x 2 inner corners; got {board.columns} x {board.rows}")
    if (board.columns + board.rows) % 2 == 0:
        raise ValueError(f"a {board.columns} x {board.rows} board (columns + rows even) looks the same after a half "
                         "turn, so its corners' order cannot be told: use one odd and one even count")
    if method == "view" and (camera is None or board_pose is None):
        raise ValueError("method 'view' needs a camera and a board_pose estimate")
    if camera is not None and not isinstance(camera, CatadioptricCamera):
        raise ValueError(f"camera must be a quadproj.CatadioptricCamera; got {type(camera).__name__}")
    grey = grey_u8(image)
    grid = None
    if method in ("auto", "direct"):
        grid = _find(grey, board)
        if grid is not None:
            grid = refine_corners(grey, order_as_board(grid, grey, board, mirrored))
    if grid is None and method != "direct" and camera is not None and board_pose is not None:
        grid = _detect_in_view(grey, board, camera, board_pose, device)
        if grid is not None and np.all(np.isfinite(grid)):
            grid = refine_corners(grey, grid)
    if grid is None or not np.all(np.isfinite(grid)):
        warnings.warn(f"no {board.columns} x {board.rows} checkerboard found (method {method!r}); corners are NaN",
                      stacklevel=2)
        return np.full((board.rows * board.columns, 2), np.nan)
    return grid.reshape(-1, 2)
