"""Remap maps as OpenEXR files through OpenImageIO: float32 channels map_x, map_y, valid, with metadata.

EXR keeps no double arrays, so the description of the camera, view and scene travels as one JSON string
attribute ("quadproj:description"), beside "quadproj:convention" and "quadproj:version". The description's
"source_size" [width, height] is the size of the source image the maps sample (files before it have none). ``write_exr`` and
``read_exr`` are the shared parts, also used for forward lookup tables (quadproj.maps.lut).
"""
import json
from typing import Any

import numpy as np

from ..core.array_types import PathLike
from ..core.errors import InputError
from ..io.oiio_errors import oiio_error
from .remap import RemapMaps

CONVENTION = ("cv2.remap: map_x, map_y are source pixel coordinates with (0, 0) the centre of the top-left source "
              "pixel; NaN where invalid; valid is 1 or 0")
CHANNELS = ("map_x", "map_y", "valid")


class MapFileError(InputError):
    """A map file that cannot be used; the message names the file and the problem (an InputError, so a
    ValueError)."""


def _text_attribute(spec, name):
    """The string attribute ``name`` of an ImageSpec, or None when it is missing or not a string."""
    try:
        value = spec.getattribute(name)
    except UnicodeDecodeError:
        return None
    return value if isinstance(value, str) else None


def open_exr(path, width, height, channels, attributes):
    """An OpenImageIO ImageOutput open on ``path`` for a float32 OpenEXR of ``width`` x ``height`` pixels with
    named ``channels`` and string ``attributes`` (a dict name -> str; quadproj:version is added). The caller
    writes the pixels (whole, or scanlines top to bottom: quadproj.dask.maps) and closes it."""
    import OpenImageIO as oiio

    from ..core.version import __version__

    spec = oiio.ImageSpec(width, height, len(channels), oiio.FLOAT)
    spec.channelnames = tuple(channels)
    spec.attribute("quadproj:version", __version__)
    for name, value in attributes.items():
        spec.attribute(name, str(value))
    out = oiio.ImageOutput.create(str(path))
    if out is None or not out.open(str(path), spec):
        raise MapFileError(f"{path}: cannot be written ({oiio_error(out)})")
    return out


def write_exr(path, pixels, channels, attributes):
    """Write ``pixels`` (H, W, len(channels)) as float32 OpenEXR with named ``channels`` and string ``attributes``
    (a dict name -> str); quadproj:version is added."""
    pixels = np.ascontiguousarray(pixels, dtype=np.float32)
    out = open_exr(path, pixels.shape[1], pixels.shape[0], channels, attributes)
    ok = out.write_image(pixels)
    out.close()
    if not ok:
        raise MapFileError(f"{path}: writing failed ({oiio_error(out)})")


def read_exr(path, channels, convention, json_attribute):
    """Read a file written by write_exr: (pixels (H, W, C) float32, the JSON attribute as a dict). Checks the
    channel names, the 'quadproj:convention' attribute and the JSON (a dict) before it reads the pixels; a file
    that cannot be opened or read to the end (missing, not an image, truncated, corrupt) is a MapFileError too,
    naming the file."""
    import OpenImageIO as oiio

    image = oiio.ImageInput.open(str(path))
    if image is None:
        raise MapFileError(f"{path}: cannot be read ({oiio_error()})")
    try:
        spec = image.spec()
        names = tuple(spec.channelnames)
        if names != tuple(channels):
            raise MapFileError(f"{path}: channels must be {tuple(channels)}; got {names}")
        if _text_attribute(spec, "quadproj:convention") != convention:
            raise MapFileError(f"{path}: not a quadproj file of this kind (no or another 'quadproj:convention')")
        try:
            meta = json.loads(_text_attribute(spec, json_attribute) or "{}")
        except json.JSONDecodeError as exc:
            raise MapFileError(f"{path}: '{json_attribute}' is not JSON ({exc})") from None
        if not isinstance(meta, dict):
            raise MapFileError(f"{path}: '{json_attribute}' must be a JSON object; got {type(meta).__name__}")
        pixels = image.read_image(oiio.FLOAT)
        if pixels is None or image.has_error:
            raise MapFileError(f"{path}: cannot be read to the end (truncated or corrupt: {oiio_error(image)})")
    finally:
        image.close()
    return np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, len(names)), meta


def write_maps_exr(path: PathLike, maps: RemapMaps, description: dict[str, Any] | None = None,
                   source_size: tuple[int, int] | None = None) -> None:
    """Write RemapMaps to an OpenEXR file (float32, 3 named channels) with a JSON ``description`` (a dict);
    ``source_size`` (width, height), pixels, of the image the maps sample is recorded in it as "source_size"."""
    if not isinstance(maps, RemapMaps):
        raise ValueError(f"maps must be a quadproj.maps.remap.RemapMaps; got {type(maps).__name__}")
    write_exr(path, maps_pixels(maps), CHANNELS, maps_attributes(description, source_size))


def maps_attributes(description=None, source_size=None):
    """The EXR attributes of a map file: the convention and the JSON ``description`` with ``source_size``."""
    description = dict(description or {})
    if source_size is not None:
        description["source_size"] = _checked_size(source_size, "source_size", ValueError)
    return {"quadproj:convention": CONVENTION, "quadproj:description": json.dumps(description, sort_keys=True)}


def maps_pixels(maps):
    """(H, W, 3) float32 channels map_x, map_y, valid (1 or 0) of RemapMaps (or of a tile of them)."""
    return np.stack([maps.map_x, maps.map_y, maps.valid.astype(np.float32)], axis=-1)


def read_maps_exr(path: PathLike) -> tuple[RemapMaps, dict[str, Any]]:
    """Read maps written by write_maps_exr: (RemapMaps, description dict). Checks channels and convention, that
    the pixels keep it: valid 1 or 0, map_x and map_y finite where valid, and a recorded source size."""
    pixels, description = read_exr(path, CHANNELS, CONVENTION, "quadproj:description")
    map_x, map_y, flag = np.moveaxis(pixels, -1, 0)
    valid = flag == 1
    wrong = ((flag != 0) & ~valid) | (valid & ~(np.isfinite(map_x) & np.isfinite(map_y)))
    if wrong.any():
        row, column = np.argwhere(wrong)[0]
        raise MapFileError(f"{path}: {wrong.sum():,} pixels break the convention (valid 1 with finite map_x and "
                           f"map_y, or 0), the first at row {row}, column {column}: {pixels[row, column].tolist()}")
    source_size(description, path)
    return RemapMaps(map_x.copy(), map_y.copy(), valid), description


def source_size(description, path):
    """(width, height) of the source image recorded in a map file's ``description``; None in a file written
    before quadproj recorded it. A MapFileError naming ``path`` when it is not two whole numbers >= 1."""
    if "source_size" not in description:
        return None
    return tuple(_checked_size(description["source_size"], f"{path}: 'source_size'", MapFileError))


def _checked_size(size, what, error):
    """[width, height] as two ints >= 1, else ``error`` naming ``what``."""
    if (not isinstance(size, (list, tuple, np.ndarray)) or len(size) != 2
            or not all(isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n >= 1 for n in size)):
        raise error(f"{what} must be [width, height], two whole numbers >= 1; got {size!r}")
    return [int(n) for n in size]
