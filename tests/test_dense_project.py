"""The fused CatadioptricCamera.project kernel (kernels/dense_project.py) against the host path it replaces
(forward_project, then the transforms and the pinhole in numpy: ``fused=False``) and against the numpy baseline
(quadproj.reference.baseline_camera.project_numpy), on the benchmark mirrors with a posed, distorted camera."""
import numpy as np
import pytest

import quadproj
from quadproj import CatadioptricCamera, PinholeCamera, Status
from quadproj.benchmark.cases import CASES
from quadproj.reference.baseline_camera import project_numpy

from .test_camera import make_camera

PIXEL_TOL = 1e-10
"""px. The fused kernel's 3 x 3 transforms round in another order than numpy's (BLAS) matrix products: with the
mirror at the world origin the mirror points come out identical and the pixels within 1e-12 px (1 ulp); with a
posed mirror each mirror-frame point differs by an ulp or so, which the solve carries into its answer (measured
<= 5e-12 px on the concave hyperboloid, 2026-12-16)."""


def scene_points(cat, n=3000, seed=3):
    """Points the camera sees through the mirror (pixel -> ray -> point at 0.5..4 sizes), points anywhere in a box
    (many invisible, behind the camera or outside the image) and NaN rows, world frame."""
    rng = np.random.default_rng(seed)
    size = cat.mirror.size
    pixels = np.column_stack([rng.uniform(-0.5, 799.5, n), rng.uniform(-0.5, 599.5, n)])
    rays = cat.backproject(pixels, device="cpu")
    s = rng.uniform(0.5, 4.0, int(rays.valid.sum()))[:, None] * size
    seen = rays.origins[rays.valid] + s * rays.directions[rays.valid]
    box = cat.to_world(rng.uniform(-4.0, 4.0, (n, 3)) * size)
    points = np.concatenate([seen, box])
    points[::101] = np.nan
    return points


def camera_of(case_name, dist=True, posed=True):
    case = CASES[case_name]
    return make_camera(case.mirror, case.cop, dist, posed)


