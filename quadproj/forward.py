"""Host side of the forward projection: checks, device choice, CPU threading; kernel in kernels/forward.py."""
import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from .device import cpu_threads, resolve_device, warp
from .errors import as_finite_vector3, as_points, as_positive_int
from .mirror import Mirror

MAX_SOLUTIONS = 8
"""K of ``all_solutions=True``: the most reflections returned per point (a quadric gives at most 8)."""

SOLVERS = {"qr": 0, "aberth": 1}
AXIAL_TOLERANCE = 1e-7
"""A COP closer than this (x mirror size) to the axis uses the axial (degree 6) equation."""
PLANE_TOLERANCE = 1e-7
"""A point closer than this (x mirror size) to the plane of COP and axis uses the degree 6 equation."""
_MIN_POINTS_PER_THREAD = 4096


@dataclass
class ForwardProjection:
    """Result of ``forward_project``.

    mirror_points: (N, 3) float64, mirror frame, the caller's unit; NaN rows where ``valid`` is False.
        With ``all_solutions=True``: (N, K, 3), every valid reflection, shortest path first, NaN padding.
    valid: (N,) bool, or (N, K) with ``all_solutions=True``.
    status: (N,) int32, a ``quadproj.Status`` code per point (0 = valid).
    d_m_d_points, d_m_d_cop, d_m_d_mirror: with ``jacobians=True``, (N, 3, 3) derivatives of mirror_points by the
        point, the COP and (A, B, C) (columns); NaN where invalid.
    """

    mirror_points: np.ndarray
    valid: np.ndarray
    status: np.ndarray
    d_m_d_points: np.ndarray = None
    d_m_d_cop: np.ndarray = None
    d_m_d_mirror: np.ndarray = None

    @property
    def count(self):
        """(N,) number of valid reflections per point (0 or 1 unless all_solutions was set)."""
        return self.valid.astype(int) if self.valid.ndim == 1 else self.valid.sum(axis=1)


def forward_project(points, cop, mirror, *, device=None, all_solutions=False, solver="aberth", threads=None,
                    jacobians=False, fast_path=None, precision="float64"):
    """Reflection points on ``mirror`` that image each 3D point into a pinhole camera centred at ``cop``.

    For a point P, M is valid when it lies on the clipped mirror, obeys the law of reflection with COP and P
    on the same side of the tangent plane, is the first mirror point on the ray from COP, and the segment
    M -> P does not cross the mirror. Among several valid M (concave mirrors) the one with the shortest path
    |COP - M| + |M - P| is returned, or all of them with ``all_solutions=True``.

    points: (N, 3) array-like, mirror frame. NaN/inf rows come back invalid (Status.INVALID_POINT).
    cop: (3,) centre of projection, mirror frame; must be finite and off the mirror surface.
    mirror: a ``quadproj.Mirror``.
    device: None (CUDA when present, else "cpu"), "cpu", "cuda" or "cuda:N".
    solver: "aberth" (Aberth-Ehrlich, default: 1.1-1.3x faster here, falls back to QR where it does not
        converge) or "qr" (balanced companion matrix, Francis double-shift QR). Both give the same points.
    threads: CPU threads (default: all cores, or QUADPROJ_THREADS).
    jacobians: also return, for the returned M, dM/dP, dM/dCOP (N, 3, 3) and dM/d(A, B, C) (N, 3, 3) by the
        implicit function theorem on the reflection constraints (in the kernel; not with all_solutions).
    fast_path: True or None tries the certified fast path first where the mirror bounds a convex solid
        (``Mirror.convex_solid_side``; elsewhere the full solve runs alone): Newton from an approximate start,
        accepted only where every validity rule holds, which proves it the only valid reflection
        (docs/fast_path.md); other points go through the full solve. Same answers, several times faster.
    precision: "float64" (default) or "float32" (mirror_points then float32): where the fast path applies, the
        fast path and the full solve in float32 (within ~1e-5 mirror sizes and 1e-3 px at 2000 px of float64's;
        docs/perf.md has the figures per mirror family), the float64 solve elsewhere (float32 roots pick wrong
        images on concave mirrors). Not with all_solutions, jacobians or fast_path=False.
    Returns a ``ForwardProjection``.
    """
    if not isinstance(mirror, Mirror):
        raise ValueError(f"mirror must be a quadproj.Mirror; got {type(mirror).__name__}")
    points = as_points(points)
    cop = check_cop(cop, mirror)
    _check_solver_and_threads(solver, threads)
    fast_path_side(mirror, fast_path)  # checks the argument
    if precision not in ("float64", "float32"):
        raise ValueError(f"precision must be 'float64' or 'float32'; got {precision!r}")
    if precision == "float32" and (all_solutions or jacobians or fast_path is False):
        raise ValueError("precision='float32' is the float32 fast path: it takes no all_solutions, jacobians or "
                         "fast_path=False (use precision='float64')")
    device = resolve_device(device)
    if precision == "float32":
        from .forward_float32 import forward_project_float32

        return ForwardProjection(*forward_project_float32(points, cop, mirror, device, solver, threads))
    count = len(points)
    k = MAX_SOLUTIONS if all_solutions else 1
    out_points = np.full((count, k, 3), np.nan)
    out_valid = np.zeros((count, k), dtype=bool)
    status = np.zeros(count, dtype=np.int32)
    if jacobians and all_solutions:
        raise ValueError("jacobians=True needs all_solutions=False (derivatives are of the returned point)")
    jac = {name: np.full((count, 3, 3), np.nan) for name in ("d_m_d_points", "d_m_d_cop", "d_m_d_mirror")} \
        if jacobians else None
    if count:
        _launch(points, cop, mirror, device, all_solutions, SOLVERS[solver], threads, out_points, out_valid, status,
                jac, fast_path)
    if not all_solutions:
        return ForwardProjection(out_points[:, 0], out_valid[:, 0], status, **(jac or {}))
    return ForwardProjection(out_points, out_valid, status)


