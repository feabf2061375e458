"""Per-thread root finders for real polynomials of degree <= 8 (built per precision by make_roots).

``companion_qr_roots``: eigenvalues of the balanced upper-Hessenberg companion matrix by the Francis
double-shift QR iteration (the algorithm of EISPACK's ``hqr``), eigenvalues only.
``aberth_roots``: simultaneous Aberth-Ehrlich iteration on the complex roots (complex numbers as wp.vec2d).
``real_roots``: the real roots only, by a derivative cascade (kernels/real_roots.py), with a certificate that
no other root lies near them or near the real axis (else the caller falls back to ``aberth_roots``).

Both take coefficients in ascending order (``coeffs[k]`` multiplies z**k) with ``coeffs[degree] != 0`` and
return ``(real parts, imaginary parts, ok)`` as ``vec8d``; entries past ``degree`` are 0. ``ok`` is 0 when the
iteration did not converge (the roots are then unusable).
"""
from functools import lru_cache
from types import SimpleNamespace

import warp as wp

from .precision import FLOAT64, func_decorator
from .real_roots import make_real_roots
from .types import vec8d, vec11d

MAX_QR_ITERATIONS = wp.constant(60)
MAX_ABERTH_ITERATIONS = wp.constant(80)
MAX_QR_POLISH = wp.constant(16)  # Aberth sweeps that polish the QR eigenvalues (a few where QR is accurate)
MAX_DEGREE = wp.constant(8)  # the forward polynomial's degree, the size of vec8


