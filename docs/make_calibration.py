"""The exact against the central model on the same corners (docs/calibration.md): residual RMS table, residual
plot and the exact calibration's projection uncertainty. Needs SciPy, matplotlib and opencv-contrib.

    python docs/make_calibration.py [--out docs/calibration]
"""
import argparse
from pathlib import Path

import numpy as np

from quadproj.calibration import Checkerboard, calibrate, projection_uncertainty, save_uncertainty_picture
from quadproj.calibration.central import fit_central
from quadproj.calibration.rotations import rotation_between
from quadproj.calibration.scenes import board_poses_seen, design_camera, moved_mirror, observe

BOARD = Checkerboard(8, 6, 0.6)
VIEWS = 12


def compare(kind, noise_px):
    """(exact CalibrationResult, CentralFit, observations, truth) for one camera design and noise level."""
    nominal = design_camera(kind)
    truth = moved_mirror(nominal, tilt_deg=3.0, shift=0.03 * nominal.mirror.size, seed=1)
    observations = observe(truth, BOARD, board_poses_seen(truth, BOARD, VIEWS, seed=2), noise_px=noise_px,
                           seed=10)
    exact = calibrate(nominal, BOARD, observations, device="cpu")
    central = fit_central(BOARD, observations, (nominal.camera.width, nominal.camera.height))
    return exact, central, observations, truth


def plot_residuals(cases, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(len(cases), 2, figsize=(11, 4.3 * len(cases)), squeeze=False)
    for row, (kind, (exact, central, observations, _)) in enumerate(cases.items()):
        for column, (name, residuals, rms) in enumerate(
                [("exact (quadproj, 5 mirror-pose parameters)", exact.residuals, exact.rms_px),
                 ("central (Mei, OpenCV omnidir + refinement, 9 parameters)", central.residuals, central.rms_px)]):
            ax = axes[row, column]
            corners, arrows = np.concatenate(observations), np.concatenate(residuals)
            keep = np.isfinite(arrows[:, 0])
            ax.quiver(corners[keep, 0], corners[keep, 1], arrows[keep, 0], -arrows[keep, 1], angles="xy",
                      scale_units="xy", scale=1 / 100.0, width=0.003, color="C3" if column else "C0")
            ax.set_xlim(0, 800)
            ax.set_ylim(600, 0)
            ax.set_aspect("equal")
            ax.set_title(f"{kind.replace('_', '-')}: {name}\nRMS {rms:.3f} px, arrows x100", fontsize=9)
            ax.set_xlabel("u (px)")
            ax.set_ylabel("v (px)")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "calibration")
    out = parser.parse_args().out
    out.mkdir(parents=True, exist_ok=True)
    rows, plotted = [], {}
    for kind in ("on_axis", "off_axis"):
        for noise in (0.0, 0.1):
            exact, central, observations, truth = compare(kind, noise)
            tilt_error = np.degrees(np.linalg.norm(rotation_between(exact.camera.mirror_R[:, 2],
                                                                    truth.mirror_R[:, 2])))
            rows.append(f"| {kind.replace('_', '-')} | {noise:g} | {exact.rms_px:.4f} | {central.rms_px:.4f} | "
                        f"{len(central.opencv_views)} of {VIEWS}: {central.opencv_rms_px:.3f} | "
                        f"{central.xi:.3f} | {tilt_error:.4f} |")
            if noise:
                plotted[kind] = exact, central, observations, truth
    plot_residuals(plotted, out / "residuals.png")
    exact = plotted["on_axis"][0]
    uncertainty = projection_uncertainty(exact, distance=2 * exact.camera.mirror.size, step=4, device="cpu")
    library = save_uncertainty_picture(uncertainty, out / "uncertainty_on_axis.png",
                                       title="on-axis, exact model: projection uncertainty at 6 units")
    print(exact.report())
    print(f"uncertainty picture by {library}")
    print("| camera | noise (px per coordinate) | exact RMS (px) | central RMS (px) | "
          "cv2.omnidir.calibrate alone: views, RMS (px) | central xi | exact: axis error (deg) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
