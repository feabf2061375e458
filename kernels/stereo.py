"""Plane-sweep stereo through mirrors: per reference pixel, depth and mirror, the scene point's exact reflection,
its pixel and a bilinear sample (the cost over a window of these samples: kernels/stereo_cost.py).

Host wrapper: quadproj/engine/stereo.py. One thread per (pixel, mirror) walks the depths of a tile along the
pixel's ray: where the mirror has the fast path and the last depth's reflection was certified, Newton starts
from it (extrapolated from the last two) and the fast path's certificate decides (kernels/stereo_warm.py);
elsewhere, and wherever that refuses, CatadioptricCamera.project's fused projection (kernels/dense_project.py:
image_of_point: the certified fast path from its usual start, else the full solve, the shortest path). Then the
pinhole with OpenCV distortion, pixel centres at integers.
"""
import warp as wp

# the whole solve is inlined here (through image_of_point), as in kernels/forward.py and dense_project.py
wp.set_module_options({"max_unroll": 4})

from .camera import CatadioptricParameters  # noqa: E402
from .dense_project import image_of_point, in_image, pixel_of_world_point  # noqa: E402
from .parameters import ProjectionParameters  # noqa: E402
from .stereo_warm import WARM_BEYOND_RIM, WARM_REFLECTION, warm_reflection  # noqa: E402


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


@wp.func
def warm_pixel(x_mirror: wp.vec3d, start: wp.vec3d, camera: CatadioptricParameters, params: ProjectionParameters,
               width: wp.float64, height: wp.float64):
    """The warm-started fast path for one point (mirror frame, caller's unit), Newton from ``start`` (solve
    frame): (pixel, inside (1: a certified reflection inside the image), M (solve frame), outcome)."""
    shift = wp.vec3d(wp.float64(0.0), wp.float64(0.0), params.z_shift)
    m, outcome = warm_reflection(start, params.cop, (x_mirror - shift) * params.inv_scale, params.A, params.B,
                                 params.C, params.z_min, params.z_max, params.fast_args[0])
    pixel = wp.vec2d(wp.float64(wp.nan), wp.float64(wp.nan))
    inside = int(0)
    if outcome == WARM_REFLECTION:
        mw = camera.mirror_R * (m / params.inv_scale + shift) + camera.mirror_t
        px, in_front = pixel_of_world_point(mw, camera)
        if in_front and in_image(px, width, height):
            pixel = px
            inside = 1
    return pixel, inside, m, outcome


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
    """samples[p, d, m] for every depth d: the grey value mirror m shows of the scene point center + depths[d] *
    rays[p] (world; ``rays`` already scaled so that the depth is the view's: z for a perspective view, distance
    for a panorama), NaN where mirror m shows no reflection of it inside its image. ``cameras[m]``: its pinhole
    and pose (the mirror frame: x_world = mirror_R x_mirror + mirror_t); ``mirrors[m]``: its
    ProjectionParameters (COP in the mirror frame); ``images[image_of_mirror[m]]``: the grey image (H, W) that
    shows it. One thread per (p, m), the depths in order, each warm-started from the last (module docstring)."""
    p, m = wp.tid()
    ray = rays[p]
    finite = wp.isfinite(ray[0]) and wp.isfinite(ray[1]) and wp.isfinite(ray[2])
    camera = cameras[m]
    params = mirrors[m]
    width = wp.float64(images.shape[2])
    height = wp.float64(images.shape[1])
    index = image_of_mirror[m]
    # the last two certified reflections (solve frame) and how many of them there are (0, 1, 2)
    last = wp.vec3d()
    before = wp.vec3d()
    known = int(0)
    for d in range(depths.shape[0]):
        samples[p, d, m] = wp.float32(wp.nan)
        if not finite:
            continue
        x_world = center + depths[d] * ray
        x_mirror = wp.transpose(camera.mirror_R) * (x_world - camera.mirror_t)
        outcome = int(0)
        inside = int(0)
        pixel = wp.vec2d()
        if known > 0 and params.fast_path != 0:
            start = last
            if known > 1:
                start = wp.float64(2.0) * last - before
            pixel, inside, m_warm, outcome = warm_pixel(x_mirror, start, camera, params, width, height)
            if outcome == WARM_REFLECTION:
                before = last
                last = m_warm
                known = wp.min(known + 1, 2)
        if outcome != WARM_REFLECTION and outcome != WARM_BEYOND_RIM:
            px, world, ok, _code, best, _cop_r, _p_r, cos_a, sin_a = image_of_point(
                x_world, camera, params, width, height, solver)
            pixel = px
            inside = ok
            known = 0
            if ok != 0 and params.fast_path != 0:
                # the solve frame's M of the answer (the mirror point, moved and scaled): the next depth's start
                shift = wp.vec3d(wp.float64(0.0), wp.float64(0.0), params.z_shift)
                last = (wp.transpose(camera.mirror_R) * (world - camera.mirror_t) - shift) * params.inv_scale
                known = 1
        if outcome == WARM_BEYOND_RIM:
            known = 0
        if inside != 0:
            samples[p, d, m] = bilinear(images, index, pixel[0], pixel[1])
