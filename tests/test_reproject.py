"""reproject_depth against an independent trace: a range image of the demo room (quadproj.maps.room), seen from a
point other than the camera's, reprojected into the catadioptric camera must match the room's own backward
trace (scene_render.trace_camera: ray map -> box intersection, no forward projection at all)."""
import numpy as np
import pytest

from quadproj import PinholeCamera
from quadproj.cli.demo import default_camera
from quadproj.maps import SceneRange, depth_points, ray_map, remap_maps, reproject_depth
from quadproj.maps.room import Room
from quadproj.maps.scene_render import trace_camera
from quadproj.views import EquirectangularView, PerspectiveView, look_rotation

CENTRE = (0.3, -0.2, -1.0)
"""The source view's centre (world, metres): inside the room, 2 m below the camera's centre and off its axis."""


@pytest.fixture(scope="module")
def cat():
    return default_camera()


@pytest.fixture(scope="module")
def room():
    return Room()


def _range_image(view, room):
    """The room's range image (H, W) from ``view`` and its colours (H, W, 3), traced from the view's centre."""
    directions, _ = view.directions(view.pixel_grid(np.arange(view.height)))
    t = room.distance(view.center, directions)
    colours = room.colours(view.center + t[:, None] * directions)
    return t.reshape(view.height, view.width), colours.reshape(view.height, view.width, 3)


@pytest.fixture(scope="module")
def panorama(cat, room):
    view = EquirectangularView(2048, 1024, center=CENTRE)
    depth, colours = _range_image(view, room)
    return view, depth, colours, reproject_depth(cat, view, depth, colours)


def test_a_range_image_of_the_room_reprojects_onto_the_rooms_own_render(cat, room, panorama):
    view, depth, colours, result = panorama
    traced = trace_camera(cat, room, room.colours, samples=1)
    rays = ray_map(cat)
    mirror = rays.valid
    covered = np.isfinite(result.depth)
    # 2 million source pixels cover the mirror's 106,000 pixels but for a few holes; a point lands on the pixel
    # nearest to it, so pixels at the mirror's rim whose centres just miss it may get one (measured: 258)
    assert (covered & mirror).sum() >= 0.998 * mirror.sum()
    assert (covered & ~mirror).sum() <= 0.005 * mirror.sum()
    # colours: the point that lands in a pixel is up to half a pixel from its centre, so at the room's edges,
    # grid lines and letters a pixel may take the colour next door (measured: 93.7 % within 0.05, median 0)
    both = covered & mirror
    error = np.abs(result.image - traced).max(axis=-1)[both]
    assert np.median(error) == 0.0 and np.mean(error < 0.05) > 0.9
    # depth: the light path |COP - M| + |M - P| of each pixel's centre, traced; the same half-pixel offset
    # (measured: relative error median 0.17 %, p99 1.1 %, max 1.9 %)
    t = room.distance(rays.mirror_points.reshape(-1, 3), rays.directions.reshape(-1, 3)).reshape(mirror.shape)
    path = np.linalg.norm(rays.mirror_points - cat.camera.center, axis=-1) + t
    relative = (np.abs(result.depth - path) / path)[both]
    assert np.median(relative) < 0.005 and np.percentile(relative, 99) < 0.02 and relative.max() < 0.04


def test_the_maps_are_remap_maps_of_the_range_image(cat, panorama):
    view, depth, _, result = panorama
    expected = remap_maps(cat, view, SceneRange(depth))
    np.testing.assert_array_equal(result.maps.valid, expected.valid)
    assert 0.3 < result.maps.valid.mean() < 0.9
    np.testing.assert_array_equal(result.maps.map_x, expected.map_x)
    np.testing.assert_array_equal(result.maps.map_y, expected.map_y)
    again = reproject_depth(cat, view, depth)  # without colours: the maps alone
    assert again.image is None and again.depth is None
    np.testing.assert_array_equal(again.maps.map_x, expected.map_x)


