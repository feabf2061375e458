"""The reference view's rays scaled to its depth convention: z in the view frame for a PerspectiveView, the
distance from the view's centre for every other view (panoramas)."""
import numpy as np

from ..core.array_types import BoolArray, FloatArray
from ..maps.views import PerspectiveView, _View


def depth_rays(view: _View) -> tuple[FloatArray, BoolArray]:
    """(rays (h * w, 3) world, seen (h * w,)): view.center + depth * rays[p] is the scene point of pixel p (rows
    first) at ``depth``; NaN rows where the pixel sees nothing."""
    directions, seen = view.directions(view.pixel_grid(np.arange(view.height)))
    if isinstance(view, PerspectiveView):
        forward = view.R[2]  # the view's +z in world coordinates
        directions = directions / (directions @ forward)[:, None]
    rays = np.where(seen[:, None], directions, np.nan)
    return rays, seen


def depth_name(view: _View) -> str:
    """What the view's depth means, for metadata and pictures."""
    return "z in the view frame" if isinstance(view, PerspectiveView) else "distance from the view centre"
