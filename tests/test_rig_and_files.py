"""A rig of four mirrors seen by one camera, and camera files (TOML) round trips and validation."""
import numpy as np
import pytest

import quadproj
from quadproj import CameraFileError, CatadioptricCamera, CatadioptricRig, Mirror, PinholeCamera
from quadproj.camera.files import camera_equal, load_camera, save_camera

from .test_camera import look_at


def four_sphere_rig(dist=None):
    """Four spheres on a square, one camera above looking down (the paper's multi-mirror rig)."""
    R, t = look_at((0.0, 0.0, 6.0), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0))
    camera = PinholeCamera(np.array([[300.0, 0, 319.5], [0, 300.0, 239.5], [0, 0, 1]]), 640, 480, dist, R, t)
    centres = [(1.2, 1.2, 0.0), (-1.2, 1.2, 0.0), (-1.2, -1.2, 0.0), (1.2, -1.2, 0.0)]
    radii = [0.5, 0.6, 0.55, 0.45]
    return CatadioptricRig([CatadioptricCamera(Mirror.sphere(r), camera, np.eye(3), c) for r, c in zip(radii, centres)])


def test_rig_backprojects_to_the_right_mirror_and_projects_back():
    rig = four_sphere_rig(dist=[-0.05, 0.01, 0.0, 0.0, 0.0])
    rng = np.random.default_rng(0)
    pixels = np.column_stack([rng.uniform(-0.5, 639.5, 40000), rng.uniform(-0.5, 479.5, 40000)])
    rays = rig.backproject(pixels)
    assert set(np.unique(rays.mirror_index)) == {-1, 0, 1, 2, 3}
    seen = rays.valid
    points = rays.origins[seen] + rng.uniform(0.2, 1.0, (seen.sum(), 1)) * rays.directions[seen]
    result = rig.project(points)
    assert result.pixels.shape == (4, len(points), 2) and result.valid.shape == (4, len(points))
    own = result.pixels[rays.mirror_index[seen], np.arange(len(points))]
    own_valid = result.valid[rays.mirror_index[seen], np.arange(len(points))]
    # the other mirrors do not hide these points in this layout, so every point is seen through its own mirror
    assert own_valid.mean() >= 0.999
    assert np.nanmax(np.linalg.norm(own - pixels[seen], axis=1)[own_valid]) <= 1e-6


def test_rig_needs_one_camera():
    rig = four_sphere_rig()
    other = PinholeCamera(np.eye(3) * [100, 100, 1] + [[0, 0, 50], [0, 0, 50], [0, 0, 0]], 100, 100)
    with pytest.raises(ValueError, match="different pinhole camera"):
        CatadioptricRig([rig.mirrors[0], CatadioptricCamera(Mirror.sphere(1.0), other)])
    with pytest.raises(ValueError, match="non-empty list"):
        CatadioptricRig([])


