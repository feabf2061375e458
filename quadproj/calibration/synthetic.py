"""Synthetic calibration data: noisy observations of known points (for bundle adjustment) and checkerboard
images seen through a catadioptric camera, rendered by backward tracing.

Image frames and pixels as everywhere (OpenCV pixels, (0, 0) the centre of the top-left pixel); the board frame
is the checkerboard's: inner corner (i, j) at (i * square, j * square, 0), a board pose (R, t) places it in the
world, X_world = R X_board + t. The board is printed on its front, the side its z axis points away from (OpenCV's
convention: a camera in front of the board sees its x axis to the right and its y axis down).
"""
from collections.abc import Sequence

import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..geometry.mirror import Mirror
from ..geometry.pinhole import PinholeCamera
from ..core.array_types import ArrayLike, Float32Array, FloatArray
from .board import Checkerboard
from .bundle import Observations


def sphere_camera() -> CatadioptricCamera:
    """A pinhole (800 x 600, f = 1100 px) 0.6 m above a sphere of radius 0.15 m, looking down at it: strongly
    non-central, so that the scale of moving poses is well determined (near a hyperboloid's focus it is nearly a
    gauge). The bundle adjustment tests' and benchmark's camera; the world frame is the sphere's."""
    pinhole = PinholeCamera([[1100.0, 0, 399.5], [0, 1100.0, 299.5], [0, 0, 1]], 800, 600,
                            R=np.diag([1.0, -1.0, -1.0]), t=[0.0, 0.0, 0.6])
    return CatadioptricCamera(Mirror.sphere(0.15), pinhole)


def observe_points(cameras: Sequence[CatadioptricCamera], points: ArrayLike,
                   poses: Sequence[tuple[ArrayLike, ArrayLike]],
                   rng: np.random.Generator, noise_px: float = 0.1, device=None) -> Observations:
    """Observations of every point (P, 3), scene frame, that projects through every camera at every pose (scene ->
    world (R, t)), with Gaussian pixel noise of ``noise_px`` per coordinate."""
    points = np.asarray(points, dtype=np.float64)
    point, camera, pose, pixels = [], [], [], []
    for c, cam in enumerate(cameras):
        for f, (R, t) in enumerate(poses):
            seen = cam.project(points @ np.asarray(R).T + t, device=device)
            k = np.flatnonzero(seen.valid)
            point.append(k), camera.append(np.full(len(k), c)), pose.append(np.full(len(k), f))
            pixels.append(seen.pixels[k] + rng.normal(0, noise_px, (len(k), 2)))
    return Observations(point=np.concatenate(point), pixels=np.concatenate(pixels),
                        camera=np.concatenate(camera), pose=np.concatenate(pose))


def seen_twice(observations: Observations, points: ArrayLike) -> tuple[Observations, FloatArray]:
    """The observations and points (renumbered) of the points seen at least twice: those a bundle adjustment
    can place."""
    points = np.asarray(points, dtype=np.float64)
    keep = np.bincount(observations.point, minlength=len(points)) >= 2
    rows = keep[observations.point]
    renumber = np.cumsum(keep) - 1
    return Observations(point=renumber[observations.point[rows]], pixels=observations.pixels[rows],
                        camera=observations.camera[rows], pose=observations.pose[rows]), points[keep]


BLACK, WHITE = 0.1, 0.9
"""The grey levels of the board's squares and of its white margin."""


def board_facing(board: Checkerboard, center: ArrayLike,
                 facing_from: ArrayLike = (0.0, 0.0, 0.0)) -> tuple[FloatArray, FloatArray]:
    """A board pose (R, t), board -> world, with the board's middle at ``center`` (world) and its front towards
    ``facing_from`` (its z axis pointing away from that point, level: its x axis horizontal, its y axis as far
    down, world -z, as the plane allows)."""
    center, facing_from = np.asarray(center, dtype=np.float64), np.asarray(facing_from, dtype=np.float64)
    z = center - facing_from
    z /= np.linalg.norm(z)
    x = np.cross((0.0, 0.0, -1.0), z)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("board_facing: the board would lie flat (seen straight from above or below)")
    x /= np.linalg.norm(x)
    R = np.column_stack([x, np.cross(z, x), z])
    return R, center - R @ board.center


