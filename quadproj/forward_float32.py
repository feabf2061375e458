"""Host side of the float32 forward projection (``forward_project(..., precision="float32")``), for GPUs with
weak float64: where the mirror bounds a convex solid seen from outside, the certified fast path in float32
(kernels/fast_path.py), then the full solve in float32 (kernels/forward_float32.py: coefficients, roots, seeds
and the geometric Newton polish) for the few points it leaves; elsewhere the float64 full solve (see
forward_project_float32). The host moves the mirror to its centre and divides all lengths by its size, in
float64, before anything becomes float32, and scales the answers back in float64.

Newton stops at float32 resolution (about 1e-7 mirror sizes; up to ~1e-4 near grazing incidence) and the validity
tests are 100x looser than float64's (kernels/precision.py), so points within ~1e-5 mirror sizes of a rim or of
a validity limit may be classified differently; docs/perf.md has the measured differences per mirror family.
"""
import numpy as np

from .device import warp
from .status import Status

STATUS_OFF_MIRROR = int(Status.OFF_MIRROR)
STATUS_NOT_A_REFLECTION = int(Status.NOT_A_REFLECTION)

AXIAL_TOLERANCE_FLOAT32 = 1e-6
"""A COP closer than this (x mirror size) to the axis uses the axial equation (float64: 1e-7)."""
PLANE_TOLERANCE_FLOAT32 = 1e-5
"""A point closer than this to the plane of COP and axis uses the degree 6 equation (float64: 1e-7)."""


COP_CLEARANCE_FLOAT32 = 1e-3
"""A COP closer than this (x mirror size) to the mirror surface takes the float64 solve: float32's blocking
tolerance (1e-5) would otherwise call camera rays blocked (measured: 54% of points at 1e-6)."""


def _distance_to_surface(cop, mirror):
    """|F(COP)| / |grad F(COP)| in the normalised, centred frame of the kernels (first-order distance, x size)."""
    z0, centred = mirror.centred()
    x, y, z = (np.asarray(cop, dtype=np.float64) - [0.0, 0.0, z0]) / centred.size
    A, B, C = centred.A, centred.B / centred.size, centred.C / centred.size ** 2
    value = x * x + y * y + A * z * z + B * z - C
    gradient = np.hypot(np.hypot(2 * x, 2 * y), 2 * A * z + B)
    return abs(value) / gradient if gradient > 0 else np.inf


def _f32(value):
    """A float64 scalar as the nearest float32 (infinities kept; finite values beyond float32's range clipped)."""
    value = float(value)
    return float(np.float32(np.clip(value, -3e38, 3e38))) if np.isfinite(value) else value


def fast_path_float32_arguments(cop, mirror, sheet_side):
    """Scalar inputs of fast_path_kernel_float32 for points already moved to the mirror's centre and divided by
    its size on the host (in float64): (cop, A, B, C, z_min, z_max, inv_scale=1, z_shift=0, fast_args)."""
    from .forward import fast_path_arguments, kernel_arguments

    wp = warp()
    cop_n, A, B, C, z_min, z_max = kernel_arguments(cop, mirror)[:6]
    fast_args = fast_path_arguments(mirror, sheet_side)
    return [wp.vec3f(*cop_n), _f32(A), _f32(B), _f32(C), _f32(z_min), _f32(z_max), 1.0, 0.0,
            wp.vec3f(*[_f32(v) for v in fast_args])]


def full_solve_float32_arguments(cop, mirror, solver):
    """Scalar inputs of forward_project_float32_kernel (after points), normalised as above."""
    from .forward import SOLVERS, kernel_arguments

    wp = warp()
    cop_n, A, B, C, z_min, z_max, _inv, is_cone, apex = kernel_arguments(cop, mirror)[:9]
    return [wp.vec3f(*cop_n), _f32(A), _f32(B), _f32(C), _f32(z_min), _f32(z_max), int(is_cone), _f32(apex),
            AXIAL_TOLERANCE_FLOAT32, PLANE_TOLERANCE_FLOAT32, SOLVERS[solver]]


