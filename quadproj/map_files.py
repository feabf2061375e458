"""Remap maps as OpenEXR files through OpenImageIO: float32 channels map_x, map_y, valid, with metadata.

EXR keeps no double arrays, so the description of the camera, view and scene travels as one JSON string
attribute ("quadproj:description"), beside "quadproj:convention" and "quadproj:version".
"""
import json

import numpy as np

from .maps import RemapMaps

CONVENTION = ("cv2.remap: map_x, map_y are source pixel coordinates with (0, 0) the centre of the top-left source "
              "pixel; NaN where invalid; valid is 1 or 0")
CHANNELS = ("map_x", "map_y", "valid")


class MapFileError(ValueError):
    """A map file that cannot be used; the message names the file and the problem."""


def write_maps_exr(path, maps, description=None):
    """Write RemapMaps to an OpenEXR file (float32, 3 named channels) with a JSON ``description`` (a dict)."""
    import OpenImageIO as oiio

    from . import __version__

    if not isinstance(maps, RemapMaps):
        raise ValueError(f"maps must be a quadproj.maps.RemapMaps; got {type(maps).__name__}")
    height, width = maps.valid.shape
    spec = oiio.ImageSpec(width, height, 3, oiio.FLOAT)
    spec.channelnames = CHANNELS
    spec.attribute("quadproj:convention", CONVENTION)
    spec.attribute("quadproj:version", __version__)
    spec.attribute("quadproj:description", json.dumps(description or {}, sort_keys=True))
    pixels = np.stack([maps.map_x, maps.map_y, maps.valid.astype(np.float32)], axis=-1).astype(np.float32)
    out = oiio.ImageOutput.create(str(path))
    if out is None or not out.open(str(path), spec):
        raise MapFileError(f"{path}: cannot be written ({oiio.geterror()})")
    ok = out.write_image(pixels)
    out.close()
    if not ok:
        raise MapFileError(f"{path}: writing failed ({oiio.geterror()})")


def read_maps_exr(path):
    """Read maps written by write_maps_exr: (RemapMaps, description dict). Checks channels and convention."""
    import OpenImageIO as oiio

    image = oiio.ImageInput.open(str(path))
    if image is None:
        raise MapFileError(f"{path}: cannot be read ({oiio.geterror()})")
    spec = image.spec()
    pixels = image.read_image(oiio.FLOAT)
    image.close()
    names = tuple(spec.channelnames)
    if names != CHANNELS:
        raise MapFileError(f"{path}: channels must be {CHANNELS}; got {names}")
    if spec.getattribute("quadproj:convention") != CONVENTION:
        raise MapFileError(f"{path}: not a quadproj map file (no or another 'quadproj:convention')")
    try:
        description = json.loads(spec.getattribute("quadproj:description") or "{}")
    except json.JSONDecodeError as exc:
        raise MapFileError(f"{path}: 'quadproj:description' is not JSON ({exc})") from None
    valid = pixels[..., 2] > 0.5
    return RemapMaps(pixels[..., 0].copy(), pixels[..., 1].copy(), valid), description
