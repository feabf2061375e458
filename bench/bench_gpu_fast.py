"""GPU run of the fast paths: float64 and float32 fast-path kernels alone, float32 end to end, 1e8 points in
chunks, and zero-copy PyTorch / CuPy inputs.

    python -m bench.bench_gpu_fast [--sizes 4e6 1.6e7] [--large 1e8] [--out DIR]

Kernel-only: points already on the device (normalised float32 for the float32 kernel), median of 5 warm
launches with wp.synchronize() around each. Certified: fraction answered by the fast path (the rest would take
the full solve). Large: forward_project from host numpy arrays, chunked (quadproj.engine.chunks.GPU_CHUNK
points per launch), with the device memory high-water mark. The kernels take their mirror and COP as one
ProjectionParameters struct (quadproj.engine.parameters.projection_parameters); the mirrors are the benchmark
cases (quadproj.benchmark.cases).
"""
import json
import os
import time

from bench.timing import gpu_bench_parser, start_device, timed_device
from quadproj.benchmark.cases import CASES

MIRRORS = {"hyperboloid": CASES["hyperboloid_convex"], "sphere": CASES["sphere"],
           "paraboloid_convex": CASES["paraboloid_convex"]}
"""The record's name: the case (convex solids seen from outside: the fast path runs)."""


