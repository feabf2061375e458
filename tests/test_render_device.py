"""The dense renders on the device (kernels/render.py, kernels/zbuffer.py, kernels/lut.py) against the host paths
they replaced (quadproj.maps.render_reference, numpy around one kernel a tile), on a camera with distortion, a
tilted mirror and a small image; plus the z-buffer's rules checked on their own."""
import numpy as np
import pytest

from quadproj import CatadioptricCamera, PinholeCamera
from quadproj.cli.demo import default_camera
from quadproj.lut import ForwardLUT
from quadproj.maps import ray_map
from quadproj.maps.render_reference import ray_map_host, render_environment_host, render_point_cloud_host
from quadproj.render import environment_point_cloud, procedural_environment, render_environment, render_point_cloud


@pytest.fixture(scope="module")
def cat():
    """The shipped camera at 0.4 x the resolution, with OpenCV distortion and the mirror tilted by 2 degrees."""
    shipped = default_camera()
    pin = shipped.camera
    K = pin.K.copy()
    K[:2] *= 0.4
    K[0, 1] = 0.3  # a skew, to check that the pinhole reads all of K
    small = PinholeCamera(K, 320, 240, dist=[0.05, -0.01, 0.001, -0.002, 0.002], R=pin.R, t=pin.t)
    a = np.radians(2.0)
    tilt = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    return CatadioptricCamera(shipped.mirror, small, mirror_R=tilt, mirror_t=[0.01, -0.02, 0.0])


@pytest.fixture(scope="module")
def env():
    return procedural_environment(256, 128)


def test_ray_map_equals_the_host_path_in_any_tiles(cat):
    expected = ray_map_host(cat, offset=(0.25, -0.125))
    for tile_rows in (None, 37):
        rays = ray_map(cat, offset=(0.25, -0.125), tile_rows=tile_rows)
        np.testing.assert_array_equal(rays.valid, expected.valid)
        assert 0.2 < rays.valid.mean() < 0.9  # the mirror and the dark ring around it are both in the image
        np.testing.assert_allclose(rays.mirror_points, expected.mirror_points, atol=1e-12, equal_nan=True)
        np.testing.assert_allclose(rays.directions, expected.directions, atol=1e-12, equal_nan=True)


@pytest.mark.parametrize("radius, samples", [(None, 1), (None, 2), (6.0, 2)])
def test_render_environment_equals_the_host_path(cat, env, radius, samples):
    background = (0.25, 0.5, 0.75)
    image = render_environment(cat, env, radius=radius, samples=samples, background=background, tile_rows=50)
    expected = render_environment_host(cat, env, radius=radius, samples=samples, background=background)
    assert image.shape == (240, 320, 3) and image.dtype == np.float32
    np.testing.assert_allclose(image, expected, atol=1e-5)
    # the corners see no mirror: the background, channel by channel
    np.testing.assert_array_equal(image[0, 0], np.float32(background))


def test_render_environment_wraps_the_seam_and_takes_one_channel(cat):
    # a one-channel environment that is 1 in its first and last columns only: where a ray looks along -x
    # (longitude 180 deg) the sample blends the two edge columns, so the seam shows as a bright line
    seam = np.zeros((64, 128), dtype=np.float32)
    seam[:, [0, -1]] = 1.0
    image = render_environment(cat, seam, samples=1)
    assert image.shape == (240, 320, 1)
    np.testing.assert_allclose(image, render_environment_host(cat, seam, samples=1), atol=1e-6)
    rays = ray_map(cat)
    # longitude within 0.4 columns of 180 deg: both pixels of the bilinear sample are edge columns
    behind = np.abs(np.arctan2(rays.directions[..., 1], -rays.directions[..., 0])) < 0.4 * 2 * np.pi / 128
    ahead = np.abs(np.arctan2(rays.directions[..., 1], rays.directions[..., 0])) < 0.4 * 2 * np.pi / 128
    assert (rays.valid & behind).sum() > 5 and np.all(image[rays.valid & behind, 0] > 0.99)
    assert (rays.valid & ahead).sum() > 5 and np.all(image[rays.valid & ahead, 0] == 0.0)


def test_render_point_cloud_equals_the_host_path_over_chunks(cat, env):
    points, colours = environment_point_cloud(env, 60_000, 6.0, center=cat.camera.center, seed=3)
    for samples in (1, 2):
        image, depth = render_point_cloud(cat, points, colours, samples=samples, chunk=7_000, background=-1.0,
                                          return_depth=True)
        expected, expected_depth = render_point_cloud_host(cat, points, colours, samples=samples, chunk=7_000,
                                                           background=-1.0, return_depth=True)
        np.testing.assert_array_equal(np.isnan(depth), np.isnan(expected_depth))
        assert 0.1 < np.isfinite(depth).mean() < 0.9
        np.testing.assert_allclose(depth, expected_depth, rtol=1e-14, equal_nan=True)
        np.testing.assert_allclose(image, expected, atol=1e-6)


