"""Interpolation error of quadproj.lut.ForwardLUT against exact projection, for docs/maps.md.

    python docs/measure_lut.py [--points 100000]

The shipped default camera; the grid about the camera centre, azimuth -180..180 deg, depth 2..20 m (inverse depth
0.05..0.5 1/m), two elevation ranges: one inside what the mirror shows, one that reaches past both of its edges.
Random points uniform in (azimuth, elevation, inverse depth); errors where the LUT and exact projection are both
valid. Prints a Markdown table.
"""
import argparse
import time

import numpy as np

from quadproj.cli.demo import default_camera
from quadproj.lut import ForwardLUT, interpolation_error

SHAPES = [(48, 16, 6), (96, 32, 12), (180, 60, 16), (360, 120, 32)]
ELEVATIONS = [(-35.0, 85.0), (-50.0, 90.0)]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--points", type=int, default=100_000)
    args = parser.parse_args(argv)
    cat = default_camera()
    print(f"default camera, {args.points:,} random points, {time.strftime('%Y-%m-%d')}\n")
    print("| elevation (deg) | shape (na, ne, nd) | nodes | median px | p99 px | max px | valid both ways | "
          "valid in the LUT only | valid exactly only |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for low, high in ELEVATIONS:
        for shape in SHAPES:
            lut = ForwardLUT.build(cat, cat.camera.center, (-np.pi, np.pi), (np.radians(low), np.radians(high)),
                                   (1 / 20, 1 / 2), shape, progress=False)
            e = interpolation_error(lut, cat, args.points, seed=0)
            print(f"| {low:g}..{high:g} | {shape} | {np.prod(shape):,} | {e['median']:.4f} | {e['p99']:.4f} | "
                  f"{e['max']:.4f} | {e['both_valid']:.2%} | {e['lut_only']:.2%} | {e['exact_only']:.2%} |", flush=True)


if __name__ == "__main__":
    main()
