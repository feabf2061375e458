"""The forward projection polynomial (kernel and numpy baseline) and the companion-QR root finder."""
import importlib.util

import numpy as np
import pytest

from quadproj.reference import baseline
from quadproj.reference.groundtruth import trace_backward
from quadproj.engine.polynomial import forward_polynomial, polynomial_roots

from .conftest import CONFIGURATIONS, IDS


def rotated_instances(mirror, cop, n, seed):
    """Ground truth in the rotated frame (COP = (0, d_y, d_z)): parameters (n, 8) and the true z of M."""
    points, m = trace_backward(mirror, cop, n, seed=seed)
    d_y = np.hypot(cop[0], cop[1])
    cos_a, sin_a = cop[1] / d_y, cop[0] / d_y
    u = points[:, 0] * cos_a - points[:, 1] * sin_a
    v = points[:, 0] * sin_a + points[:, 1] * cos_a
    params = np.column_stack([np.full(len(u), mirror.A), np.full(len(u), mirror.B), np.full(len(u), mirror.C),
                              np.full(len(u), d_y), np.full(len(u), cop[2]), u, v, points[:, 2]])
    return params, m[:, 2]


@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS, ids=IDS)
def test_kernel_polynomial_equals_numpy_and_vanishes_at_the_true_z(name, mirror, cop, convex):
    params, true_z = rotated_instances(mirror, cop, 500, seed=11)
    if mirror.is_cone:  # next to the apex's fourfold root the relative test means little (see recovered_fraction)
        away = np.abs(true_z - mirror.apex_z) > 1e-3 * mirror.size
        params, true_z = params[away], true_z[away]
    fp, c1 = forward_polynomial(*params.T)
    fp_np, c1_np = baseline.forward_polynomial(*params.T)
    scale = np.abs(fp).max(axis=1, keepdims=True)
    np.testing.assert_allclose(fp / scale, fp_np / scale, atol=1e-12)
    np.testing.assert_allclose(c1, c1_np, rtol=1e-14, atol=1e-14)
    # FP(z_true) = 0 relative to the size of its terms (plus rounding of the largest coefficient)
    powers = true_z[:, None] ** np.arange(11)
    value = np.sum(fp * powers, axis=1)
    magnitude = np.sum(np.abs(fp * powers), axis=1)
    assert np.all(np.abs(value) <= 1e-9 * magnitude + 1e-12 * scale[:, 0])
    # c1(z)^2 divides FP: deflating twice leaves F8 with the same root
    f8 = baseline.deflate_linear(baseline.deflate_linear(fp / scale, c1[:, 1], c1[:, 0]), c1[:, 1], c1[:, 0])
    value8 = np.sum(f8 * powers[:, :9], axis=1)
    magnitude8 = np.sum(np.abs(f8 * powers[:, :9]), axis=1)
    assert np.all(np.abs(value8) <= 1e-8 * magnitude8 + 1e-12 * np.abs(f8).max(axis=1))


def test_cone_polynomial_has_the_apex_factor():
    name, mirror, cop, convex = CONFIGURATIONS[7]
    params, _ = rotated_instances(mirror, cop, 200, seed=12)
    fp, c1 = forward_polynomial(*params.T)
    fp /= np.abs(fp).max(axis=1, keepdims=True)
    # apex at z = 0: the four lowest coefficients of FP vanish
    assert np.abs(fp[:, :4]).max() <= 1e-12


@pytest.mark.parametrize("degree", range(1, 9))
@pytest.mark.parametrize("solver", ["qr", "aberth"])
def test_roots_match_numpy(degree, solver):
    rng = np.random.default_rng(degree)
    coeffs = rng.normal(size=(2000, degree + 1))
    roots = polynomial_roots(coeffs, solver=solver)
    assert np.all(np.isfinite(roots[:, :degree])) and np.all(np.isnan(roots[:, degree:]))
    # real roots are reported as exactly real, as many as numpy finds
    real_counts = [(np.abs(np.roots(row[::-1]).imag) < 1e-9).sum() for row in coeffs[:200]]
    np.testing.assert_array_equal((np.isfinite(roots[:200]) & (roots[:200].imag == 0)).sum(axis=1), real_counts)
    for row, found in zip(coeffs[:200], roots[:200]):
        reference = np.roots(row[::-1])
        distance = np.abs(found[:degree, None] - reference[None, :]).min(axis=1)
        assert distance.max() <= 1e-8 * (1 + np.abs(reference).max())