@lru_cache(maxsize=None)
def make_roots(precision):
    """The @wp.func s of this module in ``precision`` (kernels/precision.py), as a namespace."""
    T = precision.scalar
    vec2, vec8, vec11, mat88 = precision.vec2, precision.vec8, precision.vec11, precision.mat88
    EPS, RADIX, TWO_PI = precision.tolerances.eps, 2.0, 6.283185307179586
    # LAPACK dlahqr's smallest subdiagonal kept, safmin x n / ulp for n = 8 (float64 8e-292, float32 8e-31)
    SAFE_MIN = (2.2250738585072014e-308 if T == wp.float64 else 1.1754944e-38) * 8.0 / EPS
    # roots_match_coefficients: a cluster of k roots errs by ~eps^(1/k) a member (float64, k = 6: 2.5e-3)
    ROOT_SUM_TOL = 1e-2 if T == wp.float64 else 1e-1
    E_SQUARED = 7.38905609893065
    func = func_decorator(precision)
    real = make_real_roots(precision)

    @func
    def companion_matrix(coeffs: vec11, degree: int):
        """Upper-Hessenberg companion matrix: first row -c[n-1]/c[n] ... -c[0]/c[n], ones below the diagonal."""
        h = mat88()
        lead = coeffs[degree]
        for col in range(degree):
            h[0, col] = -coeffs[degree - 1 - col] / lead
        for row in range(1, degree):
            h[row, row - 1] = T(1.0)
        return h

    @func
    def balance(h: mat88, n: int):
        """Diagonal similarity by powers of 2 that equalises row and column norms (EISPACK ``balanc``)."""
        sqrdx = T(RADIX) * T(RADIX)
        done = int(0)
        sweeps = int(0)
        while done == 0 and sweeps < 20:
            done = int(1)
            sweeps += 1
            for i in range(n):
                r = T(0.0)
                c = T(0.0)
                for j in range(n):
                    if j != i:
                        c += wp.abs(h[j, i])
                        r += wp.abs(h[i, j])
                if c != T(0.0) and r != T(0.0):
                    g = r / T(RADIX)
                    f = T(1.0)
                    s = c + r
                    while c < g:
                        f *= T(RADIX)
                        c *= sqrdx
                    g = r * T(RADIX)
                    while c > g:
                        f /= T(RADIX)
                        c /= sqrdx
                    if (c + r) / f < T(0.95) * s:
                        done = int(0)
                        g = T(1.0) / f
                        for jr in range(n):
                            h[i, jr] = h[i, jr] * g
                        for jc in range(n):
                            h[jc, i] = h[jc, i] * f
        return h

    @func
    def sign_of(a: T, b: T):
        """|a| with the sign of b (Fortran SIGN)."""
        if b >= T(0.0):
            return wp.abs(a)
        return -wp.abs(a)

    @func
    def subdiagonal_negligible(sub: T, upper: T, diag_above: T, diag: T, left: T, below: T):
        """Whether the subdiagonal entry ``sub`` = a[k, k-1] of the active block may be set to zero (``upper`` =
        a[k-1, k], ``diag_above`` = a[k-1, k-1], ``diag`` = a[k, k], ``left`` = a[k-1, k-2] and ``below`` =
        a[k+1, k], 0 where outside the block): LAPACK dlahqr's test. Against the neighbouring diagonal entries,
        or where both are zero against the neighbouring subdiagonal ones (EISPACK hqr took the whole matrix's norm
        there: a companion matrix, zero on its diagonal, with a root of 5e15 beside roots of 0.1 split off a
        subdiagonal 1 as negligible and returned a root 0.0 and the rest 0.01-0.05 off: issue 12, F41), then
        Ahues and Tisseur's check that the split changes no eigenvalue by more than rounding. Scalars, not the
        matrix: this runs in QR's innermost search."""
        size = wp.abs(sub)
        if size == T(0.0):
            return True
        s = wp.abs(diag_above) + wp.abs(diag)
        if s == T(0.0):
            s = wp.abs(left) + wp.abs(below)
        if size > T(EPS) * s:
            return False
        ab = wp.max(size, wp.abs(upper))
        ba = wp.min(size, wp.abs(upper))
        diff = wp.abs(diag_above - diag)
        aa = wp.max(wp.abs(diag), diff)
        bb = wp.min(wp.abs(diag), diff)
        scale = aa + ab
        return ba * (ab / scale) <= wp.max(T(SAFE_MIN), T(EPS) * (bb * (aa / scale)))

    @func
    def hessenberg_qr_eigenvalues(a: mat88, n: int):
        """Eigenvalues of an upper-Hessenberg matrix by Francis double-shift QR (EISPACK hqr, eigenvalues only, with
        LAPACK dlahqr's deflation test: subdiagonal_negligible)."""
        wr = vec8()
        wi = vec8()
        ok = int(1)
        nn = n - 1
        t = T(0.0)
        x = T(0.0)
        y = T(0.0)
        z = T(0.0)
        w = T(0.0)
        p = T(0.0)
        q = T(0.0)
        r = T(0.0)
        s = T(0.0)
        its = int(0)
        while nn >= 0:
            # find a small subdiagonal element a[l, l-1]
            l = int(0)
            ll = nn
            while ll >= 1:
                left = T(0.0)
                if ll >= 2:
                    left = a[ll - 1, ll - 2]
                below = T(0.0)
                if ll + 1 <= nn:
                    below = a[ll + 1, ll]
                if subdiagonal_negligible(a[ll, ll - 1], a[ll - 1, ll], a[ll - 1, ll - 1], a[ll, ll], left, below):
                    a[ll, ll - 1] = T(0.0)
                    l = ll
                    break
                ll -= 1
            x = a[nn, nn]
            if l == nn:
                # one root found
                wr[nn] = x + t
                wi[nn] = T(0.0)
                nn -= 1
                its = int(0)
            else:
                y = a[nn - 1, nn - 1]
                w = a[nn, nn - 1] * a[nn - 1, nn]
                if l == nn - 1:
                    # two roots found
                    p = T(0.5) * (y - x)
                    q = p * p + w
                    z = wp.sqrt(wp.abs(q))
                    x += t
                    if q >= T(0.0):
                        z = p + sign_of(z, p)
                        wr[nn - 1] = x + z
                        wr[nn] = x + z
                        if z != T(0.0):
                            wr[nn] = x - w / z
                        wi[nn - 1] = T(0.0)
                        wi[nn] = T(0.0)
                    else:
                        wr[nn - 1] = x + p
                        wr[nn] = x + p
                        wi[nn - 1] = -z
                        wi[nn] = z
                    nn -= 2
                    its = int(0)
                else:
                    if its >= MAX_QR_ITERATIONS:
                        ok = int(0)
                        break
                    if its == 10 or its == 20 or its == 40:
                        # exceptional shift
                        t += x
                        for i1 in range(nn + 1):
                            a[i1, i1] = a[i1, i1] - x
                        s = wp.abs(a[nn, nn - 1]) + wp.abs(a[nn - 1, nn - 2])
                        x = T(0.75) * s
                        y = x
                        w = T(-0.4375) * s * s
                    its += 1
                    # look for two consecutive small subdiagonal elements
                    m = nn - 2
                    while m >= l:
                        z = a[m, m]
                        r = x - z
                        s = y - z
                        p = (r * s - w) / a[m + 1, m] + a[m, m + 1]
                        q = a[m + 1, m + 1] - z - r - s
                        r = a[m + 2, m + 1]
                        s = wp.abs(p) + wp.abs(q) + wp.abs(r)
                        p /= s
                        q /= s
                        r /= s
                        if m == l:
                            break
                        u = wp.abs(a[m, m - 1]) * (wp.abs(q) + wp.abs(r))
                        v = wp.abs(p) * (wp.abs(a[m - 1, m - 1]) + wp.abs(z) + wp.abs(a[m + 1, m + 1]))
                        if u <= T(EPS) * v:
                            break
                        m -= 1
                    for i2 in range(m + 2, nn + 1):
                        a[i2, i2 - 2] = T(0.0)
                        if i2 != m + 2:
                            a[i2, i2 - 3] = T(0.0)
                    # double QR step on rows l..nn and columns m..nn
                    for k in range(m, nn):
                        if k != m:
                            p = a[k, k - 1]
                            q = a[k + 1, k - 1]
                            r = T(0.0)
                            if k != nn - 1:
                                r = a[k + 2, k - 1]
                            x = wp.abs(p) + wp.abs(q) + wp.abs(r)
                            if x != T(0.0):
                                p /= x
                                q /= x
                                r /= x
                        s = sign_of(wp.sqrt(p * p + q * q + r * r), p)
                        if s != T(0.0):
                            if k == m:
                                if l != m:
                                    a[k, k - 1] = -a[k, k - 1]
                            else:
                                a[k, k - 1] = -s * x
                            p += s
                            x = p / s
                            y = q / s
                            z = r / s
                            q /= p
                            r /= p
                            for j1 in range(k, nn + 1):
                                p = a[k, j1] + q * a[k + 1, j1]
                                if k != nn - 1:
                                    p += r * a[k + 2, j1]
                                    a[k + 2, j1] = a[k + 2, j1] - p * z
                                a[k + 1, j1] = a[k + 1, j1] - p * y
                                a[k, j1] = a[k, j1] - p * x
                            mmin = wp.min(nn, k + 3)
                            for i3 in range(l, mmin + 1):
                                p = x * a[i3, k] + y * a[i3, k + 1]
                                if k != nn - 1:
                                    p += z * a[i3, k + 2]
                                    a[i3, k + 2] = a[i3, k + 2] - p * r
                                a[i3, k + 1] = a[i3, k + 1] - p * q
                                a[i3, k] = a[i3, k] - p
        return wr, wi, ok

    complex_mul, complex_div, newton_ratio = real.complex_mul, real.complex_div, real.newton_ratio

    @func
    def aberth_iterate(coeffs: vec11, degree: int, re: vec8, im: vec8, max_iterations: int):
        """The Aberth-Ehrlich iteration (Gauss-Seidel updates) from the roots ``re`` + i ``im``; real/complex
        decided at the end. A root is final once its correction is below 4 eps |z| or p(z) is zero to rounding
        (|p(z)| <= 4 eps sum |c_k| |z|^k, which multiple roots reach before the first). A root whose Newton
        inclusion disc (radius n |p/p'|) reaches the real axis is made real. ``ok`` is 0 when some root did not
        converge in ``max_iterations`` sweeps."""
        # Loops run to the constant MAX_DEGREE and skip entries past n: with constant bounds the compiler keeps
        # re/im in registers (measured 1.1-1.4x on the CPU against loops to the run-time n, same roots bit for bit;
        # on an H200 the same speed for degrees 7-8, 10% slower for the sphere's degree 4: docs/perf.md).
        n = degree
        done = int(0)
        full = (1 << n) - 1
        it = int(0)
        while done != full and it < max_iterations:
            it += 1
            for i in range(MAX_DEGREE):
                if i < n and (done >> i) & 1 == 0:
                    z = vec2(re[i], im[i])
                    ratio, size, bound = newton_ratio(coeffs, n, z)
                    if size <= T(4.0) * T(EPS) * bound:  # p(z) is zero to rounding: as good as it gets
                        done = done | (1 << i)
                    else:
                        # pull = sum over j != i of 1 / (z - z_j) = conj(d) / |d|^2
                        pull_re = T(0.0)
                        pull_im = T(0.0)
                        for j in range(MAX_DEGREE):
                            if j < n and j != i:
                                d_re = z[0] - re[j]
                                d_im = z[1] - im[j]
                                inv = T(1.0) / (d_re * d_re + d_im * d_im)
                                pull_re += d_re * inv
                                pull_im -= d_im * inv
                        step = complex_div(ratio, vec2(T(1.0), T(0.0)) - complex_mul(ratio, vec2(pull_re, pull_im)))
                        re[i] = z[0] - step[0]
                        im[i] = z[1] - step[1]
                        if wp.length(step) <= T(4.0) * T(EPS) * wp.length(z):
                            done = done | (1 << i)
        ok = int(1)
        if done != full:
            ok = int(0)
        for i2 in range(MAX_DEGREE):
            if i2 < n:
                ratio2, size2, bound2 = newton_ratio(coeffs, n, vec2(re[i2], im[i2]))
                if wp.abs(im[i2]) <= T(n) * wp.length(ratio2) + T(4.0) * T(EPS) * wp.abs(re[i2]):
                    im[i2] = T(0.0)
        return re, im, ok

    @func
    def companion_qr_roots(coeffs: vec11, degree: int):
        """All complex roots of sum(coeffs[k] z**k), degree 1..8, via the balanced companion matrix and QR, then
        polished by the Aberth iteration from those eigenvalues (at most MAX_QR_POLISH sweeps; QR's own roots
        where it does not converge). The eigenvalues carry an error of ~eps x the matrix's norm: beside a root
        1e12 times the others, a cluster of four roots 1.5e-3 apart came out as two complex pairs 1.4e-3 off
        (numpy.roots on the same companion likewise), too far for the seeds (long fuzz, eighth session: F47)."""
        h = balance(companion_matrix(coeffs, degree), degree)
        wr, wi, ok = hessenberg_qr_eigenvalues(h, degree)
        if ok != 0:
            re, im, polished = aberth_iterate(coeffs, degree, wr, wi, MAX_QR_POLISH)
            if polished != 0:
                wr = re
                wi = im
        return wr, wi, ok

    @func
    def roots_match_coefficients(coeffs: vec11, degree: int, re: vec8, im: vec8):
        """1 where the roots' sum and the modulus of their product agree with the coefficients' (Vieta: -c[n-1]
        / c[n] and |c0 / cn|), loosely: the sum within ROOT_SUM_TOL of sum |z| (|re| + |im|), the product's
        squared modulus within a factor e^2 of (c0 / cn)^2 (each well conditioned even for a cluster, whose
        members err by ~eps^(1/k) but not all one way; no sqrt or log). 0 flags a root set that is not the
        polynomial's: Aberth settled two approximations in a 6-root cluster, each converged to rounding there,
        and lost the root at 0 (long fuzz, ninth session, F52: the far vertex of a near-paraboloid two-sheet
        hyperboloid, OFF_MIRROR for every point)."""
        n = degree
        sum_re = T(0.0)
        sum_im = T(0.0)
        sum_abs = T(0.0)
        product2 = T(1.0)
        for k in range(MAX_DEGREE):
            if k < n:
                sum_re += re[k]
                sum_im += im[k]
                sum_abs += wp.abs(re[k]) + wp.abs(im[k])
                product2 *= re[k] * re[k] + im[k] * im[k]
        ok = int(1)
        if wp.abs(sum_re + coeffs[n - 1] / coeffs[n]) + wp.abs(sum_im) > T(ROOT_SUM_TOL) * sum_abs:
            ok = int(0)
        target = coeffs[0] / coeffs[n]
        target2 = target * target
        if coeffs[0] != T(0.0) and not (product2 <= T(E_SQUARED) * target2 and target2 <= T(E_SQUARED) * product2):
            ok = int(0)
        return ok

    @func
    def aberth_roots(coeffs: vec11, degree: int):
        """All complex roots by the Aberth-Ehrlich iteration (aberth_iterate), from a circle of radius
        |c0/cn|^(1/n). ``ok`` is 0 when some root did not converge in MAX_ABERTH_ITERATIONS (the caller then
        falls back to companion QR)."""
        n = degree
        re = vec8()
        im = vec8()
        radius = T(1.0)
        if coeffs[0] != T(0.0):
            radius = wp.pow(wp.abs(coeffs[0] / coeffs[n]), T(1.0) / T(n))
        for k in range(MAX_DEGREE):
            if k < n:
                angle = T(TWO_PI) * T(k) / T(n) + T(0.4)
                re[k] = radius * wp.cos(angle)
                im[k] = radius * wp.sin(angle)
        return aberth_iterate(coeffs, degree, re, im, MAX_ABERTH_ITERATIONS)

    return SimpleNamespace(companion_matrix=companion_matrix,
                           balance=balance,
                           sign_of=sign_of,
                           subdiagonal_negligible=subdiagonal_negligible,
                           hessenberg_qr_eigenvalues=hessenberg_qr_eigenvalues,
                           companion_qr_roots=companion_qr_roots,
                           complex_mul=complex_mul,
                           complex_div=complex_div,
                           newton_ratio=newton_ratio,
                           aberth_iterate=aberth_iterate,
                           aberth_roots=aberth_roots,
                           roots_match_coefficients=roots_match_coefficients,
                           real_roots=real.real_roots)


