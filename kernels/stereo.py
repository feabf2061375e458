"""Plane-sweep stereo through mirrors: per reference pixel, depth and mirror, the scene point's exact reflection,
its pixel and a bilinear sample (the cost over a window of these samples: kernels/stereo_cost.py).

Host wrapper: quadproj/engine/stereo.py. Two launches, the answer of CatadioptricCamera.project's fused
projection (kernels/dense_project.py: image_of_point) for every sample:
1. sweep_samples_kernel, one thread per (pixel, mirror) walking the depths of a tile along the pixel's ray, for
   mirrors with the certified fast path: where the last depth's reflection was certified, Newton starts from it
   (extrapolated from the last two) and the fast path's certificate decides (kernels/stereo_warm.py); else, and
   wherever that refuses, the fast path from its usual start (certified_reflection). Samples that neither
   decides are marked PENDING (+inf).
2. full_solve_samples_kernel, one thread per sample, runs image_of_point on the PENDING ones (every sample of a
   mirror without the fast path): the full solve stays out of the first kernel's loop.
Then the pinhole with OpenCV distortion, pixel centres at integers, and a bilinear sample of the grey image.
"""
import warp as wp

# the whole solve is inlined here (through image_of_point), as in kernels/forward.py and dense_project.py
wp.set_module_options({"max_unroll": 4})

from .camera import CatadioptricParameters  # noqa: E402
from .dense_project import image_of_point, in_image, pixel_of_world_point  # noqa: E402
from .fast_path import CERTIFIED_REFLECTION, NOT_CERTIFIED, certified_reflection  # noqa: E402
from .parameters import ProjectionParameters  # noqa: E402
from .stereo_warm import warm_reflection  # noqa: E402



@wp.struct
class SweepInputs:
    """What both sample kernels read. The scene point of (p, d) is center + depths[d] * rays[p] (world; ``rays``
    already scaled so that the depth is the view's: z for a perspective view, distance for a panorama).
    ``cameras[m]``: mirror m's pinhole and pose (the mirror frame: x_world = mirror_R x_mirror + mirror_t);
    ``mirrors[m]``: its ProjectionParameters (COP in the mirror frame); ``images[image_of_mirror[m]]``: the grey
    image (H, W) that shows it."""

    center: wp.vec3d
    rays: wp.array(dtype=wp.vec3d)
    depths: wp.array(dtype=wp.float64)
    mirrors: wp.array(dtype=ProjectionParameters)
    cameras: wp.array(dtype=CatadioptricParameters)
    image_of_mirror: wp.array(dtype=wp.int32)
    images: wp.array3d(dtype=wp.float32)


@wp.func
def pending():
    """PENDING, +inf: a sample sweep_samples_kernel leaves to the full solve (real samples are finite or NaN)."""
    return wp.float32(wp.inf)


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
def pixel_of_solve_point(m: wp.vec3d, camera: CatadioptricParameters, params: ProjectionParameters,
                         width: wp.float64, height: wp.float64):
    """(pixel, inside: 1 in front of the camera and inside the image) of a reflection point M (solve frame)."""
    shift = wp.vec3d(wp.float64(0.0), wp.float64(0.0), params.z_shift)
    mw = camera.mirror_R * (m / params.inv_scale + shift) + camera.mirror_t
    pixel, in_front = pixel_of_world_point(mw, camera)
    inside = int(0)
    if in_front and in_image(pixel, width, height):
        inside = 1
    return pixel, inside


@wp.kernel(enable_backward=False)
def sweep_samples_kernel(
    sweep: SweepInputs,
    # outputs
    samples: wp.array3d(dtype=wp.float32),
):
    """samples[p, d, m] for every depth d: the grey value mirror m shows of the scene point (SweepInputs), NaN
    where mirror m shows no reflection of it inside its image, PENDING where the fast path does not decide
    (full_solve_samples_kernel's). One thread per (p, m), the depths in order, each warm-started from the last
    (module docstring)."""
    p, m = wp.tid()
    center, rays, depths, images = sweep.center, sweep.rays, sweep.depths, sweep.images
    cameras, mirrors, image_of_mirror = sweep.cameras, sweep.mirrors, sweep.image_of_mirror
    ray = rays[p]
    finite = wp.isfinite(ray[0]) and wp.isfinite(ray[1]) and wp.isfinite(ray[2])
    camera = cameras[m]
    params = mirrors[m]
    width = wp.float64(images.shape[2])
    height = wp.float64(images.shape[1])
    index = image_of_mirror[m]
    shift = wp.vec3d(wp.float64(0.0), wp.float64(0.0), params.z_shift)
    # the last two certified reflections (solve frame) and how many of them there are (0, 1, 2)
    last = wp.vec3d()
    before = wp.vec3d()
    known = int(0)
    for d in range(depths.shape[0]):
        samples[p, d, m] = wp.float32(wp.nan)
        if not finite:
            continue
        if params.fast_path == 0:
            samples[p, d, m] = pending()
            continue
        x_mirror = wp.transpose(camera.mirror_R) * (center + depths[d] * ray - camera.mirror_t)
        point = (x_mirror - shift) * params.inv_scale
        reflection = wp.vec3d()
        outcome = int(NOT_CERTIFIED)
        if known > 0:
            start = last
            if known > 1:
                start = wp.float64(2.0) * last - before
            reflection, outcome = warm_reflection(start, params.cop, point, params.A, params.B, params.C,
                                                  params.z_min, params.z_max, params.fast_args[0])
        if outcome == NOT_CERTIFIED:
            reflection, outcome = certified_reflection(params.cop, point, params.A, params.B, params.C,
                                                       params.z_min, params.z_max, params.fast_args)
        if outcome == CERTIFIED_REFLECTION:
            before = last
            last = reflection
            known = wp.min(known + 1, 2)
            pixel, inside = pixel_of_solve_point(reflection, camera, params, width, height)
            if inside != 0:
                samples[p, d, m] = bilinear(images, index, pixel[0], pixel[1])
        else:
            known = 0
            if outcome == NOT_CERTIFIED:
                samples[p, d, m] = pending()


@wp.kernel(enable_backward=False)
def full_solve_samples_kernel(
    sweep: SweepInputs,
    solver: int,
    # in and out
    samples: wp.array3d(dtype=wp.float32),
):
    """The PENDING samples of sweep_samples_kernel by image_of_point (the whole projection: the fast path, then
    the full solve with ``solver``); NaN where mirror m shows no reflection inside its image. Every other sample
    is left as it is."""
    p, d, m = wp.tid()
    if not wp.isinf(samples[p, d, m]):
        return
    samples[p, d, m] = wp.float32(wp.nan)
    images = sweep.images
    pixel, _world, inside, _code, _best, _cop_r, _p_r, _cos_a, _sin_a = image_of_point(
        sweep.center + sweep.depths[d] * sweep.rays[p], sweep.cameras[m], sweep.mirrors[m],
        wp.float64(images.shape[2]), wp.float64(images.shape[1]), solver)
    if inside != 0:
        samples[p, d, m] = bilinear(images, sweep.image_of_mirror[m], pixel[0], pixel[1])
