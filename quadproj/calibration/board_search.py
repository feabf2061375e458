"""Finding a board that the direct detector misses, with no pose estimate: virtual perspective views through the
camera model onto a sphere about its approximate viewpoint, tried in turn until one shows the board.

The views (SearchViews, one per camera, reused for every image; each view's maps made when first needed) look
along directions spread over the part of the sphere the camera sees (a Fibonacci grid of axes about 36 degrees
apart, kept where the mirror's rays land), each a 100-degree square perspective view: a board up to about 60
degrees across lies whole in one of them. A perspective view undoes most of the mirror's bending whatever the
board's distance, so the sphere's radius needs to be right only roughly (the boards' distance from the mirror).
Each image tries first the view centred nearest to its texture (|Laplacian| weighting where the pixels' rays
land), then those over its most textured parts, at most TRIED, and stops at the first detection; the corners
found in the view are projected back through the model and refined in the original image (detect.py).
"""
import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..core.array_types import Device, FloatArray
from .detect import detect_in_virtual_view
from .poses import closest_point

VIEW_SIZE = 640
"""Width and height (pixels) of each search view."""
FIELD_OF_VIEW_DEG = 100.0
"""Each search view's field of view (degrees, square)."""
AXES = 32
"""Candidate view axes on the sphere (a Fibonacci grid: neighbours about 36 degrees apart)."""
TRIED = 4
"""At most this many views are tried per image: the board lies in the image's most textured parts."""
MIN_SHARE = 0.02
"""A candidate axis is kept when at least this share of the camera's sampled rays lands nearest to it."""


def fibonacci_directions(count: int) -> FloatArray:
    """(count, 3) unit vectors spread evenly over the sphere."""
    k = np.arange(count) + 0.5
    z = 1 - 2 * k / count
    azimuth = np.pi * (1 + 5 ** 0.5) * k
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(azimuth), r * np.sin(azimuth), z])


def _looking_along(forward: FloatArray) -> FloatArray:
    """R (world -> view, rows right, down, forward) of a view looking along ``forward``, level with world z."""
    up = np.array([0.0, 0.0, 1.0]) if abs(forward[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    return np.stack([right, np.cross(forward, right), forward])


class SearchViews:
    """The search views of one camera for boards about ``distance`` from its approximate viewpoint (the point
    nearest to the rays of a grid of pixels 8 apart): the kept view ``axes``, which of them each sampled pixel's
    ray lands nearest to, and each view's RemapMaps, made when first needed and kept."""

    def __init__(self, camera: CatadioptricCamera, distance: float, *, device: Device = None):
        from ..maps import SceneSphere

        width, height = camera.camera.width, camera.camera.height
        u, v = np.meshgrid(np.arange(0, width, 8.0), np.arange(0, height, 8.0))
        rays = camera.backproject(np.column_stack([u.ravel(), v.ravel()]), device=device)
        origins, directions = rays.origins[rays.valid], rays.directions[rays.valid]
        if len(origins) < 10:
            raise ValueError("the camera's image shows (almost) no mirror: no view to search for a board in")
        self.camera, self.device = camera, device
        self.center = closest_point(origins, directions)
        self.sphere = SceneSphere(distance, self.center)
        landing = origins + self.sphere.distance(origins, directions)[:, None] * directions - self.center
        axes = fibonacci_directions(AXES)
        nearest = np.argmax(landing @ axes.T, axis=1)
        kept = np.flatnonzero(np.bincount(nearest, minlength=AXES) >= MIN_SHARE * len(landing))
        self.axes = axes[kept]
        self.samples = np.column_stack([u.ravel(), v.ravel()]).astype(int)[rays.valid]
        self.landing = landing / np.linalg.norm(landing, axis=1, keepdims=True)
        self.sample_view = np.argmax(landing @ self.axes.T, axis=1)
        self._views: dict = {}

    def view(self, k: int):
        """(PerspectiveView, RemapMaps) of view ``k``."""
        from ..maps import remap_maps
        from ..maps.views import PerspectiveView

        if k not in self._views:
            f = VIEW_SIZE / 2 / np.tan(np.radians(FIELD_OF_VIEW_DEG) / 2)
            K = np.array([[f, 0, (VIEW_SIZE - 1) / 2], [0, f, (VIEW_SIZE - 1) / 2], [0, 0, 1]])
            view = PerspectiveView(VIEW_SIZE, VIEW_SIZE, R=_looking_along(self.axes[k]), center=self.center, K=K)
            self._views[k] = view, remap_maps(self.camera, view, self.sphere, device=self.device)
        return self._views[k]

    def by_texture(self, grey: np.ndarray) -> FloatArray:
        """The views' indices in the order to try for ``grey``: first the one whose axis is nearest to the
        texture's centroid (|Laplacian| at the sampled pixels, weighting where their rays land: one board in an
        image lies around it), then the others by the texture their part of the image holds; views over plain
        image left out."""
        import cv2

        texture = np.abs(cv2.Laplacian(cv2.GaussianBlur(grey, (5, 5), 0), cv2.CV_32F))
        weight = texture[self.samples[:, 1], self.samples[:, 0]].astype(np.float64)
        score = np.bincount(self.sample_view, weight, minlength=len(self.axes))
        order = [k for k in np.argsort(score)[::-1] if score[k] > 0]
        if not order:
            return np.array([], dtype=int)
        centroid = int(np.argmax(self.axes @ (weight @ self.landing)))
        return np.array([centroid] + [k for k in order if k != centroid])


def search_board(grey: np.ndarray, board, views: SearchViews):
    """Corners (rows, columns, 2) in the original uint8 image ``grey`` (unrefined), from the first search view
    of the TRIED most textured that shows the whole board; None where none does."""
    for k in views.by_texture(grey)[:TRIED]:
        view, maps = views.view(k)
        grid = detect_in_virtual_view(grey, board, views.camera, view, views.sphere, maps, views.device)
        if grid is not None and np.all(np.isfinite(grid)):
            return grid
    return None
