"""Plane-sweep stereo through mirrors: per reference pixel, depth and mirror, the scene point's exact reflection,
its pixel and a bilinear sample (the cost over a window of these samples: kernels/stereo_cost.py).

Host wrapper: quadproj/engine/stereo.py. The reflection is that of forward_project: the certified fast path
(kernels/fast_path.py) where the mirror's parameters enable it, else the full solve (kernels/forward.py); the
pinhole is kernels/camera.py's model (OpenCV distortion, pixel centres at integers).
"""
import warp as wp

from .camera import CatadioptricParameters, distort
from .fast_path import CERTIFIED_REFLECTION, NOT_CERTIFIED, certified_reflection
from .forward import reflections_of_point, unrotate_z
from .parameters import ProjectionParameters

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
