"""Register budget of the full solve on a GPU: the same per-point solve (kernels.forward.reflections_of_point)
in lean kernels (best reflection and status only) compiled with different launch bounds, against the
production forward kernel, kernel only (points on the device, median of 5 warm launches).

    python -m bench.bench_gpu_registers [--size 4e6] [--device cuda] [--out DIR]
    python -m bench.bench_gpu_registers --compile-only 90   # fill Warp's kernel cache for sm_90, no GPU needed

launch_bounds (threads per block, minimum blocks per SM) makes the compiler cap registers per thread so that
that many blocks fit on an SM: more warps in flight, but spills if the cap is too low. Each variant compiles
its own module (about 20-30 s on an H100). The last variant reads the points as three float64 arrays
(structure of arrays) instead of one vec3d array, to see whether the memory layout matters. Like the production
kernel, the lean ones take the mirror and COP as one ProjectionParameters struct (kernels/parameters.py).
"""
import json
import os
import time

from bench.timing import gpu_bench_parser, start_device, timed_device
from quadproj.benchmark.cases import CASES

VARIANTS = [None, (256, 1), (256, 2), (128, 4), "soa"]


def lean_kernel(variant):
    """A forward kernel without the Jacobian, all-solutions and fast-path outputs, in its own module.

    ``variant``: None, (threads per block, minimum blocks per SM) for launch_bounds, or "soa" (points as x, y, z
    arrays, the mirror points too)."""
    import warp as wp

    from quadproj.kernels.forward import reflections_of_point, unrotate_z
    from quadproj.kernels.parameters import ProjectionParameters

    options = dict(enable_backward=False, module="unique")
    if isinstance(variant, tuple):
        options["launch_bounds"] = variant

    @wp.func
    def best_reflection(point: wp.vec3d, params: ProjectionParameters, solver: int):
        sols, count, code, cos_a, sin_a, cop_r, p_r = reflections_of_point(
            point, params.cop, params.A, params.B, params.C, params.z_min, params.z_max, params.inv_scale,
            params.is_cone, params.apex_z, params.axial_tol, params.plane_tol, params.z_shift, solver)
        nan = wp.float64(wp.nan)
        best = wp.vec3d(nan, nan, nan)
        if count > 0:
            best = unrotate_z(wp.vec3d(sols[0, 0], sols[0, 1], sols[0, 2]), cos_a, sin_a) / params.inv_scale + \
                wp.vec3d(wp.float64(0.0), wp.float64(0.0), params.z_shift)
        return best, code

    if variant == "soa":
        @wp.kernel(**options)
        def lean_soa(x: wp.array(dtype=wp.float64), y: wp.array(dtype=wp.float64), z: wp.array(dtype=wp.float64),
                     params: ProjectionParameters, solver: int,
                     mx: wp.array(dtype=wp.float64), my: wp.array(dtype=wp.float64), mz: wp.array(dtype=wp.float64),
                     status: wp.array(dtype=wp.int32)):
            i = wp.tid()
            best, code = best_reflection(wp.vec3d(x[i], y[i], z[i]), params, solver)
            status[i] = code
            mx[i] = best[0]
            my[i] = best[1]
            mz[i] = best[2]

        return lean_soa

    @wp.kernel(**options)
    def lean(points: wp.array(dtype=wp.vec3d), params: ProjectionParameters, solver: int,
             mirror_points: wp.array(dtype=wp.vec3d), status: wp.array(dtype=wp.int32)):
        i = wp.tid()
        best, code = best_reflection(points[i], params, solver)
        status[i] = code
        mirror_points[i] = best

    return lean


def compile_only(arch):
    """Build every variant's module for ``arch`` into Warp's kernel cache (NVRTC, no GPU needed)."""
    import quadproj

    wp = quadproj.core.device.warp()
    for variant in VARIANTS:
        t0 = time.perf_counter()
        wp.compile_aot_module(lean_kernel(variant).module, arch=arch, use_ptx=False)
        print(f"{str(variant):12s} sm_{arch}: {time.perf_counter() - t0:5.1f} s", flush=True)


def main(argv=None):
    parser = gpu_bench_parser(__doc__)
    parser.add_argument("--size", type=float, default=4e6)
    parser.add_argument("--compile-only", type=int, metavar="ARCH", help="only build the kernels for sm_ARCH")
    args = parser.parse_args(argv)
    if args.compile_only:
        return compile_only(args.compile_only)

    import numpy as np

    from quadproj.core.tables import SOLVER_NAMES
    from quadproj.engine.forward import forward_project_warp
    from quadproj.engine.parameters import projection_parameters
    from quadproj.reference.groundtruth import trace_backward

    wp, device = start_device(args.device)
    mirror, cop = CASES["hyperboloid_convex"].mirror_and_cop
    points, _ = trace_backward(mirror, cop, int(args.size), seed=0)
    n = len(points)
    on_device = wp.array(points, dtype=wp.vec3d, device=device)
    production = timed_device(wp, lambda: forward_project_warp(on_device, cop, mirror, fast_path=False))
    reference = forward_project_warp(on_device, cop, mirror, fast_path=False)["mirror_points"].numpy()
    records = [dict(variant="production forward kernel", n=n, kernel_pts_s=n / production)]
    print(json.dumps(records[-1]), flush=True)
    scalars = [projection_parameters(cop, mirror), SOLVER_NAMES["aberth"]]  # no fast path: the full solve
    columns = [wp.array(np.ascontiguousarray(points[:, k]), dtype=wp.float64, device=device) for k in range(3)]
    for variant in VARIANTS:
        kernel = lean_kernel(variant)
        s = wp.empty(n, dtype=wp.int32, device=device)
        if variant == "soa":
            m = [wp.empty(n, dtype=wp.float64, device=device) for _ in range(3)]
            inputs, outputs = columns + scalars, m + [s]
        else:
            m = wp.empty(n, dtype=wp.vec3d, device=device)
            inputs, outputs = [on_device] + scalars, [m, s]
        block_dim = variant[0] if isinstance(variant, tuple) else 256
        launch = lambda: wp.launch(kernel, dim=n, inputs=inputs, outputs=outputs, device=device,
                                   block_dim=block_dim)
        t0 = time.perf_counter()
        launch()
        wp.synchronize()
        first = time.perf_counter() - t0
        seconds = timed_device(wp, launch)
        answers = np.stack([c.numpy() for c in m], axis=1) if variant == "soa" else m.numpy()
        same = np.allclose(np.nan_to_num(answers), np.nan_to_num(reference), atol=1e-12)
        label = "lean, structure of arrays" if variant == "soa" else f"lean, launch_bounds={variant}"
        records.append(dict(variant=label, n=n, kernel_pts_s=n / seconds, first_launch_s=first,
                            same_answers=bool(same)))
        print(json.dumps(records[-1]), flush=True)
        with open(os.path.join(args.out, "gpu_register_records.json"), "w") as handle:
            json.dump(records, handle, indent=1)
    for r in records:
        print(f"{r['variant']:40s} {r['kernel_pts_s']:10.3g} pts/s")


if __name__ == "__main__":
    main()
