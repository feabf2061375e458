"""Plane-sweep stereo through mirrors: per reference pixel, depth and mirror, the scene point's exact reflection,
its pixel and a bilinear sample; then the photo-consistency cost over a window.

Host wrapper: quadproj/engine/stereo.py. The reflection is that of forward_project: the certified fast path
(kernels/fast_path.py) where the mirror's parameters enable it, else the full solve (kernels/forward.py); the
pinhole is kernels/camera.py's model (OpenCV distortion, pixel centres at integers).
"""
import warp as wp

from .camera import CatadioptricParameters, distort
from .fast_path import CERTIFIED_REFLECTION, NOT_CERTIFIED, certified_reflection
from .forward import reflections_of_point, unrotate_z
from .parameters import ProjectionParameters

COST_ZNCC = wp.constant(0)
COST_VARIANCE = wp.constant(1)


@wp.func
def best_reflection(p: wp.vec3d, mirror: ProjectionParameters, solver: int):
    """(M, 1): the shortest-path valid reflection of ``p`` (mirror frame, caller's units) on ``mirror``, same
    frame; (p, 0) where there is none."""
    shift = wp.vec3d(wp.float64(0.0), wp.float64(0.0), mirror.z_shift)
    if mirror.fast_path != 0:
        fast_m, outcome = certified_reflection(mirror.cop, (p - shift) * mirror.inv_scale, mirror.A, mirror.B,
                                               mirror.C, mirror.z_min, mirror.z_max, mirror.fast_args)
        if outcome == CERTIFIED_REFLECTION:
            return fast_m / mirror.inv_scale + shift, int(1)
        if outcome != NOT_CERTIFIED:  # certified to have no reflection on the clipped mirror
            return p, int(0)
    sols, count, code, cos_a, sin_a, cop_r, p_r = reflections_of_point(
        p, mirror.cop, mirror.A, mirror.B, mirror.C, mirror.z_min, mirror.z_max, mirror.inv_scale, mirror.is_cone,
        mirror.apex_z, mirror.axial_tol, mirror.plane_tol, mirror.z_shift, solver)
    if count == 0:
        return p, int(0)
    best = wp.vec3d(sols[0, 0], sols[0, 1], sols[0, 2])
    return unrotate_z(best, cos_a, sin_a) / mirror.inv_scale + shift, int(1)


@wp.func
def pixel_of_world_point(x: wp.vec3d, cam: CatadioptricParameters, width: int, height: int):
    """(pixel (u, v), 1) of the world point ``x`` in the pinhole (distortion included), (_, 0) where it is behind
    the camera or outside -0.5 <= u < width - 0.5, -0.5 <= v < height - 0.5."""
    c = cam.R * x + cam.t
    if not (c[2] > wp.float64(0.0)):
        return wp.vec2d(), int(0)
    xd, _jac = distort(c[0] / c[2], c[1] / c[2], cam.dist)
    u = cam.K[0, 0] * xd[0] + cam.K[0, 1] * xd[1] + cam.K[0, 2]
    v = cam.K[1, 1] * xd[1] + cam.K[1, 2]
    half = wp.float64(0.5)
    if u >= -half and u < wp.float64(width) - half and v >= -half and v < wp.float64(height) - half:
        return wp.vec2d(u, v), int(1)
    return wp.vec2d(u, v), int(0)


@wp.func
def bilinear(image: wp.array3d(dtype=wp.float32), index: int, u: wp.float64, v: wp.float64):
    """image[index] (rows v, columns u, pixel centres at integers) at (u, v), edges clamped."""
    width, height = image.shape[2], image.shape[1]
    uf = wp.float32(u)
    vf = wp.float32(v)
    u0 = wp.clamp(int(wp.floor(uf)), 0, width - 1)
    v0 = wp.clamp(int(wp.floor(vf)), 0, height - 1)
    u1 = wp.min(u0 + 1, width - 1)
    v1 = wp.min(v0 + 1, height - 1)
    a = wp.clamp(uf - wp.float32(u0), wp.float32(0.0), wp.float32(1.0))
    b = wp.clamp(vf - wp.float32(v0), wp.float32(0.0), wp.float32(1.0))
    top = image[index, v0, u0] * (wp.float32(1.0) - a) + image[index, v0, u1] * a
    bottom = image[index, v1, u0] * (wp.float32(1.0) - a) + image[index, v1, u1] * a
    return top * (wp.float32(1.0) - b) + bottom * b


