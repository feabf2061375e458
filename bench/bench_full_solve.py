"""The full solve (forward_project_warp with fast_path=False, points on the device) per root finder, side by side.

    python -m bench.bench_full_solve [--device cpu|cuda] [--points 2e4] [--cases ...] [--solvers ...] [--json F]

For each benchmark mirror (quadproj.benchmark.cases.CASES; ground-truth points traced backwards, plus axial views
of the same mirrors, COP moved onto the axis) and each ``solver=`` (quadproj.core.tables.SOLVER_NAMES): the
first launch (load or compile) timed apart, then the median of warm launches. On the CPU one launch runs on one
thread, timed by ``time.process_time`` (CPU seconds: fair on a shared machine); on a GPU by the wall clock with
wp.synchronize() around each launch. Each solver's answers are compared with Aberth-Ehrlich's (today's
default): valid masks, status codes and the largest distance between mirror points valid in both (mirror
sizes). A table is printed last.
"""
import argparse
import json
import statistics
import time

import numpy as np

DEFAULT_CASES = ["hyperboloid_convex", "sphere", "ellipsoid", "paraboloid_convex", "paraboloid_concave",
                 "hyperboloid_concave", "hyperboloid_convex@axial", "paraboloid_concave@axial"]


def parse(argv):
    from quadproj.core.tables import SOLVER_NAMES

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu", help="'cpu' (default), 'cuda' or 'cuda:N'")
    parser.add_argument("--points", type=float, default=2e4, help="points per case (default 2e4)")
    parser.add_argument("--repeats", type=int, default=3, help="warm launches per variant (median)")
    parser.add_argument("--cases", nargs="+", default=DEFAULT_CASES,
                        help="CASES names, NAME@axial for the COP on the axis")
    parser.add_argument("--solvers", nargs="+", default=["aberth", "realroots", "qr"], choices=sorted(SOLVER_NAMES))
    parser.add_argument("--json", default=None, help="write the records to this file")
    return parser.parse_args(argv)


def case_points(name, count):
    """(mirror, cop, points (N, 3)) of a case name (``NAME@axial``: the COP moved onto the axis)."""
    from quadproj.benchmark.cases import CASES
    from quadproj.reference.groundtruth import trace_backward

    base, _, view = name.partition("@")
    mirror, cop = CASES[base].mirror_and_cop
    if view == "axial":
        cop = np.array([0.0, 0.0, cop[2]])
    points, _ = trace_backward(mirror, cop, count, seed=0)
    return mirror, cop, points[:count]


def seconds(wp, device, fn, repeats):
    """Median seconds of ``repeats`` calls: CPU seconds of this process on the CPU, synchronised wall seconds on
    a GPU."""
    clock = time.process_time if device == "cpu" else time.perf_counter
    times = []
    for _ in range(repeats):
        wp.synchronize()
        t0 = clock()
        fn()
        wp.synchronize()
        times.append(clock() - t0)
    return statistics.median(times)


def main(argv=None):
    args = parse(argv)
    import quadproj
    from quadproj.engine.forward import forward_project_warp

    wp = quadproj.core.device.warp()
    device = quadproj.core.device.resolve_device(args.device)
    print(f"device: {wp.get_device(device).name}; warp {wp.__version__}; {time.strftime('%Y-%m-%d %H:%M')}",
          flush=True)
    records = []
    for name in args.cases:
        mirror, cop, points = case_points(name, int(args.points))
        on_device = wp.array(points, dtype=wp.vec3d, device=device)
        reference = None
        for solver in args.solvers:
            def launch(pts=on_device, solver=solver):
                return forward_project_warp(pts, cop, mirror, solver=solver, fast_path=False)

            t0 = time.perf_counter()
            launch(on_device[:64])
            wp.synchronize()
            first_s = time.perf_counter() - t0
            warm_s = seconds(wp, device, launch, args.repeats)
            out = launch()
            answer = (out["mirror_points"].numpy(), out["valid"].numpy().astype(bool), out["status"].numpy())
            if reference is None:
                reference = answer
            both = answer[1] & reference[1]
            diff = np.max(np.abs(answer[0][both] - reference[0][both]), initial=0.0) / mirror.size
            record = dict(case=name, solver=solver, n=len(points), device=device, first_launch_s=first_s,
                          pts_s=len(points) / warm_s, us_per_point=warm_s / len(points) * 1e6,
                          valid_fraction=float(answer[1].mean()),
                          valid_differs=int(np.sum(answer[1] != reference[1])),
                          status_differs=int(np.sum(answer[2] != reference[2])), max_diff_sizes=float(diff))
            records.append(record)
            print(json.dumps(record), flush=True)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(records, handle, indent=1)
    first_solver = args.solvers[0]
    print(f"\nfull solve, {device}, points/s ({'one thread, CPU time' if device == 'cpu' else 'kernel, warm'}); "
          f"answers against {first_solver}")
    print(f"{'case':28s} {'solver':10s} {'N':>7s} {'pts/s':>10s} {'x ' + first_solver:>10s} {'first s':>8s} "
          f"{'valid':>6s} {'valid !=':>8s} {'status !=':>9s} {'max diff':>9s}")
    base = {r["case"]: r["pts_s"] for r in records if r["solver"] == first_solver}
    for r in records:
        print(f"{r['case']:28s} {r['solver']:10s} {r['n']:7d} {r['pts_s']:10.3g} {r['pts_s'] / base[r['case']]:10.2f} "
              f"{r['first_launch_s']:8.1f} {r['valid_fraction']:6.3f} {r['valid_differs']:8d} "
              f"{r['status_differs']:9d} {r['max_diff_sizes']:9.1e}")
    return records


if __name__ == "__main__":
    main()
