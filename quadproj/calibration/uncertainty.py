"""Uncertainty of a calibration: the covariance of the parameters and the projection uncertainty over the image.

Parameters: Cov = sigma^2 (J^T J)^-1 at the solution (J: d residuals / d all unknowns, board poses included),
sigma^2 = sum(r^2) / (2M - unknowns) from the inlier residuals. Projection (mrcal's idea): a pixel q is
back-projected through the calibrated camera to the world point p at ``distance`` along its reflected ray; p is
held fixed in the world (the pinhole's frame) and projected again with the parameters moved: the 2 x 2 covariance
of the pixel is G Cov_x G^T, G = d q / d x; the map shows its worst direction, sqrt of the larger eigenvalue (px).
"""
from dataclasses import dataclass

import numpy as np

from ..core.array_types import FloatArray
from ..core.errors import as_finite_float, as_positive_int

CONDITION_LIMIT = 1e12
"""Above this condition number of the column-scaled Jacobian the parameters are called undetermined."""


def parameter_covariance(jacobian: FloatArray, residuals: FloatArray, names: list[str],
                         scales: FloatArray) -> tuple[FloatArray, float]:
    """(covariance (n, n) of all unknowns, sigma in px) from the dense ``jacobian`` (2M, n) and ``residuals``
    (2M,); ``names`` (n,) and ``scales`` (n,, a typical step each) name and scale the columns for the check.

    Raises ValueError naming the combination of unknowns the observations do not determine."""
    dof = len(residuals) - jacobian.shape[1]
    if dof <= 0:
        raise ValueError(f"{len(residuals)} residuals cannot determine {jacobian.shape[1]} unknowns; "
                         "add views or corners")
    scaled = jacobian * scales
    _, singular, Vt = np.linalg.svd(scaled, full_matrices=False)
    if not singular[-1] > singular[0] / CONDITION_LIMIT:
        weakest = np.argsort(-np.abs(Vt[-1]))[:3]
        combination = " + ".join(f"{Vt[-1, k]:.2f} {names[k]}" for k in weakest)
        raise ValueError("the observations do not determine the estimated parameters (condition number "
                         f"{singular[0] / max(singular[-1], 1e-300):.1e}); the undetermined direction is mostly "
                         f"{combination}: add views of other poses or estimate fewer parameters")
    sigma2 = float(residuals @ residuals) / dof
    inverse = (Vt.T / singular ** 2) @ Vt
    return sigma2 * np.outer(scales, scales) * inverse, float(np.sqrt(sigma2))


@dataclass
class ProjectionUncertainty:
    """``std_px`` (h, w): the 1-sigma pixel error (worst direction) at ``pixels`` (h, w, 2), NaN where the
    pixel's ray misses the mirror; ``distance``: where along the rays the points sat (length)."""

    pixels: FloatArray
    std_px: FloatArray
    distance: float


def projection_uncertainty(result, *, distance: float, step: int = 8, device=None) -> ProjectionUncertainty:
    """The projection uncertainty of a CalibrationResult over its image, on a grid of pixels ``step`` apart
    (step=1: every pixel, a (height, width) map), for world points ``distance`` from the mirror."""
    distance = as_finite_float(distance, "distance")
    if not distance > 0:
        raise ValueError(f"distance must be positive; got {distance}")
    step = as_positive_int(step, "step")
    camera = result.camera
    u = np.arange(0, camera.camera.width, step, dtype=np.float64)
    v = np.arange(0, camera.camera.height, step, dtype=np.float64)
    pixels = np.stack(np.meshgrid(u, v), axis=-1)
    std = pixel_std(result, pixels.reshape(-1, 2), distance, device=device)
    return ProjectionUncertainty(pixels, std.reshape(pixels.shape[:2]), distance)


def pixel_std(result, pixels: FloatArray, distance: float, device=None) -> FloatArray:
    """(N,) the worst-direction 1-sigma error (px) of ``pixels`` (N, 2) for points ``distance`` along their rays
    (for a rig's calibration: the ray of the mirror each pixel sees)."""
    from .problem import project_unbounded

    rays = result.camera.backproject(pixels, device=device)
    points = rays.origins + distance * rays.directions
    std = np.full(len(pixels), np.nan)
    layout, x = result.layout, result.parameters
    if hasattr(layout, "mirrors"):  # a rig (rig.py): each pixel through the mirror it sees, into that one's columns
        parts = [(camera, mirror_layout, index, rays.mirror_index == m) for m, (camera, mirror_layout, index)
                 in enumerate(zip(result.camera.mirrors, layout.mirrors, layout.index))]
    else:
        parts = [(result.camera, layout, np.arange(len(x)), rays.valid)]
    for camera, part_layout, index, ok in parts:
        if not ok.any():
            continue
        projection = project_unbounded(camera, points[ok], device=device, jacobians=True)
        G = np.zeros((int(ok.sum()), 2, len(x)))  # (n, 2, P)
        G[:, :, index] = part_layout.chain(projection.d_pixels_d_params, x[index])
        covariance = G @ result.covariance @ np.transpose(G, (0, 2, 1))
        std[ok] = np.sqrt(np.linalg.eigvalsh(covariance)[:, -1])
    return std


def save_uncertainty_picture(uncertainty: ProjectionUncertainty, path, *, title: str = "") -> str:
    """Write the map as a picture at ``path`` with matplotlib: a colour map of the 1-sigma error (px) with a
    colour bar and contours, pixels that see no mirror grey. Returns "matplotlib"; ImportError without it."""
    try:
        import matplotlib
    except ImportError:
        raise ImportError("the uncertainty picture needs matplotlib: pip install 'quadproj[plots]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = uncertainty.pixels
    extent = (p[0, 0, 0], p[0, -1, 0], p[-1, 0, 1], p[0, 0, 1])
    figure, axes = plt.subplots(figsize=(7, 5))
    colours = matplotlib.colormaps["viridis"].with_extremes(bad="0.6")
    image = axes.imshow(uncertainty.std_px, extent=extent, origin="upper", cmap=colours)
    finite = uncertainty.std_px[np.isfinite(uncertainty.std_px)]
    if finite.size and finite.max() > finite.min():
        contours = axes.contour(p[..., 0], p[..., 1], uncertainty.std_px, levels=6, colors="white", linewidths=0.6)
        axes.clabel(contours, fmt="%.2g", fontsize=7)
    figure.colorbar(image, ax=axes, label="1-sigma projection error, worst direction (px)")
    axes.set_xlabel("u (px)")
    axes.set_ylabel("v (px)")
    axes.set_title(title or f"projection uncertainty at distance {uncertainty.distance:g} (grey: no mirror)")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return "matplotlib"
