"""Forward lookup tables: interpolation against exact projection, files, bad input."""
import numpy as np
import pytest

from quadproj.cli.demo import default_camera
from quadproj.lut import ForwardLUT, interpolation_error

RANGES = ((-np.pi, np.pi), (np.radians(-35.0), np.radians(85.0)), (1 / 20, 1 / 2))  # depths 2..20 m


@pytest.fixture(scope="module")
def cat():
    return default_camera()


@pytest.fixture(scope="module")
def luts(cat):
    return {shape: ForwardLUT.build(cat, cat.camera.center, *RANGES, shape, progress=False)
            for shape in ((48, 16, 6), (96, 32, 12))}


def test_interpolation_error_against_exact_projection_shrinks_with_the_grid(cat, luts):
    coarse = interpolation_error(luts[48, 16, 6], cat, 20_000, seed=1)
    fine = interpolation_error(luts[96, 32, 12], cat, 20_000, seed=1)
    for e in (coarse, fine):
        assert e["both_valid"] > 0.99 and e["disagree"] < 0.005
    # measured (docs/maps.md, 100,000 points): fine median 0.013, p99 0.146, max 0.249 px; coarse p99 0.68, max 1.09
    assert fine["median"] < 0.03 and fine["p99"] < 0.25 and fine["max"] < 0.4, fine
    assert coarse["p99"] < 1.2 and coarse["max"] < 2.0, coarse
    assert coarse["p99"] > 2 * fine["p99"] and coarse["median"] > 2 * fine["median"]


def test_nodes_look_up_their_exact_projection_and_outside_is_invalid(cat, luts):
    lut = luts[48, 16, 6]
    nodes = lut.node_points().reshape(-1, 3)
    pixels, valid = lut.lookup(nodes)
    exact = cat.project(nodes)
    np.testing.assert_array_equal(valid, exact.valid)
    np.testing.assert_allclose(pixels[valid], exact.pixels[valid], atol=1e-9)
    c = cat.camera.center
    outside = np.array([c + [0.0, 0.0, -30.0], c + [1.0, 0.0, 0.0], c + [100.0, 0.0, 0.0], [np.nan, 0.0, 0.0]])
    pixels, valid = lut.lookup(outside)  # below -35 deg, nearer than 2 m, farther than 20 m, NaN
    assert not valid.any() and np.all(np.isnan(pixels))
    # an azimuth range that starts elsewhere takes the points of every azimuth into it
    turned = ForwardLUT.build(cat, c, (0.0, 2 * np.pi), *RANGES[1:], lut.shape, progress=False)
    points = lut.random_points(2000, seed=4)
    pixels, valid = turned.lookup(points)
    exact = cat.project(points)
    assert valid.all() and np.abs(pixels - exact.pixels).max() < 2.0


def test_exr_round_trip(cat, luts, tmp_path):
    from quadproj.maps.exr_files import MapFileError

    lut = luts[48, 16, 6]
    lut.save(tmp_path / "lut.exr", {"camera": "default"})
    again = ForwardLUT.load(tmp_path / "lut.exr")
    assert again.shape == lut.shape and again.azimuth_range == lut.azimuth_range
    np.testing.assert_array_equal(again.centre, lut.centre)
    points = lut.random_points(5000, seed=2)
    a, b = lut.lookup(points), again.lookup(points)
    np.testing.assert_array_equal(a[1], b[1])
    assert np.abs(a[0][a[1]] - b[0][b[1]]).max() < 1e-4  # float32 node pixels: ~3e-5 px
    from quadproj.maps.exr_files import write_maps_exr
    from quadproj.maps import RemapMaps

    ones = np.ones((2, 2), np.float32)
    write_maps_exr(tmp_path / "maps.exr", RemapMaps(ones, ones, ones > 0))
    with pytest.raises(MapFileError, match="channels must be"):
        ForwardLUT.load(tmp_path / "maps.exr")
    with pytest.raises(MapFileError, match="cannot be read"):
        ForwardLUT.load(tmp_path / "missing.exr")


@pytest.mark.parametrize("kwargs, message", [
    (dict(shape=(1, 4, 4)), "each at least 2"),
    (dict(shape=(4, 4)), "three integers"),
    (dict(inverse_depth_range=(0.0, 0.5)), "inverse_depth_range must be positive"),
    (dict(azimuth_range=(-4.0, 4.0)), "azimuth_range must lie in"),
    (dict(elevation_range=(0.5, 0.2)), "low < high"),
    (dict(elevation_range=(-2.0, 0.2)), "elevation_range must lie in"),
])
def test_bad_input(cat, kwargs, message):
    args = dict(azimuth_range=RANGES[0], elevation_range=RANGES[1], inverse_depth_range=RANGES[2], shape=(4, 4, 4))
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        ForwardLUT.build(cat, cat.camera.center, progress=False, **args)
