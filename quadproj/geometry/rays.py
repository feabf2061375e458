"""Rays against the clipped mirror in numpy, no root finding: the first hit of a ray, and unit normals.

Mirror frame, float64. Used by the rig (a mirror hiding another) and by the backward-traced ground truth.
"""
import numpy as np


def first_hit(origins, directions, mirror):
    """First intersection t > 0 of rays origins + t directions with the clipped mirror; NaN where none.

    origins, directions: (N, 3). Returns t: (N,).
    """
    o, d = np.asarray(origins, float), np.asarray(directions, float)
    A, B, C = mirror.A, mirror.B, mirror.C
    qa = d[:, 0] ** 2 + d[:, 1] ** 2 + A * d[:, 2] ** 2
    qb = 2 * (o[:, 0] * d[:, 0] + o[:, 1] * d[:, 1] + A * o[:, 2] * d[:, 2]) + B * d[:, 2]
    qc = o[:, 0] ** 2 + o[:, 1] ** 2 + A * o[:, 2] ** 2 + B * o[:, 2] - C
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = qb * qb - 4 * qa * qc
        root = np.sqrt(disc)
        # numerically stable pair of roots
        q = -0.5 * (qb + np.copysign(root, qb))
        t1, t2 = q / qa, qc / q
        linear = np.abs(qa) <= 1e-14 * np.einsum("ij,ij->i", d, d)
        t_lin = -qc / qb
        t1 = np.where(linear, t_lin, t1)
        t2 = np.where(linear, np.nan, t2)
        t1 = np.where(disc < 0, np.nan, t1)
        t2 = np.where(disc < 0, np.nan, t2)
        lo, hi = np.fmin(t1, t2), np.fmax(t1, t2)
        t = np.full(len(o), np.nan)
        for cand in (hi, lo):  # later assignment wins: lo first when it qualifies
            z = o[:, 2] + cand * d[:, 2]
            ok = (cand > 1e-12) & (z >= mirror.z_min) & (z <= mirror.z_max)
            t = np.where(ok, cand, t)
    return t


def mirror_normals(mirror_points, mirror):
    """Unit normals (x, y, A z + B/2) / |.| at points on the mirror, (N, 3)."""
    m = np.asarray(mirror_points, float)
    n = np.stack([m[:, 0], m[:, 1], mirror.A * m[:, 2] + mirror.B / 2], axis=1)
    return n / np.linalg.norm(n, axis=1, keepdims=True)
