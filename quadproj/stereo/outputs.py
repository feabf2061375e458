"""What a depth map is written as: depth EXR (float32, the view in the metadata, OpenImageIO), a coloured point
cloud (PLY through quadproj.io), a depth picture with a colour bar (matplotlib: quadproj[plots])."""
import json
from pathlib import Path

import numpy as np

from ..core.array_types import FloatArray
from ..core.errors import InputError
from ..io.points import write_points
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


def write_depth_exr(path, result: SweepResult, view: _View) -> None:
    """``result``'s depth (channel Z, metres, NaN where undetermined) and confidence as a float32 EXR, the view
    (view_metadata, JSON) in the header attribute VIEW_ATTRIBUTE."""
    import OpenImageIO as oiio

    from ..io.oiio_errors import oiio_error

    pixels = np.dstack([result.depth, result.confidence]).astype(np.float32)
    spec = oiio.ImageSpec(view.width, view.height, 2, oiio.FLOAT)
    spec.channelnames = ("Z", "confidence")
    spec.attribute(VIEW_ATTRIBUTE, json.dumps(view_metadata(view)))
    output = oiio.ImageOutput.create(str(path))
    if output is None or not output.open(str(path), spec):
        raise InputError(f"{path}: cannot be written as EXR ({oiio_error(output)})")
    ok = output.write_image(pixels)
    output.close()
    if not ok:
        raise InputError(f"{path}: cannot be written ({oiio_error(output)})")


def read_view_metadata(path) -> dict:
    """The view written by write_depth_exr into ``path``'s header (a dict as view_metadata)."""
    import OpenImageIO as oiio

    source = oiio.ImageInput.open(str(path))
    if source is None:
        raise InputError(f"{path}: cannot be read ({oiio.geterror()})")
    text = source.spec().getattribute(VIEW_ATTRIBUTE)
    source.close()
    if text is None:
        raise InputError(f"{path}: has no {VIEW_ATTRIBUTE} attribute (not written by quadproj stereo)")
    return json.loads(text)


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
