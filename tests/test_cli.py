"""The command line, end to end in-process."""
import pytest

from quadproj.cli import main


def test_demo_prints_a_summary_and_writes_pictures(capsys, tmp_path):
    assert main(["demo", "--points", "3000", "--device", "cpu", "--out", str(tmp_path / "demo")]) == 0
    out = capsys.readouterr().out
    assert "hyperboloid mirror" in out and "valid:" in out and "law of reflection" in out
    for name in ("catadioptric.png", "panorama.png", "perspective.png", "panorama_maps.exr", "environment.png",
                 "panorama_maps_preview.png"):
        assert (tmp_path / "demo" / name).stat().st_size > 1000
        assert f"wrote {tmp_path / 'demo' / name}" in out
    from quadproj.map_files import read_maps_exr

    maps, description = read_maps_exr(tmp_path / "demo" / "panorama_maps.exr")
    assert maps.valid.mean() > 0.5 and "scene" in description


def test_demo_without_pictures(capsys, tmp_path):
    assert main(["demo", "--points", "1000", "--device", "cpu", "--out", ""]) == 0
    assert "wrote" not in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["demo", "--device", "gpu", "--out", ""], "device must be"),
    (["demo", "--points", "0", "--out", ""], "--points must be at least 1"),
])
def test_bad_input_exits_2_with_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_help_and_no_command(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    assert "quadproj demo" in capsys.readouterr().out
    assert main([]) == 2


def test_info(capsys):
    assert main(["info"]) == 0
    assert "warp" in capsys.readouterr().out


def test_project_maps_unwarp_end_to_end(tmp_path, capsys):
    import numpy as np
    import OpenImageIO as oiio

    from quadproj.demo import default_camera
    from quadproj.render import procedural_environment, render_environment

    camera_file = tmp_path / "camera.toml"
    from quadproj.camera_file import save_camera

    cat = default_camera()
    save_camera(camera_file, cat)
    points = np.random.default_rng(0).uniform(-4, 4, (500, 3))
    np.save(tmp_path / "points.npy", points)
    np.savetxt(tmp_path / "points.csv", points, delimiter=",", header="x,y,z", comments="")
    with open(tmp_path / "points.ply", "w") as handle:
        handle.write(f"ply\nformat ascii 1.0\nelement vertex {len(points)}\nproperty float x\nproperty float y\n"
                     "property float z\nend_header\n")
        np.savetxt(handle, points)
    expected = cat.project(points)
    for name in ("points.npy", "points.csv", "points.ply"):
        out = tmp_path / f"{name}.pixels.npy"
        assert main(["project", str(tmp_path / name), "--camera", str(camera_file), "--out", str(out)]) == 0
        table = np.load(out)
        np.testing.assert_array_equal(table[:, 2].astype(bool), expected.valid)
        np.testing.assert_allclose(table[expected.valid, :2], expected.pixels[expected.valid], atol=1e-6)
    assert main(["maps", "--camera", str(camera_file), "--width", "128", "--height", "64",
                 "--out", str(tmp_path / "maps.exr")]) == 0
    image = render_environment(cat, procedural_environment(256, 128))
    oiio.ImageBuf(np.ascontiguousarray(image)).write(str(tmp_path / "cata.exr"))
    assert main(["unwarp", str(tmp_path / "cata.exr"), "--maps", str(tmp_path / "maps.exr"),
                 "--out", str(tmp_path / "pano.exr")]) == 0
    pano = oiio.ImageBuf(str(tmp_path / "pano.exr")).get_pixels(oiio.FLOAT)
    assert pano.shape == (64, 128, 3) and pano.max() > 0.1
    out = capsys.readouterr().out
    assert "wrote" in out and "projected 500 points" in out


@pytest.mark.parametrize("argv, message", [
    (["project", "missing.npy", "--camera", "missing.toml"], "no such file"),
    (["unwarp", "missing.png", "--maps", "missing.exr"], "missing.png: no such file"),
    (["maps", "--camera", "missing.toml"], "missing.toml: no such file"),
])
def test_file_commands_fail_cleanly(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