def true_corners(camera: CatadioptricCamera, board, pose: tuple[ArrayLike, ArrayLike],
                 device=None) -> FloatArray:
    """The board's inner corners in the image (rows * columns, 2) by the exact forward projection; NaN rows
    where a corner shows no reflection."""
    R, t = np.asarray(pose[0], dtype=np.float64), np.asarray(pose[1], dtype=np.float64)
    return camera.project(board.corners @ R.T + t, device=device).pixels


def checker_grey(board, xy: FloatArray, background: float, margin: float = 1.0) -> FloatArray:
    """Grey levels (N,) of board-frame points xy (N, 2), NaN rows for none: the squares (the one between corners
    (0, 0) and (1, 1) black), a white margin of ``margin`` squares around them, ``background`` beyond."""
    s = board.square
    cell = np.floor(np.nan_to_num(xy, nan=-1e9) / s)
    inside = np.all((cell >= -1) & (cell <= [board.columns - 1, board.rows - 1]), axis=1)
    on_sheet = np.all((xy >= -s * (1 + margin)) & (xy <= s * (np.array([board.columns, board.rows]) + margin - 1)
                                                    + s), axis=1)
    grey = np.where(on_sheet, WHITE, background)
    black = inside & (cell.sum(axis=1) % 2 == 0)
    return np.where(black, BLACK, grey)


def board_region(camera: CatadioptricCamera, board, pose: tuple[ArrayLike, ArrayLike], margin: float = 1.0,
                 device=None) -> tuple[slice, slice] | None:
    """(rows, columns) slices of the image that hold the board's sheet (with ``margin`` squares around its
    squares), from the forward projection of a 24 x 24 grid over the sheet, padded by 10 % and 4 pixels; None
    where no part of it projects."""
    s = board.square
    low, high = -s * (1 + margin), s * (np.array([board.columns, board.rows]) + margin)
    gx, gy = np.meshgrid(np.linspace(low, high[0], 24), np.linspace(low, high[1], 24))
    R, t = np.asarray(pose[0], dtype=np.float64), np.asarray(pose[1], dtype=np.float64)
    sheet = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)]) @ R.T + t
    pixels = camera.project(sheet, device=device).pixels
    pixels = pixels[np.all(np.isfinite(pixels), axis=1)]
    if not len(pixels):
        return None
    lo, hi = pixels.min(axis=0), pixels.max(axis=0)
    pad = 0.1 * (hi - lo) + 4
    lo = np.maximum(np.floor(lo - pad), 0).astype(int)
    hi = np.minimum(np.ceil(hi + pad) + 1, [camera.camera.width, camera.camera.height]).astype(int)
    return slice(lo[1], hi[1]), slice(lo[0], hi[0])


def render_checkerboard(camera: CatadioptricCamera, board, pose: tuple[ArrayLike, ArrayLike], *, samples: int = 4,
                        background: float = 0.5, margin: float = 1.0, device=None) -> Float32Array:
    """The camera's image (H, W) float32 of the board at ``pose`` (board -> world), by backward tracing: per
    pixel, ``samples`` x ``samples`` points (quadproj.maps.render.subpixel_offsets), each one's reflected ray
    (CatadioptricCamera.backproject, as quadproj.maps.ray_map) meets the board's plane, coloured by
    checker_grey; the average anti-aliases. Only the board_region is traced; pixels whose ray misses the mirror
    or the sheet get ``background``. The board does not hide the mirror."""
    from ..maps.render import subpixel_offsets

    R, t = np.asarray(pose[0], dtype=np.float64), np.asarray(pose[1], dtype=np.float64)
    image = np.full((camera.camera.height, camera.camera.width), background, dtype=np.float32)
    region = board_region(camera, board, (R, t), margin, device)
    if region is None:
        return image
    v, u = np.mgrid[region]
    pixels = np.column_stack([u.ravel(), v.ravel()]).astype(np.float64)
    offsets = subpixel_offsets(samples)
    total = np.zeros(len(pixels))
    for offset in offsets:
        rays = camera.backproject(pixels + offset, device=device)
        with np.errstate(divide="ignore", invalid="ignore"):
            distance = ((t - rays.origins) @ R[:, 2]) / (rays.directions @ R[:, 2])
        hit = rays.valid & (distance > 0)
        world = rays.origins + np.where(hit, distance, np.nan)[:, None] * rays.directions
        total += checker_grey(board, ((world - t) @ R)[:, :2], background, margin)
    image[region] = (total / len(offsets)).reshape(v.shape)
    return image