def check_cop(cop, mirror):
    """cop as a finite (3,) array off the (clipped) mirror surface; ValueError otherwise."""
    cop = as_finite_vector3(cop, "cop")
    surface = cop[0] ** 2 + cop[1] ** 2 + mirror.A * cop[2] ** 2 + mirror.B * cop[2] - mirror.C
    gradient = math.hypot(2 * cop[0], 2 * cop[1], 2 * mirror.A * cop[2] + mirror.B)
    if abs(surface) <= 1e-9 * mirror.size * max(gradient, 1e-300) and mirror.contains_height(cop[2]):
        raise ValueError(f"cop must not lie on the mirror surface; got {cop.tolist()}")
    return cop


def _check_solver_and_threads(solver, threads):
    if not isinstance(solver, str) or solver not in SOLVERS:
        raise ValueError(f"solver must be one of {sorted(SOLVERS)}; got {solver!r}")
    if threads is not None:
        as_positive_int(threads, "threads")


def kernel_arguments(cop, mirror):
    """The scalar kernel inputs (after ``points``): the mirror moved to its centre (Mirror.centred) and every
    length divided by the moved mirror's size; z0, the move, is the last (caller's units)."""
    wp = warp()
    z0, centred = mirror.centred()
    size = centred.size
    apex = centred.apex_z if centred.is_cone else 0.0
    cop = np.asarray(cop, dtype=np.float64) - [0.0, 0.0, z0]
    return [
        wp.vec3d(*(cop / size)),
        centred.A, centred.B / size, centred.C / size ** 2,
        centred.z_min / size, centred.z_max / size,
        1.0 / size, int(centred.is_cone), apex / size,
        AXIAL_TOLERANCE, PLANE_TOLERANCE, z0,
    ]


