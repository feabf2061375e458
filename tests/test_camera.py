"""The pinhole camera (OpenCV conventions) and the whole catadioptric camera: world <-> pixel round trips."""
import numpy as np
import pytest

from quadproj import CatadioptricCamera, PinholeCamera, Status
from quadproj.geometry.rays import first_hit
from quadproj.geometry.pinhole import rodrigues

from .conftest import CONFIGURATIONS

K = np.array([[400.0, 0.0, 399.5], [0.0, 410.0, 299.5], [0.0, 0.0, 1.0]])
DIST = np.array([-0.12, 0.03, 0.001, -0.0008, -0.004])


def look_at(center, target, up=(0.0, 0.0, 1.0)):
    """R, t of an OpenCV camera at ``center`` looking at ``target`` (z forward, y down)."""
    center, target = np.asarray(center, float), np.asarray(target, float)
    z = target - center
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, (0.0, 1.0, 0.0))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return R, -R @ center


def test_pinhole_conventions():
    R, t = look_at((0.0, 0.0, 5.0), (0.0, 0.0, 0.0))
    cam = PinholeCamera(K, 800, 600, R=R, t=t)
    pixels, in_front = cam.project(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 10.0]]))
    np.testing.assert_allclose(pixels[0], [399.5, 299.5])  # the optical axis hits the principal point
    assert in_front.tolist() == [True, False]
    np.testing.assert_allclose(cam.center, [0.0, 0.0, 5.0], atol=1e-12)
    assert cam.in_image(np.array([[-0.5, -0.5], [799.49, 599.49], [799.5, 0.0], [0.0, -0.51]])).tolist() == [
        True, True, False, False]


def test_pinhole_matches_the_opencv_formula():
    rng = np.random.default_rng(0)
    rvec, tvec = rng.normal(size=3) * 0.3, rng.normal(size=3)
    cam = PinholeCamera.from_rodrigues(K, 800, 600, rvec, tvec, dist=DIST)
    pts = rng.normal(size=(50, 3)) + [0, 0, 6]
    cam_pts = pts @ rodrigues(rvec).T + tvec
    x, y = cam_pts[:, 0] / cam_pts[:, 2], cam_pts[:, 1] / cam_pts[:, 2]
    k1, k2, p1, p2, k3 = DIST
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2 ** 2 + k3 * r2 ** 3
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    expected = np.stack([K[0, 0] * xd + K[0, 2], K[1, 1] * yd + K[1, 2]], axis=1)
    np.testing.assert_allclose(cam.project(pts)[0], expected, rtol=0, atol=1e-9)


def test_rodrigues_and_matrix_constructors_agree():
    rvec = np.array([0.1, -0.4, 0.25])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rodrigues(rvec), [0.3, -0.1, 2.0]
    a = PinholeCamera.from_rodrigues(K, 800, 600, rvec, T[:3, 3], dist=DIST)
    b = PinholeCamera.from_matrix(K, 800, 600, T, dist=DIST)
    np.testing.assert_allclose(a.R, b.R, atol=1e-15)
    assert abs(np.linalg.det(a.R) - 1) < 1e-12 and np.allclose(a.R @ a.R.T, np.eye(3))


def test_undistort_inverts_distort():
    cam = PinholeCamera(K, 800, 600, dist=DIST)
    xy = np.random.default_rng(1).uniform(-0.9, 0.9, (1000, 2))
    np.testing.assert_allclose(cam.undistort(cam.distort(xy)), xy, atol=1e-12)
    # analytic Jacobian of the distortion against central differences
    h = 1e-6
    numeric = np.stack([(cam.distort(xy + [h, 0]) - cam.distort(xy - [h, 0])) / (2 * h),
                        (cam.distort(xy + [0, h]) - cam.distort(xy - [0, h])) / (2 * h)], axis=2)
    np.testing.assert_allclose(cam.distort_jacobian(xy), numeric, atol=1e-8)


@pytest.mark.parametrize("kwargs, message", [
    (dict(K=np.eye(2)), r"K must have shape \(3, 3\)"),
    (dict(K=np.diag([-1.0, 1.0, 1.0])), "fx, fy > 0"),
    (dict(width=0), "width and height must be positive integers"),
    (dict(width=10.5), "width and height must be positive integers"),
    (dict(dist=[0.1, 0.2, 0.3]), "dist must be 4 or 5 finite numbers"),
    (dict(R=np.diag([1.0, 1.0, -1.0])), "R must be a rotation"),
    (dict(R=np.ones((3, 3))), "R must be a rotation"),
    (dict(t=[0.0, np.nan, 0.0]), "t must be finite"),
])
def test_pinhole_rejects_bad_parameters(kwargs, message):
    args = dict(K=K, width=800, height=600)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        PinholeCamera(**args)


def make_camera(mirror, cop, dist, posed):
    """A catadioptric camera whose pinhole sits at ``cop`` (mirror frame) looking at the mirror."""
    mirror_R = rodrigues([0.2, -0.1, 0.3]) if posed else np.eye(3)
    mirror_t = np.array([0.4, -0.3, 1.2]) if posed else np.zeros(3)
    center_world = mirror_R @ np.asarray(cop, float) + mirror_t
    target_z = np.clip(0.0, mirror.z_min, mirror.z_max) if np.isfinite(mirror.z_min) or np.isfinite(mirror.z_max) else 0.0
    if not (mirror.z_min <= 0.0 <= mirror.z_max):
        target_z = mirror.z_max if np.isfinite(mirror.z_max) and abs(mirror.z_max) < abs(mirror.z_min) else mirror.z_min
        target_z = 0.5 * (target_z + (mirror.z_max if target_z == mirror.z_min else mirror.z_min)) if np.isfinite(
            mirror.z_max) and np.isfinite(mirror.z_min) else target_z
    target_world = mirror_R @ np.array([0.0, 0.0, target_z]) + mirror_t
    R, t = look_at(center_world, target_world, up=mirror_R[:, 0])
    camera = PinholeCamera(np.array([[250.0, 0, 399.5], [0, 250.0, 299.5], [0, 0, 1]]), 800, 600,
                           dist=DIST if dist else None, R=R, t=t)
    return CatadioptricCamera(mirror, camera, mirror_R, mirror_t)


