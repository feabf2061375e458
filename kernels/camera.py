"""Pinhole projection (OpenCV model) of reflection points and the chain rule to pixel Jacobians (float64).

Host wrapper: quadproj/engine/camera.py (CatadioptricCamera.project with jacobians=True, backproject).
"""
import warp as wp

mat23d = wp.types.matrix(shape=(2, 3), dtype=wp.float64)
vec5d = wp.types.vector(length=5, dtype=wp.float64)
N_PARAMS = wp.constant(24)


@wp.struct
class CatadioptricParameters:
    """A CatadioptricCamera by name: the pinhole (OpenCV conventions: x_cam = R x_world + t, pixels = K
    distort(x / z)), the mirror's pose (x_world = mirror_R x_mirror + mirror_t) and its shape (mirror frame,
    x^2 + y^2 + A z^2 + B z - C = 0, z_min <= z <= z_max; caller's units, not normalised)."""

    K: wp.mat33d
    K_inv: wp.mat33d
    dist: vec5d            # k1, k2, p1, p2, k3
    R: wp.mat33d
    t: wp.vec3d
    mirror_R: wp.mat33d
    mirror_t: wp.vec3d
    A: wp.float64
    B: wp.float64
    C: wp.float64
    z_min: wp.float64
    z_max: wp.float64


@wp.func
def skew(v: wp.vec3d):
    """[v]x, the matrix of v x ."""
    zero = wp.float64(0.0)
    return wp.mat33d(zero, -v[2], v[1], v[2], zero, -v[0], -v[1], v[0], zero)


@wp.func
def distort(x: wp.float64, y: wp.float64, dist: vec5d):
    """OpenCV's (k1, k2, p1, p2, k3) model on a normalised point; returns the distorted point and d/d(x, y)."""
    two = wp.float64(2.0)
    r2 = x * x + y * y
    radial = wp.float64(1.0) + r2 * (dist[0] + r2 * (dist[1] + r2 * dist[4]))
    slope = dist[0] + r2 * (two * dist[1] + wp.float64(3.0) * dist[4] * r2)
    xd = x * radial + two * dist[2] * x * y + dist[3] * (r2 + two * x * x)
    yd = y * radial + dist[2] * (r2 + two * y * y) + two * dist[3] * x * y
    cross = two * x * y * slope + two * dist[2] * x + two * dist[3] * y
    jac = wp.mat22d(radial + two * x * x * slope + two * dist[2] * y + wp.float64(6.0) * dist[3] * x, cross,
                    cross, radial + two * y * y * slope + wp.float64(6.0) * dist[2] * y + two * dist[3] * x)
    return wp.vec2d(xd, yd), jac


