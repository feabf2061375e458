"""Derive the forward projection polynomial from first principles with SymPy, and check the implementation.

Run:  python docs/derive_forward_polynomial.py        (needs the dev extra: pip install -e .[dev])

What it does (docs/derivation.md explains each step):
 1. mirror, normal, the axis point K of the normal, the plane of reflection through K, COP and P  -> c1, c2, c3
    (and the sign erratum of the seed's c3);
 2. IE1: x from the plane substituted into the mirror equation             -> k41, k42, k43 (seed eq. 4-5);
 3. the law of reflection v_r x (P - M) = 0 with x^2 eliminated             -> E3 = k31 y^2 + k32 y + k33;
    the seed's v_r is 4x ours;
 4. FP = Res_y(IE1, E3): on exact random instances it factors as c1(z)^2 F8(z) with F8 of degree 8 (the seed's
    eq. 10 as printed has degree 10: the second erratum); the degenerate configurations and their degrees;
 5. the implementation: quadproj.reference.baseline (numpy) and the Warp kernel reproduce FP on those instances.
"""
import random
import sys

import sympy as sp

A, B, C, d_y, d_z, u, v, w, x, y, z = sp.symbols("A B C d_y d_z u v w x y z")
COP = sp.Matrix([0, d_y, d_z])
P = sp.Matrix([u, v, w])
M = sp.Matrix([x, y, z])
MIRROR = x**2 + y**2 + A * z**2 + B * z - C
RHO2 = C - A * z**2 - B * z  # x^2 + y^2 on the mirror


def plane_of_reflection():
    """c1, c2, c3 with c1 x + c2 y + c3 = 0 the plane through K, COP and P (scaled by 2 as in the seed)."""
    n = sp.Matrix([x, y, A * z + B / 2])
    K = M - n  # x and y components vanish: the normal meets the axis at K
    assert sp.simplify(K[0]) == 0 and sp.simplify(K[1]) == 0
    normal = (COP - K).cross(P - K)
    plane = sp.expand(2 * normal.dot(M - K))
    c1, c2 = plane.coeff(x), plane.coeff(y)
    c3 = sp.expand(plane - c1 * x - c2 * y)
    return [sp.expand(c) for c in (c1, c2, c3)]


def seed_plane():
    """The seed's eq. (3) as printed."""
    c1 = (B + 2 * A * z) * (d_y - v) + 2 * d_y * (w - z) + 2 * v * (z - d_z)
    c2 = u * (B + 2 * d_z - 2 * z + 2 * A * z)
    c3 = u * d_y * (B + 2 * A * z)
    return [sp.expand(c) for c in (c1, c2, c3)]


def reflection_vector():
    """V = (n.n) v_i - 2 n (v_i.n): the reflected direction times n.n (no division)."""
    n = sp.Matrix([x, y, A * z + B / 2])
    v_i = M - COP
    return (n.dot(n)) * v_i - 2 * n * (v_i.dot(n))