def forward_project_warp(points, cop, mirror, *, all_solutions=False, solver="aberth", jacobians=False,
                         fast_path=None, block_dim=256, schedule="fused"):
    """The kernel on device-resident points, results left on that device (no host copies: for GPU pipelines
    and for timing the kernel alone).

    points: a Warp array of vec3d, or a float64 (N, 3) array from PyTorch, CuPy, JAX or anything with
    ``__dlpack__`` / ``__cuda_array_interface__``, used in place (quadproj.interop.as_warp_points). ``cop`` and
    ``mirror`` are checked as in ``forward_project``. Returns a dict of Warp arrays: mirror_points (N,) vec3d,
    valid (N,) uint8, status (N,) int32, all_points and all_valid (N, 8) (shape (1, 8) unless all_solutions),
    with ``jacobians`` the implicit-function derivatives of the returned M: d_m_d_points, d_m_d_cop,
    d_m_d_mirror (N,) mat33d (columns: components of P, of COP, and A, B, C; shape (1,) without ``jacobians``),
    and ``certified`` (N,) uint8: 1 where the certified fast path gave the reflection, 2 where it proved there is
    none on the clipped mirror, 0 where the full solve ran (shape (1,) unless the fast path ran). ``fast_path``
    as in ``forward_project``.
    ``block_dim``: CUDA threads per block (each value compiles the module once more; ignored on the CPU).
    ``schedule``: "fused" (default: the fast path inside the forward kernel) or "split" (the fast-path kernel
    alone, then the full solve on the points it left, gathered densely: fewer idle GPU lanes, one small
    device-to-host copy of the count; without all_solutions and jacobians). Both give the same answers.
    """
    wp = warp()
    from .interop import as_warp_points
    from .kernels.forward import forward_project_kernel

    _check_solver_and_threads(solver, None)
    points = as_warp_points(points)
    cop = as_finite_vector3(cop, "cop")
    dev = points.device
    n = points.shape[0]
    best = wp.empty(n, dtype=wp.vec3d, device=dev)
    flag = wp.empty(n, dtype=wp.uint8, device=dev)
    code = wp.empty(n, dtype=wp.int32, device=dev)
    shape = (n, MAX_SOLUTIONS) if all_solutions else (1, MAX_SOLUTIONS)
    many = wp.empty(shape, dtype=wp.vec3d, device=dev)
    many_flag = wp.empty(shape, dtype=wp.uint8, device=dev)
    jac_shape = n if jacobians else 1
    jac = [wp.full(jac_shape, wp.mat33d(*([np.nan] * 9)), dtype=wp.mat33d, device=dev) for _ in range(3)]
    block_dim = as_positive_int(block_dim, "block_dim")
    sheet_side = fast_path_side(mirror, fast_path)
    if sheet_side is not None and not mirror.sees_only_the_outside(cop):
        sheet_side = None  # the camera may see the mirror from inside the solid (concave): the proof fails
    use_fast = sheet_side is not None
    certified = wp.zeros(n if use_fast else 1, dtype=wp.uint8, device=dev)
    if schedule not in ("fused", "split"):
        raise ValueError(f"schedule must be 'fused' or 'split'; got {schedule!r}")
    if schedule == "split" and (all_solutions or jacobians):
        raise ValueError("schedule='split' gives the best reflection only: no all_solutions or jacobians")
    if schedule == "split" and use_fast and n:
        _split_schedule(points, cop, mirror, solver, sheet_side, block_dim, best, flag, code, certified)
    elif n:
        scalars = kernel_arguments(cop, mirror) + [SOLVERS[solver], int(all_solutions), int(jacobians),
                                                   int(use_fast), fast_path_arguments(mirror, sheet_side)]
        wp.launch(forward_project_kernel, dim=n, inputs=[points] + scalars,
                  outputs=[best, flag, code, many, many_flag] + jac + [certified], device=dev, block_dim=block_dim)
    return dict(mirror_points=best, valid=flag, status=code, all_points=many, all_valid=many_flag,
                d_m_d_points=jac[0], d_m_d_cop=jac[1], d_m_d_mirror=jac[2], certified=certified)


