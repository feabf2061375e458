"""The text of camera files (quadproj/camera/toml_text.py): one matrix row a line, vectors on one line, and every
float read back bit for bit by tomllib, the reference reader; old tomli-w files still load."""
import math
import struct
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from quadproj import CameraFileError, CatadioptricCamera, CatadioptricRig, Mirror, PinholeCamera
from quadproj.camera.files import CONVENTIONS, FORMAT, UNITS, VERSION, camera_equal, load_camera, save_camera
from quadproj.camera.toml_text import dumps
from quadproj.cli.demo import default_camera
from quadproj.geometry.pinhole import rodrigues

AWKWARD = [1e-300, -0.0, 0.1 + 0.2, 5e-324, 1e-5, 1.7976931348623157e308, 1 / 3, 2.0 ** 60, -123456.789e-17]


def bits(value):
    """``value`` with every float replaced by its 8 bytes (so -0.0 != 0.0 and equal means bit for bit)."""
    if isinstance(value, float):
        return struct.pack(">d", value)
    if isinstance(value, dict):
        return {k: bits(v) for k, v in value.items()}
    if isinstance(value, list):
        return [bits(v) for v in value]
    return value


def awkward_camera():
    K = [[330.0 + 1e-13, 1e-300, 0.1 + 0.2], [-0.0, 1e300, -0.0], [0.0, -0.0, 1.0]]
    pin = PinholeCamera(K, 8, 6, dist=AWKWARD[:5], R=rodrigues([0.1, 0.2, 0.3]), t=[0.1 + 0.2, -0.0, 1e-300])
    mirror = Mirror(1 / 3, -0.0, 0.1 + 0.2, z_min=-math.inf, z_max=1e-300)
    return CatadioptricCamera(mirror, pin, rodrigues([-0.0, 1e-300, 2.5]), [5e-324, -0.0, 1.7976931348623157e308])


def awkward_rig():
    base = awkward_camera()
    other = CatadioptricCamera(Mirror(-0.64, 1e-300, -0.64, z_min=-3.0, z_max=0.0), base.camera,
                               rodrigues([0.0, 0.0, 0.1 + 0.2]), AWKWARD[6:9])
    return CatadioptricRig([base, other, CatadioptricCamera(Mirror.sphere(0.1 + 0.2), base.camera)])


def expected_document(camera):
    """What the file must hold, taken from the camera's own arrays (not from the writer's document)."""
    mirrors = camera.mirrors if isinstance(camera, CatadioptricRig) else [camera]
    pin = mirrors[0].camera
    return {"camera": {"width": pin.width, "height": pin.height, "K": pin.K.tolist(), "dist": pin.dist.tolist(),
                       "R": pin.R.tolist(), "t": pin.t.tolist()},
            "mirrors": [{"A": m.mirror.A, "B": m.mirror.B, "C": m.mirror.C, "z_min": m.mirror.z_min,
                         "z_max": m.mirror.z_max, "kind": m.mirror.kind, "R": m.mirror_R.tolist(),
                         "t": m.mirror_t.tolist()} for m in mirrors]}


@pytest.mark.parametrize("make", [awkward_camera, awkward_rig, default_camera])
def test_written_files_parse_with_tomllib_to_exactly_the_saved_values(tmp_path, make):
    camera = make()
    save_camera(tmp_path / "c.toml", camera)
    with open(tmp_path / "c.toml", "rb") as handle:
        document = tomllib.load(handle)
    assert [document.pop(key) for key in ("format", "version", "units", "conventions")] == [FORMAT, VERSION, UNITS,
                                                                                             CONVENTIONS]
    assert bits(document) == bits(expected_document(camera))
    loaded = load_camera(tmp_path / "c.toml")
    assert type(loaded) is type(camera) and camera_equal(loaded, camera)
    assert bits(expected_document(loaded)) == bits(expected_document(camera))


finite_or_infinite = st.floats(allow_nan=False, allow_infinity=True)


