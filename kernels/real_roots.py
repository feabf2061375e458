"""The real roots of a real polynomial of degree <= 8 without its complex ones (built per precision by
make_real_roots; used through kernels/roots.py).

The derivative cascade: the roots of p^(n-1) (linear) split the real line into intervals on which p^(n-2) is
monotone, so each interval whose ends differ in sign holds exactly one of its roots, found by Newton's method
kept inside the bracket (bisection where a step would leave it); those roots split the line for p^(n-3), and so
on down to p. The outer ends are +-R, R a bound on every root's modulus (Fujiwara's, so that the derivatives'
roots lie inside too: Gauss-Lucas).

A real-roots-only answer is what the full solve needs only where no other root would have been a candidate: the
full solve (kernels/forward.py) also seeds from roots with an imaginary part up to ``imag`` x (1 + |z|), and
treats roots within ``cluster_window`` x (1 + |z|) of each other as pairs or clusters. So ``real_roots``
certifies its answer (Rouche's theorem on the Taylor expansion p(x + w) = sum a_k w^k):
- each real root x found is the only root in the disc |w| <= ISOLATION x (1 + |x|) about it
  (|a_1| r > |a_0| + sum_{k >= 2} |a_k| r^k);
- no root lies in the disc |w| <= NEAR_REAL x (1 + |c|) about any stationary point c of p (a root of p':
  |a_0| > sum_{k >= 1} |a_k| r^k): a complex pair a +- ib with small b makes a stationary point of p near a, and
  two close real roots one between them;
- every bracketed Newton iteration converged.
Where the certificate fails (near-double roots, clusters, nearly real pairs: rare) the caller uses Aberth-Ehrlich.
"""
from functools import lru_cache
from types import SimpleNamespace

import warp as wp

from .polynomial import make_polynomial
from .precision import FLOAT64, func_decorator

MAX_DEGREE = wp.constant(8)
MAX_BRACKET_ITERATIONS = wp.constant(100)  # bisection alone halves a bracket of 1e12 to 1e-16 in ~95 steps
MAX_PAIR_ITERATIONS = wp.constant(12)


