"""Plane-sweep stereo through mirror rigs: one image of several mirrors (or several mirror cameras) -> a depth
map of a reference view, by exact projection of every (pixel, depth) scene point into every mirror.

Per reference pixel p and depth d the scene point X = view.center + d * ray_p (quadproj.stereo.view_rays) is
projected exactly into each mirror (kernels/stereo.py: the fast path or the full solve, then the pinhole), the
grey image sampled there (bilinear), and the samples compared over a window x window patch of the view (the patch
lies on the same fronto-parallel plane: the sweep's aggregation). Winner-take-all over the depths with a parabola
through the best cost and its neighbours (sub-depth), then the validity rule of ``SweepRule``.
"""
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..camera.rig import CatadioptricRig
from ..core.array_types import ArrayLike, BoolArray, Device, Float32Array, FloatArray
from ..core.errors import InputError, ShapeError, as_positive_int
from ..engine.stereo import COST_KINDS, sweep_costs
from ..maps.views import _View
from .view_rays import depth_rays

LUMA = np.array([0.2126, 0.7152, 0.0722])
"""Rec. 709 weights: the grey value of an RGB image that the costs compare."""


@dataclass(frozen=True)
class SweepRule:
    """When a pixel's depth counts as determined (else NaN).

    min_mirrors: mirrors that must see the scene point at the chosen depth (two at least: a match needs a pair).
    max_cost: the best cost must be at most this (ZNCC: 1 - mean correlation; 0.5 = correlation 0.5).
    min_confidence: the best cost must beat the best cost away from it (more than ``separation`` depths off) by
        this much: a flat or repetitive cost curve has no distinct minimum.
    separation: depth steps about the best that belong to its own valley.
    A minimum at the first or last depth is undetermined (the true depth may lie beyond the swept range).
    """

    min_mirrors: int = 2
    max_cost: float = 0.5
    min_confidence: float = 0.05
    separation: int = 2


@dataclass
class SweepResult:
    """plane_sweep's answer for a reference view of h x w pixels and D depths.

    depth (h, w) float64: z in the view frame (PerspectiveView) or distance from its centre (other views),
    NaN where undetermined; valid (h, w) bool; confidence (h, w) float32: how much the best cost beats the best
    one away from it (0 where undetermined); best_cost (h, w) float32; points (h, w, 3) world, metres, NaN where
    invalid; colors (h, w, C) float32: the mean of the mirrors' colours at the point, NaN where invalid;
    cost (h, w, D) float32 with keep_cost=True, else None; depths (D,) the swept depths.
    """

    depth: FloatArray
    valid: BoolArray
    confidence: Float32Array
    best_cost: Float32Array
    points: FloatArray
    colors: Float32Array
    depths: FloatArray
    cost: Float32Array | None = None


def _as_mirror_images(rig, image):
    """(cameras, image_of_mirror (M,), images (I, H, W, C) float32) of a rig and its image, or of a list of
    (CatadioptricCamera, image) pairs."""
    if isinstance(rig, CatadioptricRig):
        images = [_as_image(image, rig.camera, "image")]
        return list(rig.mirrors), np.zeros(len(rig.mirrors), dtype=np.int32), np.stack(images)
    pairs = list(rig) if isinstance(rig, (list, tuple)) else []
    if len(pairs) < 2 or not all(isinstance(p, tuple) and len(p) == 2 and isinstance(p[0], CatadioptricCamera)
                                 for p in pairs):
        raise InputError(f"rig must be a CatadioptricRig or a list of two or more (CatadioptricCamera, image) "
                         f"pairs; got {type(rig).__name__}")
    if image is not None:
        raise InputError("with a list of (CatadioptricCamera, image) pairs, pass image=None")
    images = [_as_image(img, cam.camera, f"image {k}") for k, (cam, img) in enumerate(pairs)]
    if len({img.shape for img in images}) != 1:
        raise InputError(f"the mirror cameras' images must have one size and channel count; got "
                         f"{sorted({img.shape for img in images})}")
    return [cam for cam, _ in pairs], np.arange(len(pairs), dtype=np.int32), np.stack(images)


