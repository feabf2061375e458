"""What quadproj is compared against, besides the numpy baseline: two ways a user would otherwise project.

toolbox_project: one point at a time, the way the public MATLAB toolbox of the papers does it (reimplemented, not
    copied): the degree-8 coefficients, ``numpy.roots``, and the first real root whose mirror point passes an
    angle-equality test (angle of incidence = angle of reflection). No clip, side, first-hit or blocking test.
iterative_project: one point at a time, trust-region least squares (``scipy.optimize.least_squares``) on the
    mirror point parametrised by (height z, azimuth), minimising the reflection residual, from a central guess: the
    mirror point seen from the quadric's centre O in the direction that bisects O->COP and O->P (exact for a
    sphere seen from far away), else the first hit of the ray COP->P, else the best of a 16 x 16 (z, azimuth) grid.
Both return (N, 3) mirror points with NaN where they give none.
"""
import numpy as np

from . import baseline


def _rotated(points, cop):
    d_y = np.hypot(cop[0], cop[1])
    cos_a, sin_a = (cop[1] / d_y, cop[0] / d_y) if d_y > 0 else (1.0, 0.0)
    rot = np.array([[cos_a, -sin_a, 0.0], [sin_a, cos_a, 0.0], [0.0, 0.0, 1.0]])
    return points @ rot.T, rot @ cop, rot


def toolbox_project(points, cop, mirror, angle_tol=1e-6):
    """The one-point-at-a-time root choice of the MATLAB toolbox; (N, 3), NaN where no root passes."""
    cop = np.asarray(cop, float)
    p_r, c_r, rot = _rotated(np.asarray(points, float), cop)
    A, B, C = mirror.A, mirror.B, mirror.C
    out = np.full((len(p_r), 3), np.nan)
    for i, (u, v, w) in enumerate(p_r):
        fp, c1 = baseline.forward_polynomial(A, B, C, np.array([c_r[1]]), c_r[2], np.array([u]), np.array([v]),
                                             np.array([w]))
        f8 = baseline.deflate_linear(baseline.deflate_linear(fp, c1[:, 1], c1[:, 0]), c1[:, 1], c1[:, 0])[0]
        coeffs = np.trim_zeros(f8[::-1] / np.abs(f8).max(), "f")
        for z in np.roots(coeffs):
            if abs(z.imag) > 1e-8:
                continue
            z = z.real
            k31, k32, k33 = (k[0] for k in baseline.e3_coefficients(A, B, C, np.array([c_r[1]]), c_r[2],
                                                                    np.array([v]), np.array([w])))
            e1, e2, e3 = (np.polyval(c[0][::-1], z) for c in baseline.plane_coefficients(
                A, B, np.array([c_r[1]]), c_r[2], np.array([u]), np.array([v]), np.array([w])))
            # y: the common root of IE1 and E3 (eliminating y^2 between them), x from the plane
            q41 = e1 * e1 + e2 * e2
            q42, q43 = 2 * e2 * e3, e3 * e3 + e1 * e1 * (A * z * z + B * z - C)
            q31, q32, q33 = np.polyval(k31[::-1], z), np.polyval(k32[::-1], z), np.polyval(k33[::-1], z)
            denominator = q31 * q42 - q41 * q32
            if denominator == 0 or e1 == 0:
                continue
            y = -(q31 * q43 - q41 * q33) / denominator
            x = -(e2 * y + e3) / e1
            m = np.array([x, y, z])
            n = np.array([x, y, A * z + B / 2])
            n /= np.linalg.norm(n)
            a, b = c_r - m, p_r[i] - m
            angle_in = np.arccos(np.clip(a @ n / np.linalg.norm(a), -1, 1))
            angle_out = np.arccos(np.clip(b @ n / np.linalg.norm(b), -1, 1))
            if abs(angle_in - angle_out) <= angle_tol:
                out[i] = rot.T @ m
                break
    return out


def iterative_project(points, cop, mirror, tol=1e-12):
    """Trust-region least squares on (z, azimuth) from a central guess; (N, 3), NaN where it fails."""
    from scipy.optimize import least_squares

    from ..geometry.rays import first_hit

    cop = np.asarray(cop, float)
    points = np.asarray(points, float)
    A, B = mirror.A, mirror.B
    centre = np.array([0.0, 0.0, -B / (2 * A) if A != 0 else 0.0])
    bisector = (cop - centre) / np.linalg.norm(cop - centre)
    bisector = bisector + (points - centre) / np.linalg.norm(points - centre, axis=1, keepdims=True)
    t_central = first_hit(np.broadcast_to(centre, points.shape), bisector, mirror)
    t_direct = first_hit(np.broadcast_to(cop, points.shape), points - cop, mirror)
    starts = np.where(np.isfinite(t_central)[:, None], centre + t_central[:, None] * bisector,
                      cop + t_direct[:, None] * (points - cop))
    z_lo = max(mirror.z_min, -10 * mirror.size)
    z_hi = min(mirror.z_max, 10 * mirror.size)
    out = np.full((len(points), 3), np.nan)

    def surface(params):
        z, phi = params
        rho = np.sqrt(max(mirror.radius_squared(z), 0.0))
        return np.array([rho * np.cos(phi), rho * np.sin(phi), z])

    for i, p in enumerate(points):
        start = starts[i]
        if not np.all(np.isfinite(start)):
            start = _grid_start(p, cop, mirror, z_lo, z_hi)
        z0 = float(np.clip(start[2], z_lo, z_hi))
        phi0 = float(np.arctan2(start[1], start[0]))

        def residual(params, p=p):
            m = surface(params)
            n = np.array([m[0], m[1], A * m[2] + B / 2])
            n /= np.linalg.norm(n)
            a = (cop - m) / np.linalg.norm(cop - m)
            b = (p - m) / np.linalg.norm(p - m)
            return np.cross(a + b, n)

        try:
            fit = least_squares(residual, [z0, phi0], bounds=([z_lo, -np.inf], [z_hi, np.inf]), xtol=tol, ftol=tol,
                                gtol=tol)
        except ValueError:
            continue
        if fit.success and np.linalg.norm(fit.fun) < 1e-8:
            out[i] = surface(fit.x)
    return out


def _grid_start(point, cop, mirror, z_lo, z_hi):
    """The (z, azimuth) grid point of the mirror with the smallest reflection residual."""
    zs = np.linspace(z_lo, z_hi, 18)[1:-1]
    zs = zs[mirror.radius_squared(zs) > 0]
    phis = np.linspace(-np.pi, np.pi, 16, endpoint=False)
    z, phi = np.meshgrid(zs, phis)
    rho = np.sqrt(mirror.radius_squared(z))
    m = np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=-1).reshape(-1, 3)
    n = np.stack([m[:, 0], m[:, 1], mirror.A * m[:, 2] + mirror.B / 2], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    a = (cop - m) / np.linalg.norm(cop - m, axis=1, keepdims=True)
    b = (point - m) / np.linalg.norm(point - m, axis=1, keepdims=True)
    return m[np.argmin(np.linalg.norm(np.cross(a + b, n), axis=1))]