CONVEX = [c for c in CONFIGURATIONS if c[3]]


@pytest.mark.parametrize("name, mirror, cop, convex", CONVEX, ids=[c[0] for c in CONVEX])
@pytest.mark.parametrize("dist", [False, True], ids=["no-dist", "dist"])
@pytest.mark.parametrize("posed", [False, True], ids=["identity", "posed"])
def test_pixel_ray_point_pixel_round_trip(name, mirror, cop, convex, dist, posed):
    cat = make_camera(mirror, cop, dist, posed)
    rng = np.random.default_rng(5)
    pixels = np.column_stack([rng.uniform(-0.5, 799.5, 20000), rng.uniform(-0.5, 599.5, 20000)])
    rays = cat.backproject(pixels)
    assert rays.valid.sum() > 500, "the camera sees too little of the mirror"
    keep = rays.valid
    s = rng.uniform(0.5, 5.0, keep.sum()) * mirror.size
    points = rays.origins[keep] + s[:, None] * rays.directions[keep]
    # drop points whose reflected segment meets the mirror again (not visible)
    d_m = rays.directions[keep] @ cat.mirror_R
    o_m = cat.to_mirror(rays.origins[keep]) + 1e-9 * mirror.size * d_m
    unblocked = ~(first_hit(o_m, d_m, mirror) < s)
    result = cat.project(points[unblocked])
    assert result.valid.mean() >= 0.9999
    error = np.linalg.norm(result.pixels - pixels[keep][unblocked], axis=1)
    assert np.nanmax(error[result.valid]) <= 1e-6
    np.testing.assert_allclose(result.mirror_points[result.valid], rays.origins[keep][unblocked][result.valid],
                               atol=1e-9 * mirror.size)


def test_behind_camera_and_outside_image_are_flagged():
    name, mirror, cop, convex = CONFIGURATIONS[0]
    cat = make_camera(mirror, cop, False, False)
    narrow = PinholeCamera(np.array([[5000.0, 0, 99.5], [0, 5000.0, 99.5], [0, 0, 1]]), 200, 200,
                           R=cat.camera.R, t=cat.camera.t)
    cat_narrow = CatadioptricCamera(mirror, narrow)
    points = np.random.default_rng(2).uniform(-4, 4, (3000, 3))
    wide = cat.project(points)
    thin = cat_narrow.project(points)
    assert (thin.status == Status.OUTSIDE_IMAGE).sum() > 100
    assert np.all(np.isnan(thin.pixels[~thin.valid]))
    assert thin.valid.sum() < wide.valid.sum()
    # a camera looking away from the mirror sees its reflections behind it
    R_away, t_away = look_at(narrow.center, 2 * narrow.center)
    away = CatadioptricCamera(mirror, PinholeCamera(K, 800, 600, R=R_away, t=t_away)).project(points)
    assert not away.valid.any() and (away.status == Status.BEHIND_CAMERA).sum() > 100


def test_catadioptric_bad_input():
    name, mirror, cop, convex = CONFIGURATIONS[0]
    cat = make_camera(mirror, cop, False, False)
    with pytest.raises(ValueError, match=r"points_world must have shape \(N, 3\)"):
        cat.project(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"pixels must have shape \(N, 2\)"):
        cat.backproject(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="mirror must be a quadproj.Mirror"):
        CatadioptricCamera("sphere", cat.camera)
    with pytest.raises(ValueError, match="camera must be a quadproj.PinholeCamera"):
        CatadioptricCamera(mirror, K)
    with pytest.raises(ValueError, match="mirror_R must be a rotation"):
        CatadioptricCamera(mirror, cat.camera, mirror_R=2 * np.eye(3))


@pytest.mark.parametrize("dist", [False, True], ids=["no-dist", "dist"])
def test_backprojection_kernel_equals_a_numpy_ray_trace(dist):
    from quadproj.geometry.rays import mirror_normals

    name, mirror, cop, convex = CONFIGURATIONS[5]
    cat = make_camera(mirror, cop, dist, posed=True)
    rng = np.random.default_rng(9)
    pixels = np.column_stack([rng.uniform(-0.5, 799.5, 5000), rng.uniform(-0.5, 599.5, 5000)])
    rays = cat.backproject(pixels)
    # numpy: undistorted camera ray, first hit in the mirror frame, reflection
    d = cat.camera.pixel_rays(pixels) @ cat.mirror_R
    o = cat.to_mirror(cat.camera.center[None])[0]
    t = first_hit(np.broadcast_to(o, d.shape), d, mirror)
    hit = np.isfinite(t)
    np.testing.assert_array_equal(rays.valid, hit)
    m = o + t[hit, None] * d[hit]
    n = mirror_normals(m, mirror)
    r = d[hit] - 2 * np.einsum("ij,ij->i", d[hit], n)[:, None] * n
    np.testing.assert_allclose(rays.origins[hit], cat.to_world(m), atol=1e-10)
    np.testing.assert_allclose(rays.directions[hit], r @ cat.mirror_R.T, atol=1e-10)
    assert np.all(np.isnan(rays.origins[~hit]))
