"""The float32 forward projection kernel: the full solve of kernels/forward.py built in float32
(make_forward(FLOAT32): coefficients, roots, seeds and the geometric Newton polish all in float32).

Host wrapper: quadproj/engine/float32.py. The host moves the mirror to its centre and divides every length by
its size in float64 first (quadproj.engine.parameters), so the kernel sees points and mirror of order 1.
"""
import warp as wp

from .forward import STATUS_VALID, make_forward
from .parameters import ProjectionParametersFloat32
from .precision import FLOAT32, kernel_decorator

wp.set_module_options({"max_unroll": 4}, module=FLOAT32.module)  # as kernels/forward.py does for float64

_float32 = make_forward(FLOAT32)
reflections_of_point_float32 = _float32.reflections_of_point
unrotate_z_float32 = _float32.unrotate_z


@kernel_decorator(FLOAT32, enable_backward=False)
def forward_project_float32_kernel(
    points: wp.array(dtype=wp.vec3f),
    params: ProjectionParametersFloat32,
    solver: int,
    skip: wp.array(dtype=wp.uint8),
    use_skip: int,
    # outputs
    mirror_points: wp.array(dtype=wp.vec3f),
    valid: wp.array(dtype=wp.uint8),
    status: wp.array(dtype=wp.int32),
):
    """points (N,) and ``params`` normalised and centred by the host (inv_scale 1, z_shift 0); writes the shortest-path reflection
    (same frame, NaN when none), its flag and status. Points with skip[i] != 0 (answered by the float32 fast
    path) are left as they are when ``use_skip`` != 0 (else ``skip`` is not read: shape (1,) will do)."""
    i = wp.tid()
    if use_skip != 0:
        if skip[i] != wp.uint8(0):
            return
    nan = wp.float32(wp.nan)
    mirror_points[i] = wp.vec3f(nan, nan, nan)
    valid[i] = wp.uint8(0)
    sols, count, code, cos_a, sin_a, cop_r, p_r = reflections_of_point_float32(
        points[i], params.cop, params.A, params.B, params.C, params.z_min, params.z_max, wp.float32(1.0),
        params.is_cone, params.apex_z, params.axial_tol, params.plane_tol, wp.float32(0.0), solver)
    status[i] = code
    if count > 0:
        best = wp.vec3f(sols[0, 0], sols[0, 1], sols[0, 2])
        mirror_points[i] = unrotate_z_float32(best, cos_a, sin_a)
        valid[i] = wp.uint8(1)
        status[i] = STATUS_VALID
