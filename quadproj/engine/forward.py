"""Host side of the forward projection: checks (once per call), the precision, device and schedule, then the
chunks; kernels in kernels/forward.py, kernels/fast_path.py and kernels/forward_float32.py."""
from collections.abc import Iterator
from typing import Any, Literal

import numpy as np

from ..core.array_types import ArrayLike, Device
from ..core.device import resolve_device, warp
from ..core.errors import as_points, as_positive_int
from ..core.results import MAX_SOLUTIONS, ForwardProjection
from ..core.rows import DEFAULT_CHUNK_POINTS, row_chunks
from ..core.tables import COP_CLEARANCE_FLOAT32, FLOAT32_FARTHEST_COP, FLOAT32_TO_FLOAT64, SOLVER_NAMES
from ..geometry.mirror import Mirror
from .parameters import check_cop, cop_distance, distance_to_surface, fast_path_side, projection_parameters
from .transfer import Field, Job, copy_into, copy_rows, run_job

JACOBIAN_NAMES = ("d_m_d_points", "d_m_d_cop", "d_m_d_mirror")


def forward_project(points: ArrayLike, cop: ArrayLike, mirror: Mirror, *, device: Device = None,
                    all_solutions: bool = False, solver: Literal["aberth", "qr", "realroots"] = "aberth",
                    threads: int | None = None,
                    jacobians: bool = False, fast_path: bool | None = None,
                    precision: Literal["float64", "float32"] = "float64") -> ForwardProjection:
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
        converge), "qr" (balanced companion matrix, Francis double-shift QR, its eigenvalues polished by Aberth
        steps) or "realroots" (only the real roots
        and nearly real pairs, by a derivative cascade certified by Pellet tests, Aberth where not certified;
        kernels/real_roots.py: slower than Aberth on the CPU, meant for the GPU). All give the same points.
    threads: CPU threads (default: all cores, or QUADPROJ_THREADS).
    jacobians: also return, for the returned M, dM/dP, dM/dCOP (N, 3, 3) and dM/d(A, B, C) (N, 3, 3) by the
        implicit function theorem on the reflection constraints (in the kernel; not with all_solutions).
    fast_path: True or None tries the certified fast path first where the mirror bounds a convex solid
        (``Mirror.convex_solid_side``; elsewhere the full solve runs alone): Newton from an approximate start,
        accepted only where every validity rule holds, which proves it the only valid reflection
        (docs/fast_path.md); other points go through the full solve. Same answers, several times faster.
    precision: "float64" (default) or "float32": where the fast path applies, the fast path and the full solve
        in float32, relative to the centred mirror (within ~1e-5 mirror sizes and 1e-3 px at 2000 px of
        float64's, and within a few float32 roundings of M's distance from the mirror's centre: ~6e-4 sizes for
        a reflection 5e3 sizes out on an unclipped mirror; docs/perf.md has the figures per mirror family), the
        float64 solve elsewhere (float32 roots pick wrong images on concave mirrors) and for a COP farther than
        FLOAT32_FARTHEST_COP (1e4) of its own sizes from the mirror's centre. mirror_points are float64
        either way, in the caller's frame, so the error does not grow with the mirror's distance from the origin.
        Not with all_solutions, jacobians or fast_path=False.
    Returns a ``ForwardProjection``.
    """
    if not isinstance(mirror, Mirror):
        raise ValueError(f"mirror must be a quadproj.Mirror; got {type(mirror).__name__}")
    points = as_points(points)
    cop = check_cop(cop, mirror)
    check_solver(solver)
    if threads is not None:
        as_positive_int(threads, "threads")
    all_solutions, jacobians = _as_flag(all_solutions, "all_solutions"), _as_flag(jacobians, "jacobians")
    sheet_side = fast_path_side(mirror, cop, fast_path)
    if precision not in ("float64", "float32"):
        raise ValueError(f"precision must be 'float64' or 'float32'; got {precision!r}")
    if precision == "float32" and (all_solutions or jacobians or fast_path is False):
        raise ValueError("precision='float32' is the float32 fast path: it takes no all_solutions, jacobians or "
                         "fast_path=False (use precision='float64')")
    if jacobians and all_solutions:
        raise ValueError("jacobians=True needs all_solutions=False (derivatives are of the returned point)")
    device = resolve_device(device)
    # float32 only where its answers agree with float64's (docs/perf.md): a convex solid seen from outside, the
    # COP not next to the surface nor far from the mirror; elsewhere the float64 solve. Either way float64
    # coordinates in the caller's frame: float32 works relative to the centred mirror, so its error does not grow
    # with the mirror's offset
    if precision == "float32" and sheet_side is not None and \
            distance_to_surface(cop, mirror) >= COP_CLEARANCE_FLOAT32 and \
            cop_distance(cop, mirror) <= FLOAT32_FARTHEST_COP:
        from .float32 import project_float32

        mirror_points, valid, status = project_float32(points, cop, mirror, sheet_side, device, solver, threads)
        grazing = np.flatnonzero(status == FLOAT32_TO_FLOAT64)  # float32 cannot hold these: float64 again
        if len(grazing):
            again = _project_float64(points[grazing], cop, mirror, sheet_side, device, solver, threads, False, False)
            mirror_points[grazing], valid[grazing], status[grazing] = again.mirror_points, again.valid, again.status
        return ForwardProjection(mirror_points, valid, status)
    return _project_float64(points, cop, mirror, sheet_side, device, solver, threads, all_solutions, jacobians)


def forward_project_chunks(points: ArrayLike, cop: ArrayLike, mirror: Mirror, *,
                           chunk_points: int = DEFAULT_CHUNK_POINTS,
                           **options: Any) -> Iterator[tuple[int, int, ForwardProjection]]:
    """forward_project in bounded memory: yields (start, stop, ForwardProjection of points[start:stop]) over
    chunks of ``chunk_points`` rows, for any N. ``points`` (N, 3) is any array that slices cheaply (a
    ``numpy.memmap`` of a .npy file, a Zarr array; quadproj.core.rows); ``options`` as for forward_project, with
    the same answers. Memory: the chunk's points and results only (about 100 bytes a point, 400 with
    all_solutions, 320 with jacobians)."""
    forward_project(np.empty((0, 3)), cop, mirror, **options)  # every argument checked before the first chunk
    for start, stop, rows in row_chunks(points, chunk_points):
        yield start, stop, forward_project(rows, cop, mirror, **options)


def check_solver(solver: str) -> None:
    """``solver`` must name a root finder of quadproj.core.tables.SOLVER_NAMES."""
    if not isinstance(solver, str) or solver not in SOLVER_NAMES:
        raise ValueError(f"solver must be one of {sorted(SOLVER_NAMES)}; got {solver!r}")


def _as_flag(value, name):
    """A bool argument: True, False (or numpy bools); anything else is a ValueError, not a truth value."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False; got {value!r}")
    return bool(value)


