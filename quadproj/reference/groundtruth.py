"""Ground truth by tracing backwards: camera ray -> first hit M on the clipped mirror -> reflected ray -> P.

No root finding is involved, so these pairs (P, M) check every forward solver. Mirror frame, float64.
"""
import numpy as np

from ..core.errors import as_finite_vector3
from ..geometry.mirror import Mirror
from ..geometry.rays import first_hit, mirror_normals


def trace_backward(mirror, cop, count, *, seed=0, distance=(0.5, 5.0), z_range=None, max_incidence_deg=None,
                   min_incidence_deg=None, azimuths=None):
    """``count`` ground-truth pairs: points P and their reflection points M (both (n, 3), n <= count).

    Camera rays from ``cop`` aim at random points of the clipped mirror (z uniform in ``z_range``, default the
    clip range limited to +-2 mirror sizes); the first hit M reflects the ray, and P lies on the reflected ray
    at a distance drawn uniformly from ``distance`` (x mirror size). Pairs whose reflected segment M -> P
    crosses the mirror are dropped. ``min/max_incidence_deg`` keep only rays with that angle to the normal
    (near 90 degrees: grazing). ``azimuths`` (radians) replaces the random azimuths of the aimed points, e.g.
    the COP's own azimuth for rays in the plane of COP and axis.
    """
    if not isinstance(mirror, Mirror):
        raise ValueError(f"mirror must be a quadproj.Mirror; got {type(mirror).__name__}")
    cop = as_finite_vector3(cop, "cop")
    rng = np.random.default_rng(seed)
    size = mirror.size
    if z_range is None:
        z_range = (max(mirror.z_min, -2 * size), min(mirror.z_max, 2 * size))
    z = rng.uniform(z_range[0], z_range[1], 8 * count)
    z = z[mirror.radius_squared(z) > 0.0][:count]  # heights where the surface has a circle
    rho = np.sqrt(mirror.radius_squared(z))
    phi = rng.uniform(0, 2 * np.pi, len(z))
    if azimuths is not None:
        phi = rng.choice(np.atleast_1d(np.asarray(azimuths, dtype=float)), len(z))
    targets = np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)
    directions = targets - cop
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    origins = np.broadcast_to(cop, directions.shape)
    t = first_hit(origins, directions, mirror)
    keep = np.isfinite(t)
    m = cop + t[keep, None] * directions[keep]
    d = directions[keep]
    n = mirror_normals(m, mirror)
    cos_incidence = np.abs(np.einsum("ij,ij->i", d, n))
    incidence = np.degrees(np.arccos(np.clip(cos_incidence, 0, 1)))
    angle_ok = np.ones(len(m), bool)
    if max_incidence_deg is not None:
        angle_ok &= incidence <= max_incidence_deg
    if min_incidence_deg is not None:
        angle_ok &= incidence >= min_incidence_deg
    reflected = d - 2 * np.einsum("ij,ij->i", d, n)[:, None] * n
    s = rng.uniform(distance[0], distance[1], len(m)) * size
    p = m + s[:, None] * reflected
    # drop pairs whose reflected segment meets the clipped mirror again before P
    t_block = first_hit(m + 1e-9 * size * reflected, reflected, mirror)
    unblocked = ~(t_block < s)
    keep2 = angle_ok & unblocked
    return p[keep2], m[keep2]