@pytest.mark.parametrize("solver", ["qr", "aberth"])
def test_roots_on_clustered_and_wide_roots(solver):
    rng = np.random.default_rng(3)
    cases = []
    for _ in range(300):
        base = rng.uniform(-1, 1)
        chosen = np.concatenate([[base, base + 1e-7, base - 1e-7], rng.uniform(-3, 3, 3), [50.0, -1e-3]])
        cases.append(np.polynomial.polynomial.polyfromroots(chosen))
    roots = polynomial_roots(np.array(cases), solver=solver)
    assert np.all(np.isfinite(roots))
    # clusters: each true root has a computed root within sqrt(eps)-ish; isolated roots to 1e-9
    for case, found in zip(cases, roots):
        true = np.polynomial.polynomial.polyroots(case)
        err = np.abs(true[:, None] - found[None, :]).min(axis=1)
        assert err.max() <= 1e-4


@pytest.mark.parametrize("solver", ["qr", "aberth"])
def test_roots_beside_one_huge_root(solver):
    """A root 1e8..1e16 times the others (a far COP's polynomial kept to its full degree, issue 12, F41): every
    small root found, Aberth to 1e-9, QR to 1e-3 (LAPACK's eigenvalues of the same companion matrix, numpy.roots,
    are up to 2.7e-4 off here; the forward kernel polishes roots on the polynomial). QR's balanced companion matrix
    has a zero diagonal under a first row of 1e15: EISPACK's deflation test against the whole matrix's norm split
    it where it must not (a spurious root 0, the others up to 0.12 off)."""
    rng = np.random.default_rng(41)
    cases, truths = [], []
    for degree in range(3, 9):
        for _ in range(40):
            small = rng.uniform(-0.2, 0.2, degree - 1)
            huge = rng.choice([-1, 1]) * 10.0 ** rng.uniform(8, 16)
            truths.append(np.sort(small))
            row = np.zeros(9)
            row[:degree + 1] = np.polynomial.polynomial.polyfromroots(np.append(small, huge)) / huge
            cases.append(row)
    roots = polynomial_roots(np.array(cases), solver=solver)
    for true, found in zip(truths, roots):
        found = found[np.isfinite(found) & (np.abs(found) < 1.0)]
        assert len(found) == len(true), found
        err = np.abs(true[:, None] - found[None, :]).min(axis=1)
        assert err.max() <= (1e-9 if solver == "aberth" else 1e-3), (true, found)
    # the reproducer's own deflated polynomial (COP 5.2e3 sizes from a unit sphere), numpy's roots as reference
    row = np.array([1.004617068991801e-04, -1.2397732602136028e-03, -2.4652117982320487e-02, 8.707921600173206e-02,
                    1.0, 2.0860506691780088e-16])
    found = polynomial_roots(row[None], solver=solver)[0, :5]
    reference = np.roots(row[::-1])
    assert np.abs(found[:, None] - reference[None, :]).min(axis=1).max() <= 1e-9 * np.abs(found).clip(1, None).max()
    assert np.abs(found - 0).min() > 1e-3  # no spurious root 0


def test_roots_reject_bad_shapes_and_constant_rows():
    with pytest.raises(ValueError, match="coeffs must have shape"):
        polynomial_roots(np.zeros((3, 12)))
    with pytest.raises(ValueError, match="solver must be one of"):
        polynomial_roots(np.zeros((3, 3)), solver="eig")
    roots = polynomial_roots(np.array([[1.0, 0.0, 0.0], [2.0, -1.0, 0.0]]))
    assert np.all(np.isnan(roots[0]))
    assert roots[1, 0] == pytest.approx(2.0)


@pytest.mark.skipif(importlib.util.find_spec("sympy") is None, reason="needs the dev extra (sympy)")
def test_derivation_script_checks_pass():
    import runpy
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "docs" / "derive_forward_polynomial.py"
    namespace = runpy.run_path(str(script))
    namespace["run_checks"](instances=3, verbose=False)