def _split_schedule(points, cop, mirror, solver, sheet_side, block_dim, best, flag, code, certified):
    """The fast-path kernel on every point, then forward_project_kernel (full solve only) on the others,
    gathered into dense arrays (kernels/compaction.py); results written into best, flag, code, certified."""
    wp = warp()
    from .kernels.compaction import gather_kernel, merge_kernel, not_certified_kernel, scatter_kernel
    from .kernels.fast_path import fast_path_kernel_float64

    dev, n = points.device, points.shape[0]
    scalars = kernel_arguments(cop, mirror)
    fast_points = wp.empty(n, dtype=wp.vec3d, device=dev)
    wp.launch(fast_path_kernel_float64, dim=n,
              inputs=[points] + scalars[:7] + [scalars[11], fast_path_arguments(mirror, sheet_side)],
              outputs=[fast_points, certified], device=dev, block_dim=block_dim)
    flags = wp.empty(n, dtype=wp.int32, device=dev)
    offsets = wp.empty(n, dtype=wp.int32, device=dev)
    wp.launch(not_certified_kernel, dim=n, inputs=[certified], outputs=[flags], device=dev)
    wp.utils.array_scan(flags, offsets, inclusive=False)
    code.fill_(0)
    flag.fill_(0)
    best.fill_(wp.vec3d(np.nan, np.nan, np.nan))
    wp.launch(merge_kernel, dim=n, inputs=[fast_points, certified], outputs=[best, flag, code], device=dev)
    rest = int(offsets[n - 1:].numpy()[0] + flags[n - 1:].numpy()[0])  # the one host sync
    if rest == 0:
        return
    rest_points = wp.empty(rest, dtype=wp.vec3d, device=dev)
    rest_index = wp.empty(rest, dtype=wp.int32, device=dev)
    wp.launch(gather_kernel, dim=n, inputs=[points, flags, offsets], outputs=[rest_points, rest_index], device=dev)
    out = forward_project_warp(rest_points, cop, mirror, solver=solver, fast_path=False, block_dim=block_dim)
    wp.launch(scatter_kernel, dim=rest, inputs=[rest_index, out["mirror_points"], out["valid"], out["status"]],
              outputs=[best, flag, code], device=dev)


def fast_path_arguments(mirror, sheet_side):
    """The kernel's fast_args (sheet_side, focus_z, far_z) in the normalised, centred frame of kernel_arguments:
    far_z is the rim where the normals turn sideways (the open end of a paraboloid or hyperboloid sheet)."""
    wp = warp()
    if sheet_side is None:
        return wp.vec3d(0.0, 0.0, 0.0)
    z0, centred = mirror.centred()
    size = centred.size
    opens_down = sheet_side < 0 or (mirror.A == 0.0 and mirror.B > 0.0)
    far_z = mirror.z_min if opens_down else mirror.z_max
    return wp.vec3d(sheet_side, (mirror.inner_focus_z() - z0) / size, (far_z - z0) / size)


def fast_path_side(mirror, fast_path):
    """None where the certified fast path does not run, else the kernel's ``sheet_side`` (0.0, +1.0 or -1.0).

    ``fast_path``: None (auto: wherever the mirror bounds a convex solid), True (the same; no error elsewhere,
    the full solve then runs alone) or False (never).
    """
    if fast_path is not None and not isinstance(fast_path, (bool, np.bool_)):
        raise ValueError(f"fast_path must be None, True or False; got {fast_path!r}")
    if fast_path is False:
        return None
    return mirror.convex_solid_side()


