"""remap_maps' fused kernel (one launch per tile: view ray, scene point, projection) against the host path it
replaces (the rays and the scene in numpy, then the projection: ``engine=`` a callable), on every view x scene,
and remap_maps_warp (the maps left on the device)."""
import numpy as np
import pytest

import quadproj
from quadproj import Status
from quadproj.benchmark.cases import CASES
from quadproj.maps import SceneRange, ScenePlane, SceneSphere, remap_maps, remap_maps_warp
from quadproj.maps.views import (CylindricalView, EquirectangularView, PerspectiveView, StereographicView,
                                 look_rotation)
from quadproj.reference.baseline_camera import project_numpy

from .test_camera import make_camera


def host_path(cat, points):
    """The projection of the path before the fused kernel (forward_project, then the pinhole in numpy)."""
    return cat.project(points, device="cpu", fused=False)


def posed_camera():
    case = CASES["hyperboloid_convex"]
    return make_camera(case.mirror, case.cop, True, True)


def views(center):
    """One small view of each kind, all looking at the mirror's side of the scene from ``center``."""
    R = look_rotation(0.4, np.radians(-50.0))
    K = np.array([[40.0, 0.0, 31.5], [0.0, 42.0, 23.5], [0.0, 0.0, 1.0]])
    return [PerspectiveView(64, 48, R=R, center=center, K=K),
            EquirectangularView(72, 36, R=R, center=center, lat_range=(np.radians(-80.0), np.radians(60.0))),
            CylindricalView(60, 30, center=center, lon_range=(-2.0, 2.5), tan_range=(-3.0, 0.5)),
            StereographicView(50, 40, center=center, f=12.0)]


def scenes(view):
    """A sphere about the view, a tilted plane below the mirror, and a range image with holes."""
    rng = np.random.default_rng(view.width)
    ranges = rng.uniform(0.5, 8.0, (view.height, view.width))
    ranges[0, :6], ranges[1, :4], ranges[2, :2] = np.nan, -1.0, np.inf
    return [SceneSphere(25.0, center=view.center + [0.3, -0.2, 0.1]),
            ScenePlane(view.center - [0.0, 0.0, 4.0], (0.1, -0.2, 1.0)), SceneRange(ranges)]


CAMERA = posed_camera()
CASES_VS = [(view, scene) for view in views(CAMERA.camera.center) for scene in scenes(view)]
IDS = [f"{type(v).__name__}-{type(s).__name__}" for v, s in CASES_VS]


def assert_same_maps(fused, host, ulps=1):
    np.testing.assert_array_equal(fused.valid, host.valid)
    assert np.all(np.isnan(fused.map_x[~fused.valid])) and np.all(np.isnan(fused.map_y[~fused.valid]))
    for a, b in ((fused.map_x, host.map_x), (fused.map_y, host.map_y)):
        # within `ulps` float32 steps: the float64 pixels agree to ~1e-12 px, their float32 rounding may differ
        np.testing.assert_array_max_ulp(a[fused.valid], b[host.valid], maxulp=ulps)


@pytest.mark.parametrize("view, scene", CASES_VS, ids=IDS)
def test_fused_maps_equal_the_host_path(view, scene):
    fused = remap_maps(CAMERA, view, scene, device="cpu", tile_rows=7)  # tiles that do not divide the height
    host = remap_maps(CAMERA, view, scene, engine=host_path)
    assert 0.05 < fused.valid.mean(), "the view sees too little of the mirror's image to compare"
    assert_same_maps(fused, host)
    assert fused.status.shape == fused.valid.shape
    assert np.all(fused.status[fused.valid] == Status.VALID) and np.all(fused.status[~fused.valid] != Status.VALID)
    if isinstance(scene, SceneRange):  # rays with no range are invalid points
        assert np.all(fused.status[0, :6] == Status.INVALID_POINT)
        assert np.all(fused.status[2, :2] == Status.INVALID_POINT)


def test_fused_maps_agree_with_the_numpy_baseline():
    view = views(CAMERA.camera.center)[1]
    scene = SceneSphere(25.0, center=view.center)
    fused = remap_maps(CAMERA, view, scene, device="cpu")
    baseline = remap_maps(CAMERA, view, scene, engine=project_numpy)
    both = fused.valid & baseline.valid
    assert both.sum() > 500 and (fused.valid == baseline.valid).mean() >= 0.999
    np.testing.assert_allclose(fused.map_x[both], baseline.map_x[both], rtol=0, atol=1e-3)
    np.testing.assert_allclose(fused.map_y[both], baseline.map_y[both], rtol=0, atol=1e-3)


