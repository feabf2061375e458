"""GPU run of the forward projection: kernel-only and end-to-end points/s, and agreement with the CPU.

    python -m bench.bench_gpu [--sizes 1e6 4e6] [--out DIR]

Needs a CUDA device. Kernel-only: points already on the device, wp.synchronize() around each launch, median
of 5 warm launches (the first launch, which compiles, is timed apart). End-to-end: forward_project from numpy
and back. Agreement: the GPU's answers on the first 20,000 points against the numpy baseline's (the GPU
machine's Warp may lack the CPU compiler). The mirrors and COPs are the suite's (quadproj.benchmark.cases.MIRRORS).
"""
import json
import os
import time

from bench.timing import first_and_warm, gpu_bench_parser, start_device
from quadproj.benchmark.cases import MIRRORS

DEFAULT_MIRRORS = ["hyperboloid", "paraboloid", "sphere"]


def main(argv=None):
    parser = gpu_bench_parser(__doc__)
    parser.add_argument("--sizes", nargs="+", type=float, default=[1e6, 4e6])
    parser.add_argument("--mirrors", nargs="+", default=DEFAULT_MIRRORS, choices=sorted(MIRRORS))
    parser.add_argument("--block-dims", nargs="+", type=int, default=[64, 128, 256],
                        help="threads per block to compare (aberth, largest size, first mirror)")
    args = parser.parse_args(argv)

    import numpy as np

    import quadproj
    from quadproj.reference.baseline import forward_project_numpy
    from quadproj.engine.forward import forward_project_warp
    from quadproj.reference.groundtruth import trace_backward

    wp, device = start_device(args.device)
    records = []
    for name in args.mirrors:
        mirror, cop = MIRRORS[name].mirror_and_cop
        pool, pool_m = trace_backward(mirror, cop, int(3 * max(args.sizes)), seed=0)
        for size in args.sizes:
            n = min(int(size), len(pool))
            points, true_m = pool[:n], pool_m[:n]
            on_device = wp.array(points, dtype=wp.vec3d, device=device)
            for method in ("aberth", "qr", "fast"):
                solver = "aberth" if method == "fast" else method
                fast_path = None if method == "fast" else False
                first, kernel_s = first_and_warm(
                    wp, lambda: forward_project_warp(on_device[:1000], cop, mirror, solver=solver, fast_path=fast_path),
                    lambda: forward_project_warp(on_device, cop, mirror, solver=solver, fast_path=fast_path))
                out = forward_project_warp(on_device, cop, mirror, solver=solver, fast_path=fast_path)
                t0 = time.perf_counter()
                certified = float(out["certified"].numpy().mean()) if out["certified"].shape[0] == n else 0.0
                result = quadproj.forward_project(points, cop, mirror, device=device, solver=solver,
                                                  fast_path=fast_path)
                end_to_end_s = time.perf_counter() - t0
                many = quadproj.forward_project(points, cop, mirror, device=device, solver=solver, all_solutions=True,
                                                fast_path=fast_path)
                err = np.nanmin(np.where(many.valid, np.linalg.norm(many.mirror_points - true_m[:, None], axis=2),
                                         np.inf), axis=1)
                cpu = forward_project_numpy(points[:20000], cop, mirror)  # the full solve
                same_valid = float(np.mean(cpu.valid == result.valid[:20000]))
                both = cpu.valid & result.valid[:20000]
                max_diff = float(np.max(np.abs(cpu.mirror_points[both] - result.mirror_points[:20000][both]), initial=0))
                record = dict(mirror=name, n=n, solver=method, certified=certified, kernel_pts_s=n / kernel_s,
                              end_to_end_pts_s=n / end_to_end_s, first_launch_s=first,
                              recovered_1e9=float(np.mean(err <= 1e-9 * mirror.size)),
                              numpy_valid_agreement=same_valid, numpy_max_abs_diff=max_diff)
                records.append(record)
                print(json.dumps(record), flush=True)
                with open(os.path.join(args.out, "gpu_records.json"), "w") as handle:
                    json.dump(records, handle, indent=1)
    tune_block_dim(args, records, wp, device)
    print(f"{'mirror':12s} {'N':>9s} {'solver':7s} {'kernel pts/s':>13s} {'end-to-end':>11s} {'recovered':>9s} "
          f"{'np agree':>9s} {'max diff':>9s}")
    for r in records:
        if r.get("kind") == "block_dim":
            print(f"block_dim {r['block_dim']}: {r['kernel_pts_s']:.3g} pts/s ({r['mirror']}, N={r['n']})")
            continue
        print(f"{r['mirror']:12s} {r['n']:9d} {r['solver']:7s} {r['kernel_pts_s']:13.3g} {r['end_to_end_pts_s']:11.3g} "
              f"{r['recovered_1e9']:9.5f} {r['numpy_valid_agreement']:9.5f} {r['numpy_max_abs_diff']:9.1e}")


def tune_block_dim(args, records, wp, device):
    """Kernel-only points/s for each block size on the first mirror at the largest size (median of 5)."""
    from quadproj.engine.forward import forward_project_warp
    from quadproj.reference.groundtruth import trace_backward

    name = args.mirrors[0]
    mirror, cop = MIRRORS[name].mirror_and_cop
    points, _ = trace_backward(mirror, cop, int(max(args.sizes)), seed=1)
    on_device = wp.array(points, dtype=wp.vec3d, device=device)
    for block_dim in args.block_dims:
        first, seconds = first_and_warm(
            wp, lambda: forward_project_warp(on_device[:1000], cop, mirror, block_dim=block_dim, fast_path=False),
            lambda: forward_project_warp(on_device, cop, mirror, block_dim=block_dim, fast_path=False))
        record = dict(kind="block_dim", mirror=name, n=len(points), block_dim=block_dim,
                      kernel_pts_s=len(points) / seconds, first_launch_s=first)
        print(json.dumps(record), flush=True)
        records.append(record)


if __name__ == "__main__":
    main()
