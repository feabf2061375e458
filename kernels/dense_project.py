"""Fused dense kernels: world point -> mirror frame -> reflection -> pinhole with distortion -> pixel, in one
launch; and remap maps per tile: target pixel -> view ray -> scene point -> that projection -> map_x, map_y.

The reflection is forward_project_kernel's (kernels/forward.py): the certified fast path where the host enables
it (params.fast_path), the full solve elsewhere, the shortest path first; the pinhole is image_of of
quadproj/camera/catadioptric.py (BEHIND_CAMERA, OUTSIDE_IMAGE). Frames: world; mirror (X_world = mirror_R
X_mirror + mirror_t); camera (x_cam = R X_world + t). Float64 throughout; map_x, map_y are rounded to float32 at
the end. Host side: quadproj/engine/dense.py.
"""
import warp as wp

# as in kernels/forward.py: the whole solve is inlined here; unrolling its constant loops fully would multiply
# the generated code (and the compile time) several times
wp.set_module_options({"max_unroll": 4})

from ..core.tables import Status  # noqa: E402
from .camera import N_PARAMS, CatadioptricParameters, distort, mat23d  # noqa: E402
from .fast_path import (CERTIFIED_BEYOND_RIM, CERTIFIED_REFLECTION, CERTIFIED_SEGMENT_CROSSES_SOLID,  # noqa: E402
                        NOT_CERTIFIED, certified_reflection)
from .forward import reflections_of_point, unrotate_z  # noqa: E402
from .parameters import ProjectionParameters  # noqa: E402
from .reflection import reflection_jacobians  # noqa: E402
from .scenes import SceneParameters, scene_distance  # noqa: E402
from .views import ViewParameters, view_direction  # noqa: E402

STATUS_VALID = wp.constant(int(Status.VALID))
STATUS_OFF_MIRROR = wp.constant(int(Status.OFF_MIRROR))
STATUS_NOT_A_REFLECTION = wp.constant(int(Status.NOT_A_REFLECTION))
STATUS_BEHIND_CAMERA = wp.constant(int(Status.BEHIND_CAMERA))
STATUS_OUTSIDE_IMAGE = wp.constant(int(Status.OUTSIDE_IMAGE))


@wp.func
def shortest_reflection(p: wp.vec3d, params: ProjectionParameters, solver: int):
    """forward_project_kernel's answer for one point p (mirror frame, caller's unit), without all_solutions:
    (M (mirror frame, caller's unit; meaningful where count > 0), count (0 or more), status, and for the
    Jacobians the solve's frame: M, COP and P rotated and normalised, cos_a, sin_a)."""
    cop, A, B, C, z_min, z_max = params.cop, params.A, params.B, params.C, params.z_min, params.z_max
    inv_scale, z_shift = params.inv_scale, params.z_shift
    shift = wp.vec3d(wp.float64(0.0), wp.float64(0.0), z_shift)
    fast_m = wp.vec3d()
    outcome = int(NOT_CERTIFIED)
    if params.fast_path != 0:
        if wp.isfinite(p[0]) and wp.isfinite(p[1]) and wp.isfinite(p[2]):
            fast_m, outcome = certified_reflection(cop, (p - shift) * inv_scale, A, B, C, z_min, z_max,
                                                   params.fast_args)
    count = int(0)
    code = int(STATUS_VALID)
    cos_a = wp.float64(1.0)
    sin_a = wp.float64(0.0)
    cop_r = cop
    p_r = (p - shift) * inv_scale
    best = fast_m
    if outcome == CERTIFIED_REFLECTION:
        count = 1
    elif outcome == CERTIFIED_BEYOND_RIM:
        code = STATUS_OFF_MIRROR
    elif outcome == CERTIFIED_SEGMENT_CROSSES_SOLID:
        code = STATUS_NOT_A_REFLECTION
    else:
        sols, count_solve, code_solve, cos_s, sin_s, cop_s, p_s = reflections_of_point(
            p, cop, A, B, C, z_min, z_max, inv_scale, params.is_cone, params.apex_z, params.axial_tol,
            params.plane_tol, z_shift, solver)
        count, code, cos_a, sin_a, cop_r, p_r = count_solve, code_solve, cos_s, sin_s, cop_s, p_s
        best = wp.vec3d(sols[0, 0], sols[0, 1], sols[0, 2])
    scale = wp.float64(1.0) / inv_scale
    m = unrotate_z(best, cos_a, sin_a) * scale + shift
    return m, count, code, best, cop_r, p_r, cos_a, sin_a


