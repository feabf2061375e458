"""Host side of the float32 forward projection (``forward_project(..., precision="float32")``; forward_project decides where it runs), for GPUs with
weak float64: where the mirror bounds a convex solid seen from outside, the certified fast path in float32
(kernels/fast_path.py), then the full solve in float32 (kernels/forward_float32.py: coefficients, roots, seeds
and the geometric Newton polish) for the few points it leaves; elsewhere the float64 full solve (see
forward_project_float32). The host moves the mirror to its centre and divides all lengths by the call's length
scale (quadproj.engine.parameters.kernel_frame), in float64, before anything becomes float32, and scales the
answers back in float64.

Newton stops at float32 resolution (about 1e-7 mirror sizes; up to ~1e-4 near grazing incidence) and the validity
tests are 100x looser than float64's (quadproj.core.tables), so points within ~1e-5 mirror sizes of a rim or of
a validity limit may be classified differently; docs/perf.md has the measured differences per mirror family.
"""
import numpy as np

from ..core.device import warp
from ..core.tables import CERTIFIED_STATUS, SOLVER_NAMES, Certified
from .parameters import kernel_frame, projection_parameters
from .transfer import Field, Job, run_job


def project_float32(points, cop, mirror, sheet_side, device, solver="aberth", threads=None):
    """(mirror_points (N, 3) float64 from float32 answers, valid (N,), status (N,)) for checked float64 ``points``
    (N, 3): with a ``sheet_side`` (quadproj.engine.parameters.fast_path_side) the float32 fast path, then the
    float32 full solve on the points it leaves; with None the float32 full solve alone (for measurements:
    bench/bench_float32.py). Pipelined chunks on a GPU, slices on CPU threads (engine.transfer.run_job)."""
    count = len(points)
    host = dict(mirror_points=np.empty((count, 3)), valid=np.empty(count, dtype=bool),
                status=np.empty(count, dtype=np.int32))
    if count:
        load_float64_fallback(device)
        run_job(float32_job(points, host, cop, mirror, sheet_side, solver), count, device, threads)
    return host["mirror_points"], host["valid"], host["status"]


def load_float64_fallback(device):
    """Load the float64 forward module on ``device`` now: forward_project solves the rows float32 hands over
    (FLOAT32_TO_FLOAT64) with it, and otherwise its compilation (tens of seconds on CUDA when not cached) or load
    would fall inside whichever later call first meets such a row, not in a warm-up that had none (docs/perf.md,
    "Host transfers")."""
    if device in _LOADED:
        return
    wp = warp()
    from ..kernels.forward import forward_project_kernel

    wp.load_module(forward_project_kernel.module, device=device)
    _LOADED.add(device)


_LOADED = set()


def float32_job(points, host, cop, mirror, sheet_side, solver):
    """The engine.transfer Job of the float32 kernels: checked float64 ``points`` (N, 3) in (normalised and cast
    to float32 as they are copied), ``host`` mirror_points (N, 3) float64, valid (N,) bool, status (N,) int32 out
    (scaled back in float64 and the fast path's verdicts merged as they are copied)."""
    wp = warp()
    from ..kernels.fast_path import fast_path_kernel_float32
    from ..kernels.forward_float32 import forward_project_float32_kernel

    z0, _, size = kernel_frame(cop, mirror)
    shift = np.array([0.0, 0.0, z0])
    fast_params = projection_parameters(cop, mirror, sheet_side, "float32")
    full_params = projection_parameters(cop, mirror, None, "float32")
    use_fast = sheet_side is not None
    verdicts = [(int(c), int(CERTIFIED_STATUS[c])) for c in CERTIFIED_STATUS if c != Certified.REFLECTION]

    def fill(views, start, stop):  # normalise_points' (p - (0, 0, z0)) / size in float64, then float32
        rows, staged = points[start:stop], views["points"]
        np.divide(rows[:, :2], size, out=staged[:, :2], casting="same_kind")  # x - 0.0 is x, bit for bit
        np.divide(rows[:, 2] - z0, size, out=staged[:, 2], casting="same_kind")

    def launch(arrays, n, start):
        pts, m, flag, code, skip = (arrays[name] for name in ("points", "m", "flag", "code", "skip"))
        flag.zero_()
        code.zero_()
        skip.zero_()
        if use_fast:
            wp.launch(fast_path_kernel_float32, dim=n, inputs=[pts, fast_params], outputs=[m, skip], device=pts.device)
        wp.launch(forward_project_float32_kernel, dim=n, inputs=[pts, full_params, SOLVER_NAMES[solver], skip,
                                                                 int(use_fast)],
                  outputs=[m, flag, code], device=pts.device)

    def finish(views, start, stop):  # back to the caller's frame and unit in float64 (normalise_points' inverse)
        out = host["mirror_points"][start:stop]
        np.multiply(views["m"], size, out=out, dtype=np.float64)
        np.add(out, shift, out=out)
        valid, status = host["valid"][start:stop], host["status"][start:stop]
        np.not_equal(views["flag"], 0, out=valid)
        np.copyto(status, views["code"])
        if use_fast:
            certified = views["skip"]
            valid |= certified == Certified.REFLECTION
            for code, verdict in verdicts:
                status[certified == code] = verdict

    outputs = [Field("m", wp.vec3f), Field("flag", wp.uint8), Field("code", wp.int32)]
    skip = Field("skip", wp.uint8, (), use_fast)
    return Job(inputs=(Field("points", wp.vec3f),), outputs=tuple(outputs + [skip] * use_fast),
               scratch=() if use_fast else (skip,), fill=fill, launch=launch, finish=finish, layout="forward32")