@pytest.fixture(scope="module")
def pinhole(room):
    """A 160 x 120 pinhole at CENTRE looking north-east and 20 deg down, with distortion, and its z-depth image
    (z_cam of the room's surface, from the room's own range), its range image and its room points."""
    R = look_rotation(np.radians(40.0), np.radians(-20.0))
    K = np.array([[120.0, 0, 79.5], [0, 120.0, 59.5], [0, 0, 1]])
    pin = PinholeCamera(K, 160, 120, dist=[-0.1, 0.02, 0.0, 0.0, 0.0], R=R, t=-R @ np.array(CENTRE))
    v, u = np.mgrid[0:120, 0:160]
    directions = pin.pixel_rays(np.column_stack([u.ravel(), v.ravel()]).astype(float))
    t = room.distance(pin.center, directions)
    points = pin.center + t[:, None] * directions
    z = (points @ pin.R.T + pin.t)[:, 2]
    return pin, z.reshape(120, 160), t.reshape(120, 160), points


def test_a_pinholes_z_depth_gives_its_points_back(pinhole):
    pin, z, _, points = pinhole
    found = depth_points(pin, z, depth="z")
    np.testing.assert_allclose(found, points, atol=1e-9)
    pixels, in_front = pin.project(found)  # independent of the rays: the pinhole's own projection
    v, u = np.mgrid[0:120, 0:160]
    assert np.all(in_front)
    np.testing.assert_allclose(pixels, np.column_stack([u.ravel(), v.ravel()]), atol=1e-6)


def test_z_depth_and_range_of_a_pinhole_give_the_same_maps(cat, room, pinhole):
    pin, z, t, points = pinhole
    by_z = reproject_depth(cat, pin, z, depth="z")
    by_range = reproject_depth(cat, pin, t)
    exact = cat.project(points)
    assert exact.valid.mean() > 0.5
    for result in (by_z, by_range):
        np.testing.assert_array_equal(result.maps.valid.ravel(), exact.valid)
        np.testing.assert_allclose(result.maps.map_x.ravel(), exact.pixels[:, 0], atol=1e-3, equal_nan=True)
        np.testing.assert_allclose(result.maps.map_y.ravel(), exact.pixels[:, 1], atol=1e-3, equal_nan=True)


def test_holes_stay_holes(cat, room):
    view = PerspectiveView(64, 48, R=look_rotation(0.3, -0.4), center=CENTRE,
                           K=np.array([[50.0, 0, 31.5], [0, 50.0, 23.5], [0, 0, 1]]))
    depth, colours = _range_image(view, room)
    depth[:10] = np.nan
    depth[10:20] = -1.0
    result = reproject_depth(cat, view, depth, colours[..., 0], background=-1.0)
    assert not result.maps.valid[:20].any() and result.maps.valid[20:].mean() > 0.5
    assert np.all(np.isnan(result.maps.map_x[:20]))
    assert result.image.shape == (600, 800, 1)
    assert np.isfinite(result.depth).sum() <= result.maps.valid.sum()
    hit = np.isfinite(result.depth)
    assert hit.sum() > 100 and np.all(result.image[~hit] == -1.0) and np.all(result.image[hit] >= 0.0)


def test_bad_input_says_what_was_expected(cat):
    view = EquirectangularView(32, 16)
    with pytest.raises(ValueError, match=r"depth_image must have shape \(16, 32\)"):
        reproject_depth(cat, view, np.ones((16, 31)))
    with pytest.raises(ValueError, match="depth='z' needs a PerspectiveView or a PinholeCamera"):
        reproject_depth(cat, view, np.ones((16, 32)), depth="z")
    with pytest.raises(ValueError, match="depth must be 'range' or 'z'"):
        reproject_depth(cat, view, np.ones((16, 32)), depth="inverse")
    with pytest.raises(ValueError, match=r"colours must have shape \(16, 32, C\)"):
        reproject_depth(cat, view, np.ones((16, 32)), np.ones((16, 30, 3)))
    with pytest.raises(ValueError, match="source must be a quadproj.maps view or a quadproj.PinholeCamera"):
        reproject_depth(cat, cat, np.ones((16, 32)))
    with pytest.raises(ValueError, match="camera must be a quadproj.CatadioptricCamera"):
        reproject_depth(view, view, np.ones((16, 32)))