@wp.func
def mirror_jacobians(best: wp.vec3d, cop_r: wp.vec3d, p_r: wp.vec3d, params: ProjectionParameters,
                     cos_a: wp.float64, sin_a: wp.float64):
    """dM/dP, dM/dCOP, dM/d(A, B, C) in the caller's mirror frame and units, as forward_project_kernel writes
    them: the implicit-function derivatives in the solve's rotated, normalised frame, taken back."""
    inv_scale, z_shift = params.inv_scale, params.z_shift
    zero = wp.float64(0.0)
    one = wp.float64(1.0)
    jp, jc, jm = reflection_jacobians(best, cop_r, p_r, params.A, params.B)
    rz = wp.mat33d(cos_a, -sin_a, zero, sin_a, cos_a, zero, zero, zero, one)
    units = wp.mat33d(one / inv_scale, zero, zero, zero, one, zero, zero, zero, inv_scale)
    moved = wp.mat33d(one, zero, zero, wp.float64(2.0) * z_shift, one, zero, -z_shift * z_shift, -z_shift, one)
    return wp.transpose(rz) * jp * rz, wp.transpose(rz) * jc * rz, wp.transpose(rz) * jm * units * moved


@wp.func
def pixel_of_world_point(mirror_world: wp.vec3d, camera: CatadioptricParameters):
    """(pixel (u, v), in front: z_cam > 0) of a world point through the pinhole with OpenCV distortion."""
    cam = camera.R * mirror_world + camera.t
    x = cam[0] / cam[2]
    y = cam[1] / cam[2]
    d, _jac = distort(x, y, camera.dist)
    K = camera.K
    pixel = wp.vec2d(d[0] * K[0, 0] + d[1] * K[0, 1] + K[0, 2], d[0] * K[1, 0] + d[1] * K[1, 1] + K[1, 2])
    return pixel, cam[2] > wp.float64(0.0)


@wp.func
def in_image(pixel: wp.vec2d, width: wp.float64, height: wp.float64):
    """-0.5 <= u < width - 0.5 and -0.5 <= v < height - 0.5 (False for NaN)."""
    half = wp.float64(0.5)
    return pixel[0] >= -half and pixel[0] < width - half and pixel[1] >= -half and pixel[1] < height - half


@wp.func
def image_of_point(p_world: wp.vec3d, camera: CatadioptricParameters, params: ProjectionParameters,
                   width: wp.float64, height: wp.float64, solver: int):
    """One world point through the whole camera: (pixel, mirror point (world), valid, status, and the solve's
    frame for the Jacobians: M, COP, P rotated and normalised, cos_a, sin_a). NaN pixel and mirror point where
    not valid; status a quadproj.Status (BEHIND_CAMERA, OUTSIDE_IMAGE added to the reflection's codes)."""
    nan = wp.float64(wp.nan)
    p = wp.transpose(camera.mirror_R) * (p_world - camera.mirror_t)
    m, count, code, best, cop_r, p_r, cos_a, sin_a = shortest_reflection(p, params, solver)
    pixel = wp.vec2d(nan, nan)
    world = wp.vec3d(nan, nan, nan)
    ok = int(0)
    if count > 0:
        mw = camera.mirror_R * m + camera.mirror_t
        px, in_front = pixel_of_world_point(mw, camera)
        if not in_front:
            code = STATUS_BEHIND_CAMERA
        elif not in_image(px, width, height):
            code = STATUS_OUTSIDE_IMAGE
        else:
            pixel = px
            world = mw
            ok = 1
    return pixel, world, ok, code, best, cop_r, p_r, cos_a, sin_a