def forward_project_mirrors(points, cops, mirrors, *, device=None, solver="aberth", threads=None,
                            fast_path=None):
    """Several mirrors in one launch per batch: point n in the frame of mirror m, ``points`` (M, N, 3), ``cops``
    (M, 3) in each mirror's frame, ``mirrors`` a list of M Mirror. Returns (mirror_points (M, N, 3), valid (M, N),
    status (M, N)) with the same rules and choice as ``forward_project`` (``fast_path`` too, per mirror)."""
    wp = warp()
    from .kernels.forward import forward_project_rig_kernel

    points = np.ascontiguousarray(points, dtype=np.float64)
    if points.ndim != 3 or points.shape[2] != 3 or points.shape[0] != len(mirrors):
        raise ValueError(f"points must have shape (M, N, 3) with M = {len(mirrors)} mirrors; got {points.shape}")
    _check_solver_and_threads(solver, threads)
    rows = []
    for cop, mirror in zip(cops, mirrors):
        cop = check_cop(cop, mirror)
        args = kernel_arguments(cop, mirror)
        sheet_side = fast_path_side(mirror, fast_path)
        if sheet_side is not None and not mirror.sees_only_the_outside(cop):
            sheet_side = None
        fast_args = fast_path_arguments(mirror, sheet_side)
        rows.append([*np.asarray(args[0]), *args[1:9], args[11], float(sheet_side is not None), *fast_args])
    table = np.array(rows, dtype=np.float64)
    device = resolve_device(device)
    m_count, n = points.shape[:2]
    out_points = np.full((m_count, n, 3), np.nan)
    out_valid = np.zeros((m_count, n), dtype=bool)
    status = np.zeros((m_count, n), dtype=np.int32)

    def run(start, stop, dev):
        pts = wp.array(np.ascontiguousarray(points[:, start:stop]), dtype=wp.vec3d, device=dev)
        best = wp.empty((m_count, stop - start), dtype=wp.vec3d, device=dev)
        flag = wp.empty((m_count, stop - start), dtype=wp.uint8, device=dev)
        code = wp.empty((m_count, stop - start), dtype=wp.int32, device=dev)
        wp.launch(forward_project_rig_kernel, dim=(m_count, stop - start),
                  inputs=[pts, wp.array(table, dtype=wp.float64, device=dev), AXIAL_TOLERANCE, PLANE_TOLERANCE,
                          SOLVERS[solver]], outputs=[best, flag, code], device=dev)
        out_points[:, start:stop] = best.numpy()
        out_valid[:, start:stop] = flag.numpy().astype(bool)
        status[:, start:stop] = code.numpy()

    if n:
        _split(run, n, device, threads)
    return out_points, out_valid, status


GPU_CHUNK = 1 << 24
"""Points per launch on a GPU (about 1.4 GB of device memory for the kernel's inputs and outputs)."""


def _split(run, count, device, threads):
    """Run ``run(start, stop, device)`` over chunks of GPU_CHUNK points on a GPU (device memory stays bounded
    for any N), or over CPU threads on slices of the points."""
    if device != "cpu":
        for start in range(0, count, GPU_CHUNK):
            run(start, min(start + GPU_CHUNK, count), device)
        return
    workers = max(1, min(threads or cpu_threads(), count // _MIN_POINTS_PER_THREAD))
    if workers == 1:
        run(0, count, "cpu")
        return
    run(0, 1, "cpu")  # load the module once before threads launch (compiling from several threads is untested)
    # a few slices per thread, handed out as threads free up: a slower core (a busy VM) then does fewer of them
    slices = max(workers, min(4 * workers, count // _MIN_POINTS_PER_THREAD))
    bounds = [int(b) for b in np.linspace(0, count, slices + 1)]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        list(pool.map(lambda b: run(b[0], b[1], "cpu"), zip(bounds[:-1], bounds[1:])))


def _launch(points, cop, mirror, device, all_solutions, solver, threads, out_points, out_valid, status,
            jacobians=None, fast_path=False):
    wp = warp()
    solver_name = next(name for name, value in SOLVERS.items() if value == solver)
    count = len(points)

    def run(start, stop, dev):
        pts = wp.array(points[start:stop], dtype=wp.vec3d, device=dev)
        out = forward_project_warp(pts, cop, mirror, all_solutions=all_solutions, solver=solver_name,
                                   jacobians=jacobians is not None, fast_path=fast_path)
        status[start:stop] = out["status"].numpy()
        if all_solutions:
            out_points[start:stop] = out["all_points"].numpy()
            out_valid[start:stop] = out["all_valid"].numpy().astype(bool)
        else:
            out_points[start:stop, 0] = out["mirror_points"].numpy()
            out_valid[start:stop, 0] = out["valid"].numpy().astype(bool)
        if jacobians is not None:
            for name, target in jacobians.items():
                target[start:stop] = out[name].numpy()

    _split(run, count, device, threads)
