"""The best central model of the same corners, for comparison: Mei's unified model (a projection onto a unit
sphere, then from a point xi above its centre through a pinhole with k1, k2, p1, p2) as OpenCV's omnidir module
(opencv-contrib) has it.

1. cv2.omnidir.calibrate on all views; where its initialisation keeps fewer than half of them, on fixed subsets
   (every 2nd, every 3rd view...), keeping the fit that uses most views.
2. The views it left out: the pixels lifted to the sphere (cv2.undistortPoints, Mei's closed-form lift), each
   board's pose fitted to those rays (poses.fit_pose_to_rays).
3. All views refined together (SciPy least_squares, finite differences on the sparse pattern) over K (fx, fy,
   cx, cy), xi, the distortion and every pose: the central model's best fit to every corner.
"""
from dataclasses import dataclass

import numpy as np

from ..core.array_types import FloatArray
from .board import Checkerboard
from .poses import fit_pose_to_rays

_CRITERIA_ITERATIONS = 300
_INTRINSICS = 9  # fx, fy, cx, cy, xi, k1, k2, p1, p2


@dataclass
class CentralFit:
    """The central fit: rms_px (sqrt of the mean squared residual length over every seen corner), residuals per
    view ((rows * columns, 2) px, NaN for corners not seen), K (3, 3), xi, dist (k1, k2, p1, p2), and what
    cv2.omnidir.calibrate alone gave: opencv_views (the views it used) and opencv_rms_px (over those)."""

    rms_px: float
    residuals: list[FloatArray]
    K: FloatArray
    xi: float
    dist: FloatArray
    opencv_views: list[int]
    opencv_rms_px: float


def _omnidir():
    try:
        import cv2

        return cv2, cv2.omnidir
    except (ImportError, AttributeError):
        raise ImportError("the central model needs OpenCV's contrib modules: pip install "
                          "opencv-contrib-python-headless") from None


def fit_central(board: Checkerboard, observations: list[FloatArray], image_size: tuple[int, int]) -> CentralFit:
    """Mei's central model fitted to ``observations`` (as for calibrate) of ``board`` in an image of
    ``image_size`` (width, height) px. ImportError without opencv-contrib; ValueError if OpenCV finds no start."""
    cv2, omnidir = _omnidir()
    from scipy.optimize import least_squares
    from scipy.sparse import lil_matrix

    seen = [np.isfinite(o[:, 0]) for o in observations]
    objects = [board.corners[s][None].astype(np.float64) for s in seen]
    images = [o[s][None].astype(np.float64) for o, s in zip(observations, seen)]
    start = _opencv_start(cv2, omnidir, objects, images, image_size)
    K, xi, dist, poses, opencv_views, opencv_rms = start
    for view in range(len(objects)):
        if view not in poses:
            directions = _lift(cv2, images[view][0], K, xi, dist)
            R, t = fit_pose_to_rays(objects[view][0], np.zeros_like(directions), directions)
            poses[view] = (cv2.Rodrigues(R)[0].ravel(), t)
    z0 = np.concatenate([[K[0, 0], K[1, 1], K[0, 2], K[1, 2], xi], dist]
                        + [np.concatenate(poses[v]) for v in range(len(objects))])

    def residuals(z):
        K_z = np.array([[z[0], 0.0, z[2]], [0.0, z[1], z[3]], [0.0, 0.0, 1.0]])
        out = []
        for v, (obj, img) in enumerate(zip(objects, images)):
            pose = z[_INTRINSICS + 6 * v:_INTRINSICS + 6 * v + 6]
            predicted, _ = omnidir.projectPoints(obj, pose[:3], pose[3:], K_z, float(z[4]), z[5:9])
            out.append((predicted.reshape(-1, 2) - img[0]).ravel())
        return np.concatenate(out)

    pattern = lil_matrix((2 * sum(o.shape[1] for o in objects), len(z0)), dtype=np.int8)
    pattern[:, :_INTRINSICS] = 1
    row = 0
    for v, obj in enumerate(objects):
        pattern[row:row + 2 * obj.shape[1], _INTRINSICS + 6 * v:_INTRINSICS + 6 * v + 6] = 1
        row += 2 * obj.shape[1]
    solution = least_squares(residuals, z0, method="trf", jac_sparsity=pattern.tocsr(), x_scale="jac",
                             max_nfev=200)
    z = solution.x
    flat = residuals(z).reshape(-1, 2)
    per_view, row = [], 0
    for s in seen:
        full = np.full((len(s), 2), np.nan)
        full[s] = flat[row:row + s.sum()]
        per_view.append(full)
        row += s.sum()
    return CentralFit(float(np.sqrt(np.mean(np.sum(flat ** 2, axis=1)))), per_view,
                      np.array([[z[0], 0.0, z[2]], [0.0, z[1], z[3]], [0.0, 0.0, 1.0]]), float(z[4]), z[5:9].copy(),
                      opencv_views, opencv_rms)


def _opencv_start(cv2, omnidir, objects, images, image_size):
    """(K, xi, dist, {view: (rvec, tvec)}, views used, RMS) of cv2.omnidir.calibrate on all views, or on the fixed
    subset it uses most views of where it keeps fewer than half."""
    criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, _CRITERIA_ITERATIONS, 1e-12)
    count = len(objects)
    subsets = [list(range(count))] + [list(range(offset, count, stride)) for stride in (2, 3)
                                      for offset in range(stride)]
    best = None
    for subset in subsets:
        try:
            rms, K, xi, dist, rvecs, tvecs, used = omnidir.calibrate(
                [objects[v] for v in subset], [images[v] for v in subset], tuple(image_size), np.eye(3),
                np.array([[1.0]]), np.zeros((1, 4)), omnidir.CALIB_FIX_SKEW, criteria)
        except cv2.error:
            continue
        views = [subset[int(k)] for k in np.ravel(used)] if used is not None else []
        if best is None or len(views) > len(best[4]):
            poses = {v: (np.ravel(r), np.ravel(t)) for v, r, t in zip(views, rvecs, tvecs)}
            best = (K, float(np.ravel(xi)[0]), np.ravel(dist), poses, views, float(rms))
        if 2 * len(best[4]) >= count:
            break
    if best is None or len(best[4]) < 2:
        raise ValueError("cv2.omnidir.calibrate found no start for the central model in these views")
    return best


def _lift(cv2, pixels, K, xi, dist):
    """(n, 3) unit directions from the sphere's centre of ``pixels`` (n, 2), Mei's model."""
    m = cv2.undistortPoints(pixels.reshape(-1, 1, 2), K, dist).reshape(-1, 2)
    r2 = np.sum(m ** 2, axis=1)
    eta = (xi + np.sqrt(1 + (1 - xi * xi) * r2)) / (r2 + 1)
    directions = np.column_stack([eta * m[:, 0], eta * m[:, 1], eta - xi])
    return directions / np.linalg.norm(directions, axis=1, keepdims=True)
