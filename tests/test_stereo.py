"""Plane-sweep stereo through mirror rigs (quadproj.stereo): depth of textured scenes rendered by backward tracing,
the validity rule and bad inputs (the sweep kernel's samples against CatadioptricCamera.project:
tests/test_stereo_warm.py)."""
import numpy as np
import pytest

import quadproj
from quadproj.maps import ScenePlane
from quadproj.maps.views import EquirectangularView, PerspectiveView
from quadproj.stereo import SweepRule, plane_sweep, rigs, scenes
from quadproj.stereo.sweep import bilinear_colours
from quadproj.stereo.view_rays import depth_rays

CAMERA = dict(width=640, height=480, focal=440.0)
DEPTHS = 1.0 / np.linspace(1 / 0.5, 1 / 2.0, 64)  # 0.5 .. 2 m, even steps in inverse depth


def _setup(rig):
    """(rig, reference view, scene, the rig's image of it, the sweep of that image with its cost volume)."""
    view = rigs.view_behind(rig, width=64, height=48)
    scene = scenes.tilted_wall_and_ball(view.center, view.R[2])
    image = scene.render(rig, samples=2)
    return rig, view, scene, image, plane_sweep(rig, image, view, DEPTHS, device="cpu", keep_cost=True)


@pytest.fixture(scope="module")
def balls():
    return _setup(rigs.four_balls(**CAMERA))


@pytest.fixture(scope="module")
def hyperboloids():
    return _setup(rigs.off_axis_hyperboloids(**CAMERA))


def _relative_errors(result, scene, view):
    truth = scene.depth(view)
    assert np.all(np.isfinite(truth)), "the test scene must fill the view"
    return np.abs(result.depth - truth)[result.valid] / truth[result.valid]


@pytest.mark.parametrize("setup", ["balls", "hyperboloids"])
def test_depth_of_a_textured_scene(setup, request):
    rig, view, scene, image, result = request.getfixturevalue(setup)
    kept = result.valid.mean()
    assert 0.7 <= kept <= 1.0, f"kept fraction {kept:.2f}"
    errors = _relative_errors(result, scene, view)
    assert np.median(errors) <= 0.02
    assert np.mean(errors <= 0.05) >= 0.90
    # undetermined pixels are NaN everywhere, determined ones finite
    assert np.all(np.isnan(result.depth[~result.valid])) and np.all(np.isfinite(result.depth[result.valid]))
    assert np.all(np.isnan(result.points[~result.valid]))
    assert np.all(result.confidence[result.valid] >= SweepRule().min_confidence)


def test_points_and_colours_lie_on_the_scene(balls):
    rig, view, scene, image, result = balls
    assert result.cost.shape == (view.height, view.width, len(DEPTHS))
    good = result.valid & (np.abs(result.depth - scene.depth(view)) <= 0.02 * scene.depth(view))
    true_points = scene.points(view)[good]
    # points: world, on the view's rays, within the depth error of the true ones
    distance = np.linalg.norm(result.points[good] - true_points, axis=1)
    assert np.all(distance <= 0.03 * np.linalg.norm(true_points - view.center, axis=1))
    # colours: the texture there (the mirrors' bilinear colours, blurred by the render's pixels)
    assert np.median(np.abs(result.colors[good] - scene.texture(true_points))) <= 0.08


def test_a_panorama_view_sweeps_distance(balls):
    """An equirectangular reference view: its depths are distances from its centre."""
    rig, view, scene, image, _result = balls
    R = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # view x (lon 0) = world -z, up = +y
    pano = EquirectangularView(40, 24, R=R, center=view.center, lon_range=(-0.5, 0.5), lat_range=(-0.3, 0.3))
    truth = scene.depth(pano)
    rays, _ = depth_rays(pano)
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0)  # distance: unit rays
    result = plane_sweep(rig, image, pano, 1.0 / np.linspace(1 / 0.6, 1 / 2.5, 64), device="cpu")
    assert result.valid.mean() >= 0.7
    errors = np.abs(result.depth - truth)[result.valid] / truth[result.valid]
    assert np.median(errors) <= 0.02 and np.mean(errors <= 0.05) >= 0.9


