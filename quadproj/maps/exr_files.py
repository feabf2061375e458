"""Remap maps as OpenEXR files through OpenImageIO: float32 channels map_x, map_y, valid, with metadata.

EXR keeps no double arrays, so the description of the camera, view and scene travels as one JSON string
attribute ("quadproj:description"), beside "quadproj:convention" and "quadproj:version". ``write_exr`` and
``read_exr`` are the shared parts, also used for forward lookup tables (quadproj.maps.lut).
"""
import json

import numpy as np

from .remap import RemapMaps

CONVENTION = ("cv2.remap: map_x, map_y are source pixel coordinates with (0, 0) the centre of the top-left source "
              "pixel; NaN where invalid; valid is 1 or 0")
CHANNELS = ("map_x", "map_y", "valid")


class MapFileError(ValueError):
    """A map file that cannot be used; the message names the file and the problem."""


def write_exr(path, pixels, channels, attributes):
    """Write ``pixels`` (H, W, len(channels)) as float32 OpenEXR with named ``channels`` and string ``attributes``
    (a dict name -> str); quadproj:version is added."""
    import OpenImageIO as oiio

    from ..core.version import __version__

    pixels = np.ascontiguousarray(pixels, dtype=np.float32)
    height, width = pixels.shape[:2]
    spec = oiio.ImageSpec(width, height, len(channels), oiio.FLOAT)
    spec.channelnames = tuple(channels)
    spec.attribute("quadproj:version", __version__)
    for name, value in attributes.items():
        spec.attribute(name, str(value))
    out = oiio.ImageOutput.create(str(path))
    if out is None or not out.open(str(path), spec):
        raise MapFileError(f"{path}: cannot be written ({oiio.geterror()})")
    ok = out.write_image(pixels)
    out.close()
    if not ok:
        raise MapFileError(f"{path}: writing failed ({oiio.geterror()})")


def read_exr(path, channels, convention, json_attribute):
    """Read a file written by write_exr: (pixels (H, W, C) float32, the JSON attribute as a dict). Checks the
    channel names and the 'quadproj:convention' attribute, naming the file in every error."""
    import OpenImageIO as oiio

    image = oiio.ImageInput.open(str(path))
    if image is None:
        raise MapFileError(f"{path}: cannot be read ({oiio.geterror()})")
    spec = image.spec()
    pixels = image.read_image(oiio.FLOAT)
    image.close()
    names = tuple(spec.channelnames)
    if names != tuple(channels):
        raise MapFileError(f"{path}: channels must be {tuple(channels)}; got {names}")
    if spec.getattribute("quadproj:convention") != convention:
        raise MapFileError(f"{path}: not a quadproj file of this kind (no or another 'quadproj:convention')")
    try:
        meta = json.loads(spec.getattribute(json_attribute) or "{}")
    except json.JSONDecodeError as exc:
        raise MapFileError(f"{path}: '{json_attribute}' is not JSON ({exc})") from None
    return pixels.reshape(spec.height, spec.width, len(names)), meta


def write_maps_exr(path, maps, description=None):
    """Write RemapMaps to an OpenEXR file (float32, 3 named channels) with a JSON ``description`` (a dict)."""
    if not isinstance(maps, RemapMaps):
        raise ValueError(f"maps must be a quadproj.maps.remap.RemapMaps; got {type(maps).__name__}")
    pixels = np.stack([maps.map_x, maps.map_y, maps.valid.astype(np.float32)], axis=-1)
    write_exr(path, pixels, CHANNELS, {"quadproj:convention": CONVENTION,
                                       "quadproj:description": json.dumps(description or {}, sort_keys=True)})


def read_maps_exr(path):
    """Read maps written by write_maps_exr: (RemapMaps, description dict). Checks channels and convention."""
    pixels, description = read_exr(path, CHANNELS, CONVENTION, "quadproj:description")
    valid = pixels[..., 2] > 0.5
    return RemapMaps(pixels[..., 0].copy(), pixels[..., 1].copy(), valid), description