def _project_float64(points, cop, mirror, sheet_side, device, solver, threads, all_solutions, jacobians):
    """The float64 kernel over checked points (N, 3), into host arrays (a ForwardProjection): pipelined chunks on
    a GPU, slices on CPU threads (engine.transfer.run_job)."""
    count = len(points)
    k = (MAX_SOLUTIONS,) if all_solutions else ()
    host = dict(status=np.empty(count, dtype=np.int32))
    points_name, valid_name = ("all_points", "all_valid") if all_solutions else ("mirror_points", "valid")
    host[points_name] = np.empty((count,) + k + (3,))
    host[valid_name] = np.empty((count,) + k, dtype=bool)
    if jacobians:
        host.update({name: np.empty((count, 3, 3)) for name in JACOBIAN_NAMES})
    if count:
        run_job(float64_job(points, host, projection_parameters(cop, mirror, sheet_side), solver, all_solutions,
                            jacobians), count, device, threads)
    jac = {name: host[name] for name in JACOBIAN_NAMES} if jacobians else {}
    return ForwardProjection(host[points_name], host[valid_name], host["status"], **jac)


def float64_job(points, host, params, solver, all_solutions, jacobians, block_dim=256):
    """The engine.transfer Job of forward_project_kernel: checked ``points`` (N, 3) in, the arrays of ``host``
    (dict name -> numpy array of N rows, names as in forward_project_warp) out."""
    wp = warp()
    outputs, scratch = float64_fields(all_solutions, jacobians, params.fast_path)
    copied = [f for f in outputs if f.name in host]

    def launch(arrays, n, start):
        launch_float64(arrays, n, params, SOLVER_NAMES[solver], all_solutions, jacobians, block_dim)

    return Job(inputs=(Field("points", wp.vec3d),), outputs=tuple(copied),
               scratch=tuple(f for f in outputs + scratch if f not in copied),
               fill=copy_rows(dict(points=points)), launch=launch, finish=copy_into(host), layout="forward64")


