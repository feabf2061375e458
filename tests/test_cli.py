"""The command line, end to end in-process."""
import pytest

from quadproj.cli import main


def test_demo_prints_a_summary(capsys):
    assert main(["demo", "--points", "3000", "--device", "cpu"]) == 0
    out = capsys.readouterr().out
    assert "hyperboloid mirror" in out and "valid:" in out and "law of reflection" in out


@pytest.mark.parametrize("argv, message", [
    (["demo", "--device", "gpu"], "device must be"),
    (["demo", "--points", "0"], "--points must be at least 1"),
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
