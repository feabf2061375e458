"""Plane-sweep stereo through mirrors: per reference pixel, depth and mirror, the scene point's exact reflection,
its pixel and a bilinear sample (the cost over a window of these samples: kernels/stereo_cost.py).

Host wrapper: quadproj/engine/stereo.py. The projection is CatadioptricCamera.project's fused one
(kernels/dense_project.py: image_of_point): the certified fast path where the mirror's parameters enable it, else
the full solve, the shortest path; the pinhole with OpenCV distortion, pixel centres at integers.
"""
import warp as wp

# the whole solve is inlined here (through image_of_point), as in kernels/forward.py and dense_project.py
wp.set_module_options({"max_unroll": 4})

from .camera import CatadioptricParameters  # noqa: E402
from .dense_project import image_of_point  # noqa: E402
from .parameters import ProjectionParameters  # noqa: E402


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
    x_world = center + depths[d] * ray
    pixel, _world, inside, _code, _best, _cop_r, _p_r, _cos_a, _sin_a = image_of_point(
        x_world, cameras[m], mirrors[m], wp.float64(images.shape[2]), wp.float64(images.shape[1]), solver)
    if inside == 0:
        return
    index = image_of_mirror[m]
    samples[p, d, m] = bilinear(images, index, pixel[0], pixel[1])
