"""Register budget of the full solve on a GPU: the same per-point solve (kernels.forward.reflections_of_point)
in lean kernels (best reflection and status only) compiled with different launch bounds, against the
production forward kernel, kernel only (points on the device, median of 5 warm launches).

    python bench/bench_gpu_registers.py [--size 4e6] [--device cuda] [--out DIR]

launch_bounds (threads per block, minimum blocks per SM) makes the compiler cap registers per thread so that
that many blocks fit on an SM: more warps in flight, but spills if the cap is too low. Each variant compiles
its own module (about 20-30 s on an H100).
"""
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from bench.timing import gpu_bench_parser, start_device, timed_device  # noqa: E402

VARIANTS = [None, (256, 1), (256, 2), (128, 4)]


def lean_kernel(launch_bounds):
    """A forward kernel without the Jacobian, all-solutions and fast-path outputs, in its own module."""
    import warp as wp

    from quadproj.kernels.forward import reflections_of_point, unrotate_z

    options = dict(enable_backward=False, module="unique")
    if launch_bounds is not None:
        options["launch_bounds"] = launch_bounds

    @wp.kernel(**options)
    def lean(points: wp.array(dtype=wp.vec3d), cop: wp.vec3d, A: wp.float64, B: wp.float64, C: wp.float64,
             z_min: wp.float64, z_max: wp.float64, inv_scale: wp.float64, is_cone: int, apex_z: wp.float64,
             axial_tol: wp.float64, plane_tol: wp.float64, z_shift: wp.float64, solver: int,
             mirror_points: wp.array(dtype=wp.vec3d), status: wp.array(dtype=wp.int32)):
        i = wp.tid()
        sols, count, code, cos_a, sin_a, cop_r, p_r = reflections_of_point(
            points[i], cop, A, B, C, z_min, z_max, inv_scale, is_cone, apex_z, axial_tol, plane_tol, z_shift,
            solver)
        status[i] = code
        nan = wp.float64(wp.nan)
        best = wp.vec3d(nan, nan, nan)
        if count > 0:
            best = unrotate_z(wp.vec3d(sols[0, 0], sols[0, 1], sols[0, 2]), cos_a, sin_a) / inv_scale + wp.vec3d(
                wp.float64(0.0), wp.float64(0.0), z_shift)
        mirror_points[i] = best

    return lean


def main(argv=None):
    parser = gpu_bench_parser(__doc__)
    parser.add_argument("--size", type=float, default=4e6)
    args = parser.parse_args(argv)

    import numpy as np

    import quadproj
    from quadproj.forward import SOLVERS, forward_project_warp, kernel_arguments
    from quadproj.groundtruth import trace_backward

    wp, device = start_device(args.device)
    mirror, cop = quadproj.Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0), (0.2, 0.3, 2.0)
    points, _ = trace_backward(mirror, cop, int(args.size), seed=0)
    n = len(points)
    on_device = wp.array(points, dtype=wp.vec3d, device=device)
    production = timed_device(wp, lambda: forward_project_warp(on_device, cop, mirror, fast_path=False))
    reference = forward_project_warp(on_device, cop, mirror, fast_path=False)["mirror_points"].numpy()
    records = [dict(variant="production forward kernel", n=n, kernel_pts_s=n / production)]
    print(json.dumps(records[-1]), flush=True)
    scalars = kernel_arguments(cop, mirror) + [SOLVERS["aberth"]]
    for bounds in VARIANTS:
        kernel = lean_kernel(bounds)
        m = wp.empty(n, dtype=wp.vec3d, device=device)
        s = wp.empty(n, dtype=wp.int32, device=device)
        block_dim = bounds[0] if bounds else 256
        launch = lambda: wp.launch(kernel, dim=n, inputs=[on_device] + scalars, outputs=[m, s], device=device,
                                   block_dim=block_dim)
        t0 = time.perf_counter()
        launch()
        wp.synchronize()
        first = time.perf_counter() - t0
        seconds = timed_device(wp, launch)
        same = np.allclose(np.nan_to_num(m.numpy()), np.nan_to_num(reference), atol=1e-12)
        records.append(dict(variant=f"lean, launch_bounds={bounds}", n=n, kernel_pts_s=n / seconds,
                            first_launch_s=first, same_answers=bool(same)))
        print(json.dumps(records[-1]), flush=True)
        with open(os.path.join(args.out, "gpu_register_records.json"), "w") as handle:
            json.dump(records, handle, indent=1)
    for r in records:
        print(f"{r['variant']:40s} {r['kernel_pts_s']:10.3g} pts/s")


if __name__ == "__main__":
    main()
