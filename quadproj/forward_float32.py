"""Host side of the float32 forward projection: the certified fast path in float32 (kernels/fast_path.py), the
float64 solve for every point it leaves. For GPUs with weak float64; on the CPU it is about as fast as float64.

Where it applies (a mirror bounding a convex solid, seen from outside: docs/fast_path.md) the float32 kernel
answers nearly every point; its Newton stops at float32 resolution (about 1e-7 mirror sizes) and its validity
tests are 100x looser than float64's (kernels/precision.py). Elsewhere every point takes the float64 solve.
"""
import numpy as np

from .device import warp


def fast_path_float32_arguments(cop, mirror, sheet_side):
    """Scalar inputs of fast_path_kernel_float32 for points already moved to the mirror's centre and divided by
    its size on the host (in float64): (cop, A, B, C, z_min, z_max, inv_scale=1, z_shift=0, fast_args)."""
    from .forward import fast_path_arguments, kernel_arguments

    wp = warp()
    scalars = kernel_arguments(cop, mirror)
    cop_n, A, B, C, z_min, z_max = scalars[:6]
    fast_args = fast_path_arguments(mirror, sheet_side)
    clip = lambda z: float(np.clip(z, -3e38, 3e38))  # +-inf stays +-inf in float32 anyway
    return [wp.vec3f(*cop_n), float(A), float(B), float(C), clip(z_min), clip(z_max), 1.0, 0.0,
            wp.vec3f(*[clip(v) for v in fast_args])]


def forward_project_float32(points, cop, mirror, device, solver, threads):
    """(mirror_points (N, 3) float32, valid (N,), status (N,)) for checked float64 ``points`` (N, 3).

    The float32 fast path where it certifies, else forward_project's float64 answer (fast_path=None).
    """
    from .forward import _split, fast_path_side, forward_project

    wp = warp()
    count = len(points)
    out_points = np.full((count, 3), np.nan, dtype=np.float32)
    certified = np.zeros(count, dtype=bool)
    sheet_side = fast_path_side(mirror, None)
    if sheet_side is not None and mirror.sees_only_the_outside(cop) and count:
        from .kernels.fast_path import fast_path_kernel_float32

        z0, centred = mirror.centred()
        normalised = ((points - [0.0, 0.0, z0]) / centred.size).astype(np.float32)
        scalars = fast_path_float32_arguments(cop, mirror, sheet_side)

        def run(start, stop, dev):
            m = wp.empty(stop - start, dtype=wp.vec3f, device=dev)
            flag = wp.empty(stop - start, dtype=wp.uint8, device=dev)
            wp.launch(fast_path_kernel_float32, dim=stop - start,
                      inputs=[wp.array(normalised[start:stop], dtype=wp.vec3f, device=dev)] + scalars,
                      outputs=[m, flag], device=dev)
            certified[start:stop] = flag.numpy().astype(bool)
            out_points[start:stop] = m.numpy() * np.float32(centred.size) + np.float32([0.0, 0.0, z0])

        _split(run, count, device, threads)
    valid = certified.copy()
    status = np.zeros(count, dtype=np.int32)
    rest = np.flatnonzero(~certified)
    if len(rest):
        full = forward_project(points[rest], cop, mirror, device=device, solver=solver, threads=threads)
        out_points[rest] = full.mirror_points
        valid[rest] = full.valid
        status[rest] = full.status
    return out_points, valid, status