def test_camera_file_round_trip(tmp_path):
    rig = four_sphere_rig(dist=[-0.05, 0.01, 0.001, 0.0, 0.002])
    path = tmp_path / "rig.toml"
    save_camera(path, rig)
    text = path.read_text()
    assert "metres" in text and "OpenCV" in text and "quadproj-catadioptric-camera" in text
    loaded = load_camera(path)
    assert isinstance(loaded, CatadioptricRig) and camera_equal(loaded, rig)
    single = CatadioptricCamera(Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0), rig.camera,
                                quadproj.geometry.pinhole.rodrigues([0.1, 0.2, 0.3]), [0.5, 0.0, -1.0])
    save_camera(tmp_path / "one.toml", single)
    again = load_camera(tmp_path / "one.toml")
    assert isinstance(again, CatadioptricCamera) and camera_equal(again, single)
    assert again.mirror.z_max == 0.0 and again.mirror.z_min == -3.0
    assert loaded.mirrors[0].mirror.z_max == np.inf  # infinite bounds survive the file


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('format = "quadproj-catadioptric-camera"', 'format = "other"'), "'format' must be"),
    (lambda t: t.replace("version = 1", "version = 7"), "'version' must be 1"),
    (lambda t: t.replace("width = 640", "width = -3"), r"\[camera\]: width and height must be positive"),
    (lambda t: t.replace("A = 1.0", "A = nan", 1), r"\[\[mirrors\]\] #0: A must be a finite number"),
    (lambda t: t.replace("A = 1.0\n", "", 1), r"\[\[mirrors\]\] #0 is missing 'A'"),
    (lambda t: t + "\n[[[broken", "not valid TOML"),
    (lambda t: t.replace("version = 1", "version = 1.0"), "'version' must be 1"),
    (lambda t: t.replace('kind = "sphere"', 'kind = "cone"', 1), "kind is 'cone' but A, B, C describe a sphere"),
    (lambda t: 'format = "quadproj-catadioptric-camera"\nversion = 1\ncamera = 5\n' + t[t.index("[[mirrors]]"):],
     "'camera' must be a table"),
    (lambda t: t.replace("A = 1.0", "A = {x = 1}", 1), r"\[\[mirrors\]\] #0 'A' must be a number; got a table$"),
    (lambda t: t.replace("width = 640", "width = 1979-05-27"),
     r"\[camera\] 'width' must be an integer; got a date \(1979-05-27\)$"),
    (lambda t: t.replace("width = 640", "width = 99999999999999999999"), "got an integer beyond 64 bits$"),
    (lambda t: t.replace("z_max = ", "z_max = true\nold_z_max = ", 1), "'z_max' must be a number; got a boolean"),
])
def test_camera_file_errors_name_the_field(tmp_path, edit, message):
    path = tmp_path / "rig.toml"
    save_camera(path, four_sphere_rig())
    path.write_text(edit(path.read_text()))
    with pytest.raises(CameraFileError, match=message):
        load_camera(path)


def test_missing_camera_file(tmp_path):
    with pytest.raises(CameraFileError, match="no such file"):
        load_camera(tmp_path / "nope.toml")


def test_one_launch_for_all_mirrors_equals_one_mirror_at_a_time():
    rig = four_sphere_rig()
    points = np.random.default_rng(4).uniform(-3, 3, (20000, 3)) + [0, 0, 1.5]
    together = rig.project(points)
    for m, cat in enumerate(rig.mirrors):
        alone = cat.project(points)
        np.testing.assert_array_equal(together.valid[m], alone.valid)
        np.testing.assert_array_equal(together.status[m], alone.status)
        np.testing.assert_allclose(together.pixels[m], alone.pixels, rtol=0, atol=1e-9)
    assert together.valid.any(axis=1).all()


def test_unreadable_camera_files(tmp_path):
    with pytest.raises(CameraFileError, match="cannot be read"):
        load_camera(tmp_path)
    with pytest.raises(CameraFileError, match="cannot be written"):
        save_camera(tmp_path, four_sphere_rig())
    (tmp_path / "bad.toml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(CameraFileError, match="not valid TOML"):
        load_camera(tmp_path / "bad.toml")
    with pytest.raises(CameraFileError, match="path must be a file name"):
        load_camera(None)


def test_rig_fast_path_gives_the_full_solve_answers():
    from quadproj.engine.rig import forward_project_mirrors

    mirrors = [Mirror.sphere(1.0), Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0),
               Mirror.paraboloid(0.5, z_max=2.0)]  # the last is seen from inside: no fast path there
    cops = [(0.3, 0.2, 3.0), (0.2, 0.3, 2.0), (0.3, 0.1, 4.0)]
    points = np.random.default_rng(5).uniform(-4, 4, (3, 5000, 3))
    fast = forward_project_mirrors(points, cops, mirrors, device="cpu")
    full = forward_project_mirrors(points, cops, mirrors, device="cpu", fast_path=False)
    np.testing.assert_array_equal(fast[1], full[1])
    np.testing.assert_allclose(fast[0], full[0], atol=1e-9, rtol=0)
    same = fast[2] == full[2]
    proved_none = np.isin(fast[2], [quadproj.Status.OFF_MIRROR, quadproj.Status.NOT_A_REFLECTION])
    assert np.all(same | (proved_none & ~full[1]))
    assert fast[1].sum() > 1000
