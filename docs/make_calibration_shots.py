"""Checkerboard shots for `quadproj calibrate` (docs/calibration.md, "End to end"): the nominal design's camera
file and 8-bit PNGs of a 9 x 6 board (squares 0.3) rendered through the mirror moved by 3 degrees and 3% of its
size (the hidden truth, written too, to compare the calibration with). Needs SciPy.

    python docs/make_calibration_shots.py [--kind off_axis] [--views 8] [--out shots]
    quadproj calibrate shots/shot*.png --board 9x6x0.3 --initial shots/nominal.toml --out calibrated.toml \\
        --report report
"""
import argparse
from pathlib import Path

import numpy as np

from quadproj.calibration import Checkerboard
from quadproj.calibration.scenes import board_poses_seen, design_camera, moved_mirror
from quadproj.calibration.synthetic import render_checkerboard
from quadproj.camera.files import save_camera
from quadproj.io.images import write_image


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", default="off_axis", choices=["on_axis", "off_axis"])
    parser.add_argument("--views", type=int, default=8)
    parser.add_argument("--out", type=Path, default=Path("shots"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    board = Checkerboard(9, 6, 0.3)
    nominal = design_camera(args.kind)
    truth = moved_mirror(nominal, tilt_deg=3.0, shift=0.03 * nominal.mirror.size, seed=1)
    save_camera(args.out / "nominal.toml", nominal)
    save_camera(args.out / "truth.toml", truth)
    poses = board_poses_seen(truth, board, args.views, distance=(0.6, 1.0), max_tilt_deg=60.0, seed=3)
    for k, pose in enumerate(poses):
        image = render_checkerboard(truth, board, pose, samples=3)
        write_image(args.out / f"shot{k}.png", (image * 255 + 0.5).astype(np.uint8))
    print(f"wrote {args.out}/nominal.toml, truth.toml and shot0..{len(poses) - 1}.png")


if __name__ == "__main__":
    main()