@wp.kernel(enable_backward=False)
def dense_project_kernel(
    points_world: wp.array(dtype=wp.vec3d),
    camera: CatadioptricParameters,
    params: ProjectionParameters,
    width: wp.float64,
    height: wp.float64,
    solver: int,
    jacobians: int,
    # outputs
    pixels: wp.array(dtype=wp.vec2d),
    mirror_world: wp.array(dtype=wp.vec3d),
    valid: wp.array(dtype=wp.uint8),
    status: wp.array(dtype=wp.int32),
    d_m_d_points: wp.array(dtype=wp.mat33d),
    d_m_d_cop: wp.array(dtype=wp.mat33d),
    d_m_d_mirror: wp.array(dtype=wp.mat33d),
):
    """CatadioptricCamera.project per point: points_world (N,) world; ``params`` the mirror and the COP in the
    mirror frame (kernels/parameters.py), ``camera`` the pinhole and poses; image width, height in pixels.
    Writes pixels (N,), mirror points (world), valid, status; with jacobians != 0 also the mirror frame's
    dM/d(P, COP, A, B, C) of the valid points (NaN elsewhere), for pixel_jacobians_kernel."""
    i = wp.tid()
    pixel, world, ok, code, best, cop_r, p_r, cos_a, sin_a = image_of_point(points_world[i], camera, params,
                                                                            width, height, solver)
    pixels[i] = pixel
    mirror_world[i] = world
    valid[i] = wp.uint8(ok)
    status[i] = code
    if jacobians != 0:
        nan = wp.float64(wp.nan)
        jp = wp.mat33d(nan, nan, nan, nan, nan, nan, nan, nan, nan)
        jc = jp
        jm = jp
        if ok != 0:
            jp, jc, jm = mirror_jacobians(best, cop_r, p_r, params, cos_a, sin_a)
        d_m_d_points[i] = jp
        d_m_d_cop[i] = jc
        d_m_d_mirror[i] = jm


@wp.kernel(enable_backward=False)
def remap_tile_kernel(
    view: ViewParameters,
    scene: SceneParameters,
    range_image: wp.array2d(dtype=wp.float64),
    first_pixel: int,
    camera: CatadioptricParameters,
    params: ProjectionParameters,
    width: wp.float64,
    height: wp.float64,
    solver: int,
    # outputs
    map_x: wp.array(dtype=wp.float32),
    map_y: wp.array(dtype=wp.float32),
    valid: wp.array(dtype=wp.uint8),
    status: wp.array(dtype=wp.int32),
):
    """Remap maps of the target pixels first_pixel + i (row-major over the view: row k // view.width, column
    k % view.width) into map_x[i] etc.: the view's ray from view.center meets the scene at t (range_image: (H, W)
    of the whole view for SCENE_RANGE, else unused), the world point there goes through the camera (width,
    height: the camera's image). map_x, map_y: float32 source pixels (cv2.remap convention), NaN where not valid;
    status as for dense_project_kernel (INVALID_POINT where the ray misses the scene)."""
    i = wp.tid()
    k = first_pixel + i
    row = k // view.width
    column = k - row * view.width
    d = view_direction(view, wp.float64(column), wp.float64(row))
    t = scene_distance(scene, range_image, view.center, d, row, column)
    p = view.center + t * d
    if not wp.isfinite(t):
        nan = wp.float64(wp.nan)
        p = wp.vec3d(nan, nan, nan)
    pixel, world, ok, code, best, cop_r, p_r, cos_a, sin_a = image_of_point(p, camera, params, width, height,
                                                                            solver)
    map_x[i] = wp.float32(pixel[0])
    map_y[i] = wp.float32(pixel[1])
    valid[i] = wp.uint8(ok)
    status[i] = code


@wp.kernel(enable_backward=False)
def nan_invalid_jacobians_kernel(
    valid: wp.array(dtype=wp.uint8),
    # outputs
    d_pixels_d_points: wp.array(dtype=mat23d),
    d_pixels_d_params: wp.array2d(dtype=wp.vec2d),
):
    """NaN in every Jacobian entry of the rows that are not valid (as CatadioptricProjection.with_jacobians)."""
    i = wp.tid()
    if valid[i] != wp.uint8(0):
        return
    nan = wp.float64(wp.nan)
    d_pixels_d_points[i] = mat23d(nan, nan, nan, nan, nan, nan)
    for c in range(N_PARAMS):
        d_pixels_d_params[i, c] = wp.vec2d(nan, nan)
