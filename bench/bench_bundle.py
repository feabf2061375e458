"""Bundle adjustment at scale: the analytic sparse Jacobian (the kernels' d pixels / d points, chain rule)
against SciPy's finite differences on the same sparsity, on the same problem.

    python -m bench.bench_bundle [--points 1e4] [--poses 20] [--methods analytic finite-difference]
                                 [--device cpu] [--json out.json]

The problem: quadproj.calibration.synthetic.sphere_camera (a sphere of 0.15 m seen from 0.6 m above), points
1 to 2.5 m around it, seen from ``--poses`` poses of a moving camera (pose 0 held: the gauge), 0.1 px noise;
points start 3 cm off, poses 0.6 deg and 2 cm off. One solve per method (each is many projections: the first
projection, which loads or compiles the kernels, is timed apart). Printed last: a table.
"""
import argparse
import json
import os
import platform
import time


def problem(point_count, pose_count, seed=0):
    """(camera, observations, true points, true poses, start points, start poses)."""
    import numpy as np

    from quadproj.calibration.synthetic import observe_points, seen_twice, sphere_camera
    from quadproj.geometry.pinhole import rodrigues

    rng = np.random.default_rng(seed)
    camera = sphere_camera()
    radius, azimuth = rng.uniform(1.0, 2.5, point_count), rng.uniform(0, 2 * np.pi, point_count)
    points = np.column_stack([radius * np.cos(azimuth), radius * np.sin(azimuth),
                              rng.uniform(-1.0, 0.3, point_count)])
    poses = [(rodrigues([0.02 * np.sin(f), -0.02 * np.cos(f), 2 * np.pi * f / pose_count]),
              np.array([0.3 * np.cos(f), 0.3 * np.sin(f), 0.05 * f / pose_count])) for f in range(pose_count)]
    observations, points = seen_twice(observe_points([camera], points, poses, rng), points)
    start = points + rng.normal(0, 0.03, points.shape)
    poses0 = [poses[0]] + [(rodrigues(rng.normal(0, 0.006, 3)) @ R, t + rng.normal(0, 0.02, 3))
                           for R, t in poses[1:]]
    return camera, observations, points, poses, start, poses0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--points", type=float, default=1e4)
    parser.add_argument("--poses", type=int, default=20)
    parser.add_argument("--methods", nargs="+", default=["analytic", "finite-difference"],
                        choices=["analytic", "finite-difference"])
    parser.add_argument("--device", default="cpu", help="Warp device of the projections (the chain rule: CPU)")
    parser.add_argument("--json")
    args = parser.parse_args(argv)
    import numpy as np

    from quadproj.calibration.bundle import bundle_adjust

    t0 = time.perf_counter()
    camera, observations, points, poses, start, poses0 = problem(int(args.points), args.poses)
    camera.project(points[:10], jacobians=True, device=args.device)
    setup = time.perf_counter() - t0
    t0 = time.perf_counter()
    camera.project(points[:10], jacobians=True, device=args.device)
    print(f"bundle adjustment, sphere camera; {platform.machine()}, {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.1f}, device {args.device}, {time.strftime('%Y-%m-%d')}; problem + first projection "
          f"(kernel load / compile) {setup:.1f} s, a warm 10-point projection {time.perf_counter() - t0:.3f} s")
    rows = []
    for method in args.methods:
        t0 = time.perf_counter()
        result = bundle_adjust(camera, observations, start, poses0, jacobian=method, device=args.device)
        seconds = time.perf_counter() - t0
        error = np.linalg.norm(result.points - points, axis=1)
        rows.append(dict(method=method, points=len(points), observations=len(observations.pixels),
                         unknowns=result.jacobian.shape[1], nfev=result.nfev, njev=result.njev, seconds=seconds,
                         rms_px=result.rms_px, median_point_error_mm=1e3 * float(np.median(error)),
                         load=os.getloadavg()[0], message=result.message))
    print(f"\n| method | points | observations | unknowns | nfev | njev | seconds | rms px | median point error mm "
          f"| load |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['method']} | {r['points']} | {r['observations']} | {r['unknowns']} | {r['nfev']} | {r['njev']} "
              f"| {r['seconds']:.1f} | {r['rms_px']:.3f} | {r['median_point_error_mm']:.1f} | {r['load']:.1f} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
