"""What a depth map is written as: depth EXR (float32, the view in the metadata, OpenImageIO), a coloured point
cloud (PLY through quadproj.io), a depth picture with a colour bar (matplotlib: quadproj[plots])."""
import json
from pathlib import Path

import numpy as np

from ..core.array_types import FloatArray
from ..core.errors import InputError
from ..io.points import write_points
from ..maps.exr_files import read_exr, write_exr
from ..maps.views import _View
from .sweep import SweepResult
from .view_rays import depth_name

VIEW_ATTRIBUTE = "quadproj:view"
"""The EXR header attribute holding the view as JSON (its class, size, R, centre and its own fields)."""


def view_metadata(view: _View) -> dict:
    """The view as plain data: {"type": class name, "width", "height", "R", "center", and K / lon_range / ...}."""
    data = {"type": type(view).__name__, "depth": depth_name(view)}
    for name, value in vars(view).items():
        data[name] = np.asarray(value).tolist() if not isinstance(value, (int, float)) else value
    return data


DEPTH_CONVENTION = ("quadproj stereo depth: Z = depth in metres (z in the view frame for a PerspectiveView, distance "
                    "from the view centre otherwise), NaN where undetermined; confidence = the cost margin")
DEPTH_CHANNELS = ("Z", "confidence")


def write_depth_exr(path, result: SweepResult, view: _View) -> None:
    """``result``'s depth (channel Z, metres, NaN where undetermined) and confidence as a float32 EXR
    (quadproj.maps.exr_files.write_exr), the view (view_metadata, JSON) in the header attribute VIEW_ATTRIBUTE."""
    pixels = np.dstack([result.depth, result.confidence])
    write_exr(path, pixels, DEPTH_CHANNELS, {"quadproj:convention": DEPTH_CONVENTION,
                                             VIEW_ATTRIBUTE: json.dumps(view_metadata(view))})


def read_depth_exr(path) -> tuple[FloatArray, FloatArray, dict]:
    """(depth (h, w), confidence (h, w), the view as view_metadata's dict) of a file of write_depth_exr; a
    MapFileError (a ValueError) for any other file."""
    pixels, view = read_exr(path, DEPTH_CHANNELS, DEPTH_CONVENTION, VIEW_ATTRIBUTE)
    return pixels[..., 0], pixels[..., 1], view


def write_point_cloud(path, result: SweepResult) -> int:
    """The determined pixels' world points and colours (8 bits, from 0..1) as a point cloud (.ply, .npy, ...,
    quadproj.io.points); returns the number of points."""
    keep = result.valid
    colours = result.colors[keep][:, :3]
    if colours.shape[1] == 1:
        colours = np.repeat(colours, 3, axis=1)
    colours = np.clip(np.round(np.nan_to_num(colours) * 255), 0, 255).astype(np.uint8)
    write_points(path, result.points[keep], colours)
    return int(keep.sum())


def depth_picture(path, depth: FloatArray, *, title: str = "depth", label: str = "depth (m)",
                  vmin: float | None = None, vmax: float | None = None, cmap: str = "viridis") -> None:
    """A PNG of ``depth`` (h, w) with a colour bar labelled ``label``; NaN pixels grey."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise InputError("depth pictures need matplotlib: pip install 'quadproj[plots]'") from None
    colours = plt.get_cmap(cmap).with_extremes(bad="0.6")
    height, width = depth.shape
    fig, ax = plt.subplots(figsize=(4.0 + 1.2, 4.0 * height / width + 0.6))
    shown = ax.imshow(np.ma.masked_invalid(depth), cmap=colours, vmin=vmin, vmax=vmax, interpolation="nearest")
    ax.set_title(title)
    ax.set_axis_off()
    fig.colorbar(shown, ax=ax, label=label)
    fig.tight_layout()
    fig.savefig(Path(path), dpi=100)
    plt.close(fig)
