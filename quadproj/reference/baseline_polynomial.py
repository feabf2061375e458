"""The numpy baseline's polynomial part: batched coefficients of FP(z), deflation, eigvals on companions.

Arrays of polynomials are (N, degree + 1), ascending powers of z; the same mathematics as kernels/polynomial.py.
"""
import numpy as np

from ..core.tables import FLOAT64, MAX_SOLUTIONS

_DEGREE_TOL = FLOAT64.degree
_FACTOR_TOL = FLOAT64.eps ** 0.5  # c1's root is a root of FP to this of its terms (kernels/polynomial.py)


def _mul(a, b):
    out = np.zeros((a.shape[0], a.shape[1] + b.shape[1] - 1))
    for j in range(b.shape[1]):
        out[:, j:j + a.shape[1]] += a * b[:, j:j + 1]
    return out


def _add(*polys):
    width = max(p.shape[1] for p in polys)
    out = np.zeros((polys[0].shape[0], width))
    for p in polys:
        out[:, :p.shape[1]] += p
    return out


def _lin(c0, c1):
    return np.stack(np.broadcast_arrays(c0, c1), axis=1).astype(np.float64)


def _evaluate(poly, z):
    """Horner on (N, d+1) coefficients at (N,) or (N, K) z; returns value and derivative."""
    z = np.asarray(z)
    shape = (-1,) + (1,) * (z.ndim - 1)
    value = np.broadcast_to(poly[:, -1].reshape(shape), z.shape).copy()
    slope = np.zeros_like(value)
    with np.errstate(invalid="ignore", over="ignore"):  # non-finite rows give NaN here; they are rejected later
        for k in range(poly.shape[1] - 2, -1, -1):
            slope = slope * z + value
            value = value * z + poly[:, k].reshape(shape)
    return value, slope


def plane_coefficients(A, B, d_y, d_z, u, v, w):
    """c1, c2, c3 as (N, 2) polynomials (see kernels/polynomial.py)."""
    c1 = _lin(B * (d_y - v) + 2 * d_y * w - 2 * v * d_z, 2 * A * (d_y - v) - 2 * d_y + 2 * v)
    c2 = _lin(u * (B + 2 * d_z), 2 * u * (A - 1.0))
    c3 = _lin(-u * d_y * B, -2 * u * d_y * A)
    return c1, c2, c3


def e3_coefficients(A, B, C, d_y, d_z, v, w):
    """k31 (N, 2), k32 (N, 3), k33 (N, 4) of E3: k31 y^2 + k32 y + k33 = 0."""
    n = len(v)
    one = np.ones(n)
    h = _lin(B / 2 * one, A * one)
    rho2 = np.stack([C * one, -B * one, -A * one], axis=1)
    z_minus_dz = _lin(-d_z * one, one)
    w_minus_z = _lin(w, -one)
    h2 = _mul(h, h)
    g = _add(_mul(z_minus_dz, rho2 - h2), -2 * _mul(h, rho2))
    k31 = 2 * d_y[:, None] * (w_minus_z + h)
    k32 = _add(_mul(w_minus_z, _add(h2 - rho2, -2 * _mul(z_minus_dz, h))), -2 * (v * d_y)[:, None] * h, g)[:, :3]
    k33 = _add(-d_y[:, None] * _mul(w_minus_z, rho2 + h2), -v[:, None] * g)
    return k31, k32, k33


def forward_polynomial(A, B, C, d_y, d_z, u, v, w):
    """FP(z) (N, 11) and c1(z) (N, 2): the resultant in y of IE1 and E3."""
    c1, c2, c3 = plane_coefficients(A, B, d_y, d_z, u, v, w)
    n = len(v)
    k41 = _mul(c1, c1) + _mul(c2, c2)
    k42 = 2 * _mul(c2, c3)
    one = np.ones(n)
    k43 = _add(_mul(c3, c3), _mul(_mul(c1, c1), np.stack([-C * one, B * one, A * one], axis=1)))
    k31, k32, k33 = e3_coefficients(A, B, C, d_y, d_z, v, w)
    t1 = _add(_mul(k41, k33), -_mul(k43, k31))
    t2 = _add(_mul(k41, k32), -_mul(k42, k31))
    t3 = _add(_mul(k42, k33), -_mul(k43, k32))
    return _add(_mul(t1, t1), -_mul(t2, t3)), c1


def deflate_linear(poly, alpha, beta):
    """Divide each row of poly (N, d+1) by alpha z + beta; returns (N, d), up to a constant factor per row.

    Where r = -beta/alpha is a root of the row (to sqrt(eps) of its terms), the quotient's coefficients below the
    largest term of the row at |z| = |r| come from the bottom, the others from the top (composite deflation; as
    kernels/polynomial.py: deflate_linear, F44); elsewhere one direction for all (_deflate_one_way)."""
    n, width = poly.shape
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        r = np.where(alpha != 0, -beta / alpha, 0.0)
        terms = np.abs(poly) * np.abs(r)[:, None] ** np.arange(width)
        split = np.argmax(terms, axis=1)  # the first of equal terms, as the kernel
        q = np.zeros((n, width - 1))
        carry = np.zeros(n)
        for k in range(width - 1, 0, -1):
            carry = poly[:, k] + r * carry
            q[:, k - 1] = carry
        remainder = poly[:, 0] + r * carry  # p(r)
        total = terms.sum(axis=1)
        carry = np.zeros(n)
        for k in range(width - 1):  # the quotient by alpha z + beta, x alpha
            carry = (poly[:, k] - alpha * carry) / np.where(beta != 0, beta, 1.0)
            q[:, k] = np.where(k < split, alpha * carry, q[:, k])
        composite = (alpha != 0) & np.isfinite(total) & (np.abs(remainder) <= _FACTOR_TOL * total)
    return np.where(composite[:, None], q, _deflate_one_way(poly, alpha, beta))