def test_the_z_buffer_keeps_the_nearest_point_and_the_first_of_equals(cat, env):
    points, _ = environment_point_cloud(env, 20_000, 6.0, center=cat.camera.center, seed=4)
    near = cat.camera.center + 0.5 * (points - cat.camera.center)  # shorter light paths, other pixels
    ones, twos, threes = (np.full((len(points), 1), value, dtype=np.float32) for value in (1.0, 2.0, 3.0))
    # the far cloud, then the near one, then the near one again (ties with it): never 3, the first of equals
    image, depth = render_point_cloud(cat, np.concatenate([points, near, near]),
                                      np.concatenate([ones, twos, threes]), chunk=15_000, return_depth=True)
    _, far_depth = render_point_cloud(cat, points, ones, return_depth=True)
    _, near_depth = render_point_cloud(cat, near, twos, return_depth=True)
    near_wins = np.isfinite(near_depth) & ~(far_depth <= near_depth)
    far_wins = np.isfinite(far_depth) & ~(near_depth <= far_depth)
    assert near_wins.sum() > 1000 and far_wins.sum() > 1000 and (near_wins & far_wins).sum() == 0
    np.testing.assert_array_equal(depth, np.fmin(far_depth, near_depth))
    assert np.all(image[near_wins, 0] == 2.0) and np.all(image[far_wins, 0] == 1.0)
    assert np.all(image[~(near_wins | far_wins), 0] == 0.0)


def test_forward_lut_nodes_are_their_exact_projections(cat):
    # elevations up to the zenith: the nodes above the mirror's field of view are invalid
    lut = ForwardLUT.build(cat, cat.camera.center, (-np.pi, np.pi), (np.radians(-60.0), np.radians(90.0)),
                           (0.05, 0.5), (24, 12, 3), progress=False, chunk=200)
    exact = cat.project(lut.node_points().reshape(-1, 3))
    valid = lut.valid.reshape(-1)
    assert 0.2 < valid.mean() < 0.95
    np.testing.assert_array_equal(valid, exact.valid)
    np.testing.assert_allclose(lut.pixels.reshape(-1, 2), exact.pixels, atol=1e-9, equal_nan=True)


def test_bad_input_says_what_was_expected(cat, env):
    with pytest.raises(ValueError, match="method must be 'warp' or 'oiio'"):
        render_environment(cat, env, method="cv2")
    with pytest.raises(ValueError, match="camera must be a quadproj.CatadioptricCamera"):
        render_environment(cat.camera, env)
    with pytest.raises(ValueError, match="environment must have shape"):
        render_environment(cat, np.zeros((2, 3, 4, 5)))
    with pytest.raises(ValueError, match="camera must be a quadproj.CatadioptricCamera"):
        render_point_cloud(cat.camera, np.zeros((1, 3)), np.zeros(1))
    with pytest.raises(ValueError, match="chunk must be a positive integer"):
        render_point_cloud(cat, np.zeros((1, 3)), np.zeros(1), chunk=0)
    with pytest.raises(ValueError, match="colours must have shape"):
        render_point_cloud(cat, np.zeros((2, 3)), np.zeros(3))


def test_device_arrays_go_in_and_stay_on_the_device(cat, env):
    import warp as wp

    points, colours = environment_point_cloud(env, 5_000, 6.0, center=cat.camera.center, seed=5)
    expected, expected_depth = render_point_cloud(cat, points, colours, return_depth=True, device="cpu")
    on_device = wp.array(points, dtype=wp.vec3d, device="cpu")
    image, depth = render_point_cloud(cat, on_device, wp.array(colours, dtype=wp.float32, device="cpu"),
                                      return_depth=True, output="warp", chunk=2_000)
    assert isinstance(image, wp.array) and isinstance(depth, wp.array) and image.shape == (240, 320, 3)
    np.testing.assert_array_equal(image.numpy(), expected)
    np.testing.assert_array_equal(depth.numpy(), expected_depth)
    # one channel as (N,), and a float64 (N, 3) producer of DLPack other than numpy: a Warp float64 array
    grey = render_point_cloud(cat, wp.array(points, dtype=wp.float64, device="cpu"),
                              wp.array(colours[:, 0], dtype=wp.float32, device="cpu"))
    np.testing.assert_array_equal(grey[..., 0], expected[..., 0])
    rendered = render_environment(cat, env, samples=1, output="warp", device="cpu")
    assert isinstance(rendered, wp.array)
    np.testing.assert_array_equal(rendered.numpy(), render_environment(cat, env, samples=1, device="cpu"))
    with pytest.raises(ValueError, match="colours must be a float32"):
        render_point_cloud(cat, on_device, wp.array(colours, dtype=wp.float64, device="cpu"))
    with pytest.raises(ValueError, match="output must be 'numpy' or 'warp'"):
        render_point_cloud(cat, points, colours, output="torch")
