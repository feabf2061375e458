"""Host side of the camera kernels (kernels/camera.py): pixel Jacobians by the chain rule, and backprojection."""
import numpy as np

from ..core.device import resolve_device, warp
from .chunks import run_in_chunks

PARAMETER_COUNT = 24
"""Columns of d pixels / d parameters (quadproj.camera.catadioptric.PARAMETER_NAMES names them)."""


def catadioptric_parameters(camera):
    """The kernels' CatadioptricParameters of a CatadioptricCamera, filled by name."""
    wp = warp()
    from ..kernels.camera import CatadioptricParameters, vec5d

    pinhole, mirror = camera.camera, camera.mirror
    params = CatadioptricParameters()
    params.K, params.K_inv = wp.mat33d(*pinhole.K.ravel()), wp.mat33d(*np.linalg.inv(pinhole.K).ravel())
    params.dist = vec5d(*pinhole.dist)
    params.R, params.t = wp.mat33d(*pinhole.R.ravel()), wp.vec3d(*pinhole.t)
    params.mirror_R, params.mirror_t = wp.mat33d(*camera.mirror_R.ravel()), wp.vec3d(*camera.mirror_t)
    params.A, params.B, params.C = mirror.A, mirror.B, mirror.C
    params.z_min, params.z_max = mirror.z_min, mirror.z_max
    return params


def pixel_jacobians(camera, points_world, result, mirror_world, threads=None):
    """d pixels / d points_world (N, 2, 3) and d pixels / d parameters (N, 2, 24) by the chain rule from the
    forward kernel's dM/d(P, COP, A, B, C) in ``result`` (a ForwardProjection with Jacobians, mirror frame); on
    the CPU threads (the few flops per point do not pay a GPU round trip)."""
    wp = warp()
    from ..kernels.camera import mat23d, pixel_jacobians_kernel

    n = len(points_world)
    inputs = [(mirror_world, wp.vec3d), (points_world, wp.vec3d), (result.d_m_d_points, wp.mat33d),
              (result.d_m_d_cop, wp.mat33d), (result.d_m_d_mirror, wp.mat33d)]
    params = catadioptric_parameters(camera)
    d_points = np.empty((n, 2, 3))
    d_params = np.empty((n, PARAMETER_COUNT, 2))

    def run(start, stop, dev):
        arrays = [wp.array(np.ascontiguousarray(a[start:stop]), dtype=dtype, device=dev) for a, dtype in inputs]
        out_points = wp.empty(stop - start, dtype=mat23d, device=dev)
        out_params = wp.empty((stop - start, PARAMETER_COUNT), dtype=wp.vec2d, device=dev)
        wp.launch(pixel_jacobians_kernel, dim=stop - start, inputs=arrays + [params],
                  outputs=[out_points, out_params], device=dev)
        d_points[start:stop] = out_points.numpy().reshape(-1, 2, 3)
        d_params[start:stop] = out_params.numpy().reshape(-1, PARAMETER_COUNT, 2)

    if n:
        run_in_chunks(run, n, "cpu", threads)
    return d_points, np.transpose(d_params, (0, 2, 1))


def backproject(camera, pixels, device=None):
    """(origins (N, 3), directions (N, 3), valid (N,)) for checked pixels (N, 2) float64: the camera ray's first hit
    on the clipped mirror and the reflected unit direction, world frame; NaN where the ray misses the mirror."""
    wp = warp()
    from ..kernels.camera import backproject_kernel

    device = resolve_device(device)
    n = len(pixels)
    origins = wp.empty(n, dtype=wp.vec3d, device=device)
    directions = wp.empty(n, dtype=wp.vec3d, device=device)
    valid = wp.empty(n, dtype=wp.uint8, device=device)
    if n:
        wp.launch(backproject_kernel, dim=n,
                  inputs=[wp.array(np.ascontiguousarray(pixels), dtype=wp.vec2d, device=device),
                          catadioptric_parameters(camera)],
                  outputs=[origins, directions, valid], device=device)
    return origins.numpy().reshape(n, 3), directions.numpy().reshape(n, 3), valid.numpy().astype(bool).reshape(n)