def test_default_camera_panorama_tiles_and_threads_do_not_change_the_maps():
    cat = quadproj.default_camera()
    view = EquirectangularView(96, 48, center=cat.camera.center, lat_range=(np.radians(-45.0), np.radians(90.0)))
    scene = SceneSphere(1e4, center=cat.camera.center)
    one = remap_maps(cat, view, scene, device="cpu", tile_rows=48, threads=1)
    tiled = remap_maps(cat, view, scene, device="cpu", tile_rows=5, threads=2)
    for name in ("map_x", "map_y", "valid", "status"):
        np.testing.assert_array_equal(getattr(one, name), getattr(tiled, name))
    assert_same_maps(one, remap_maps(cat, view, scene, engine=host_path))


def test_maps_stay_on_the_device_and_take_a_device_range_image():
    wp = quadproj.core.device.warp()
    view = views(CAMERA.camera.center)[0]
    ranges = scenes(view)[2].range_image
    reference = remap_maps(CAMERA, view, SceneRange(ranges), device="cpu")
    on_device = wp.array(ranges, dtype=wp.float64, device="cpu")
    out = remap_maps_warp(CAMERA, view, SceneRange(on_device), device="cpu", tile_rows=10)
    assert isinstance(out["map_x"], wp.array) and out["map_x"].shape == (view.height, view.width)
    assert out["map_x"].dtype == wp.float32
    np.testing.assert_array_equal(out["map_x"].numpy(), reference.map_x)
    np.testing.assert_array_equal(out["map_y"].numpy(), reference.map_y)
    np.testing.assert_array_equal(out["valid"].numpy().astype(bool), reference.valid)
    np.testing.assert_array_equal(out["status"].numpy(), reference.status)
    np.testing.assert_array_equal(remap_maps(CAMERA, view, SceneRange(on_device), device="cpu").map_x,
                                  reference.map_x)


def test_a_view_of_the_callers_own_still_works():
    """A _View subclass the kernels do not know keeps its own directions (numpy), then the fused projection."""
    base = views(CAMERA.camera.center)[0]

    class Flipped(PerspectiveView):
        def directions(self, pixels):
            d, seen = super().directions(pixels)
            return -d, seen

    flipped = Flipped(base.width, base.height, R=base.R, center=base.center, K=base.K)
    scene = SceneSphere(25.0, center=base.center)
    fused = remap_maps(CAMERA, flipped, scene, device="cpu")
    assert_same_maps(fused, remap_maps(CAMERA, flipped, scene, engine=host_path))
    assert not np.array_equal(fused.valid, remap_maps(CAMERA, base, scene, device="cpu").valid)
    with pytest.raises(ValueError, match="remap_maps_warp takes the views"):
        remap_maps_warp(CAMERA, flipped, scene, device="cpu")


@pytest.mark.parametrize("scene, message", [
    (SceneRange(np.ones((3, 3))), "range_image must have the view's shape"),
    ("sphere", "scene must be"),
])
def test_bad_map_inputs_are_refused(scene, message):
    view = views(CAMERA.camera.center)[0]
    with pytest.raises(ValueError, match=message):
        remap_maps_warp(CAMERA, view, scene, device="cpu")
    with pytest.raises(ValueError, match=message):
        remap_maps(CAMERA, view, scene, device="cpu")


def test_a_float32_device_range_image_is_refused():
    wp = quadproj.core.device.warp()
    view = views(CAMERA.camera.center)[0]
    image = wp.zeros((view.height, view.width), dtype=wp.float32, device="cpu")
    with pytest.raises(ValueError, match="range_image must be float64"):
        remap_maps_warp(CAMERA, view, SceneRange(image), device="cpu")


@pytest.mark.skipif(not quadproj.core.device.warp().get_cuda_devices(), reason="no CUDA device")
def test_fused_maps_on_cuda_equal_the_cpu():
    """On a GPU (skipped where none): every view x scene, maps from the device against the CPU's."""
    for view, scene in CASES_VS:
        cpu = remap_maps(CAMERA, view, scene, device="cpu")
        gpu = remap_maps(CAMERA, view, scene, device="cuda", tile_rows=9)
        # (the GPU's sin, cos and fused multiply-adds round otherwise: a pixel at a rim may flip)
        both = cpu.valid & gpu.valid
        assert (cpu.valid == gpu.valid).mean() >= 0.999 and both.sum() > 0.05 * both.size
        np.testing.assert_allclose(gpu.map_x[both], cpu.map_x[both], rtol=0, atol=1e-3)
        np.testing.assert_allclose(gpu.map_y[both], cpu.map_y[both], rtol=0, atol=1e-3)
        on_device = remap_maps_warp(CAMERA, view, scene, device="cuda")
        np.testing.assert_array_equal(on_device["valid"].numpy().astype(bool), gpu.valid)
