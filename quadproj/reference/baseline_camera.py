"""The numpy baseline of a whole CatadioptricCamera: project_numpy (world -> pixel, with pixel Jacobians by the
chain rule of kernels/camera.py in numpy); the benchmarks' and tests' reference for CatadioptricCamera.project."""
import numpy as np

from ..core.errors import as_points
from .baseline import forward_project_numpy


def project_numpy(camera, points_world, *, jacobians=False):
    """CatadioptricCamera.project computed by the numpy baseline (float64, CPU): the same CatadioptricProjection.
    Also an ``engine`` of quadproj.maps.remap_maps."""
    points_world = as_points(points_world, "points_world")
    result = forward_project_numpy(camera.to_mirror(points_world), camera.center_in_mirror_frame(), camera.mirror,
                                   jacobians=jacobians)
    projection = camera.image_of(result)
    if not jacobians:
        return projection
    return projection.with_jacobians(*pixel_jacobians_numpy(camera, points_world, result, projection.mirror_points))


def _skew(v):
    """(N, 3) -> (N, 3, 3) cross-product matrices [v]x."""
    zero = np.zeros(len(v))
    return np.stack([np.stack([zero, -v[:, 2], v[:, 1]], 1), np.stack([v[:, 2], zero, -v[:, 0]], 1),
                     np.stack([-v[:, 1], v[:, 0], zero], 1)], axis=1)


def pixel_jacobians_numpy(cat, points_world, result, mirror_world):
    """d pixels / d points (N, 2, 3) and / d parameters (N, 2, 24): the chain rule of kernels/camera.py in numpy."""
    cam = cat.camera
    R, t, Rm, tm = cam.R, cam.t, cat.mirror_R, cat.mirror_t
    n = len(points_world)
    x_cam = mirror_world @ R.T + t
    z = x_cam[:, 2]
    xy = x_cam[:, :2] / z[:, None]
    d_pi = np.zeros((n, 2, 3))  # d xy / d x_cam
    d_pi[:, 0, 0] = d_pi[:, 1, 1] = 1 / z
    d_pi[:, 0, 2], d_pi[:, 1, 2] = -xy[:, 0] / z, -xy[:, 1] / z
    k_lin = cam.K[:2, :2]
    j_proj = k_lin @ cam.distort_jacobian(xy) @ d_pi  # d pixel / d x_cam, (n, 2, 3)
    jp = Rm @ result.d_m_d_points @ Rm.T  # d M_world / d P_world
    jc = Rm @ result.d_m_d_cop @ Rm.T     # d M_world / d COP_world
    params = np.zeros((n, 2, 24))
    d_points = j_proj @ R @ jp
    # camera rotation and translation: directly, and through the COP = -R^T t
    d_xcam_rot = -_skew(mirror_world @ R.T) + R @ jc @ (-R.T @ _skew(t[None])[0])
    d_xcam_t = np.eye(3) + R @ jc @ (-R.T)
    params[:, :, 0:3] = j_proj @ d_xcam_rot
    params[:, :, 3:6] = j_proj @ d_xcam_t
    # intrinsics and distortion
    d = cam.distort(xy)
    params[:, 0, 6], params[:, 1, 7] = d[:, 0], d[:, 1]
    params[:, 0, 8], params[:, 1, 9] = 1.0, 1.0
    x, y = xy[:, 0], xy[:, 1]
    r2 = x * x + y * y
    d_dist = np.stack([np.stack([x * r2, y * r2], 1), np.stack([x * r2 ** 2, y * r2 ** 2], 1),
                       np.stack([2 * x * y, r2 + 2 * y * y], 1), np.stack([r2 + 2 * x * x, 2 * x * y], 1),
                       np.stack([x * r2 ** 3, y * r2 ** 3], 1)], axis=2)  # (n, 2, 5)
    params[:, :, 10:15] = k_lin @ d_dist
    # mirror pose and shape
    m_mirror = result.mirror_points
    d_pm_rot = Rm.T @ _skew(points_world - tm)
    d_cm_rot = Rm.T @ _skew((cam.center - tm)[None])
    d_mw_rot = -_skew(m_mirror @ Rm.T) + Rm @ (result.d_m_d_points @ d_pm_rot + result.d_m_d_cop @ d_cm_rot)
    d_mw_t = np.eye(3) - Rm @ (result.d_m_d_points + result.d_m_d_cop) @ Rm.T
    params[:, :, 15:18] = j_proj @ R @ d_mw_rot
    params[:, :, 18:21] = j_proj @ R @ d_mw_t
    params[:, :, 21:24] = j_proj @ R @ Rm @ result.d_m_d_mirror
    return d_points, params