@wp.kernel(enable_backward=False)
def pixel_jacobians_kernel(
    mirror_world: wp.array(dtype=wp.vec3d),
    points_world: wp.array(dtype=wp.vec3d),
    d_m_d_points: wp.array(dtype=wp.mat33d),
    d_m_d_cop: wp.array(dtype=wp.mat33d),
    d_m_d_mirror: wp.array(dtype=wp.mat33d),
    camera: CatadioptricParameters,
    # outputs
    d_pixels_d_points: wp.array(dtype=mat23d),
    d_pixels_d_params: wp.array2d(dtype=wp.vec2d),
):
    """Chain rule from dM/d(P, COP, A, B, C) (mirror frame, from the forward kernel) to d pixel / d(points,
    24 parameters: camera rotation (left perturbation), t, fx, fy, cx, cy, k1, k2, p1, p2, k3, mirror rotation (left
    perturbation), mirror t, A, B, C). Rows with a NaN mirror point get NaN."""
    i = wp.tid()
    K, dist, R, t = camera.K, camera.dist, camera.R, camera.t
    mirror_R, mirror_t = camera.mirror_R, camera.mirror_t
    mw = mirror_world[i]
    zero = wp.float64(0.0)
    one = wp.float64(1.0)
    eye = wp.identity(n=3, dtype=wp.float64)
    x_cam = R * mw + t
    inv_z = one / x_cam[2]
    x = x_cam[0] * inv_z
    y = x_cam[1] * inv_z
    d_pi = mat23d(inv_z, zero, -x * inv_z, zero, inv_z, -y * inv_z)
    dd, d_jac = distort(x, y, dist)
    k_lin = wp.mat22d(K[0, 0], K[0, 1], zero, K[1, 1])
    j_proj = k_lin * d_jac * d_pi
    jp_m = d_m_d_points[i]
    jc_m = d_m_d_cop[i]
    rm_t = wp.transpose(mirror_R)
    jc = mirror_R * jc_m * rm_t
    d_pixels_d_points[i] = j_proj * R * mirror_R * jp_m * rm_t
    j_rot = j_proj * (-skew(R * mw) - R * jc * wp.transpose(R) * skew(t))
    j_t = j_proj * (eye - R * jc * wp.transpose(R))
    center = -(wp.transpose(R) * t)
    pw = points_world[i]
    d_mw_rot = -skew(mw - mirror_t) + mirror_R * (jp_m * rm_t * skew(pw - mirror_t) + jc_m * rm_t * skew(center - mirror_t))
    j_mrot = j_proj * R * d_mw_rot
    j_mt = j_proj * R * (eye - mirror_R * (jp_m + jc_m) * rm_t)
    j_abc = j_proj * R * mirror_R * d_m_d_mirror[i]
    for c in range(3):
        d_pixels_d_params[i, c] = wp.vec2d(j_rot[0, c], j_rot[1, c])
        d_pixels_d_params[i, 3 + c] = wp.vec2d(j_t[0, c], j_t[1, c])
        d_pixels_d_params[i, 15 + c] = wp.vec2d(j_mrot[0, c], j_mrot[1, c])
        d_pixels_d_params[i, 18 + c] = wp.vec2d(j_mt[0, c], j_mt[1, c])
        d_pixels_d_params[i, 21 + c] = wp.vec2d(j_abc[0, c], j_abc[1, c])
    d_pixels_d_params[i, 6] = wp.vec2d(dd[0], zero)
    d_pixels_d_params[i, 7] = wp.vec2d(zero, dd[1])
    d_pixels_d_params[i, 8] = wp.vec2d(one, zero)
    d_pixels_d_params[i, 9] = wp.vec2d(zero, one)
    two = wp.float64(2.0)
    r2 = x * x + y * y
    d_k1 = wp.vec2d(x * r2, y * r2)
    d_k2 = wp.vec2d(x * r2 * r2, y * r2 * r2)
    d_p1 = wp.vec2d(two * x * y, r2 + two * y * y)
    d_p2 = wp.vec2d(r2 + two * x * x, two * x * y)
    d_k3 = wp.vec2d(x * r2 * r2 * r2, y * r2 * r2 * r2)
    d_pixels_d_params[i, 10] = k_lin * d_k1
    d_pixels_d_params[i, 11] = k_lin * d_k2
    d_pixels_d_params[i, 12] = k_lin * d_p1
    d_pixels_d_params[i, 13] = k_lin * d_p2
    d_pixels_d_params[i, 14] = k_lin * d_k3


@wp.func
def undistort(xd: wp.vec2d, dist: vec5d):
    """Inverse of distort by Newton's method (20 steps at most); NaN where it does not converge to 1e-12."""
    xy = xd
    for it in range(20):
        value, jac = distort(xy[0], xy[1], dist)
        step = wp.inverse(jac) * (value - xd)
        xy = xy - step
        if wp.length(step) <= wp.float64(1e-15):
            break
    value2, jac2 = distort(xy[0], xy[1], dist)
    if not (wp.length(value2 - xd) <= wp.float64(1e-12) * (wp.float64(1.0) + wp.length(xd))):
        nan = wp.float64(wp.nan)
        xy = wp.vec2d(nan, nan)
    return xy