def _as_image(image, pinhole, name):
    """``image`` as (H, W, C) float32 of the pinhole's size, finite."""
    array = np.asarray(image, dtype=np.float32)
    if array.ndim == 2:
        array = array[..., None]
    if array.ndim != 3 or array.shape[:2] != (pinhole.height, pinhole.width):
        raise ShapeError(name, f"({pinhole.height}, {pinhole.width}, C) (the camera's image size)", array.shape)
    if not np.all(np.isfinite(array)):
        raise InputError(f"{name} has NaN or infinite pixels")
    return array


def grey(images):
    """(I, H, W) float32 grey values of (I, H, W, C) images: Rec. 709 luma for C = 3 or 4, else the mean."""
    if images.shape[-1] in (3, 4):
        return np.ascontiguousarray(images[..., :3] @ LUMA.astype(np.float32))
    return np.ascontiguousarray(images.mean(axis=-1))


def _as_depths(depths):
    depths = np.asarray(depths, dtype=np.float64)
    if depths.ndim != 1 or len(depths) < 3:
        raise ShapeError("depths", "(D,) with D >= 3", depths.shape)
    if not np.all(np.isfinite(depths)) or not np.all(depths > 0) or not np.all(np.diff(depths) > 0):
        raise InputError("depths must be finite, positive and increasing")
    return depths


def plane_sweep(rig: CatadioptricRig | Sequence[tuple[CatadioptricCamera, ArrayLike]], image: ArrayLike | None,
                view: _View, depths: ArrayLike, *, window: int = 5, cost: str = "zncc", keep_cost: bool = False,
                rule: SweepRule = SweepRule(), device: Device = None, threads: int | None = None,
                progress: bool = False) -> SweepResult:
    """The depth map of ``view`` from one ``image`` (H, W, C) of the ``rig``'s mirrors (or ``rig`` a list of
    (CatadioptricCamera, image) pairs and ``image`` None: several mirror cameras, images of one size).

    view: a quadproj.views view (its centre and rays, world); depths: (D,) increasing, positive: z in the view's
    frame for a PerspectiveView, distance from its centre for the other views (metres). window: odd side of the
    cost window (pixels of the view); cost: "zncc" (1 - mean ZNCC over the pairs of mirrors) or "variance"
    (the variance of the samples across mirrors, mean over the window). keep_cost: also return the cost volume.
    rule: the validity rule (SweepRule). device: any Warp device (None: CUDA when present); threads: CPU threads;
    progress: a tqdm bar over the depths.
    Returns a SweepResult.
    """
    cameras, image_of_mirror, images, depths, window = check_sweep(rig, image, view, depths, window, cost, rule)
    rays, _seen = depth_rays(view)
    volume, seen_by = sweep_costs(view.center, rays, (view.height, view.width), depths, cameras, image_of_mirror,
                                  grey(images), window=window, cost=cost, device=device, threads=threads,
                                  progress=progress)
    return result_of_costs(volume, seen_by, view, rays, depths, rule, keep_cost,
                           lambda points: mean_colours(cameras, image_of_mirror, images, points, device))


def check_sweep(rig, image, view, depths, window, cost, rule):
    """plane_sweep's checks: (cameras, image_of_mirror (M,), images (I, H, W, C) float32, depths (D,), window)."""
    if not isinstance(view, _View) or not hasattr(view, "directions"):
        raise InputError(f"view must be one of the quadproj.views views; got {type(view).__name__}")
    cameras, image_of_mirror, images = _as_mirror_images(rig, image)
    if len(cameras) < 2:
        raise InputError(f"plane_sweep needs two mirrors at least; got {len(cameras)}")
    depths = _as_depths(depths)
    window = as_positive_int(window, "window")
    if window % 2 == 0:
        raise InputError(f"window must be odd (a patch centred on the pixel); got {window}")
    if cost not in COST_KINDS:
        raise InputError(f"cost must be one of {sorted(COST_KINDS)}; got {cost!r}")
    if not isinstance(rule, SweepRule):
        raise InputError(f"rule must be a quadproj.stereo.SweepRule; got {type(rule).__name__}")
    return cameras, image_of_mirror, images, depths, window


