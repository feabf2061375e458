"""Example mirror rigs for stereo (tests, docs/stereo.md, bench/bench_stereo.py): one pinhole at the world
origin looking along +z (OpenCV: x right, y down) at several mirrors; they reflect the scene behind and around
the camera (z < 0). Each comes with a reference view between the mirrors looking back (-z) at that scene."""
import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..camera.rig import CatadioptricRig
from ..geometry.mirror import Mirror
from ..geometry.pinhole import PinholeCamera
from ..maps.views import PerspectiveView

LOOK_BACK = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
"""R of a view looking along world -z (x right, y down in the image: right x down = forward)."""


def _pinhole(width, height, focal):
    K = np.array([[focal, 0.0, (width - 1) / 2], [0.0, focal, (height - 1) / 2], [0.0, 0.0, 1.0]])
    return PinholeCamera(K, width, height)


def axis_rotation(axis) -> np.ndarray:
    """A rotation (3, 3) whose third column (the mirror's +z in the world) is ``axis`` normalised."""
    z = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    x = np.cross([0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def four_balls(*, width: int = 1024, height: int = 768, focal: float = 700.0, radius: float = 0.15,
               spacing: float = 0.2, distance: float = 0.6) -> CatadioptricRig:
    """Four spherical mirrors of ``radius`` metres at (+-spacing, +-spacing, distance)."""
    pinhole = _pinhole(width, height, focal)
    centres = [(sx * spacing, sy * spacing, distance) for sx in (-1, 1) for sy in (-1, 1)]
    return CatadioptricRig([CatadioptricCamera(Mirror.sphere(radius), pinhole, mirror_t=c) for c in centres])


def off_axis_hyperboloids(*, width: int = 1024, height: int = 768, focal: float = 700.0, count: int = 3,
                          spacing: float = 0.25, distance: float = 0.6, tilt_degrees: float = 15.0
                          ) -> CatadioptricRig:
    """``count`` hyperbolic mirrors (upper sheet of z^2/a^2 - r^2/b^2 = 1 moved so that its vertex is at the
    mirror origin, a = 0.1, b = 0.12, rim 0.04 m behind the vertex) on a circle of ``spacing`` metres about the
    optical axis at ``distance``, each axis tilted ``tilt_degrees`` away from the line to the camera: the camera
    is at neither focus (non-central)."""
    pinhole = _pinhole(width, height, focal)
    cameras = []
    for k in range(count):
        angle = 2 * np.pi * k / count + np.pi / 2
        centre = np.array([spacing * np.cos(angle), spacing * np.sin(angle), distance])
        outward = np.array([np.cos(angle), np.sin(angle), 0.0])
        tilt = np.radians(tilt_degrees)
        axis = np.cos(tilt) * centre / np.linalg.norm(centre) + np.sin(tilt) * outward
        mirror = Mirror.hyperboloid(0.1, 0.12, center_z=-0.1, sheet="upper", z_rim=0.04)
        cameras.append(CatadioptricCamera(mirror, pinhole, mirror_R=axis_rotation(axis), mirror_t=centre))
    return CatadioptricRig(cameras)


def view_behind(rig: CatadioptricRig, *, width: int = 96, height: int = 72, fov_degrees: float = 60.0
                ) -> PerspectiveView:
    """A PerspectiveView at the mirrors' centroid looking back along -z (behind the camera)."""
    centre = np.mean([camera.mirror_t for camera in rig.mirrors], axis=0)
    focal = (width / 2) / np.tan(np.radians(fov_degrees) / 2)
    K = np.array([[focal, 0.0, (width - 1) / 2], [0.0, focal, (height - 1) / 2], [0.0, 0.0, 1.0]])
    return PerspectiveView(width, height, R=LOOK_BACK, center=centre, K=K)
