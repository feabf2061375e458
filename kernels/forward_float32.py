"""The float32 forward projection kernel: the full solve of kernels/forward.py built in float32
(make_forward(FLOAT32): coefficients, roots, seeds and the geometric Newton polish all in float32).

Host wrapper: quadproj/engine/float32.py. The host moves the mirror to its centre and divides every length by
its size in float64 first (quadproj.engine.parameters), so the kernel sees points and mirror of order 1.
Answers near grazing incidence or on nearly flat parts of the mirror (float32 cannot hold them:
quadproj.core.tables.FLOAT32_MIN_STIFFNESS), from the
fast path or the full solve, and the full solve's "blocked" verdicts (taken at float32's blocking tolerance, mostly
for rays that graze the mirror) are marked FLOAT32_TO_FLOAT64 for the host to solve again in float64.
"""
import warp as wp

from ..core import tables
from .forward import STATUS_CAMERA_RAY_BLOCKED, STATUS_POINT_RAY_BLOCKED, STATUS_VALID, make_forward
from .geometry import make_geometry
from .parameters import ProjectionParametersFloat32
from .precision import FLOAT32, func_decorator, kernel_decorator

wp.set_module_options({"max_unroll": 4}, module=FLOAT32.module)  # as kernels/forward.py does for float64

_float32 = make_forward(FLOAT32)
reflections_of_point_float32 = _float32.reflections_of_point
unrotate_z_float32 = _float32.unrotate_z
mirror_gradient_float32 = make_geometry(FLOAT32).mirror_gradient

CERTIFIED_REFLECTION = wp.constant(int(tables.Certified.REFLECTION))
FLOAT32_TO_FLOAT64 = wp.constant(tables.FLOAT32_TO_FLOAT64)
MIN_STIFFNESS = wp.constant(wp.float32(tables.FLOAT32_MIN_STIFFNESS))
NEAR_POINT = wp.constant(wp.float32(tables.COP_CLEARANCE_FLOAT32))


@func_decorator(FLOAT32)
def float32_cannot_hold(m: wp.vec3f, cop: wp.vec3f, point: wp.vec3f, A: wp.float32, B: wp.float32):
    """True where float32 cannot hold the reflection point M (near grazing incidence, or where the path length
    barely changes along the mirror): cos x H below FLOAT32_MIN_STIFFNESS (quadproj.core.tables has H and the
    measured error model); and for M within NEAR_POINT sizes of P, where float32 knows the direction to P only
    to eps32 / |M - P| (1e-4 rad at 1e-3 sizes: its reflection tolerance), as the host does for a COP that close
    (quadproj.core.tables.COP_CLEARANCE_FLOAT32)."""
    if wp.length(point - m) < NEAR_POINT:
        return True
    g = mirror_gradient_float32(m, A, B)
    n = wp.normalize(g)
    to_cop = cop - m
    u = wp.normalize(to_cop)
    cosine = wp.abs(wp.dot(u, n))
    t = u - wp.dot(u, n) * n  # the tangent in the plane of incidence, of length sin
    sin2 = wp.dot(t, t)
    curvature = wp.float32(0.0)  # normal curvature along t
    if sin2 > wp.float32(0.0):
        curvature = wp.abs(wp.float32(2.0) * (t[0] * t[0] + t[1] * t[1] + A * t[2] * t[2])) / (sin2 * wp.length(g))
    spread = wp.float32(1.0) / wp.length(to_cop) + wp.float32(1.0) / wp.length(point - m)
    stiffness = cosine * cosine * spread + wp.float32(2.0) * curvature * cosine
    return cosine * stiffness < MIN_STIFFNESS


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
    path) are left as they are when ``use_skip`` != 0 (else ``skip`` is not read: shape (1,) will do), except
    certified reflections at grazing incidence: those get skip 0 and status FLOAT32_TO_FLOAT64, as do the full
    solve's and its blocked verdicts."""
    i = wp.tid()
    nan = wp.float32(wp.nan)
    if use_skip != 0:
        if skip[i] != wp.uint8(0):
            if skip[i] == wp.uint8(CERTIFIED_REFLECTION):
                if float32_cannot_hold(mirror_points[i], params.cop, points[i], params.A, params.B):
                    skip[i] = wp.uint8(0)
                    mirror_points[i] = wp.vec3f(nan, nan, nan)
                    valid[i] = wp.uint8(0)
                    status[i] = FLOAT32_TO_FLOAT64
            return
    mirror_points[i] = wp.vec3f(nan, nan, nan)
    valid[i] = wp.uint8(0)
    sols, count, code, cos_a, sin_a, cop_r, p_r = reflections_of_point_float32(
        points[i], params.cop, params.A, params.B, params.C, params.z_min, params.z_max, wp.float32(1.0),
        params.is_cone, params.apex_z, params.axial_tol, params.plane_tol, wp.float32(0.0), solver)
    status[i] = code
    if code == STATUS_CAMERA_RAY_BLOCKED or code == STATUS_POINT_RAY_BLOCKED:
        status[i] = FLOAT32_TO_FLOAT64  # decided at float32's blocking tolerance, mostly at grazing incidence
    if count > 0:
        best = wp.vec3f(sols[0, 0], sols[0, 1], sols[0, 2])
        if float32_cannot_hold(best, cop_r, p_r, params.A, params.B):
            status[i] = FLOAT32_TO_FLOAT64
        else:
            mirror_points[i] = unrotate_z_float32(best, cos_a, sin_a)
            valid[i] = wp.uint8(1)
            status[i] = STATUS_VALID
