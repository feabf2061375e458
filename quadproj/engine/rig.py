"""Host side of the rig kernel (kernels/forward.py: forward_project_rig_kernel): several mirrors, one launch."""
import numpy as np

from ..core.device import resolve_device, warp
from ..core.tables import SOLVER_NAMES
from .chunks import run_in_chunks
from .forward import check_solver
from .parameters import check_cop, fast_path_side, projection_parameters


def forward_project_mirrors(points, cops, mirrors, *, device=None, solver="aberth", threads=None,
                            fast_path=None):
    """Several mirrors in one launch per batch: point n in the frame of mirror m, ``points`` (M, N, 3), ``cops``
    (M, 3) in each mirror's frame, ``mirrors`` a list of M Mirror. Returns (mirror_points (M, N, 3), valid (M, N),
    status (M, N)) with the same rules and choice as ``forward_project`` (``fast_path`` too, per mirror)."""
    wp = warp()
    from ..kernels.forward import forward_project_rig_kernel
    from ..kernels.parameters import ProjectionParameters

    points = np.ascontiguousarray(points, dtype=np.float64)
    if points.ndim != 3 or points.shape[2] != 3 or points.shape[0] != len(mirrors):
        raise ValueError(f"points must have shape (M, N, 3) with M = {len(mirrors)} mirrors; got {points.shape}")
    check_solver(solver)
    table = []
    for cop, mirror in zip(cops, mirrors):
        cop = check_cop(cop, mirror)
        table.append(projection_parameters(cop, mirror, fast_path_side(mirror, cop, fast_path)))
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
                  inputs=[pts, wp.array(table, dtype=ProjectionParameters, device=dev), SOLVER_NAMES[solver]],
                  outputs=[best, flag, code], device=dev)
        out_points[:, start:stop] = best.numpy()
        out_valid[:, start:stop] = flag.numpy().astype(bool)
        status[:, start:stop] = code.numpy()

    if n:
        run_in_chunks(run, n, device, threads)
    return out_points, out_valid, status