def test_variance_cost_recovers_depth_too(balls):
    rig, view, scene, image, _result = balls
    result = plane_sweep(rig, image, view, DEPTHS, cost="variance", rule=SweepRule(max_cost=0.01, min_confidence=0.0),
                         device="cpu")
    errors = _relative_errors(result, scene, view)
    assert result.valid.mean() >= 0.5
    assert np.median(errors) <= 0.02


def test_a_flat_image_determines_nothing(balls):
    rig, _view, _scene, image, _result = balls
    small = rigs.view_behind(rig, width=16, height=12)
    result = plane_sweep(rig, np.full_like(image, 0.5), small, DEPTHS, device="cpu")
    assert not result.valid.any() and np.all(np.isnan(result.depth))


def test_pairs_of_cameras_and_images_match_the_rig(hyperboloids):
    rig, _view, _scene, image, _result = hyperboloids
    small = rigs.view_behind(rig, width=24, height=18)
    whole = plane_sweep(rig, image, small, DEPTHS, device="cpu")
    pairs = plane_sweep([(camera, image) for camera in rig.mirrors], None, small, DEPTHS, device="cpu")
    np.testing.assert_array_equal(whole.valid, pairs.valid)
    np.testing.assert_allclose(whole.depth[whole.valid], pairs.depth[pairs.valid])


def test_scene_render_against_forward_projection(balls):
    """The backward-traced render shows, at the forward projection of a scene point, that point's colour."""
    rig, view, scene, image, _result = balls
    points = scene.points(view)[::4, ::4].reshape(-1, 3)
    checked = 0
    for camera in rig.mirrors:
        result = camera.project(points)
        px = result.pixels[result.valid]
        # away from the mirror's silhouette, where the render's pixels mix mirror and background
        rounded = np.round(px).astype(int)
        inside = np.all([image[rounded[:, 1] + dv, rounded[:, 0] + du].sum(axis=1) > 0
                         for du in (-2, 2) for dv in (-2, 2)], axis=0)
        colours = bilinear_colours(image, px[inside])
        assert np.median(np.abs(colours - scene.texture(points[result.valid][inside]))) <= 0.06
        checked += inside.sum()
    assert checked > 100


def test_depth_of_a_plane_is_its_z_in_the_view():
    view = PerspectiveView(8, 6, center=(0.0, 0.0, 1.0), R=rigs.LOOK_BACK)
    scene = scenes.Scene([ScenePlane((0.0, 0.0, -1.5), (0.0, 0.0, 1.0))])
    np.testing.assert_allclose(scene.depth(view), 2.5)
    ball = scenes.SceneBall(0.5, (0.0, 0.0, -2.0))
    t = ball.distance(np.zeros(3), np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]))
    np.testing.assert_allclose(t[0], 1.5)
    assert np.isnan(t[1])


@pytest.mark.parametrize("change, message", [
    (dict(depths=[1.0, 2.0]), "depths"),
    (dict(depths=[1.0, 0.5, 2.0]), "increasing"),
    (dict(depths=[-1.0, 0.5, 2.0]), "positive"),
    (dict(window=4), "odd"),
    (dict(window=0), "window"),
    (dict(cost="sad"), "cost must be one of"),
    (dict(view="front"), "view must be"),
    (dict(image=np.zeros((10, 10, 3))), r"\(480, 640, C\)"),
    (dict(image=np.full((480, 640, 3), np.nan)), "NaN"),
    (dict(rig="rig"), "CatadioptricRig"),
    (dict(rule=0.5), "SweepRule"),
    (dict(device="tpu"), "device"),
])
def test_bad_inputs_are_clear_value_errors(change, message):
    rig = rigs.four_balls(**CAMERA)
    arguments = dict(rig=rig, image=np.zeros((480, 640, 3)), view=rigs.view_behind(rig, width=4, height=3),
                     depths=DEPTHS)
    arguments.update(change)
    options = {key: arguments.pop(key) for key in ("window", "cost", "rule", "device") if key in arguments}
    with pytest.raises(ValueError, match=message):
        plane_sweep(arguments["rig"], arguments["image"], arguments["view"], arguments["depths"], **options)


def test_one_mirror_is_not_enough():
    rig = rigs.four_balls(**CAMERA)
    one = quadproj.CatadioptricRig(rig.mirrors[:1])
    with pytest.raises(ValueError, match="two mirrors"):
        plane_sweep(one, np.zeros((480, 640, 3)), rigs.view_behind(rig, width=4, height=3), DEPTHS)