def main(argv=None):
    parser = gpu_bench_parser(__doc__)
    parser.add_argument("--sizes", nargs="+", type=float, default=[4e6, 1.6e7])
    parser.add_argument("--large", type=float, default=1e8)
    args = parser.parse_args(argv)

    import numpy as np

    import quadproj
    from quadproj.engine.chunks import GPU_CHUNK
    from quadproj.engine.forward import forward_project_warp
    from quadproj.engine.parameters import fast_path_side, normalise_points, projection_parameters
    from quadproj.reference.groundtruth import trace_backward
    from quadproj.kernels.fast_path import fast_path_kernel_float32, fast_path_kernel_float64

    wp, device = start_device(args.device)
    records = []

    def save(record):
        records.append(record)
        print(json.dumps(record), flush=True)
        with open(os.path.join(args.out, "gpu_fast_records.json"), "w") as handle:
            json.dump(records, handle, indent=1)

    for name, case in MIRRORS.items():
        mirror, cop = case.mirror_and_cop
        pool, _ = trace_backward(mirror, cop, int(1.5 * max(args.sizes)), seed=0)
        side = fast_path_side(mirror, cop, None)
        params64 = projection_parameters(cop, mirror, side)
        params32 = projection_parameters(cop, mirror, side, "float32")
        for size in args.sizes:
            n = min(int(size), len(pool))
            points = pool[:n]
            p64 = wp.array(points, dtype=wp.vec3d, device=device)
            p32 = wp.array(normalise_points(points, mirror, np.float32)[0], dtype=wp.vec3f, device=device)
            inputs64, inputs32 = [p64, params64], [p32, params32]
            m64, m32 = wp.empty(n, dtype=wp.vec3d, device=device), wp.empty(n, dtype=wp.vec3f, device=device)
            c64, c32 = wp.empty(n, dtype=wp.uint8, device=device), wp.empty(n, dtype=wp.uint8, device=device)
            t0 = time.perf_counter()
            wp.launch(fast_path_kernel_float64, dim=n, inputs=inputs64, outputs=[m64, c64], device=device)
            wp.synchronize()
            first = time.perf_counter() - t0
            fast64 = timed_device(wp, lambda: wp.launch(fast_path_kernel_float64, dim=n, inputs=inputs64,
                                                                 outputs=[m64, c64], device=device))
            fast32 = timed_device(wp, lambda: wp.launch(fast_path_kernel_float32, dim=n, inputs=inputs32,
                                                                 outputs=[m32, c32], device=device))
            combined = timed_device(wp, lambda: forward_project_warp(p64, cop, mirror))
            full = timed_device(wp, lambda: forward_project_warp(p64, cop, mirror, fast_path=False))
            split = timed_device(wp, lambda: forward_project_warp(p64, cop, mirror, schedule="split"))
            fused_out = forward_project_warp(p64, cop, mirror)
            split_out = forward_project_warp(p64, cop, mirror, schedule="split")
            fused_valid, split_valid = fused_out["valid"].numpy().astype(bool), split_out["valid"].numpy().astype(bool)
            split_diff = float(np.nan_to_num(np.abs(fused_out["mirror_points"].numpy()[fused_valid & split_valid]
                                                    - split_out["mirror_points"].numpy()[fused_valid & split_valid]),
                                             nan=np.inf).max(initial=0.0))
            t0 = time.perf_counter()
            r32 = quadproj.forward_project(points, cop, mirror, device=device, precision="float32")
            end_to_end32 = time.perf_counter() - t0
            t0 = time.perf_counter()
            r64 = quadproj.forward_project(points, cop, mirror, device=device)
            end_to_end64 = time.perf_counter() - t0
            both = r32.valid & r64.valid
            err = np.linalg.norm(r32.mirror_points[both] - r64.mirror_points[both], axis=1) / mirror.size
            save(dict(kind="fast", mirror=name, n=n, first_launch_s=first,
                      fast64_kernel_pts_s=n / fast64, fast32_kernel_pts_s=n / fast32,
                      forward_kernel_fast_path_pts_s=n / combined, forward_kernel_full_solve_pts_s=n / full,
                      forward_split_schedule_pts_s=n / split,
                      split_valid_differs=int(np.sum(fused_valid != split_valid)), split_max_diff=split_diff,
                      certified64=float(c64.numpy().mean()), certified32=float(c32.numpy().mean()),
                      end_to_end_float64_pts_s=n / end_to_end64, end_to_end_float32_pts_s=n / end_to_end32,
                      float32_valid_agreement=float(np.mean(r32.valid == r64.valid)),
                      float32_err_p999=float(np.percentile(err, 99.9)), float32_err_max=float(err.max())))

    # 1e8 points from the host, chunked (--large 0 skips it)
    name = "hyperboloid"
    mirror, cop = MIRRORS[name].mirror_and_cop
    pool, _ = trace_backward(mirror, cop, int(min(1e7, max(1e5, args.large))), seed=2)  # 1e5 for the interop part
    if args.large > 0:
        large = np.tile(pool, (int(np.ceil(args.large / len(pool))), 1))[:int(args.large)]
        quadproj.forward_project(large[:1000], cop, mirror, device=device)
        t0 = time.perf_counter()
        result = quadproj.forward_project(large, cop, mirror, device=device)
        seconds = time.perf_counter() - t0
        high = getattr(wp, "get_mempool_used_mem_high", None)
        save(dict(kind="large", mirror=name, n=len(large), end_to_end_pts_s=len(large) / seconds,
                  valid=float(result.valid.mean()), chunk=GPU_CHUNK,
                  device_mempool_high_bytes=int(high(device)) if high and device != "cpu" else None,
                  host_input_bytes=int(large.nbytes)))

    # zero-copy inputs from PyTorch and CuPy
    points = pool[:100000]
    reference = quadproj.forward_project(points, cop, mirror, device=device)
    for library in ("torch", "cupy") if device != "cpu" else ():
        try:
            module = __import__(library)
        except ImportError:
            save(dict(kind="interop", library=library, available=False))
            continue
        source = module.asarray(points, device="cuda") if library == "torch" else module.asarray(points)
        pointer = source.data_ptr() if library == "torch" else source.data.ptr
        view = quadproj.core.interop.as_warp_points(source)
        out = forward_project_warp(source, cop, mirror)
        back = wp.to_torch(out["mirror_points"]) if library == "torch" else module.from_dlpack(out["mirror_points"])
        got = back.cpu().numpy() if library == "torch" else module.asnumpy(back)
        same = np.allclose(np.nan_to_num(got), np.nan_to_num(reference.mirror_points), atol=1e-12)
        save(dict(kind="interop", library=library, version=module.__version__, zero_copy_in=view.ptr == pointer,
                  same_answers=bool(same), output_shape=list(got.shape)))

    print(f"{'mirror':18s} {'N':>9s} {'fast64 kern':>11s} {'fast32 kern':>11s} {'fwd+fast':>10s} {'fwd full':>10s} "
          f"{'cert64':>8s} {'e2e f64':>9s} {'e2e f32':>9s} {'f32 err p99.9':>13s}")
    for r in records:
        if r["kind"] == "fast":
            print(f"{r['mirror']:18s} {r['n']:9d} {r['fast64_kernel_pts_s']:11.3g} {r['fast32_kernel_pts_s']:11.3g} "
                  f"{r['forward_kernel_fast_path_pts_s']:10.3g} {r['forward_kernel_full_solve_pts_s']:10.3g} "
                  f"{r['certified64']:8.5f} {r['end_to_end_float64_pts_s']:9.3g} "
                  f"{r['end_to_end_float32_pts_s']:9.3g} {r['float32_err_p999']:13.2e}")
        else:
            print(json.dumps(r))


if __name__ == "__main__":
    main()