def float64_fields(all_solutions, jacobians, fast_path):
    """(outputs, scratch): the Fields of forward_project_kernel's outputs that a call returns and the others
    (placeholders of one row where the kernel does not write them)."""
    wp = warp()
    k = (MAX_SOLUTIONS,)
    best = [Field("mirror_points", wp.vec3d), Field("valid", wp.uint8)]
    many = [Field("all_points", wp.vec3d, k, all_solutions), Field("all_valid", wp.uint8, k, all_solutions)]
    jac = [Field(name, wp.mat33d, (), jacobians) for name in JACOBIAN_NAMES]
    certified = [Field("certified", wp.uint8, (), bool(fast_path))]
    status = [Field("status", wp.int32)]
    if all_solutions:
        return many + status, best + jac + certified
    if jacobians:
        return best + status + jac, many + certified
    return best + status, many + jac + certified


def launch_float64(arrays, n, params, solver, all_solutions, jacobians, block_dim):
    """forward_project_kernel on arrays["points"] (n rows) into the other arrays of float64_fields (Jacobians
    NaN and ``certified`` 0 first, on the current stream)."""
    wp = warp()
    from ..kernels.forward import forward_project_kernel

    for name in JACOBIAN_NAMES:
        arrays[name].fill_(wp.mat33d(*([np.nan] * 9)))
    arrays["certified"].zero_()
    if n:
        names = ["mirror_points", "valid", "status", "all_points", "all_valid", *JACOBIAN_NAMES, "certified"]
        wp.launch(forward_project_kernel, dim=n, inputs=[arrays["points"], params, solver, int(all_solutions),
                                                         int(jacobians)],
                  outputs=[arrays[name] for name in names], device=arrays["points"].device, block_dim=block_dim)