@settings(max_examples=200, deadline=None)
@given(vector=st.lists(finite_or_infinite, max_size=6), matrix=st.lists(st.lists(finite_or_infinite, min_size=1,
                                                                                   max_size=4), min_size=1, max_size=4),
       number=finite_or_infinite, integer=st.integers(-2 ** 63, 2 ** 63 - 1), text=st.text(max_size=20))
def test_any_float_reads_back_bit_for_bit(vector, matrix, number, integer, text):
    document = {"n": number, "i": integer, "s": text, "table": {"v": vector, "m": matrix},
                "rows": [{"m": matrix}, {"v": vector, "n": number}]}
    written = dumps(document)
    assert bits(tomllib.loads(written)) == bits(document)
    assert written.count("\n") == 16 + 2 * len(matrix)  # a matrix row a line, everything else on one


def test_layout_one_row_a_line():
    text = (Path(resources.files("quadproj")) / "data" / "default_camera.toml").read_text()
    assert "K = [\n    [330.0, 0.0, 399.5],\n    [0.0, 330.0, 299.5],\n    [0.0, 0.0, 1.0],\n]\n" in text
    assert "\ndist = [-0.05, 0.01, 0.0, 0.0, 0.0]\n" in text and "\nt = [-0.05, 0.02, 1.0]\n" in text
    assert len(text.splitlines()) == 34  # tomli-w wrote 84


def test_the_shipped_default_camera_is_a_fresh_save(tmp_path):
    save_camera(tmp_path / "default.toml", default_camera())
    shipped = (Path(resources.files("quadproj")) / "data" / "default_camera.toml").read_bytes()
    assert (tmp_path / "default.toml").read_bytes() == shipped


def test_files_written_by_tomli_w_still_load():
    """The seventeen-lines-a-matrix layout that tomli-w wrote before (tests/data/camera_written_by_tomli_w.toml)."""
    old = Path(__file__).parent / "data" / "camera_written_by_tomli_w.toml"
    assert "K = [\n    [\n        330.0,\n" in old.read_text()
    camera = load_camera(old)
    assert camera_equal(camera, default_camera())
    assert bits(expected_document(camera)) == bits(expected_document(default_camera()))


@pytest.mark.parametrize("spoil, message", [
    (lambda c: c.camera.K.__setitem__((0, 2), np.nan), r"\[camera\]: K must be"),
    (lambda c: c.camera.dist.__setitem__(1, np.inf), r"\[camera\]: dist must be 4 or 5 finite numbers"),
    (lambda c: c.camera.t.__setitem__(2, -np.inf), r"\[camera\]: t must be finite"),
    (lambda c: c.mirror_t.__setitem__(0, np.nan), r"\[\[mirrors\]\] #0: mirror_t must be finite"),
    (lambda c: object.__setattr__(c.mirror, "z_max", np.nan), r"\[\[mirrors\]\] #0: z_max must be a number or"),
])
def test_what_the_loader_refuses_is_not_saved(tmp_path, spoil, message):
    camera = default_camera()
    spoil(camera)
    with pytest.raises(CameraFileError, match=rf"^{tmp_path / 'c.toml'} \(not written\): {message}"):
        save_camera(tmp_path / "c.toml", camera)
    assert not (tmp_path / "c.toml").exists()


def test_the_text_writer_refuses_nan_and_other_values():
    with pytest.raises(ValueError, match=r"^camera\.K is NaN, which a camera file cannot hold$"):
        dumps({"camera": {"K": [[1.0, math.nan]]}})
    with pytest.raises(ValueError, match=r"^mirrors\[1\]\.A is NaN"):
        dumps({"mirrors": [{"A": 1.0}, {"A": -math.nan}]})
    with pytest.raises(TypeError, match="got dict"):
        dumps({"camera": {"nested": {"x": 1.0}}})
    with pytest.raises(ValueError, match="bare TOML keys"):
        dumps({"two words": 1})
    assert dumps({"z_min": -math.inf, "z_max": math.inf}) == "z_min = -inf\nz_max = inf\n"