@wp.kernel(enable_backward=False)
def sweep_samples_kernel(
    center: wp.vec3d,
    rays: wp.array(dtype=wp.vec3d),
    depths: wp.array(dtype=wp.float64),
    mirrors: wp.array(dtype=ProjectionParameters),
    cameras: wp.array(dtype=CatadioptricParameters),
    image_of_mirror: wp.array(dtype=wp.int32),
    images: wp.array3d(dtype=wp.float32),
    solver: int,
    # outputs
    samples: wp.array3d(dtype=wp.float32),
):
    """samples[p, d, m]: the grey value mirror m shows of the scene point center + depths[d] * rays[p] (world;
    ``rays`` already scaled so that the depth is the view's: z for a perspective view, distance for a panorama),
    NaN where mirror m shows no reflection of it inside its image. ``cameras[m]``: its pinhole and pose (the
    mirror frame: x_world = mirror_R x_mirror + mirror_t); ``mirrors[m]``: its ProjectionParameters (COP in the
    mirror frame); ``images[image_of_mirror[m]]``: the grey image (H, W) that shows it."""
    p, d, m = wp.tid()
    samples[p, d, m] = wp.float32(wp.nan)
    ray = rays[p]
    if not (wp.isfinite(ray[0]) and wp.isfinite(ray[1]) and wp.isfinite(ray[2])):
        return
    cam = cameras[m]
    x_world = center + depths[d] * ray
    x_mirror = wp.transpose(cam.mirror_R) * (x_world - cam.mirror_t)
    mirror_point, found = best_reflection(x_mirror, mirrors[m], solver)
    if found == 0:
        return
    index = image_of_mirror[m]
    pixel, inside = pixel_of_world_point(cam.mirror_R * mirror_point + cam.mirror_t, cam, images.shape[2],
                                         images.shape[1])
    if inside == 0:
        return
    samples[p, d, m] = bilinear(images, index, pixel[0], pixel[1])


@wp.func
def zncc_of_pair(samples: wp.array3d(dtype=wp.float32), row: int, col: int, width: int, height: int, d: int,
                 half: int, i: int, j: int):
    """(ZNCC, window pixels used) of mirrors i and j over the window about (row, col) at depth d: only pixels
    that both see count; (0, 0) for a flat window."""
    n = float(0.0)
    si = float(0.0)
    sj = float(0.0)
    sii = float(0.0)
    sjj = float(0.0)
    sij = float(0.0)
    for dr in range(-half, half + 1):
        for dc in range(-half, half + 1):
            r = row + dr
            c = col + dc
            if r >= 0 and r < height and c >= 0 and c < width:
                a = samples[r * width + c, d, i]
                b = samples[r * width + c, d, j]
                if wp.isfinite(a) and wp.isfinite(b):
                    n += 1.0
                    si += a
                    sj += b
                    sii += a * a
                    sjj += b * b
                    sij += a * b
    if n < 2.0:
        return float(0.0), int(0)
    vi = sii - si * si / n
    vj = sjj - sj * sj / n
    if vi <= 1e-12 * n or vj <= 1e-12 * n:
        return float(0.0), int(0)
    return (sij - si * sj / n) / wp.sqrt(vi * vj), int(n)


@wp.kernel(enable_backward=False)
def sweep_cost_kernel(
    samples: wp.array3d(dtype=wp.float32),
    width: int,
    height: int,
    half: int,
    cost_kind: int,
    min_window: int,
    # outputs
    cost: wp.array2d(dtype=wp.float32),
    seen_by: wp.array2d(dtype=wp.int32),
):
    """cost[p, d] over the (2 half + 1)^2 window about reference pixel p (row-major, ``width`` x ``height``) at
    depth d: COST_ZNCC: 1 - the mean ZNCC over the pairs of mirrors that both see at least ``min_window`` window
    pixels (0 best, 2 worst); COST_VARIANCE: the mean over the window of the variance across the mirrors that
    see a pixel (two at least). NaN where no pair qualifies. seen_by[p, d]: the mirrors that see pixel p there."""
    p, d = wp.tid()
    mirrors = samples.shape[2]
    row = p // width
    col = p - row * width
    count = int(0)
    for m in range(mirrors):
        if wp.isfinite(samples[p, d, m]):
            count += 1
    seen_by[p, d] = count
    cost[p, d] = wp.float32(wp.nan)
    if cost_kind == COST_ZNCC:
        total = float(0.0)
        pairs = int(0)
        for i in range(mirrors):
            for j in range(i + 1, mirrors):
                score, used = zncc_of_pair(samples, row, col, width, height, d, half, i, j)
                if used >= min_window:
                    total += score
                    pairs += 1
        if pairs > 0:
            cost[p, d] = wp.float32(1.0 - total / float(pairs))
        return
    spread = float(0.0)
    used_pixels = int(0)
    for dr in range(-half, half + 1):
        for dc in range(-half, half + 1):
            r = row + dr
            c = col + dc
            if r >= 0 and r < height and c >= 0 and c < width:
                n = float(0.0)
                s = float(0.0)
                ss = float(0.0)
                for m2 in range(mirrors):
                    a = samples[r * width + c, d, m2]
                    if wp.isfinite(a):
                        n += 1.0
                        s += a
                        ss += a * a
                if n >= 2.0:
                    spread += wp.max(ss / n - (s / n) * (s / n), 0.0)
                    used_pixels += 1
    if used_pixels >= min_window:
        cost[p, d] = wp.float32(spread / float(used_pixels))
