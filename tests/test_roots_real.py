"""The real-roots-only solver (kernels/real_roots.py, ``solver="realroots"``): its roots against numpy's
companion-matrix eigenvalues (an independent solver), its certificate on clusters, and the full solve with it
against the full solve with Aberth-Ehrlich (same valid masks, status codes and mirror points)."""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import quadproj
from quadproj.core.tables import FLOAT64
from quadproj.engine.polynomial import polynomial_roots

from . import fuzz_strategies as fz
from .conftest import AXIAL_Z, CONFIGURATIONS, IDS


def certified_rows(coeffs):
    """(roots (N, 8) complex from the realroots solver, certified (N,)): NaN rows where it did not certify."""
    roots = polynomial_roots(coeffs, solver="realroots")
    reference = polynomial_roots(coeffs, solver="aberth")
    # a certified row has its entries; an uncertified one is all NaN (so is a certified one with no candidate)
    nearly_real = (np.abs(reference.imag) <= 0.05) & ~np.isnan(reference.real)
    return roots, ~np.isnan(roots[:, 0]) | ~np.any(nearly_real, axis=1)


def candidates_of(row, window):
    """The roots of numpy.roots(row) (ascending coefficients) with |imag| <= window (1 + |re|), sorted."""
    r = np.roots(row[::-1])
    r = r[np.abs(r.imag) <= window * (1 + np.abs(r.real))]
    return r[np.lexsort((r.imag, r.real))]


@pytest.mark.parametrize("degree", range(1, 9))
def test_real_roots_are_numpys_on_random_polynomials(degree):
    rng = np.random.default_rng(degree)
    coeffs = rng.normal(size=(3000, degree + 1))
    roots, certified = certified_rows(coeffs)
    assert certified.mean() > 0.99  # the fallback to Aberth-Ehrlich stays rare
    for row, got, ok in zip(coeffs, roots, certified):
        if not ok:
            continue
        want = np.roots(row[::-1])
        real = np.sort(want.real[np.abs(want.imag) <= 1e-9 * (1 + np.abs(want.real))])
        got = got[~np.isnan(got)]
        got_real = np.sort(got.real[got.imag == 0])
        assert len(got_real) == len(real)
        np.testing.assert_allclose(got_real, real, rtol=1e-7, atol=1e-7)
        for z in got[got.imag != 0]:  # the nearly real pairs are roots too
            assert np.min(np.abs(want - z)) <= 1e-6 * (1 + abs(z))


def test_no_nearly_double_root_is_lost():
    """Polynomials with a close real pair, a nearly real complex pair or a triple cluster (where Sturm-free
    real-root finders lose roots): a certified answer holds every root the full solve would seed from
    (|imag| <= tables.imag (1 + |z|)), and every other root the full solve sees within its cluster window."""
    rng = np.random.default_rng(5)
    rows = []
    for _ in range(3000):
        centre = rng.uniform(-1.5, 1.5)
        gap = 10.0 ** rng.uniform(-9, -1)
        kind = rng.integers(3)
        if kind == 0:
            cluster = [centre, centre + gap]
        elif kind == 1:
            cluster = [centre + 1j * gap, centre - 1j * gap]
        else:
            cluster = [centre, centre + gap, centre - gap * rng.uniform(0.5, 2.0)]
        others = list(rng.uniform(-2, 2, size=rng.integers(1, 4)))
        pair = rng.uniform(-2, 2) + 1j * rng.uniform(0.05, 1.0)
        poly = np.real(np.poly(cluster + others + [pair, np.conj(pair)]))
        rows.append(np.pad(poly[::-1], (0, 9 - len(poly))))
    coeffs = np.array(rows)
    roots, certified = certified_rows(coeffs)
    checked = 0
    for row, got, ok in zip(coeffs, roots, certified):
        if not ok:
            continue
        checked += 1
        got = got[~np.isnan(got)]
        for z in candidates_of(row, FLOAT64.imag):
            assert np.min(np.abs(got - z), initial=np.inf) <= 1e-5 * (1 + abs(z)), (row, got, z)
    assert checked > 1000  # most are certified: only the tightest clusters go to Aberth-Ehrlich


def project_pair(points, cop, mirror, **options):
    """forward_project with Aberth-Ehrlich and with the real-roots solver (the full solve)."""
    return [quadproj.forward_project(points, cop, mirror, device="cpu", fast_path=False, solver=solver, **options)
            for solver in ("aberth", "realroots")]


def assert_same(a, b, size):
    np.testing.assert_array_equal(a.valid, b.valid)
    np.testing.assert_array_equal(a.status, b.status)
    both = a.valid & b.valid
    # 1e-12 sizes, and 1e-12 of M's distance from the origin (the two polishes stop at different roundings:
    # 2.5e-12 for a grazing reflection 65 sizes out, cos 0.023)
    err = np.linalg.norm(a.mirror_points[both] - b.mirror_points[both], axis=1)
    tol = 1e-12 * (size + np.linalg.norm(a.mirror_points[both], axis=1))
    assert np.all(err <= tol), (err - tol).max()


@pytest.mark.parametrize("view", ["off-axis", "axial"])
@pytest.mark.parametrize("name, mirror, cop, convex", CONFIGURATIONS, ids=IDS)
def test_full_solve_gives_aberths_answers(name, mirror, cop, convex, view):
    from quadproj.reference.groundtruth import trace_backward

    if view == "axial":
        cop = (0.0, 0.0, AXIAL_Z.get(name, cop[2]))
    points, _ = trace_backward(mirror, np.asarray(cop), 1500, seed=3)
    rng = np.random.default_rng(4)  # and points anywhere around the mirror (no reflection for many)
    around = rng.uniform(-3, 3, size=(1500, 3)) * mirror.size
    points = np.concatenate([points, around])
    aberth, real = project_pair(points, cop, mirror, all_solutions=True)
    assert_same(aberth, real, mirror.size)


def test_overflowed_coefficients_fail_as_with_aberth():
    # points whose squares overflow: Aberth-Ehrlich and QR report SOLVER_FAILED, and so must the real roots
    points = [[1e200, 0.0, 0.0], [1e300, 1e300, 0.0], [2.0, 0.5, 0.1]]
    aberth, real = project_pair(points, [0.3, 0.2, 3.0], quadproj.Mirror.sphere(1.0))
    assert_same(aberth, real, 1.0)
    assert list(real.status[:2]) == [quadproj.Status.SOLVER_FAILED] * 2


@settings(max_examples=60, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large])
@given(scene=fz.scenes(), spec=fz.point_specs())
def test_fuzz_scenes_give_aberths_answers(scene, spec):
    points = fz.make_points(scene, spec, fz.POINT_COUNT["quick"])
    mirror = scene.mirror()
    aberth, real = project_pair(points, scene.cop(), mirror)
    assert_same(aberth, real, mirror.size)