def assert_same_projection(fused, host, tol=PIXEL_TOL):
    np.testing.assert_array_equal([Status(s).name for s in fused.status], [Status(s).name for s in host.status])
    np.testing.assert_array_equal(fused.valid, host.valid)
    assert np.all(np.isnan(fused.pixels[~fused.valid])) and np.all(np.isnan(fused.mirror_points[~fused.valid]))
    np.testing.assert_allclose(fused.pixels[fused.valid], host.pixels[host.valid], rtol=0, atol=tol)
    np.testing.assert_allclose(fused.mirror_points[fused.valid], host.mirror_points[host.valid], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("posed", [False, True], ids=["identity", "posed"])
def test_fused_project_equals_the_host_path(name, posed):
    cat = camera_of(name, posed=posed)
    points = scene_points(cat)
    fused = cat.project(points, device="cpu")
    host = cat.project(points, device="cpu", fused=False)
    assert fused.valid.sum() > 500, "too few visible points to compare"
    assert_same_projection(fused, host, tol=PIXEL_TOL if posed else 1e-12)
    if not posed:  # the same points into the same solve: the same reflections, bit for bit
        np.testing.assert_array_equal(fused.mirror_points, host.mirror_points)
    statuses = set(fused.status.tolist())
    assert Status.INVALID_POINT in statuses and len(statuses) >= 3


@pytest.mark.parametrize("name", sorted(CASES))
def test_fused_project_agrees_with_the_numpy_baseline(name):
    cat = camera_of(name)
    points = scene_points(cat, n=1500, seed=8)
    fused = cat.project(points, device="cpu")
    baseline = project_numpy(cat, points)
    # (statuses of invalid points may differ: the fast path's certificates name another failed test than the
    # baseline's full solve; the camera's own codes must agree)
    both = fused.valid & baseline.valid
    assert both.sum() > 300 and (fused.valid == baseline.valid).mean() >= 0.999
    for code in (Status.BEHIND_CAMERA, Status.OUTSIDE_IMAGE):
        assert ((fused.status == code) == (baseline.status == code)).mean() >= 0.999
    np.testing.assert_allclose(fused.pixels[both], baseline.pixels[both], rtol=0, atol=1e-5)


def test_behind_camera_and_outside_image_come_from_the_kernel():
    case = CASES["sphere"]
    cat = camera_of("sphere", dist=False, posed=False)
    narrow = CatadioptricCamera(case.mirror, PinholeCamera(np.array([[5000.0, 0, 99.5], [0, 5000.0, 99.5],
                                                                     [0, 0, 1]]), 200, 200, R=cat.camera.R,
                                                           t=cat.camera.t))
    away_R = np.diag([1.0, -1.0, -1.0]) @ cat.camera.R  # turned half round about its x axis: faces away
    away = CatadioptricCamera(case.mirror, PinholeCamera(cat.camera.K, 800, 600, R=away_R,
                                                         t=-away_R @ cat.camera.center))
    points = np.random.default_rng(2).uniform(-4, 4, (3000, 3))
    thin, back = narrow.project(points, device="cpu"), away.project(points, device="cpu")
    assert (thin.status == Status.OUTSIDE_IMAGE).sum() > 100
    assert (back.status == Status.BEHIND_CAMERA).sum() > 100 and not back.valid.any()
    assert_same_projection(thin, narrow.project(points, device="cpu", fused=False))
    assert_same_projection(back, away.project(points, device="cpu", fused=False))


@pytest.mark.parametrize("name", ["hyperboloid_convex", "paraboloid_concave"])
def test_fused_jacobians_equal_the_host_path(name):
    cat = camera_of(name)
    points = scene_points(cat, n=800)
    fused = cat.project(points, device="cpu", jacobians=True)
    host = cat.project(points, device="cpu", jacobians=True, fused=False)
    assert_same_projection(fused, host)
    for key in ("d_pixels_d_points", "d_pixels_d_params"):
        a, b = getattr(fused, key), getattr(host, key)
        assert a.shape == b.shape and np.all(np.isnan(a[~fused.valid]))
        scale = np.nanmax(np.abs(b), axis=0)
        np.testing.assert_allclose(a[fused.valid] / np.maximum(scale, 1.0), b[host.valid] / np.maximum(scale, 1.0),
                                   rtol=0, atol=1e-9)


def test_device_arrays_go_in_and_stay_on_the_device():
    wp = quadproj.core.device.warp()
    cat = camera_of("hyperboloid_convex")
    points = scene_points(cat, n=500)
    reference = cat.project(points, device="cpu", jacobians=True)
    on_device = wp.array(points, dtype=wp.vec3d, device="cpu")
    out = cat.project_warp(on_device, jacobians=True)
    assert isinstance(out["pixels"], wp.array) and out["pixels"].dtype == wp.vec2d
    np.testing.assert_array_equal(out["valid"].numpy().astype(bool), reference.valid)
    np.testing.assert_array_equal(out["pixels"].numpy(), reference.pixels)
    np.testing.assert_array_equal(out["d_pixels_d_params"].numpy().transpose(0, 2, 1), reference.d_pixels_d_params)
    # a Warp array given to project: the same numpy result
    np.testing.assert_array_equal(cat.project(on_device).pixels, reference.pixels)

    class DlpackOnly:
        """An array that offers nothing but DLPack (as a torch or JAX tensor does)."""

        def __init__(self, array):
            self.array, self.shape = array, array.shape

        def __dlpack__(self, **kwargs):
            return self.array.__dlpack__(**kwargs)

        def __dlpack_device__(self):
            return self.array.__dlpack_device__()

    through_dlpack = cat.project(DlpackOnly(points))
    np.testing.assert_array_equal(through_dlpack.status, reference.status)
    np.testing.assert_array_equal(through_dlpack.pixels, reference.pixels)

    class CpuTensor(DlpackOnly):
        """A CPU array that numpy converts too (as a CPU torch tensor): project converts it as before."""

        def __array__(self, dtype=None, copy=None):
            return np.asarray(self.array, dtype=dtype)

    single = points.astype(np.float32)
    np.testing.assert_array_equal(cat.project(CpuTensor(single)).pixels, cat.project(single).pixels)


@pytest.mark.parametrize("call, message", [
    (lambda cat: cat.project_warp(np.zeros((4, 3), dtype=np.float32)), "float64"),
    (lambda cat: cat.project_warp(np.zeros((4, 2))), "inner shape"),
    (lambda cat: cat.project(np.zeros((4, 3)), jacobians="yes"), "jacobians must be True or False"),
    (lambda cat: cat.project(np.zeros((4, 3)), threads=0), "threads"),
    (lambda cat: cat.project(np.zeros((4, 3)), device="tpu"), "device must be"),
])
def test_bad_inputs_are_refused(call, message):
    with pytest.raises(ValueError, match=message):
        call(camera_of("sphere"))


def test_empty_input():
    cat = camera_of("sphere")
    assert cat.project(np.empty((0, 3)), device="cpu").pixels.shape == (0, 2)
    assert cat.project_warp(np.empty((0, 3)))["valid"].shape == (0,)


def test_fused_rig_equals_its_one_launch_host_path():
    """CatadioptricRig.project: one fused launch per mirror against the rig kernel plus the pinhole in numpy."""
    from .test_rig_and_files import four_sphere_rig

    rig = four_sphere_rig(dist=[-0.05, 0.01, 0.001, 0.0, 0.0])
    rig.mirrors[1].mirror_R = quadproj.geometry.pinhole.rodrigues([0.1, -0.2, 0.05])  # one posed mirror
    points = np.random.default_rng(4).uniform(-3, 3, (6000, 3)) + [0, 0, 1.5]
    points[::97] = np.nan
    fused, host = rig.project(points, device="cpu"), rig.project(points, device="cpu", fused=False)
    assert fused.pixels.shape == (4, len(points), 2) and fused.valid.any(axis=1).all()
    for m in range(4):
        np.testing.assert_array_equal(fused.status[m], host.status[m])
        np.testing.assert_array_equal(fused.valid[m], host.valid[m])
        np.testing.assert_allclose(fused.pixels[m][fused.valid[m]], host.pixels[m][host.valid[m]], rtol=0,
                                   atol=PIXEL_TOL)
        assert np.all(np.isnan(fused.mirror_points[m][~fused.valid[m]]))


def _cuda_present():
    return bool(quadproj.core.device.warp().get_cuda_devices())


@pytest.mark.skipif(not _cuda_present(), reason="no CUDA device")
def test_fused_project_on_cuda_equals_the_cpu():
    """On a GPU (skipped where none): the fused kernel, from numpy and device-resident, against the CPU's."""
    wp = quadproj.core.device.warp()
    cat = camera_of("hyperboloid_convex")
    points = scene_points(cat)
    cpu = cat.project(points, device="cpu", jacobians=True)
    gpu = cat.project(points, device="cuda", jacobians=True)
    # (the GPU's fused multiply-adds round otherwise than the CPU: answers to 1e-9 px, a rim point may flip)
    both = cpu.valid & gpu.valid
    assert (cpu.valid == gpu.valid).mean() >= 0.999 and both.sum() > 500
    np.testing.assert_allclose(gpu.pixels[both], cpu.pixels[both], rtol=0, atol=1e-6)
    np.testing.assert_allclose(gpu.d_pixels_d_points[both], cpu.d_pixels_d_points[both], rtol=1e-6, atol=1e-6)
    out = cat.project_warp(wp.array(points, dtype=wp.vec3d, device="cuda"))
    assert str(out["pixels"].device).startswith("cuda")
    np.testing.assert_array_equal(out["valid"].numpy().astype(bool), gpu.valid)
