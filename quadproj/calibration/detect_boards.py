"""The board's corners in every image of a calibration set, through the nominal camera where the direct detector
fails or errs: the observations calibrate() takes.

Per image: OpenCV's detector on the image itself (detect.py, "direct") and the search views through the nominal
model (board_search.py, "view"). Both run: on bent, small squares near a mirror's rim the direct detector can
place a few corners several pixels off with no warning (seen: 8.7 px on an off-axis design camera), while the
view undoes most of the bending (but its detection, too, can err). Where both find the board and agree within
AGREE_PX everywhere, the direct corners are kept; where they disagree, the grid that the nominal camera explains
better (nominal_misfit: a misplaced corner stands out against the smooth error of a nominal model a few degrees
off); where one finds it, that one's; neither: the image is dropped (NaN). Every grid is refined by
cv2.cornerSubPix in the original image.
"""
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..core.array_types import Device, FloatArray
from .board_search import SearchViews, search_board
from .detect import detect_corners, grey_u8, refine_corners
from .poses import initial_board_pose

AGREE_PX = 1.0
"""The direct and the view's corners agree when no corner of the two lies further apart than this (px)."""


@dataclass
class Detections:
    """``observations``: per image (rows * columns, 2) pixels in the board's order, NaN where the board was not
    found; ``methods``: per image "direct", "view", "direct (view disagreed)", "view (direct disagreed)" or
    "none"."""

    observations: list[FloatArray]
    methods: list[str]

    @property
    def found(self) -> list[int]:
        """The indices of the images where the board was found."""
        return [k for k, method in enumerate(self.methods) if method != "none"]


def detect_boards(images: Sequence[np.ndarray], board, nominal: CatadioptricCamera, *,
                  distance: float | None = None, device: Device = None,
                  progress: Callable[[int], None] | None = None) -> Detections:
    """The corners of ``board`` in each image (H, W[, C]) of ``nominal`` (the camera's design; its image size).
    ``distance``: about how far the boards are from the mirror, a length (default: the mirror's size; the
    search views need it only roughly).
    ``progress(k)`` is called after image k."""
    if not isinstance(nominal, CatadioptricCamera):
        raise ValueError(f"nominal must be a quadproj.CatadioptricCamera; got {type(nominal).__name__}")
    views = SearchViews(nominal, nominal.mirror.size if distance is None else distance, device=device)
    observations, methods = [], []
    for k, image in enumerate(images):
        grey = grey_u8(image)
        if grey.shape != (nominal.camera.height, nominal.camera.width):
            raise ValueError(f"image {k} is {grey.shape[1]} x {grey.shape[0]} pixels; the camera's is "
                             f"{nominal.camera.width} x {nominal.camera.height}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "no board found" is counted here, not warned per image
            direct = detect_corners(grey, board, method="direct")
        grid = search_board(grey, board, views)
        viewed = None if grid is None else refine_corners(grey, grid).reshape(-1, 2)
        observation, method = _choose(direct, viewed, nominal, board, device)
        observations.append(observation)
        methods.append(method)
        if progress is not None:
            progress(k)
    return Detections(observations, methods)


def _choose(direct, viewed, nominal, board, device) -> tuple[FloatArray, str]:
    """The corners to keep of the direct and the view's detection (either None or NaN where not found)."""
    found = bool(np.all(np.isfinite(direct)))
    if viewed is None:
        return direct, "direct" if found else "none"
    if not found:
        return viewed, "view"
    if np.linalg.norm(direct - viewed, axis=1).max() <= AGREE_PX:
        return direct, "direct"
    if nominal_misfit(nominal, board, viewed, device) < nominal_misfit(nominal, board, direct, device):
        return viewed, "view (direct disagreed)"
    return direct, "direct (view disagreed)"


def nominal_misfit(nominal: CatadioptricCamera, board, pixels: FloatArray, device: Device = None) -> float:
    """How badly the nominal camera explains ``pixels`` (rows * columns, 2): the residuals against the board's
    corners projected through ``nominal`` at the board pose fitted to them (initial_board_pose) are smooth over
    the grid where only the model is off; the largest second difference of the residuals along the board's rows
    and columns (px) measures what is not. inf where no pose can be fitted."""
    try:
        R, t = initial_board_pose(nominal, board.corners, pixels, device=device)
    except ValueError:
        return np.inf
    residual = (nominal.project(board.corners @ R.T + t, device=device).pixels - pixels)
    residual = residual.reshape(board.rows, board.columns, 2)
    bends = [np.diff(residual, 2, axis=0), np.diff(residual, 2, axis=1)]
    return float(np.nan_to_num(max(np.linalg.norm(b, axis=-1).max() for b in bends), nan=np.inf))
