"""World -> pixel throughput of the catadioptric camera, with and without Jacobians, Warp CPU against numpy.

    python -m bench.bench_camera [--sizes 1e4 1e5 1e6] [--json out.json]

Points: a camera (with distortion, posed mirror) looking at a lower-sheet hyperboloid; world points on the
reflected rays of random pixels (all visible). Warp: the kernel (all cores) + host chain rule; numpy: the
baseline's forward projection and numpy IFT Jacobians + the same chain rule
(quadproj.reference.baseline_camera.project_numpy). Median of warm runs.
"""
import argparse
import json
import os
import platform
import time

from bench.timing import timed


def camera():
    """The benchmark's lower-sheet hyperboloid (quadproj.benchmark.cases), posed, seen from its off-axis COP
    through a pinhole with distortion."""
    import numpy as np

    import quadproj
    from quadproj.benchmark.cases import CASES
    from quadproj.geometry.pinhole import rodrigues

    mirror, cop = CASES["hyperboloid_convex"].mirror_and_cop
    mirror_R, mirror_t = rodrigues([0.1, -0.05, 0.2]), np.array([0.3, -0.2, 1.0])
    center = mirror_R @ cop + mirror_t
    target = mirror_R @ np.array([0.0, 0.0, -1.5]) + mirror_t
    z = (target - center) / np.linalg.norm(target - center)
    x = np.cross(z, mirror_R[:, 0])
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(z, x), z])
    pin = quadproj.PinholeCamera([[600.0, 0, 399.5], [0, 600.0, 299.5], [0, 0, 1]], 800, 600,
                                 dist=[-0.1, 0.02, 0.001, -0.001, 0.0], R=R, t=-R @ center)
    return quadproj.CatadioptricCamera(mirror, pin, mirror_R, mirror_t)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", nargs="+", type=float, default=[1e4, 1e5, 1e6])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json")
    args = parser.parse_args(argv)
    import numpy as np

    from quadproj.reference.baseline_camera import project_numpy

    cat = camera()
    engines = dict(warp=lambda points, jac: cat.project(points, jacobians=jac),
                   numpy=lambda points, jac: project_numpy(cat, points, jacobians=jac))
    rng = np.random.default_rng(0)
    n_max = int(max(args.sizes))
    pixels = np.column_stack([rng.uniform(-0.5, 799.5, 3 * n_max), rng.uniform(-0.5, 599.5, 3 * n_max)])
    rays = cat.backproject(pixels)
    points = rays.origins[rays.valid] + rng.uniform(0.5, 4.0, (rays.valid.sum(), 1)) * rays.directions[rays.valid]
    print(f"catadioptric camera, hyperboloid, distortion, posed mirror; {platform.machine()}, {os.cpu_count()} cores, "
          f"{time.strftime('%Y-%m-%d')}")
    print(f"{'N':>9s} {'warp':>10s} {'warp+jac':>10s} {'jac cost':>8s} {'numpy':>9s} {'numpy+jac':>10s} "
          f"{'ratio':>7s} {'ratio jac':>9s}")
    records = []
    for size in args.sizes:
        n = min(int(size), len(points))
        pts = points[:n]
        speeds = {}
        for engine, project in engines.items():
            for jac in (False, True):
                project(pts[:1000], jac)
                repeats = 1 if (engine == "numpy" and n >= 1e6) else args.repeats
                speeds[engine, jac] = n / timed(lambda: project(pts, jac), repeats)
        record = dict(n=n, warp=speeds["warp", False], warp_jac=speeds["warp", True], numpy=speeds["numpy", False],
                      numpy_jac=speeds["numpy", True])
        records.append(record)
        print(f"{n:9d} {record['warp']:10.3g} {record['warp_jac']:10.3g} {record['warp'] / record['warp_jac']:7.2f}x "
              f"{record['numpy']:9.3g} {record['numpy_jac']:10.3g} {record['warp'] / record['numpy']:6.1f}x "
              f"{record['warp_jac'] / record['numpy_jac']:8.1f}x", flush=True)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(dict(date=time.strftime("%Y-%m-%d"), cores=os.cpu_count(), records=records), handle, indent=1)


if __name__ == "__main__":
    main()
