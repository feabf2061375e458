"""quadproj against the ways a user would otherwise project, on the same ground-truth points.

    python -m bench.bench_peers [--n 2000] [--mirrors hyperboloid sphere]

Methods: quadproj (Warp, all cores), the numpy baseline, the MATLAB toolbox's one-point-at-a-time method
(quadproj/reference/peers.py: toolbox_project) and iterative least squares from a central guess
(iterative_project). The mirrors and COPs are the suite's (quadproj.benchmark.cases.MIRRORS).
Columns: points/s (every method on the same --n points; one warm run), ratio to numpy, the fraction of
ground-truth mirror points recovered within 1e-9 mirror sizes (for quadproj and numpy among all the reflections
they return with all_solutions=True: a concave mirror shows some points several times, and the ground truth is
one of them), and the p99.9 mirror-point error (x mirror size).
"""
import argparse
import os
import time

from quadproj.benchmark.cases import MIRRORS


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n", type=int, default=2000, help="points for the one-at-a-time methods")
    parser.add_argument("--mirrors", nargs="+", default=["hyperboloid", "sphere"], choices=sorted(MIRRORS))
    args = parser.parse_args(argv)
    import numpy as np

    import quadproj
    from quadproj.reference.baseline import forward_project_numpy
    from quadproj.reference.groundtruth import trace_backward
    from quadproj.reference.peers import iterative_project, toolbox_project

    print(f"{time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores; N = {args.n} (ground truth, every point visible)")
    print(f"{'mirror':12s} {'method':22s} {'points/s':>10s} {'vs numpy':>9s} {'recovered':>10s} {'p99.9 err':>10s}")
    for name in args.mirrors:
        mirror, cop = MIRRORS[name].mirror_and_cop
        points, true_m = trace_backward(mirror, cop, 3 * args.n, seed=1)
        points, true_m = points[:args.n], true_m[:args.n]
        methods = {
            "quadproj (warp, cpu)": lambda: quadproj.forward_project(points, cop, mirror, device="cpu").mirror_points,
            "numpy baseline": lambda: forward_project_numpy(points, cop, mirror).mirror_points,
            "toolbox one-at-a-time": lambda: toolbox_project(points, cop, mirror),
            "iterative least squares": lambda: iterative_project(points, cop, mirror),
        }
        every = {  # recovery only (not timed): all reflections
            "quadproj (warp, cpu)": lambda: quadproj.forward_project(points, cop, mirror, device="cpu",
                                                                     all_solutions=True).mirror_points,
            "numpy baseline": lambda: forward_project_numpy(points, cop, mirror, all_solutions=True).mirror_points,
        }
        methods["quadproj (warp, cpu)"]()  # warm-up (kernel load)
        speeds, rows = {}, []
        for method, run in methods.items():
            t0 = time.perf_counter()
            m = run()
            speeds[method] = len(points) / (time.perf_counter() - t0)
            if method in every:  # a concave mirror can show a point several times: any of them counts
                m = every[method]()
                err = np.nanmin(np.linalg.norm(m - true_m[:, None], axis=2), axis=1, initial=np.inf) / mirror.size
            else:
                err = np.linalg.norm(m - true_m, axis=1) / mirror.size
            err = np.where(np.isfinite(err), err, np.inf)
            rows.append((method, np.mean(err <= 1e-9), np.percentile(err, 99.9, method="higher")))
        for method, recovered, p999 in rows:
            print(f"{name:12s} {method:22s} {speeds[method]:10.3g} {speeds[method] / speeds['numpy baseline']:8.2f}x "
                  f"{recovered:10.4%} {p999:10.1e}", flush=True)


if __name__ == "__main__":
    main()