@wp.func
def first_hit_parameter(o: wp.vec3d, d: wp.vec3d, A: wp.float64, B: wp.float64, C: wp.float64,
                        z_min: wp.float64, z_max: wp.float64):
    """Smallest t > 0 with o + t d on the clipped mirror x^2 + y^2 + A z^2 + B z - C = 0; -1 when none."""
    qa = d[0] * d[0] + d[1] * d[1] + A * d[2] * d[2]
    qb = wp.float64(2.0) * (o[0] * d[0] + o[1] * d[1] + A * o[2] * d[2]) + B * d[2]
    qc = o[0] * o[0] + o[1] * o[1] + A * o[2] * o[2] + B * o[2] - C
    t_lo = wp.float64(-1.0)
    t_hi = wp.float64(-1.0)
    if wp.abs(qa) <= wp.float64(1e-14) * wp.dot(d, d):
        if qb != wp.float64(0.0):
            t_lo = -qc / qb
    else:
        disc = qb * qb - wp.float64(4.0) * qa * qc
        if disc >= wp.float64(0.0):
            root = wp.sqrt(disc)
            q = wp.float64(-0.5) * (qb + wp.sign(qb) * root)
            if qb == wp.float64(0.0):
                q = wp.float64(-0.5) * root
            t1 = q / qa
            t2 = qc / q
            t_lo = wp.min(t1, t2)
            t_hi = wp.max(t1, t2)
    for k in range(2):
        t = t_lo
        if k == 1:
            t = t_hi
        if t > wp.float64(1e-12):
            z = o[2] + t * d[2]
            if z >= z_min and z <= z_max:
                return t
    return wp.float64(-1.0)


@wp.func
def reflected_ray(px: wp.vec2d, camera: CatadioptricParameters):
    """Pixel (u, v) -> camera ray (undistorted) -> first hit M on the clipped mirror -> reflected unit ray: returns
    (M world, unit direction world, True), or (NaN, NaN, False) where undistortion fails or the ray misses."""
    nan = wp.float64(wp.nan)
    none = wp.vec3d(nan, nan, nan)
    xd = camera.K_inv * wp.vec3d(px[0], px[1], wp.float64(1.0))
    xy = undistort(wp.vec2d(xd[0], xd[1]), camera.dist)
    if not (wp.isfinite(xy[0]) and wp.isfinite(xy[1])):
        return none, none, False
    R, mirror_R = camera.R, camera.mirror_R
    ray_world = wp.normalize(wp.transpose(R) * wp.vec3d(xy[0], xy[1], wp.float64(1.0)))
    center = -(wp.transpose(R) * camera.t)
    o = wp.transpose(mirror_R) * (center - camera.mirror_t)
    d = wp.transpose(mirror_R) * ray_world
    A, B = camera.A, camera.B
    hit = first_hit_parameter(o, d, A, B, camera.C, camera.z_min, camera.z_max)
    if hit <= wp.float64(0.0):
        return none, none, False
    m = o + hit * d
    n = wp.normalize(wp.vec3d(m[0], m[1], A * m[2] + B / wp.float64(2.0)))
    r = d - wp.float64(2.0) * wp.dot(d, n) * n
    return mirror_R * m + camera.mirror_t, mirror_R * r, True


@wp.kernel(enable_backward=False)
def backproject_kernel(
    pixels: wp.array(dtype=wp.vec2d),
    camera: CatadioptricParameters,
    # outputs
    origins: wp.array(dtype=wp.vec3d),
    directions: wp.array(dtype=wp.vec3d),
    valid: wp.array(dtype=wp.uint8),
):
    """Pixel -> camera ray (undistorted) -> first hit M on the clipped mirror -> reflected unit ray (world)."""
    i = wp.tid()
    origin, direction, ok = reflected_ray(pixels[i], camera)
    origins[i] = origin
    directions[i] = direction
    valid[i] = wp.uint8(0)
    if ok:
        valid[i] = wp.uint8(1)