def _deflate_one_way(poly, alpha, beta):
    """deflate_linear in one direction for all coefficients, for stability: from the top when |r| <= 1, else from
    the bottom (dividing by 1 - z/r)."""
    n, width = poly.shape
    top = np.abs(beta) <= np.abs(alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(top, -beta / alpha, 0.0)
        s = np.where(top, 0.0, -alpha / beta)
    s = np.where((alpha == 0) & (beta == 0), 0.0, s)
    q = np.zeros((n, width - 1))
    carry = np.zeros(n)
    for k in range(width - 1, 0, -1):
        carry = poly[:, k] + r * carry
        q[:, k - 1] = np.where(top, carry, 0.0)
    carry = np.zeros(n)
    for k in range(width - 1):
        carry = poly[:, k] + s * carry
        q[:, k] = np.where(top, q[:, k], carry)
    # from the bottom, the quotient's coefficients at and above p's actual degree (exact leading zeros, e.g. a
    # paraboloid's z^10) are the remainder's rounding, not zeros: they made a root of 2.7e10 (kernels/polynomial.py)
    nonzero = poly != 0
    actual = np.where(nonzero.any(axis=1), width - 1 - np.argmax(nonzero[:, ::-1], axis=1), 0)
    garbage = ~top[:, None] & (alpha != 0)[:, None] & (np.arange(width - 1)[None, :] >= actual[:, None])
    return np.where(garbage, 0.0, q)


def _normalise(poly):
    big = np.abs(poly).max(axis=1, keepdims=True)
    return poly / np.where(big > 0, big, 1.0)


def polynomial_roots(poly, reach=None):
    """Roots (N, 8) complex (NaN padding) of rows of poly (N, <= 9 coefficients), by eigvals per degree group.

    Leading coefficients whose terms are below the degree tolerance x the largest term for |z| <= ``reach`` (N,)
    (default 1: the coefficients themselves) are dropped (kernels/polynomial.py: relevant_degree)."""
    n = poly.shape[0]
    reach = np.ones(n) if reach is None else np.asarray(reach, dtype=np.float64)
    terms = np.abs(poly) * reach[:, None] ** np.arange(poly.shape[1])
    big = terms.max(axis=1)
    significant = terms > _DEGREE_TOL * big[:, None]
    degree = np.where(significant.any(axis=1), poly.shape[1] - 1 - np.argmax(significant[:, ::-1], axis=1), 0)
    roots = np.full((n, MAX_SOLUTIONS), np.nan + 0j)
    for d in range(1, poly.shape[1]):
        rows = np.nonzero(degree == d)[0]
        if len(rows) == 0:
            continue
        companion = np.zeros((len(rows), d, d))
        companion[:, 0, :] = -poly[rows, d - 1::-1] / poly[rows, d:d + 1]
        companion[:, np.arange(1, d), np.arange(d - 1)] = 1.0
        roots[rows, :d] = np.linalg.eigvals(companion)
    return roots


def foot_point_quartic(A, B, C, d, d_z):
    """(N, 5) quartic in t whose real roots give the foot points of COPs (0, d, d_z) (rotated frame, d (N,),
    d_z (N,)): COP - M = t n(M), n = (x, y, A z + B/2), M = (0, d / s, g / q), s = 1 + t, q = 1 + A t,
    g = d_z - t B/2, on the mirror where d^2 q^2 + s^2 (A g^2 + B g q - C q^2) = 0 (kernels/forward.py:
    seeds_at_normal_incidence)."""
    one = np.ones(len(d))
    s, q, g = _lin(one, one), _lin(one, A * one), _lin(d_z, -B / 2 * one)
    q2 = _mul(q, q)
    inner = _add(A * _mul(g, g), B * _mul(g, q), -C * q2)
    return _add((d * d)[:, None] * q2, _mul(_mul(s, s), inner))


def ring_quartic(A, B, C, a, b):
    """(N, 5) quartic in z of the ring points reflecting P = (0, 0, b) to COP = (0, 0, a) (a, b (N,)): the normal at
    M = (0, y, z), y^2 = C - A z^2 - B z, meets the axis at q = (1 - A) z - B/2, and it bisects COP-M-P where
    (a - q)^2 |M - P|^2 = (q - b)^2 |M - COP|^2 (kernels/forward.py: ring_reflects)."""
    one = np.ones(len(a))
    q = _lin(-B / 2 * one, (1.0 - A) * one)
    rho2 = np.stack([C * one, -B * one, -A * one], axis=1)
    a_q, q_b = _add(a[:, None], -q), _add(q, -b[:, None])
    to_p = _add(rho2, _mul(_lin(-b, one), _lin(-b, one)))
    to_cop = _add(rho2, _mul(_lin(-a, one), _lin(-a, one)))
    return _add(_mul(_mul(a_q, a_q), to_p), -_mul(_mul(q_b, q_b), to_cop))