def forward_project_warp(points: Any, cop: ArrayLike, mirror: Mirror, *, all_solutions: bool = False,
                         solver: Literal["aberth", "qr", "realroots"] = "aberth", jacobians: bool = False,
                         fast_path: bool | None = None, block_dim: int = 256,
                         schedule: Literal["fused", "split"] = "fused") -> dict[str, Any]:
    """The kernel on device-resident points, results left on that device (no host copies: for GPU pipelines
    and for timing the kernel alone).

    points: a Warp array of vec3d, or a float64 (N, 3) array from PyTorch, CuPy, JAX or anything with
    ``__dlpack__`` / ``__cuda_array_interface__``, used in place (quadproj.core.interop.as_warp_points). ``cop`` and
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
    from ..core.interop import as_warp_points

    check_solver(solver)
    all_solutions, jacobians = _as_flag(all_solutions, "all_solutions"), _as_flag(jacobians, "jacobians")
    points = as_warp_points(points)
    cop = check_cop(cop, mirror)
    block_dim = as_positive_int(block_dim, "block_dim")
    sheet_side = fast_path_side(mirror, cop, fast_path)
    if schedule not in ("fused", "split"):
        raise ValueError(f"schedule must be 'fused' or 'split'; got {schedule!r}")
    if schedule == "split" and (all_solutions or jacobians):
        raise ValueError("schedule='split' gives the best reflection only: no all_solutions or jacobians")
    params = projection_parameters(cop, mirror, sheet_side)
    if schedule == "split" and sheet_side is not None:
        return _split_schedule(points, cop, mirror, params, SOLVER_NAMES[solver], block_dim)
    return _launch_float64(points, params, SOLVER_NAMES[solver], all_solutions, jacobians, block_dim)


def _launch_float64(points, params, solver, all_solutions, jacobians, block_dim):
    """forward_project_kernel on a Warp array of points; outputs as described in forward_project_warp."""
    wp = warp()
    outputs, scratch = float64_fields(all_solutions, jacobians, params.fast_path)
    n = points.shape[0]
    arrays = {f.name: wp.empty(f.shape(n), dtype=f.dtype, device=points.device) for f in outputs + scratch}
    launch_float64(dict(arrays, points=points), n, params, solver, all_solutions, jacobians, block_dim)
    return arrays


def _split_schedule(points, cop, mirror, params, solver, block_dim):
    """The fast-path kernel on every point, then forward_project_kernel (full solve only) on the others,
    gathered into dense arrays (kernels/compaction.py); the outputs of forward_project_warp."""
    wp = warp()
    from ..kernels.compaction import gather_kernel, merge_kernel, not_certified_kernel, scatter_kernel
    from ..kernels.fast_path import fast_path_kernel_float64

    dev, n = points.device, points.shape[0]
    best = wp.full(n, wp.vec3d(np.nan, np.nan, np.nan), dtype=wp.vec3d, device=dev)
    flag = wp.zeros(n, dtype=wp.uint8, device=dev)
    code = wp.zeros(n, dtype=wp.int32, device=dev)
    certified = wp.zeros(n, dtype=wp.uint8, device=dev)
    unused = dict(all_points=wp.empty((1, MAX_SOLUTIONS), dtype=wp.vec3d, device=dev),
                  all_valid=wp.empty((1, MAX_SOLUTIONS), dtype=wp.uint8, device=dev),
                  **{name: wp.full(1, wp.mat33d(*([np.nan] * 9)), dtype=wp.mat33d, device=dev)
                     for name in JACOBIAN_NAMES})
    outputs = dict(mirror_points=best, valid=flag, status=code, certified=certified, **unused)
    if n == 0:
        return outputs
    fast_points = wp.empty(n, dtype=wp.vec3d, device=dev)
    wp.launch(fast_path_kernel_float64, dim=n, inputs=[points, params], outputs=[fast_points, certified],
              device=dev, block_dim=block_dim)
    flags = wp.empty(n, dtype=wp.int32, device=dev)
    offsets = wp.empty(n, dtype=wp.int32, device=dev)
    wp.launch(not_certified_kernel, dim=n, inputs=[certified], outputs=[flags], device=dev)
    wp.utils.array_scan(flags, offsets, inclusive=False)
    wp.launch(merge_kernel, dim=n, inputs=[fast_points, certified], outputs=[best, flag, code], device=dev)
    rest = int(offsets[n - 1:].numpy()[0] + flags[n - 1:].numpy()[0])  # the one host sync
    if rest == 0:
        return outputs
    rest_points = wp.empty(rest, dtype=wp.vec3d, device=dev)
    rest_index = wp.empty(rest, dtype=wp.int32, device=dev)
    wp.launch(gather_kernel, dim=n, inputs=[points, flags, offsets], outputs=[rest_points, rest_index], device=dev)
    full_params = projection_parameters(cop, mirror, None)
    out = _launch_float64(rest_points, full_params, solver, False, False, block_dim)
    wp.launch(scatter_kernel, dim=rest, inputs=[rest_index, out["mirror_points"], out["valid"], out["status"]],
              outputs=[best, flag, code], device=dev)
    return outputs
