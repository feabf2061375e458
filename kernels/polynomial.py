"""The forward projection polynomial in z, per point (ascending coefficients in ``vec11d``; built per precision
by make_polynomial).

Frame: the mirror frame rotated about z so that the centre of projection is COP = (0, d_y, d_z); the 3D point
is P = (u, v, w); the mirror is x^2 + y^2 + A z^2 + B z - C = 0. See docs/derivation.md: with the plane of
reflection c1 x + c2 y + c3 = 0 (IE1 after substituting x) and the x-component E3 of v_r x (P - M) = 0, the
resultant in y is FP(z) = c1(z)^2 F8(z). ``forward_polynomial`` returns FP; ``deflate_linear`` divides out the
known factors (c1, and for a cone the apex (z - z_apex)^4).
"""
from functools import lru_cache
from types import SimpleNamespace

import warp as wp

from .precision import FLOAT64, func_decorator
from .types import vec11d


@lru_cache(maxsize=None)
def make_polynomial(precision):
    """The @wp.func s of this module in ``precision`` (kernels/precision.py), as a namespace."""
    T = precision.scalar
    vec11 = precision.vec11
    func = func_decorator(precision)
    # c1's root is taken for a root of p where |p(r)| is within this of p's terms there (kernels: deflate_linear)
    factor_tol = precision.tolerances.eps ** 0.5

    @func
    def poly_mul(a: vec11, degree_a: int, b: vec11, degree_b: int):
        """Product of two polynomials; the degrees bound the loops (degree_a + degree_b <= 10)."""
        out = vec11()
        for i in range(degree_a + 1):
            for j in range(degree_b + 1):
                out[i + j] = out[i + j] + a[i] * b[j]
        return out

    @func
    def poly1(c0: T, c1: T):
        """The polynomial c0 + c1 z."""
        out = vec11()
        out[0] = c0
        out[1] = c1
        return out

    @func
    def poly2(c0: T, c1: T, c2: T):
        """The polynomial c0 + c1 z + c2 z^2."""
        out = vec11()
        out[0] = c0
        out[1] = c1
        out[2] = c2
        return out

    @func
    def plane_coefficients(A: T, B: T, d_y: T, d_z: T,
                           u: T, v: T, w: T):
        """c1(z), c2(z), c3(z) of the plane of reflection c1 x + c2 y + c3 = 0 (seed eq. 3, c3 sign corrected)."""
        two = T(2.0)
        c1 = poly1(B * (d_y - v) + two * d_y * w - two * v * d_z, two * A * (d_y - v) - two * d_y + two * v)
        c2 = poly1(u * (B + two * d_z), two * u * (A - T(1.0)))
        c3 = poly1(-u * d_y * B, -two * u * d_y * A)
        return c1, c2, c3

    @func
    def e3_coefficients(A: T, B: T, C: T, d_y: T, d_z: T,
                        v: T, w: T):
        """k31(z), k32(z), k33(z) of E3: k31 y^2 + k32 y + k33 = 0, the x-component of V x (P - M) = 0.

        V = (n.n) v_i - 2 n (v_i.n) with n = (x, y, h), h = A z + B/2, and x^2 = rho2 - y^2 on the mirror,
        rho2 = C - A z^2 - B z; E3 = (w - z) V_y - (v - y) V_z holds no x (and no u).
        """
        two = T(2.0)
        h = poly1(B / two, A)
        rho2 = poly2(C, -B, -A)
        z_minus_dz = poly1(-d_z, T(1.0))
        w_minus_z = poly1(w, T(-1.0))
        h2 = poly_mul(h, 1, h, 1)
        g = poly_mul(z_minus_dz, 1, rho2 - h2, 2) - two * poly_mul(h, 1, rho2, 2)  # V_z without its y term
        k31 = two * d_y * (w_minus_z + h)
        k32 = poly_mul(w_minus_z, 1, h2 - rho2 - two * poly_mul(z_minus_dz, 1, h, 1), 2) - two * v * d_y * h + g
        k33 = -d_y * poly_mul(w_minus_z, 1, rho2 + h2, 2) - v * g
        return k31, k32, k33

    @func
    def forward_polynomial(A: T, B: T, C: T, d_y: T, d_z: T,
                           u: T, v: T, w: T):
        """FP(z) = Res_y(IE1, E3) = c1(z)^2 F8(z), degree <= 10, and c1(z) (degree <= 1)."""
        two = T(2.0)
        c1, c2, c3 = plane_coefficients(A, B, d_y, d_z, u, v, w)
        # IE1: k41 y^2 + k42 y + k43 (x substituted from the plane into the mirror equation, times c1^2)
        k41 = poly_mul(c1, 1, c1, 1) + poly_mul(c2, 1, c2, 1)
        k42 = two * poly_mul(c2, 1, c3, 1)
        mirror_q = poly2(-C, B, A)  # A z^2 + B z - C
        k43 = poly_mul(c3, 1, c3, 1) + poly_mul(poly_mul(c1, 1, c1, 1), 2, mirror_q, 2)
        k31, k32, k33 = e3_coefficients(A, B, C, d_y, d_z, v, w)
        # resultant of two quadratics in y: (a1 c2 - a2 c1)^2 - (a1 b2 - a2 b1)(b1 c2 - b2 c1)
        t1 = poly_mul(k41, 2, k33, 3) - poly_mul(k43, 4, k31, 1)
        # k32 has degree 2 (its z^3 terms cancel exactly), so t2 has degree 4 and t3 degree 6
        t2 = poly_mul(k41, 2, k32, 2) - poly_mul(k42, 2, k31, 1)
        t3 = poly_mul(k42, 2, k33, 3) - poly_mul(k43, 4, k32, 2)
        fp = poly_mul(t1, 5, t1, 5) - poly_mul(t2, 4, t3, 6)
        return fp, c1

    @func
    def largest_term_at(p: vec11, degree: int, r: T):
        """The index k of the largest term |p_k| |r|^k of p at |z| = |r|, and the sum of those terms (may be inf)."""
        largest = T(-1.0)
        split = int(0)
        terms = T(0.0)
        power = T(1.0)
        for k in range(degree + 1):
            term = wp.abs(p[k]) * power
            terms = terms + term
            if term > largest:
                largest = term
                split = k
            power = power * wp.abs(r)
        return split, terms

    @func
    def deflate_linear(p: vec11, degree: int, alpha: T, beta: T):
        """Divide p (degree ``degree``) by the exact factor alpha z + beta, dropping the remainder.

        Returns the quotient up to a constant factor (roots are all that matter), of degree ``degree - 1``
        when alpha != 0. Where the factor's root r = -beta/alpha is a root of p (to sqrt(eps) of its terms), the
        quotient's coefficients above the largest term of p at |z| = |r| come from the top and those below it
        from the bottom (composite deflation, Peters and Wilkinson 1971: the remainder's rounding lands on that
        largest term). From the top alone, as before, it landed on the constant coefficient: near a needle's
        vertex that is 1e-20 of the largest, and its root 1e-12 was lost (issue 12, F44). Where r is no root
        of p (c1's slope is rounding, a sphere's c1 is constant) the direction is chosen for stability: from the
        top when |r| <= 1, else from the bottom (dividing by 1 - z/r).
        """
        q = vec11()
        if alpha == T(0.0) and beta == T(0.0):
            return p
        if alpha != T(0.0):
            r = -beta / alpha
            split, terms = largest_term_at(p, degree, r)
            carry = T(0.0)
            k = degree
            while k >= 1:  # from the top
                carry = p[k] + r * carry
                q[k - 1] = carry
                k -= 1
            remainder = p[0] + r * carry  # p(r)
            if wp.isfinite(terms) and wp.abs(remainder) <= T(factor_tol) * terms:
                carry = T(0.0)
                for k1 in range(split):  # split > 0 only where r != 0: the quotient by alpha z + beta, x alpha
                    carry = (p[k1] - alpha * carry) / beta
                    q[k1] = alpha * carry
                return q
            if wp.abs(beta) <= wp.abs(alpha):
                return q
        s = -alpha / beta
        # from the bottom, the quotient's coefficients at and above p's actual degree (exact leading zeros: a
        # paraboloid's z^10) would be the remainder's rounding, not zeros (issue 12, F37: a root of 2.7e10 that
        # kept the z^8 term): they keep the top-down zeros; a constant factor (alpha = 0) divides nothing, so its
        # p[degree] goes
        top = degree
        if alpha != T(0.0):
            while top > 0 and p[top] == T(0.0):
                top -= 1
        carry = T(0.0)
        for k2 in range(top):
            carry = p[k2] + s * carry
            q[k2] = carry
        return q

    @func
    def normalise(p: vec11, degree: int):
        """p / max|p_k| (the roots do not change)."""
        big = T(0.0)
        for k in range(degree + 1):
            big = wp.max(big, wp.abs(p[k]))
        if big > T(0.0):
            p = p / big
        return p

    @func
    def relevant_degree(p: vec11, degree: int, rel_tol: T, reach: T):
        """Highest k <= degree whose term |p_k| reach^k exceeds rel_tol x the largest term |p_j| reach^j: the
        degree of p where its roots matter, |z| <= reach (reach >= 1; effective_degree is reach = 1). A leading
        coefficient that is small beside the largest coefficient may still hold roots near reach apart (issue 12,
        F37: 4e-13 x the largest, dropped, made two real roots 27 sizes out a complex pair)."""
        big = T(0.0)
        power = T(1.0)
        for k in range(degree + 1):
            big = wp.max(big, wp.abs(p[k]) * power)
            power = power * reach
        n = degree
        power = power / reach
        while n > 0 and wp.abs(p[n]) * power <= rel_tol * big:
            n -= 1
            power = power / reach
        return n

    @func
    def effective_degree(p: vec11, degree: int, rel_tol: T):
        """Highest k <= degree with |p_k| > rel_tol * max|p| (p normalised first); 0 for a zero polynomial:
        relevant_degree over |z| <= 1."""
        return relevant_degree(p, degree, rel_tol, T(1.0))

    @func
    def poly_eval(p: vec11, degree: int, z: T):
        """p(z) and p'(z) by Horner's rule."""
        value = p[degree]
        slope = T(0.0)
        k = degree - 1
        while k >= 0:
            slope = slope * z + value
            value = value * z + p[k]
            k -= 1
        return value, slope

    return SimpleNamespace(poly_mul=poly_mul,
                           poly1=poly1,
                           poly2=poly2,
                           plane_coefficients=plane_coefficients,
                           e3_coefficients=e3_coefficients,
                           forward_polynomial=forward_polynomial,
                           largest_term_at=largest_term_at,
                           deflate_linear=deflate_linear,
                           normalise=normalise,
                           effective_degree=effective_degree,
                           relevant_degree=relevant_degree,
                           poly_eval=poly_eval)


_float64 = make_polynomial(FLOAT64)
poly_mul = _float64.poly_mul
poly1 = _float64.poly1
poly2 = _float64.poly2
plane_coefficients = _float64.plane_coefficients
e3_coefficients = _float64.e3_coefficients
forward_polynomial = _float64.forward_polynomial
largest_term_at = _float64.largest_term_at
deflate_linear = _float64.deflate_linear
normalise = _float64.normalise
effective_degree = _float64.effective_degree
relevant_degree = _float64.relevant_degree
poly_eval = _float64.poly_eval


@wp.kernel(enable_backward=False)
def forward_polynomial_kernel(
    params: wp.array2d(dtype=wp.float64),
    # outputs
    fp_out: wp.array(dtype=vec11d),
    c1_out: wp.array(dtype=vec11d),
):
    """FP(z) and c1(z) for rows (A, B, C, d_y, d_z, u, v, w) of ``params``."""
    i = wp.tid()
    fp, c1 = forward_polynomial(params[i, 0], params[i, 1], params[i, 2], params[i, 3], params[i, 4],
                                params[i, 5], params[i, 6], params[i, 7])
    fp_out[i] = fp
    c1_out[i] = c1