def result_of_costs(volume, seen_by, view, rays, depths, rule, keep_cost, colours_of):
    """The SweepResult of a cost volume (P, D) and seen_by (P, D) of ``view`` (its depth rays (P, 3)):
    winner_take_all, the world points and their colours (``colours_of(points (P, 3)) -> (P, C)``)."""
    depth, best_cost, confidence, valid = winner_take_all(volume, seen_by, depths, rule)
    points = view.center + depth[:, None] * rays
    colors = colours_of(points)
    shape = (view.height, view.width)
    return SweepResult(depth.reshape(shape), valid.reshape(shape), confidence.reshape(shape),
                       best_cost.reshape(shape), points.reshape(shape + (3,)),
                       colors.reshape(shape + (colors.shape[-1],)), depths,
                       volume.reshape(shape + (len(depths),)) if keep_cost else None)


def winner_take_all(volume, seen_by, depths, rule):
    """(depth (P,), best cost (P,), confidence (P,), valid (P,)) from the cost volume (P, D) and the mirrors
    that see each point (P, D): the best depth, refined by a parabola through its neighbours' costs (in depth
    steps, then interpolated in ``depths``), and the validity rule."""
    count, n_depths = volume.shape
    finite = np.isfinite(volume)
    filled = np.where(finite, volume, np.inf)
    best = np.argmin(filled, axis=1)
    rows = np.arange(count)
    best_cost = filled[rows, best]
    steps = np.arange(n_depths)
    away = np.abs(steps[None, :] - best[:, None]) > rule.separation
    runner_up = np.min(np.where(away, filled, np.inf), axis=1)
    confidence = np.where(np.isfinite(best_cost), np.minimum(runner_up, 2.0) - best_cost, 0.0)
    inner = (best > 0) & (best < n_depths - 1)
    left = filled[rows, np.clip(best - 1, 0, n_depths - 1)]
    right = filled[rows, np.clip(best + 1, 0, n_depths - 1)]
    with np.errstate(invalid="ignore", divide="ignore"):
        curvature = left - 2 * best_cost + right
        shift = np.clip(0.5 * (left - right) / curvature, -0.5, 0.5)
    refined = inner & np.isfinite(shift) & (curvature > 0)
    position = best + np.where(refined, shift, 0.0)
    valid = (inner & refined & np.isfinite(best_cost) & (best_cost <= rule.max_cost)
             & (confidence >= rule.min_confidence) & (seen_by[rows, best] >= rule.min_mirrors))
    depth = np.where(valid, np.interp(position, steps, depths), np.nan)
    return depth, best_cost.astype(np.float32), np.where(valid, confidence, 0.0).astype(np.float32), valid


def mean_colours(cameras, image_of_mirror, images, points, device):
    """(P, C) float32: the mean over the mirrors that see them of the bilinear colour of ``points`` (P, 3) world
    (NaN rows: none), by each CatadioptricCamera.project; NaN where no mirror sees the point."""
    total = np.zeros((len(points), images.shape[-1]))
    seen = np.zeros(len(points))
    good = np.all(np.isfinite(points), axis=1)
    for camera, index in zip(cameras, image_of_mirror):
        if not good.any():
            break
        result = camera.project(points[good], device=device)
        colours = bilinear_colours(images[index], result.pixels[result.valid])
        rows = np.flatnonzero(good)[result.valid]
        total[rows] += colours
        seen[rows] += 1
    with np.errstate(invalid="ignore", divide="ignore"):
        return (total / seen[:, None]).astype(np.float32)


def bilinear_colours(image, pixels):
    """(N, C) bilinear samples of ``image`` (H, W, C) at ``pixels`` (N, 2) (u, v; pixel centres at integers),
    edges clamped, as the sweep kernel samples."""
    height, width = image.shape[:2]
    u0 = np.clip(np.floor(pixels[:, 0]).astype(int), 0, width - 1)
    v0 = np.clip(np.floor(pixels[:, 1]).astype(int), 0, height - 1)
    u1, v1 = np.minimum(u0 + 1, width - 1), np.minimum(v0 + 1, height - 1)
    a = np.clip(pixels[:, 0] - u0, 0, 1)[:, None]
    b = np.clip(pixels[:, 1] - v0, 0, 1)[:, None]
    top = image[v0, u0] * (1 - a) + image[v0, u1] * a
    bottom = image[v1, u0] * (1 - a) + image[v1, u1] * a
    return top * (1 - b) + bottom * b
