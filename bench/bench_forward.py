"""Points/s of the Warp forward projection on the CPU against the numpy baseline, on the same points.

    python -m bench.bench_forward                  # N = 1e4, 1e5, 1e6 on the default mirrors
    python -m bench.bench_forward --sizes 1e4 1e5 --mirrors hyperboloid --json out.json

For each mirror and N: ground-truth points traced backwards (every point has a reflection), then Warp's full
solve (fast_path=False) with the Aberth solver on 1 thread and on all cores, with companion QR on all cores, the
certified fast path (the default, docs/fast_path.md) on 1 thread and all cores (median of warm runs), and numpy
(quadproj.reference.baseline) on the same points. "recovered": fraction of ground-truth mirror points found within
1e-9 mirror sizes (all solutions considered, since a concave mirror can show a point several times).
Kernel compile time is measured apart, in a fresh process with an empty kernel cache
(quadproj.benchmark.cold_compile). The mirrors and COPs are the suite's (quadproj.benchmark.cases.MIRRORS).
Timing is wall time.
"""
import argparse
import json
import os
import platform
import time

from bench.timing import timed
from quadproj.benchmark.cases import MIRRORS


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", nargs="+", type=float, default=[1e4, 1e5, 1e6], help="numbers of points")
    parser.add_argument("--mirrors", nargs="+", default=["hyperboloid", "sphere"], choices=sorted(MIRRORS))
    parser.add_argument("--repeats", type=int, default=3, help="warm runs per measurement (median)")
    parser.add_argument("--numpy-max", type=float, default=1e6, help="largest N run through numpy")
    parser.add_argument("--json", help="write the records here")
    args = parser.parse_args(argv)

    import numpy as np

    import quadproj
    from quadproj.benchmark.cold_compile import cold_compile_seconds
    from quadproj.core.device import cpu_threads
    from quadproj.reference.baseline import forward_project_numpy
    from quadproj.reference.groundtruth import trace_backward

    cold = cold_compile_seconds(["cpu"], log=lambda line: None)["cpu"]
    threads = cpu_threads()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; numpy {np.__version__}; "
          f"warp {quadproj.core.device.warp().__version__}; {time.strftime('%Y-%m-%d')}")
    print("kernel compile (fresh process, empty cache): " + ("failed" if cold is None else f"{cold:.1f} s"))
    records = []
    header = (f"{'mirror':12s} {'N':>9s} {'aberth 1 thr':>12s} {f'aberth {threads} thr':>12s} "
              f"{f'qr {threads} thr':>10s} {'fast 1 thr':>10s} {f'fast {threads} thr':>10s} {'numpy':>9s} "
              f"{'ratio 1 thr':>11s} {f'ratio {threads} thr':>11s} {'fast ratio':>10s} {'recovered':>9s}")
    print(header)
    fmt = lambda v: f"{v:.3g}" if v is not None else "-"
    for name in args.mirrors:
        mirror, cop = MIRRORS[name].mirror_and_cop
        for size in args.sizes:
            n = int(size)
            points, true_m = trace_backward(mirror, cop, int(n * 3), seed=0)  # some rays are blocked
            points, true_m = points[:n], true_m[:n]
            n = len(points)
            speeds = {}
            for solver, workers in (("aberth", 1), ("aberth", threads), ("qr", threads), ("fast", 1),
                                    ("fast", threads)):
                options = dict(solver="aberth", fast_path=None) if solver == "fast" else dict(solver=solver,
                                                                                              fast_path=False)
                run = lambda: quadproj.forward_project(points, cop, mirror, device="cpu", threads=workers, **options)
                quadproj.forward_project(points[:1000], cop, mirror, device="cpu", **options)  # warm-up
                speeds[solver, workers] = n / timed(run, args.repeats)
            many = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=True)
            err = np.nanmin(np.where(many.valid, np.linalg.norm(many.mirror_points - true_m[:, None], axis=2),
                                     np.inf), axis=1)
            recovered = float(np.mean(err <= 1e-9 * mirror.size))
            numpy_pts_s = None
            if n <= args.numpy_max:
                forward_project_numpy(points[:1000], cop, mirror)
                numpy_pts_s = n / timed(lambda: forward_project_numpy(points, cop, mirror),
                                        1 if n >= 1e6 else args.repeats)
            ratio = lambda speed: speed / numpy_pts_s if numpy_pts_s else None
            record = dict(mirror=name, n=n, threads=threads, numpy_pts_s=numpy_pts_s, recovered_1e9=recovered,
                          aberth_1_thread_pts_s=speeds["aberth", 1], aberth_all_threads_pts_s=speeds["aberth", threads],
                          qr_all_threads_pts_s=speeds["qr", threads], ratio_1_thread=ratio(speeds["aberth", 1]),
                          ratio_all_threads=ratio(speeds["aberth", threads]), compile_s=cold,
                          fast_1_thread_pts_s=speeds["fast", 1], fast_all_threads_pts_s=speeds["fast", threads],
                          fast_ratio_all_threads=ratio(speeds["fast", threads]))
            records.append(record)
            print(f"{name:12s} {n:9d} {speeds['aberth', 1]:12.3g} {speeds['aberth', threads]:12.3g} "
                  f"{speeds['qr', threads]:10.3g} {speeds['fast', 1]:10.3g} {speeds['fast', threads]:10.3g} "
                  f"{fmt(numpy_pts_s):>9s} {fmt(record['ratio_1_thread']):>11s} "
                  f"{fmt(record['ratio_all_threads']):>11s} {fmt(record['fast_ratio_all_threads']):>10s} "
                  f"{recovered:9.5f}", flush=True)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(dict(date=time.strftime("%Y-%m-%d"), machine=platform.machine(), cores=os.cpu_count(),
                           records=records), handle, indent=1)
    return records


if __name__ == "__main__":
    main()