@lru_cache(maxsize=None)
def make_real_roots(precision):
    """The @wp.func s of this module in ``precision`` (kernels/precision.py), as a namespace."""
    T = precision.scalar
    vec2, vec8, vec11 = precision.vec2, precision.vec8, precision.vec11
    func = func_decorator(precision)
    poly_eval = make_polynomial(precision).poly_eval
    tol = precision.tolerances
    EPS = tol.eps
    # the certificate's disc radius (x (1 + |z|)): the full solve's cluster window (which reaches further than
    # its nearly-real window, imag), with a margin for rounding
    ISOLATION = 1.001 * tol.cluster_window
    PAIR_SEARCH = 3.0 * ISOLATION  # nearly real pairs are looked for this far from a stationary point
    SEEDED_IMAG = 2.0 * tol.imag  # a nearly real pair this close to the axis is certified (the full solve seeds from it)
    PAIR_STEP = 4.0 * EPS
    SMALLEST_BOUND = 1e-30  # keeps the bracket [-R, R] non-empty for p = c z^n

    @func
    def complex_mul(a: vec2, b: vec2):
        """(a0 + i a1)(b0 + i b1)."""
        return vec2(a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0])

    @func
    def complex_div(a: vec2, b: vec2):
        """a / b with one reciprocal."""
        inv = T(1.0) / (b[0] * b[0] + b[1] * b[1])
        return vec2((a[0] * b[0] + a[1] * b[1]) * inv, (a[1] * b[0] - a[0] * b[1]) * inv)

    @func
    def newton_ratio(coeffs: vec11, degree: int, z: vec2):
        """p(z) / p'(z) at complex z (Horner), |p(z)|, and the rounding bound sum |c_k| |z|^k of p(z)."""
        p = vec2(coeffs[degree], T(0.0))
        dp = vec2(T(0.0), T(0.0))
        bound = wp.abs(coeffs[degree])
        modulus = wp.length(z)
        k = degree - 1
        while k >= 0:
            dp = complex_mul(dp, z) + p
            p = complex_mul(p, z) + vec2(coeffs[k], T(0.0))
            bound = bound * modulus + wp.abs(coeffs[k])
            k -= 1
        return complex_div(p, dp), wp.length(p), bound

    @func
    def horner_with_bound(q: vec11, degree: int, x: T):
        """q(x), q'(x) and the rounding bound sum |q_k| |x|^k of q(x)."""
        value = q[degree]
        slope = T(0.0)
        bound = wp.abs(q[degree])
        size = wp.abs(x)
        k = degree - 1
        while k >= 0:
            slope = slope * x + value
            value = value * x + q[k]
            bound = bound * size + wp.abs(q[k])
            k -= 1
        return value, slope, bound

    @func
    def scaled_derivative(coeffs: vec11, degree: int, order: int):
        """p^(order) / order! (ascending coefficients, degree ``degree - order``): c_(i+order) binom(i+order, i)."""
        out = vec11()
        binom = T(1.0)
        for i in range(degree - order + 1):
            out[i] = coeffs[i + order] * binom
            binom = binom * T(i + 1 + order) / T(i + 1)
        return out

    @func
    def root_bound(coeffs: vec11, degree: int):
        """Fujiwara's bound 2 max_k |c_(n-k) / c_n|^(1/k) on the modulus of every root (slightly enlarged)."""
        lead = wp.abs(coeffs[degree])
        bound = T(0.0)
        for k in range(1, degree + 1):
            ratio = wp.abs(coeffs[degree - k]) / lead
            if k == degree:
                ratio = ratio * T(0.5)  # the constant term's ratio is halved in Fujiwara's bound
            if ratio > T(0.0):
                bound = wp.max(bound, wp.pow(ratio, T(1.0) / T(k)))
        return T(2.0001) * bound + T(SMALLEST_BOUND)

    @func
    def bracketed_root(q: vec11, degree: int, a: T, b: T, f_a: T):
        """The root of q in [a, b] (q(a) has the sign of f_a, q(b) the other one; q monotone there): Newton
        steps that stay inside the shrinking bracket, bisection otherwise, until a step or the bracket is below
        4 eps |x| or q(x) is zero to rounding. Returns (root, converged)."""
        a_negative = f_a < T(0.0)
        x = T(0.5) * (a + b)
        converged = int(0)
        for it in range(MAX_BRACKET_ITERATIONS):
            f, df, rounding = horner_with_bound(q, degree, x)
            if wp.abs(f) <= T(4.0 * EPS) * rounding:  # q(x) is zero to rounding: as good as it gets
                converged = 1
                break
            if (f < T(0.0)) == a_negative:
                a = x
            else:
                b = x
            x_new = T(0.5) * (a + b)
            if df != T(0.0):
                newton = x - f / df
                if newton > a and newton < b:
                    x_new = newton
            step = wp.abs(x_new - x)
            x = x_new
            if step <= T(4.0 * EPS) * wp.abs(x) or b - a <= T(4.0 * EPS) * wp.max(wp.abs(a), wp.abs(b)):
                converged = 1
                break
        return x, converged

    @func
    def taylor_coefficients(coeffs: vec11, degree: int, x: T):
        """a_k = p^(k)(x) / k!, so that p(x + w) = sum a_k w^k (repeated synthetic division by z - x)."""
        t = coeffs
        for k in range(degree):
            i = degree - 1
            while i >= k:
                t[i] = t[i] + x * t[i + 1]
                i -= 1
        return t

    @func
    def tail_bound(a: vec11, degree: int, first: int, r: T):
        """sum_{k >= first} |a_k| r^k."""
        total = T(0.0)
        power = T(1.0)
        for k in range(degree + 1):
            if k >= first:
                total += wp.abs(a[k]) * power
            power = power * r
        return total

    @func
    def complex_newton(coeffs: vec11, degree: int, z: vec2):
        """Newton's method on p from the complex z (a simple root nearby): (root, converged: p(z) zero to rounding
        or the last step below PAIR_STEP x (1 + |z|))."""
        converged = int(0)
        for it in range(MAX_PAIR_ITERATIONS):
            ratio, size, rounding = newton_ratio(coeffs, degree, z)
            if size <= T(4.0 * EPS) * rounding:  # p(z) is zero to rounding
                converged = 1
                break
            z = z - ratio
            if wp.length(ratio) <= T(PAIR_STEP) * (T(1.0) + wp.length(z)):
                converged = 1
                break
        return z, converged

    @func
    def isolated(coeffs: vec11, degree: int, re: vec8, im: vec8, count: int, group: int, centre: T, r: T,
                 inside: int):
        """1 where exactly ``inside`` roots of p lie in the disc |z - centre| <= r, proved by Pellet's test
        (|a_m| r^m > sum_{k != m} |a_k| r^k, a_k the Taylor coefficients at the centre) on p with the known
        roots outside the disc (those not in ``group``, bits over re + i im; pairs as consecutive conjugates)
        divided out, so that the test is not spoilt by roots that are known to lie outside."""
        g = coeffs
        d = degree
        for k in range(count):
            # roots known to lie outside the disc; any other root (a known one inside, not in the group) stays,
            # so that the count fails
            outside = (re[k] - centre) * (re[k] - centre) + im[k] * im[k] > r * r
            if (group >> k) & 1 == 0 and outside:
                if im[k] == T(0.0):  # divide by z - re[k], from the top
                    carry = g[d]
                    j = d - 1
                    while j >= 0:
                        value = g[j]
                        g[j] = carry
                        carry = value + re[k] * carry
                        j -= 1
                    g[d] = T(0.0)
                    d -= 1
                if im[k] < T(0.0):  # divide by z^2 - 2 re z + |z|^2 (the pair k, k + 1)
                    s1 = T(2.0) * re[k]
                    s0 = -(re[k] * re[k] + im[k] * im[k])
                    q = vec11()
                    j2 = d - 2
                    while j2 >= 0:
                        q[j2] = g[j2 + 2] + s1 * q[j2 + 1] + s0 * q[j2 + 2]
                        j2 -= 1
                    g = q
                    d -= 2
        a = taylor_coefficients(g, d, centre)
        power = T(1.0)
        rest = T(0.0)
        main = T(0.0)
        for k2 in range(d + 1):
            if k2 == inside:
                main = wp.abs(a[k2]) * power
            else:
                rest += wp.abs(a[k2]) * power
            power = power * r
        return int(main > rest)

    @func
    def real_roots(coeffs: vec11, degree: int):
        """The real roots of sum(coeffs[k] z**k) (degree 1..8, coeffs[degree] != 0), ascending, then the nearly
        real complex pairs (next to stationary points of p, both members).

        Returns (real parts, imaginary parts (vec8 each), their count, certified): certified is 1 where every
        iteration converged, each real root is isolated, each pair is the only pair of roots near its stationary
        point and no other stationary point has a root near it (see the module docstring), else 0 (the roots
        are then not to be relied on)."""
        n = degree
        for k0 in range(n + 1):
            if not wp.isfinite(coeffs[k0]):  # overflowed coefficients: no answer (Aberth-Ehrlich and QR fail too)
                return vec8(), vec8(), int(0), int(0)
        bound = root_bound(coeffs, n)
        ends = vec8()  # the roots of the previous derivative, ascending: the inner ends of the brackets
        end_count = int(0)
        stationary = vec8()
        stationary_count = int(0)
        certified = int(1)
        for level in range(n):
            order = n - 1 - level
            q = scaled_derivative(coeffs, n, order)
            d = level + 1
            found = vec8()
            count = int(0)
            left = -bound
            f_left, _s = poly_eval(q, d, left)
            for i in range(end_count + 1):
                right = bound
                if i < end_count:
                    right = ends[i]
                f_right, _s2 = poly_eval(q, d, right)
                if (f_left < T(0.0)) != (f_right < T(0.0)):
                    root, converged = bracketed_root(q, d, left, right, f_left)
                    found[count] = root
                    count += 1
                    if converged == 0:
                        certified = 0
                left = right
                f_left = f_right
            if order == 0:
                stationary = ends
                stationary_count = end_count
            ends = found
            end_count = count
        imag = vec8()
        total = end_count
        paired = int(0)  # bit k: real root k is one of a close pair
        for k2 in range(stationary_count):
            c = stationary[k2]
            a2 = taylor_coefficients(coeffs, n, c)
            near = not (wp.abs(a2[0]) > tail_bound(a2, n, 1, T(ISOLATION) * (T(1.0) + wp.abs(c))))
            # (a pair a little further out is looked for too, only to be divided out in the certificate)
            if near or not (wp.abs(a2[0]) > tail_bound(a2, n, 1, T(PAIR_SEARCH) * (T(1.0) + wp.abs(c)))):
                # roots near c: a nearly real pair (a minimum of |p| at c: a_0 / a_2 > 0), kept with both
                # members as Aberth-Ehrlich would give them, or two close real roots on either side of c
                pair_ok = int(0)
                if a2[0] * a2[2] > T(0.0) and total + 2 <= n:
                    z, pair_ok = complex_newton(coeffs, n, vec2(c, wp.sqrt(a2[0] / a2[2])))
                    if wp.abs(z[1]) <= T(SEEDED_IMAG) * T(1e-3) * (T(1.0) + wp.abs(z[0])):
                        pair_ok = int(0)  # Newton went to the real axis: a cluster, left to Aberth-Ehrlich
                    for k5 in range(end_count, total):
                        if wp.abs(z[0] - ends[k5]) + wp.abs(wp.abs(z[1]) - wp.abs(imag[k5])) <= T(ISOLATION) * T(1e-3):
                            pair_ok = int(0)  # a pair found twice
                    if pair_ok != 0:
                        ends[total] = z[0]
                        imag[total] = -wp.abs(z[1])
                        ends[total + 1] = z[0]
                        imag[total + 1] = wp.abs(z[1])
                        total += 2
                if a2[0] * a2[2] <= T(0.0) and near:
                    # a maximum of |p|: no root of its own; between two close real roots, they are a pair. Unless
                    # p(c) is zero to rounding: then its sign, and so the roots found next to c, mean nothing
                    _v, _d, rounding = horner_with_bound(coeffs, n, c)
                    pair_ok = int(wp.abs(a2[0]) > T(64.0 * EPS) * rounding)
                    for k3 in range(end_count - 1):
                        if ends[k3] < c and ends[k3 + 1] > c and ends[k3 + 1] - ends[k3] <= T(4.0 * ISOLATION) * (
                                T(1.0) + wp.abs(c)):
                            if (paired >> k3) & 3 != 0:
                                pair_ok = int(0)  # three close real roots: a cluster
                            paired = paired | (3 << k3)
                if pair_ok == 0 and near:
                    certified = 0
        # the certificate of each group (a real root alone, a close real pair, a nearly real pair that the full
        # solve would seed from): exactly its roots lie in the disc about it that reaches ISOLATION past them
        k4 = int(0)
        while certified != 0 and k4 < total:
            group = 1 << k4
            centre = ends[k4]
            reach = T(0.0)
            inside = int(1)
            check = int(1)
            if k4 < end_count and (paired >> k4) & 1 != 0:
                group = 3 << k4
                centre = T(0.5) * (ends[k4] + ends[k4 + 1])
                reach = T(0.5) * (ends[k4 + 1] - ends[k4])
                inside = 2
            if k4 >= end_count:
                group = 3 << k4
                reach = wp.abs(imag[k4])
                inside = 2
                check = int(reach <= T(SEEDED_IMAG) * (T(1.0) + wp.abs(centre)))
            if check != 0 and isolated(coeffs, n, ends, imag, total, group, centre,
                                       reach + T(ISOLATION) * (T(1.0) + wp.abs(centre)), inside) == 0:
                certified = 0
            k4 += inside
        return ends, imag, total, certified

    return SimpleNamespace(complex_mul=complex_mul, complex_div=complex_div, newton_ratio=newton_ratio,
                           horner_with_bound=horner_with_bound, scaled_derivative=scaled_derivative, root_bound=root_bound,
                           bracketed_root=bracketed_root, taylor_coefficients=taylor_coefficients,
                           tail_bound=tail_bound, complex_newton=complex_newton, isolated=isolated,
                           real_roots=real_roots)


_float64 = make_real_roots(FLOAT64)
complex_mul = _float64.complex_mul
complex_div = _float64.complex_div
newton_ratio = _float64.newton_ratio
horner_with_bound = _float64.horner_with_bound
scaled_derivative = _float64.scaled_derivative
root_bound = _float64.root_bound
bracketed_root = _float64.bracketed_root
taylor_coefficients = _float64.taylor_coefficients
tail_bound = _float64.tail_bound
complex_newton = _float64.complex_newton
isolated = _float64.isolated
real_roots = _float64.real_roots
