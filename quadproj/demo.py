"""The built-in demo: a hyperbolic mirror camera in a room, and a check of its answers."""
import numpy as np

from .groundtruth import mirror_normals

# lower sheet of (z + 0)^2 / 1 - (x^2 + y^2) / 0.64 = 1, rim at z = -3; camera above, slightly off the axis
DEMO_MIRROR = dict(A=-0.64, B=0.0, C=-0.64, z_min=-3.0, z_max=0.0)
DEMO_COP = (0.05, 0.02, 1.0)


def demo_scene(count, seed=0):
    """(count, 3) points on the floor (z = -4), ceiling (z = 2) and walls (|x|, |y| = 5) of a room, metres."""
    rng = np.random.default_rng(seed)
    face = rng.integers(0, 6, count)
    a, b = rng.uniform(-1, 1, count), rng.uniform(-1, 1, count)
    points = np.empty((count, 3))
    horizontal = face < 2
    points[horizontal] = np.column_stack([5 * a, 5 * b, np.where(face == 0, -4.0, 2.0)])[horizontal]
    wall = ~horizontal
    sign = np.where(face % 2 == 0, 5.0, -5.0)
    along_x = face >= 4
    height = -1.0 + 3.0 * b
    walls = np.where(along_x[:, None], np.column_stack([5 * a, sign, height]), np.column_stack([sign, 5 * a, height]))
    points[wall] = walls[wall]
    return points


def reflection_angle_error(mirror_points, points, cop, mirror):
    """max over points of |angle(COP - M, n) - angle(P - M, n)| in radians (0 for an exact reflection)."""
    if len(mirror_points) == 0:
        return 0.0
    n = mirror_normals(mirror_points, mirror)
    to_cop = np.asarray(cop) - mirror_points
    to_point = points - mirror_points
    cos_in = np.einsum("ij,ij->i", to_cop, n) / np.linalg.norm(to_cop, axis=1)
    cos_out = np.einsum("ij,ij->i", to_point, n) / np.linalg.norm(to_point, axis=1)
    return float(np.max(np.abs(np.arccos(np.clip(cos_in, -1, 1)) - np.arccos(np.clip(cos_out, -1, 1)))))