def full_solve_float32(points, cop, mirror, device="cpu", solver="aberth"):
    """The float32 full solve alone on every point (no fast path): (mirror_points (N, 3) float64, valid (N,)).
    For measurements (bench/bench_float32.py, tests); forward_project uses it only as described above."""
    from .kernels.forward_float32 import forward_project_float32_kernel

    wp = warp()
    z0, centred = mirror.centred()
    n = len(points)
    pts = wp.array(((points - [0.0, 0.0, z0]) / centred.size).astype(np.float32), dtype=wp.vec3f, device=device)
    m = wp.empty(n, dtype=wp.vec3f, device=device)
    flag = wp.zeros(n, dtype=wp.uint8, device=device)
    code = wp.zeros(n, dtype=wp.int32, device=device)
    wp.launch(forward_project_float32_kernel, dim=n,
              inputs=[pts] + full_solve_float32_arguments(cop, mirror, solver) + [wp.zeros(1, dtype=wp.uint8,
                                                                                             device=device)],
              outputs=[m, flag, code], device=device)
    return m.numpy().astype(np.float64) * centred.size + [0.0, 0.0, z0], flag.numpy().astype(bool)


def forward_project_float32(points, cop, mirror, device, solver, threads, full_solve="auto"):
    """(mirror_points (N, 3) float32, valid (N,), status (N,)) for checked float64 ``points`` (N, 3).

    A COP within COP_CLEARANCE_FLOAT32 of the surface takes the float64 solve throughout.
    ``full_solve``: where the points the fast path leaves go. "auto": the float32 full solve where the fast
    path applies (a convex solid seen from outside: there it agrees with float64, and it sees only the few
    points the fast path could not certify), the float64 full solve elsewhere (concave views, cones, cylinders,
    one-sheet hyperboloids: there the float32 roots are too inaccurate, e.g. 80% agreement on a concave
    hyperboloid, docs/perf.md). "float32" forces the float32 full solve everywhere (for measurements).
    """
    from .forward import _split, fast_path_side, forward_project
    from .kernels.fast_path import fast_path_kernel_float32
    from .kernels.forward_float32 import forward_project_float32_kernel

    wp = warp()
    count = len(points)
    out_points = np.full((count, 3), np.nan, dtype=np.float32)
    valid = np.zeros(count, dtype=bool)
    status = np.zeros(count, dtype=np.int32)
    if not count:
        return out_points, valid, status
    z0, centred = mirror.centred()
    size = centred.size
    normalised = ((points - [0.0, 0.0, z0]) / size).astype(np.float32)
    if full_solve not in ("auto", "float32"):
        raise ValueError(f"full_solve must be 'auto' or 'float32'; got {full_solve!r}")
    sheet_side = fast_path_side(mirror, None)
    use_fast = sheet_side is not None and mirror.sees_only_the_outside(cop)
    near_surface = _distance_to_surface(cop, mirror) < COP_CLEARANCE_FLOAT32
    if (not use_fast or near_surface) and full_solve == "auto":
        full = forward_project(points, cop, mirror, device=device, solver=solver, threads=threads)
        return full.mirror_points.astype(np.float32), full.valid, full.status
    fast_scalars = fast_path_float32_arguments(cop, mirror, sheet_side) if use_fast else None
    full_scalars = full_solve_float32_arguments(cop, mirror, solver)

    def run(start, stop, dev):
        n = stop - start
        pts = wp.array(normalised[start:stop], dtype=wp.vec3f, device=dev)
        m = wp.empty(n, dtype=wp.vec3f, device=dev)
        flag = wp.zeros(n, dtype=wp.uint8, device=dev)
        code = wp.zeros(n, dtype=wp.int32, device=dev)
        skip = wp.zeros(1, dtype=wp.uint8, device=dev)
        if use_fast:
            skip = wp.empty(n, dtype=wp.uint8, device=dev)
            wp.launch(fast_path_kernel_float32, dim=n, inputs=[pts] + fast_scalars, outputs=[m, skip], device=dev)
        wp.launch(forward_project_float32_kernel, dim=n, inputs=[pts] + full_scalars + [skip],
                  outputs=[m, flag, code], device=dev)
        # back to the caller's frame and unit in float64, then stored as float32
        out_points[start:stop] = m.numpy().astype(np.float64) * size + [0.0, 0.0, z0]
        certified = skip.numpy() if use_fast else np.zeros(n, dtype=np.uint8)
        valid[start:stop] = (flag.numpy() != 0) | (certified == 1)
        status[start:stop] = np.select([certified == 2, certified == 3], [STATUS_OFF_MIRROR, STATUS_NOT_A_REFLECTION],
                                       code.numpy())

    _split(run, count, device, threads)
    return out_points, valid, status
