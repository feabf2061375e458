"""The best central approximation of a mirror camera, for comparison with the exact model (docs/stereo.md).

A non-central camera's reflected rays do not meet in one point. Its central approximation keeps each pixel's
reflected direction (exact, from CatadioptricCamera.backproject) but starts every ray at one viewpoint: the
point closest, in least squares, to all the mirror's reflected rays (the centre of its caustic, as a single
viewpoint would be). A scene point then projects to the pixel whose direction points at it from there, found by
Gauss-Newton on the pixel (finite-difference Jacobian of the backprojected direction).
"""
from dataclasses import dataclass

import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..core.array_types import BoolArray, Device, FloatArray
from ..maps.remap import ray_map

NEWTON_STEPS = 6
STEP_PIXELS = 0.25
"""Finite-difference step of the direction's Jacobian (pixels)."""
DIRECTION_TOLERANCE = 1e-6
"""A solved pixel's direction must match the point's to this (radians); else it is no image of the point."""


def closest_point_to_lines(origins: FloatArray, directions: FloatArray) -> FloatArray:
    """(3,) the point minimising the sum of squared distances to the lines origins + s directions (N, 3 each,
    unit directions): sum (I - d d^T) (c - o) = 0."""
    projector = np.eye(3)[None] - directions[:, :, None] * directions[:, None, :]
    return np.linalg.solve(projector.sum(axis=0), np.einsum("nij,nj->i", projector, origins))


@dataclass
class CentralApproximation:
    """A mirror camera with all its reflected rays moved to start at ``viewpoint`` (world, metres); ``camera``
    the exact CatadioptricCamera; ``rms_offset`` the rms distance (metres) of its rays from the viewpoint."""

    camera: CatadioptricCamera
    viewpoint: FloatArray
    rms_offset: float

    @classmethod
    def fit(cls, camera: CatadioptricCamera, *, device: Device = None) -> "CentralApproximation":
        """The viewpoint fitted to the reflected rays of every pixel that sees the mirror."""
        rays = ray_map(camera, device=device)
        origins, directions = rays.mirror_points[rays.valid], rays.directions[rays.valid]
        if len(origins) < 3:
            raise ValueError("the camera sees too little of its mirror to fit a viewpoint")
        viewpoint = closest_point_to_lines(origins, directions)
        offset = np.cross(viewpoint - origins, directions)
        return cls(camera, viewpoint, float(np.sqrt(np.mean(np.sum(offset ** 2, axis=1)))))

    def _directions(self, pixels, device):
        rays = self.camera.backproject(pixels, device=device)
        return rays.directions

    def project(self, points: FloatArray, *, device: Device = None) -> tuple[FloatArray, BoolArray]:
        """World points (N, 3) -> (pixels (N, 2), valid (N,)): the pixel whose reflected direction points from the
        viewpoint at the point; NaN where no pixel of the mirror does."""
        pinhole = self.camera.camera
        wanted = points - self.viewpoint
        wanted = wanted / np.linalg.norm(wanted, axis=1, keepdims=True)
        pixels = self._start(wanted, device)
        du, dv = np.array([STEP_PIXELS, 0.0]), np.array([0.0, STEP_PIXELS])
        for _ in range(NEWTON_STEPS):
            d0 = self._directions(pixels, device)
            ju = (self._directions(pixels + du, device) - d0) / STEP_PIXELS
            jv = (self._directions(pixels + dv, device) - d0) / STEP_PIXELS
            jacobian = np.stack([ju, jv], axis=2)  # (N, 3, 2)
            normal = np.einsum("nki,nkj->nij", jacobian, jacobian)
            rhs = np.einsum("nki,nk->ni", jacobian, wanted - d0)
            with np.errstate(invalid="ignore"):
                ok = np.isfinite(normal).all(axis=(1, 2)) & (np.abs(np.linalg.det(np.nan_to_num(normal))) > 1e-30)
            step = np.full_like(pixels, np.nan)
            step[ok] = np.linalg.solve(normal[ok], rhs[ok][..., None])[..., 0]
            pixels = pixels + np.clip(step, -20, 20)
        error = np.linalg.norm(self._directions(pixels, device) - wanted, axis=1)
        valid = (error <= DIRECTION_TOLERANCE) & pinhole.in_image(np.nan_to_num(pixels, nan=-1.0))
        pixels[~valid] = np.nan
        return pixels, valid

    def _start(self, wanted, device):
        """Start pixels (N, 2): the pixel of a coarse grid over the image whose direction is nearest."""
        from scipy.spatial import cKDTree

        pinhole = self.camera.camera
        v, u = np.mgrid[0:pinhole.height:2, 0:pinhole.width:2]
        grid = np.column_stack([u.ravel(), v.ravel()]).astype(np.float64)
        directions = self._directions(grid, device)
        seen = np.all(np.isfinite(directions), axis=1)
        _, nearest = cKDTree(directions[seen]).query(np.nan_to_num(wanted))
        return grid[seen][nearest].copy()


def central_sweep(rig, image, view, depths, *, window: int = 5, cost: str = "zncc", rule=None,
                  device: Device = None):
    """plane_sweep with every mirror replaced by its CentralApproximation: the same samples (bilinear, grey),
    cost kernel, winner-take-all and validity rule; only the projection differs (host code, one depth at a
    time: for comparison, not speed). Returns (SweepResult, [CentralApproximation per mirror])."""
    from .sweep import SweepRule, bilinear_colours, check_sweep, grey, result_of_costs
    from .view_rays import depth_rays
    from ..engine.stereo import costs_of_samples

    rule = SweepRule() if rule is None else rule
    cameras, image_of_mirror, images, depths, window = check_sweep(rig, image, view, depths, window, cost, rule)
    models = [CentralApproximation.fit(camera, device=device) for camera in cameras]
    greys = grey(images)[..., None]
    rays, seen = depth_rays(view)
    samples = np.full((len(rays), len(depths), len(models)), np.nan, dtype=np.float32)
    for d, depth in enumerate(depths):
        points = view.center + depth * rays[seen]
        for m, (model, index) in enumerate(zip(models, image_of_mirror)):
            pixels, valid = model.project(points, device=device)
            rows = np.flatnonzero(seen)[valid]
            samples[rows, d, m] = bilinear_colours(greys[index], pixels[valid])[:, 0]
    volume, seen_by = costs_of_samples(samples, (view.height, view.width), window=window, cost=cost, device=device)

    def colours_of(points):
        total = np.zeros((len(points), images.shape[-1]))
        count = np.zeros(len(points))
        good = np.all(np.isfinite(points), axis=1)
        for model, index in zip(models, image_of_mirror):
            pixels, valid = model.project(points[good], device=device)
            rows = np.flatnonzero(good)[valid]
            total[rows] += bilinear_colours(images[index], pixels[valid])
            count[rows] += 1
        with np.errstate(invalid="ignore", divide="ignore"):
            return (total / count[:, None]).astype(np.float32)

    return result_of_costs(volume, seen_by, view, rays, depths, rule, False, colours_of), models
