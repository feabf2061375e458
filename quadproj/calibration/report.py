"""A calibration's report folder: summary.txt (the fit, each parameter's 1-sigma, the views used and left
out), residuals.png (every corner's residual as an arrow, magnified) and uncertainty.png (the projection
uncertainty, uncertainty.py). The pictures need matplotlib."""
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..core.array_types import Device, FloatArray


def board_distance(result, board) -> float:
    """The median distance of the boards' middles from the calibrated mirror's origin (a length)."""
    middles = [R @ board.center + t for R, t in result.board_poses]
    return float(np.median(np.linalg.norm(np.array(middles) - result.camera.mirror_t, axis=1)))


def magnification(rms_px: float) -> float:
    """The arrow magnification of the residual plot: a power of ten that draws an RMS residual 3 to 30 px long."""
    return float(np.clip(10.0 ** np.floor(np.log10(30.0 / max(rms_px, 1e-6))), 1.0, 1e4))


def save_residual_plot(result, observations: Sequence[FloatArray], path, *, labels: Sequence[str] = ()) -> None:
    """Arrows from each corner ``observations`` (per view (rows * columns, 2) px) along its residual (predicted -
    observed, ``result.residuals``), one colour per view, outliers crossed; image axes, v down."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    width, height = result.camera.camera.width, result.camera.camera.height
    scale = magnification(result.rms_px)
    figure, axes = plt.subplots(figsize=(8, 8 * height / width + 0.6))
    for v, (corners, residual, outlier) in enumerate(zip(observations, result.residuals, result.outliers)):
        keep = np.isfinite(residual[:, 0])
        label = labels[v] if v < len(labels) else f"view {v}"
        axes.quiver(corners[keep, 0], corners[keep, 1], residual[keep, 0], -residual[keep, 1], angles="xy",
                    scale_units="xy", scale=1 / scale, width=0.0025, color=f"C{v % 10}", label=label)
        if outlier.any():
            axes.plot(corners[outlier, 0], corners[outlier, 1], "rx", markersize=7)
    axes.set_xlim(-0.5, width - 0.5)
    axes.set_ylim(height - 0.5, -0.5)
    axes.set_aspect("equal")
    axes.set_xlabel("u (px)")
    axes.set_ylabel("v (px)")
    outliers = sum(int(o.sum()) for o in result.outliers)
    axes.set_title(f"residuals (predicted - detected) x{scale:g}: RMS {result.rms_px:.3f} px, "
                   f"{outliers} outliers (red x)", fontsize=10)
    if len(observations) <= 12:
        axes.legend(fontsize=7, loc="upper right")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def summary_text(result, names: Sequence[str], methods: Sequence[str], observations: Sequence[FloatArray]) -> str:
    """result.report() and one line per image: how its board was found (detect_boards) and, for the views used,
    corners, RMS and outliers. ``names``, ``methods``: per image; ``observations``: per used view."""
    lines = [result.report(), "", f"{'image':<32} {'board found':<26} {'corners':>7} {'RMS px':>8} {'outliers':>8}"]
    used = iter(zip(result.residuals, result.outliers))
    for name, method in zip(names, methods):
        if method == "none":
            lines.append(f"{name:<32} {'not found (left out)':<26}")
            continue
        residual, outlier = next(used)
        seen = np.isfinite(residual[:, 0])
        inlier = seen & ~outlier
        rms = np.sqrt(np.mean(np.sum(residual[inlier] ** 2, axis=1))) if inlier.any() else np.nan
        lines.append(f"{name:<32} {method:<26} {int(seen.sum()):>7} {rms:>8.4f} {int(outlier.sum()):>8}")
    return "\n".join(lines) + "\n"


def write_report(result, folder, *, names: Sequence[str], methods: Sequence[str],
                 observations: Sequence[FloatArray], distance: float, device: Device = None) -> list[Path]:
    """Write summary.txt, residuals.png and uncertainty.png (points ``distance`` along the rays) in ``folder``
    (created); returns their paths."""
    from .uncertainty import projection_uncertainty, save_uncertainty_picture

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / "summary.txt", folder / "residuals.png", folder / "uncertainty.png"]
    paths[0].write_text(summary_text(result, names, methods, observations), encoding="utf-8")
    save_residual_plot(result, observations, paths[1], labels=[n for n, m in zip(names, methods) if m != "none"])
    step = max(1, min(result.camera.camera.width, result.camera.camera.height) // 100)
    uncertainty = projection_uncertainty(result, distance=distance, step=step, device=device)
    save_uncertainty_picture(uncertainty, paths[2], title=f"projection uncertainty, points {distance:.3g} from "
                                                          "the mirror\n(grey: no mirror)")
    return paths
