"""Synthetic scenes with ground truth for stereo: textured planes and spheres, rendered through a mirror rig by
backward tracing (quadproj.maps.scene_render: each pixel's reflected ray to the scene, no root finding), and the
true depth of every pixel of a reference view.

The texture is solid (a function of the 3D point, world, metres), so one texture paints every surface of a scene
and the colour of a point does not depend on which surface or mirror shows it.
"""
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..camera.rig import CatadioptricRig
from ..core.array_types import Device, Float32Array, FloatArray
from ..maps.remap import ScenePlane, SceneSphere
from ..maps.scene_render import trace_camera
from ..maps.views import _View
from .view_rays import depth_rays


@dataclass
class SolidTexture:
    """Colours (N, 3) in 0..1 of world points (N, 3), metres: a sum of ``waves`` cosines with random directions
    and wavelengths from ``shortest`` to ``longest`` metres (seeded by ``seed``), one set per channel; contrast
    at every scale between, so that a correlation window finds it at any distance."""

    shortest: float = 0.06
    longest: float = 0.6
    waves: int = 24
    seed: int = 0
    _frequencies: FloatArray = field(init=False, repr=False)
    _phases: FloatArray = field(init=False, repr=False)

    def __post_init__(self):
        if not 0 < self.shortest <= self.longest:
            raise ValueError(f"need 0 < shortest <= longest (metres); got {self.shortest}, {self.longest}")
        rng = np.random.default_rng(self.seed)
        directions = rng.normal(size=(3, self.waves, 3))
        directions /= np.linalg.norm(directions, axis=-1, keepdims=True)
        wavelengths = np.exp(rng.uniform(np.log(self.shortest), np.log(self.longest), size=(3, self.waves, 1)))
        self._frequencies = 2 * np.pi * directions / wavelengths
        self._phases = rng.uniform(0, 2 * np.pi, size=(3, self.waves))

    def __call__(self, points: FloatArray) -> FloatArray:
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        waves = np.cos(np.einsum("nk,cwk->ncw", points, self._frequencies) + self._phases)
        return 0.5 + 0.5 * np.tanh(1.5 * waves.sum(axis=-1) / np.sqrt(self.waves))


class SceneBall(SceneSphere):
    """A ball of ``radius`` about ``center`` (world, metres) seen from outside: the near intersection (its parent
    SceneSphere is an environment seen from inside: the far one)."""

    def distance(self, origin, directions, rows=None):
        """Ray parameter t > 0 (N,) of the first hit from outside, NaN where the ray misses (or starts inside)."""
        oc = np.asarray(origin, dtype=np.float64) - self.center
        b = np.sum(directions * oc, axis=-1)
        disc = b * b - (np.sum(oc * oc, axis=-1) - self.radius ** 2)
        with np.errstate(invalid="ignore"):
            t = -b - np.sqrt(disc)
        return np.where((disc >= 0) & (t > 0), t, np.nan)


@dataclass
class Scene:
    """Scene surfaces (quadproj.maps.remap ScenePlane / SceneSphere, or anything with ``distance``) painted with
    ``texture``; a ray sees the nearest. Itself a scene surface (``distance``), so remap_maps and the renders of
    quadproj.maps take it."""

    surfaces: Sequence
    texture: SolidTexture = field(default_factory=SolidTexture)

    def distance(self, origin, directions, rows=None):
        """Ray parameter t (N,) of the nearest surface the rays meet (metres), NaN where they meet none."""
        ts = np.stack([surface.distance(origin, directions, rows) for surface in self.surfaces])
        with np.errstate(invalid="ignore"):
            return np.where(np.all(np.isnan(ts), axis=0), np.nan, np.nanmin(np.where(np.isnan(ts), np.inf, ts), 0))

    def render(self, rig: CatadioptricRig, *, samples: int = 2, device: Device = None) -> Float32Array:
        """The rig's image (H, W, 3) float32 of the scene, ``samples`` x ``samples`` rays a pixel: each mirror
        traced backwards (trace_camera) and the mirrors' images added (they show disjoint pixels: a rig's mirrors
        do not hide one another); 0 where no mirror, or no surface, is seen."""
        return sum(trace_camera(camera, self, self.texture, samples=samples, device=device)
                   for camera in rig.mirrors)

    def depth(self, view: _View) -> FloatArray:
        """The true depth (h, w) of every pixel of ``view`` (z in the view frame for a PerspectiveView, distance
        from its centre for the others), NaN where the pixel sees no surface."""
        rays, _seen = depth_rays(view)
        length = np.linalg.norm(rays, axis=1)
        t = self.distance(view.center, rays / length[:, None])
        return (t / length).reshape(view.height, view.width)

    def points(self, view: _View) -> FloatArray:
        """The true scene point (h, w, 3) world of every pixel of ``view``; NaN where it sees none."""
        rays, _seen = depth_rays(view)
        return (view.center + self.depth(view).reshape(-1, 1) * rays).reshape(view.height, view.width, 3)


def tilted_wall_and_ball(center, forward, *, distance: float = 1.2, tilt_degrees: float = 25.0,
                         ball_radius: float = 0.2, texture: SolidTexture | None = None) -> Scene:
    """A plane ``distance`` metres from ``center`` (world) along ``forward``, tilted by ``tilt_degrees`` about
    an axis across it, and a ball half-way between, off to one side: depths vary across a view that looks along
    ``forward`` from ``center``."""
    center = np.asarray(center, dtype=np.float64)
    forward = np.asarray(forward, dtype=np.float64) / np.linalg.norm(forward)
    side = np.cross(forward, [0.0, 0.0, 1.0] if abs(forward[2]) < 0.9 else [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    tilt = np.radians(tilt_degrees)
    normal = np.cos(tilt) * forward + np.sin(tilt) * side
    up = np.cross(side, forward)
    wall = ScenePlane(center + distance * forward, normal)
    ball = SceneBall(ball_radius, center + 0.75 * distance * forward + 0.3 * distance * up)
    return Scene([wall, ball], texture or SolidTexture())