_float64 = make_roots(FLOAT64)
companion_matrix = _float64.companion_matrix
balance = _float64.balance
sign_of = _float64.sign_of
hessenberg_qr_eigenvalues = _float64.hessenberg_qr_eigenvalues
companion_qr_roots = _float64.companion_qr_roots
complex_mul = _float64.complex_mul
complex_div = _float64.complex_div
newton_ratio = _float64.newton_ratio
aberth_roots = _float64.aberth_roots
real_roots = _float64.real_roots


@wp.kernel(enable_backward=False)
def polynomial_roots_kernel(
    coeffs: wp.array(dtype=vec11d),
    degrees: wp.array(dtype=wp.int32),
    solver: int,
    # outputs
    roots_re: wp.array(dtype=vec8d),
    roots_im: wp.array(dtype=vec8d),
    converged: wp.array(dtype=wp.int32),
):
    """Roots of a batch of polynomials (ascending coefficients, degree 1..8 each); solver 0: QR, 1: Aberth,
    2: the real roots and nearly real pairs only (kernels/real_roots.py), NaN past them (``converged`` 1 where real_roots certified them)."""
    i = wp.tid()
    re = vec8d()
    im = vec8d()
    ok = int(0)
    if solver == 1:
        re, im, ok = aberth_roots(coeffs[i], int(degrees[i]))
    elif solver == 2:
        count = int(0)
        re, im, count, ok = real_roots(coeffs[i], int(degrees[i]))
        for k in range(8):
            if k >= count:
                re[k] = wp.float64(wp.nan)
    else:
        re, im, ok = companion_qr_roots(coeffs[i], int(degrees[i]))
    roots_re[i] = re
    roots_im[i] = im
    converged[i] = ok