def on_mirror(expr):
    """Reduce an expression in x with x^2 = rho2 - y^2."""
    poly = sp.Poly(sp.expand(expr), x)
    out = 0
    for (power,), coeff in poly.terms():
        out += coeff * (RHO2 - y**2) ** (power // 2) * x ** (power % 2)
    return sp.expand(out)


def derive(verbose=True):
    """Steps 1-3; returns c1, c2, c3, k41, k42, k43, k31, k32, k33 (polynomials in z)."""
    say = print if verbose else (lambda *a: None)
    c1, c2, c3 = plane_of_reflection()
    s1, s2, s3 = seed_plane()
    assert sp.expand(c1 - s1) == 0 and sp.expand(c2 - s2) == 0
    assert sp.expand(c3 + s3) == 0, "expected the seed's c3 with the opposite sign"
    say("1. plane of reflection: c1, c2 as in the seed; c3 = -u d_y (B + 2 A z)  (seed eq. 3 prints +: erratum 1)")
    x_of_plane = -(c2 * y + c3) / c1
    ie1 = sp.expand(sp.cancel(MIRROR.subs(x, x_of_plane) * c1**2))
    k41, k42, k43 = [sp.expand(ie1.coeff(y, k)) for k in (2, 1, 0)]
    assert sp.expand(k41 - (c1**2 + c2**2)) == 0
    assert sp.expand(k42 - (-2 * d_y * u**2 * (B + 2 * A * z) * (B + 2 * d_z - 2 * z + 2 * A * z))) == 0
    assert sp.expand(k43 - (c3**2 + c1**2 * (A * z**2 + B * z - C))) == 0
    say("2. IE1 = k41 y^2 + k42 y + k43: k41 = c1^2 + c2^2 and k42 as printed in the seed; k43 = c3^2 + c1^2 q(z)")
    V = reflection_vector()
    seed_vr = [
        x * (4 * A**2 * z**2 + 4 * A * B * z - 4 * A * z**2 + 8 * d_z * A * z + B**2 + 4 * d_z * B - 4 * C + 8 * d_y * y),
        4 * A**2 * y * z**2 - 4 * d_y * A**2 * z**2 + 4 * A * B * y * z - 4 * d_y * A * B * z - 4 * A * y * z**2
        + 8 * d_z * A * y * z + 4 * d_y * A * z**2 + B**2 * y - d_y * B**2 + 4 * d_z * B * y + 4 * d_y * B * z
        + 8 * d_y * y**2 - 4 * C * y - 4 * C * d_y,
        4 * C * z - 4 * C * d_z + B**2 * d_z - 4 * A * z**3 - 4 * B * z**2 + 3 * B**2 * z + 4 * A**2 * z**3 - 4 * B * C
        + 4 * A**2 * d_z * z**2 - 8 * A * C * z + 4 * B * d_y * y + 4 * B * d_z * z + 8 * A * B * z**2
        + 4 * A * d_z * z**2 + 4 * A * B * d_z * z + 8 * A * d_y * y * z,
    ]
    for k in range(3):
        assert on_mirror(4 * V[k] - seed_vr[k]) == 0
    say("3. reflected vector: the seed's v_r is 4 (n.n) v_r on the mirror, as printed")
    cross = V.cross(P - M)
    e3 = on_mirror(cross[0])
    assert sp.Poly(e3, x).degree() == 0, "E3 must hold no x"
    k31, k32, k33 = [sp.expand(e3.coeff(y, k)) for k in (2, 1, 0)]
    seed_k31 = -4 * d_y * (B + 2 * w - 2 * z + 2 * A * z)
    seed_k32 = (4 * C * d_z + 4 * C * w - 8 * C * z - B**2 * d_z - B**2 * w + 4 * B * z**2 - 2 * B**2 * z + 4 * B * C
                - 4 * A**2 * d_z * z**2 - 4 * A**2 * w * z**2 + 8 * A * C * z + 4 * B * d_y * v - 4 * B * d_z * w
                - 4 * A * B * z**2 + 4 * A * d_z * z**2 + 4 * A * w * z**2 - 4 * A * B * d_z * z - 4 * A * B * w * z
                + 8 * A * d_y * v * z - 8 * A * d_z * w * z)
    seed_k33 = (4 * A**2 * v * z**3 - 4 * A**2 * d_y * z**3 - 4 * B * C * v - 4 * C * d_z * v + 4 * C * d_y * w
                - 4 * C * d_y * z + 4 * C * v * z + B**2 * d_z * v + B**2 * d_y * w + 4 * A * d_y * z**3
                + 4 * B * d_y * z**2 - B**2 * d_y * z - 4 * A * v * z**3 - 4 * B * v * z**2 + 3 * B**2 * v * z
                - 4 * A * B * d_y * z**2 + 8 * A * B * v * z**2 + 4 * A * d_z * v * z**2 - 4 * A * d_y * w * z**2
                + 4 * A**2 * d_z * v * z**2 + 4 * A**2 * d_y * w * z**2 - 8 * A * C * v * z + 4 * B * d_z * v * z
                - 4 * B * d_y * w * z + 4 * A * B * d_z * v * z + 4 * A * B * d_y * w * z)
    for ours, seed in ((k31, seed_k31), (k32, seed_k32), (k33, seed_k33)):
        assert sp.expand(-4 * ours - seed) == 0
    assert sp.degree(k32, z) == 2 and sp.degree(k33, z) == 3
    say("   E3 = x-component of V x (P - M) = -1/4 of the seed's E3 (k31, k32, k33 as printed); deg 1, 2, 3 in z")
    return c1, c2, c3, k41, k42, k43, k31, k32, k33


def resultant(k41, k42, k43, k31, k32, k33):
    """Res_y of two quadratics in y (the seed's eq. 10 expanded)."""
    return (k41 * k33 - k43 * k31) ** 2 - (k41 * k32 - k42 * k31) * (k42 * k33 - k43 * k32)


def random_instance(rng, **fixed):
    """Exact rational A, B, C, d_y, d_z, u, v, w (fixed ones override)."""
    values = {A: sp.Rational(rng.randint(-9, 9), 7), B: sp.Rational(rng.randint(-9, 9), 5),
              C: sp.Rational(rng.randint(1, 9), 3), d_y: sp.Rational(rng.randint(1, 9), 4),
              d_z: sp.Rational(rng.randint(-9, 9), 3), u: sp.Rational(rng.randint(1, 9), 5),
              v: sp.Rational(rng.randint(-9, 9), 5), w: sp.Rational(rng.randint(-9, 9), 5)}
    values.update({globals()[k]: sp.nsimplify(val) for k, val in fixed.items()})
    return values


CASES = [
    ("general off-axis", {}),
    ("sphere A = 1", {"A": 1}),
    ("paraboloid A = 0", {"A": 0}),
    ("cylinder A = B = 0", {"A": 0, "B": 0}),
    ("cone B = C = 0", {"A": -1, "B": 0, "C": 0}),
    ("camera on the axis d_y = 0", {"d_y": 0}),
    ("P in the plane of COP and axis u = 0", {"u": 0}),
]


def run_checks(instances=3, verbose=True):
    """All steps; raises AssertionError on any mismatch. Returns the table of degenerate cases."""
    import numpy as np

    say = print if verbose else (lambda *a: None)
    c1, c2, c3, k41, k42, k43, k31, k32, k33 = derive(verbose)
    fp = resultant(k41, k42, k43, k31, k32, k33)
    rng = random.Random(2011)
    table = []
    say("4. FP = Res_y(IE1, E3) on exact random instances: degree, factors")
    for name, fixed in CASES:
        for _ in range(instances):
            values = random_instance(rng, **fixed)
            while sp.Poly(c1.subs(values), z).degree() < (0 if fixed.get("A") == 1 else 1):
                values = random_instance(rng, **fixed)  # avoid accidental constant c1
            fp_i = sp.Poly(sp.expand(fp.subs(values)), z)
            c1_i = sp.Poly(c1.subs(values), z)
            quotient, remainder = sp.div(fp_i, c1_i**2)
            assert remainder.is_zero, f"{name}: c1^2 must divide FP"
            factors = [(sp.Poly(f, z).degree(), m) for f, m in sp.factor_list(quotient.as_expr(), z)[1]]
            if name == "general off-axis":
                assert quotient.degree() == 8 and fp_i.degree() == 10
            if fixed.get("d_y") == 0 or fixed.get("u") == 0:  # the kernels deflate c1^2 once more
                assert sp.div(quotient, c1_i**2)[1].is_zero, f"{name}: F8 = c1^2 F6 expected"
            if fixed.get("B") == 0 and fixed.get("C") == 0:  # the kernels deflate the apex (z - 0)^4
                assert sp.div(quotient, sp.Poly(z**4, z))[1].is_zero, f"{name}: F8 = z^4 F4 expected"
            # the implementation: numpy baseline and the Warp kernel against the exact FP
            exact = np.array([float(fp_i.coeff_monomial(z**k)) for k in range(11)])
            args = [float(values[s]) for s in (A, B, C, d_y, d_z, u, v, w)]
            from quadproj.engine import polynomial
            from quadproj.reference import baseline

            numeric_np = baseline.forward_polynomial(*[np.array([a]) for a in args])[0][0]
            numeric_wp = polynomial.forward_polynomial(*args)[0][0]
            scale = np.abs(exact).max()
            assert np.abs(numeric_np - exact).max() <= 1e-12 * scale, name
            assert np.abs(numeric_wp - exact).max() <= 1e-12 * scale, name
        table.append((name, fp_i.degree(), quotient.degree(), factors))
        say(f"   {name:40s} deg FP {fp_i.degree():2d}, FP / c1^2 degree {quotient.degree()}, factors {factors}")
    say("   the seed's eq. 10 as printed is FP (degree 10); F8 = FP / c1^2 (erratum 2); on the axis and in the")
    say("   plane of COP and axis F8 = c1^2 F6; for a cone F8 = (z - z_apex)^4 F4")
    say("5. quadproj.reference.baseline.forward_polynomial and the Warp kernel reproduce FP to 1e-12 (relative)")
    return table


if __name__ == "__main__":
    run_checks(instances=int(sys.argv[1]) if len(sys.argv) > 1 else 2)
    print("all checks passed")
