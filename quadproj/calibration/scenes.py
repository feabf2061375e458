"""Synthetic calibration data: designs of an on-axis and an off-axis mirror camera, board poses that a camera
sees, and the boards' corners projected exactly (quadproj's forward projection) with optional pixel noise."""
import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..core.array_types import FloatArray
from ..geometry.mirror import Mirror
from ..geometry.pinhole import PinholeCamera
from .board import Checkerboard
from .rotations import exp_rotation, perpendicular_basis


def look_at(center: FloatArray, target: FloatArray, up: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(R, t) of an OpenCV pinhole at ``center`` looking at ``target`` (x_cam = R X + t; image up ~ ``up``)."""
    z = np.asarray(target, float) - center
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(z, x), z])
    return R, -R @ np.asarray(center, float)


def design_camera(kind: str = "on_axis") -> CatadioptricCamera:
    """A hyperbolic mirror (lower sheet, vertex at z = -1, rim at z = -3, foci at z = +-1.28) under an 800 x 600
    pinhole (f = 500 px: the mirror's rim fills the image's height) above it: "on_axis" at (0, 0, 1) looking down the axis, "off_axis" at (0.9, 0.3, 1)
    looking at (0, 0, -1.8). The pinhole is not at the focus: both are non-central; off-axis much more so."""
    mirror = Mirror.hyperboloid(1.0, 0.8, sheet="lower", z_rim=-3.0)
    K = np.array([[500.0, 0.0, 399.5], [0.0, 500.0, 299.5], [0.0, 0.0, 1.0]])
    if kind == "on_axis":
        R, t = look_at(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -2.0]), up=np.array([0.0, 1.0, 0.0]))
    elif kind == "off_axis":
        R, t = look_at(np.array([0.9, 0.3, 1.0]), np.array([0.0, 0.0, -1.8]), up=np.array([0.0, 1.0, 0.0]))
    else:
        raise ValueError(f"kind must be 'on_axis' or 'off_axis'; got {kind!r}")
    return CatadioptricCamera(mirror, PinholeCamera(K, 800, 600, [-0.05, 0.01, 0.0, 0.0, 0.0], R, t))


def moved_mirror(camera: CatadioptricCamera, *, tilt_deg: float, shift: float, seed: int = 0) -> CatadioptricCamera:
    """``camera`` with its mirror tilted by ``tilt_deg`` about a random axis perpendicular to its own, turned by a
    random angle about its own axis (the gauge: no change in any pixel) and moved by ``shift`` (a length) in a
    random direction."""
    rng = np.random.default_rng(seed)
    axis = camera.mirror_R[:, 2]
    tilt = perpendicular_basis(axis) @ rng.normal(size=2)
    twist = exp_rotation(axis * rng.uniform(-np.pi, np.pi))
    direction = rng.normal(size=3)
    R = exp_rotation(tilt / np.linalg.norm(tilt) * np.radians(tilt_deg)) @ twist @ camera.mirror_R
    t = camera.mirror_t + shift * direction / np.linalg.norm(direction)
    return CatadioptricCamera(camera.mirror, camera.camera, R, t)


def board_poses_seen(camera: CatadioptricCamera, board: Checkerboard, count: int, *, distance=(1.0, 2.0),
                     max_tilt_deg: float = 30.0, seed: int = 0) -> list[tuple[FloatArray, FloatArray]]:
    """``count`` poses (R, t board -> world) at which ``camera`` sees every corner of ``board``: the board's
    middle on the ray of a random pixel, ``distance`` (x mirror size) from the mirror, facing back along the ray
    within ``max_tilt_deg``, turned by a random angle in its plane."""
    rng = np.random.default_rng(seed)
    size, poses = camera.mirror.size, []
    for _ in range(200 * count):
        pixel = rng.uniform([0, 0], [camera.camera.width - 1, camera.camera.height - 1])[None]
        rays = camera.backproject(pixel)
        if not rays.valid[0]:
            continue
        middle = rays.origins[0] + rng.uniform(*distance) * size * rays.directions[0]
        normal = exp_rotation(perpendicular_basis(rays.directions[0]) @ rng.normal(size=2)
                              * np.radians(max_tilt_deg) / 2) @ rays.directions[0]
        in_plane = perpendicular_basis(normal) @ exp_rotation(np.array([0, 0, rng.uniform(0, 2 * np.pi)]))[:2, :2]
        R = np.column_stack([in_plane, normal])
        t = middle - R @ board.center
        if camera.project(board.corners @ R.T + t).valid.all():
            poses.append((R, t))
            if len(poses) == count:
                return poses
    raise ValueError(f"found only {len(poses)} of {count} board poses that the camera sees whole")


def observe(camera: CatadioptricCamera, board: Checkerboard, poses, *, noise_px: float = 0.0,
            seed: int = 0) -> list[FloatArray]:
    """Each pose's corners projected exactly by ``camera`` (rows * columns, 2), plus Gaussian noise of
    ``noise_px`` per coordinate; NaN rows where the camera sees no reflection."""
    rng = np.random.default_rng(seed)
    observations = []
    for R, t in poses:
        pixels = camera.project(board.corners @ R.T + t).pixels
        observations.append(pixels + rng.normal(scale=noise_px, size=pixels.shape))
    return observations
