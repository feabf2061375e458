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
