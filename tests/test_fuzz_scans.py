"""Targeted scans of backward-traced pairs for the kinds of scene where issue 12's first ground-truth run missed
"five ordinary points in 720k": an ellipsoid seen from inside (where the default also broke the shortest-path
rule), a convex hyperboloid (Aberth failed where QR found the point), a very flat hyperboloid, and a COP 6e-8 sizes
inside a concave hyperboloid (2 of 3 images found). (The fifth, a COP near a cylinder, is F4/F5 in
test_fuzz_findings.py.) The original reproducers were not kept; these scans draw such scenes at random
(deterministic seeds), trace at least ``PAIRS`` pairs per kind (4e4 on CI, 1e5 with ``QUADPROJ_FUZZ=long``) and
require every one recovered, by the default call (or another valid image with a path no longer: the shortest-path
rule) and among all_solutions, and every valid row to pass the independent check (tests/fuzz_strategies.py:
check_rows).

Measured 2026-12-16 (this 2-core VM, 1e5 pairs a kind): no miss seen from inside an ellipsoid or of a convex
hyperboloid; the very flat hyperboloids (b/a = 3..100) missed 0.065% of pairs by accuracy (valid answers
2e-8..1.8e-4 sizes from the traced point at cos 5e-8..8e-5 from grazing) until kernels/reflection.py:
refine_reflection re-took its differences over shorter steps, 3 in 1e5 since (F33); a COP just inside a concave
hyperboloid missed 1 (F34, 3.8e-9 sizes off). Both none since refine_reflection takes the miss's analytic Jacobian
and also refines where the residual over the miss's weakest slope is large (2026-12-16, sixth session).
Cylinders seen from 1e1..1e7 radii (F36; with pairs 1e-8..1e-3 radii from the mirror): 152 wrong valid rows in
1e5 before each point was solved at its reflection's height, none since, and none missed (~10 s). Paraboloids
seen from 1e2..1e6 sizes (F35): 26 missed in 1e5 (F13's CAMERA_RAY_BLOCKED and F37), none wrong valid (~10 s).
Sixth session (2026-12-16): COPs exactly on a clip plane (none missed) and exactly on the cut-away quadric (F12:
34% missed, CAMERA_RAY_BLOCKED, until kernels/geometry.py: segment_blocked stopped treating a crossing at the COP
itself as one merged with M; 1 in 1e5 since, F30's kind), and needle-like sheets clipped far (F38: 6 in 3e4 until
Mirror.centred took the sharp kept vertex as the origin; none in 1e5 since), ~15 s each.
Paraboloids seen from far: none missed since the sixth session's fix (the solvers' degree, F13, F37). Oblate
ellipsoids with the COP next to the equator's fold (F39; P out to 1e5 radii): 142 missed in 1e5, 2 since the
fallback seeds (sixth session).
Sixth session (2026-12-16): near-axial COPs inside concave mirrors (1e-18..1e-5 sizes off the axis, where the
axial and the general equation are both solved since F21's fix) and COPs 1e-7..1e-4 sizes outside a paraboloid
(F6's region, no longer excluded from the fuzz): none of 1e5 pairs missed each, on main as on the branch (~16 s).
Seventh session (2026-12-17): the cylinders are also traced out to 1e5 radii along the reflected ray (F42): 5 valid
rows failed the check before the refinement's miss dropped its rounding along the rays (M 5e-14 radii outside, a
ray grazing at 7e-6 rad), none since.
Tenth session (2026-12-17): COPs 1e2..1e6 own sizes up inside hyperboloids, cones cut below the apex and
paraboloids (F51's geometry; F54), traced near the COP's height: 703 of 100,238 pairs lost (every solver returning
the far wall's reflection) until the call's length scale grew with the COP's distance for every mirror that
reaches infinity, 185 (103 on one-sheet and 29 on two-sheet hyperboloids, mostly asymptote slopes <= 0.3, 51 on
paraboloids, 2 on cones: the roots of reflections within a few sizes of one another, 1e2+ sizes from the frame's
origin, come out as one cluster), none since P's foot point on the mirror is also seeded where P lies within
NEAR_FRACTION (5%) of |P - COP| of it (kernels/forward.py: seeds_next_to_surface), ~15 s. The other side (the COP
1e-3..1e-1 of the wall's radius from the wall, points out to 100 sizes): 1 of 100,498 lost, by all_solutions only
(F55), none since the midpoint of COP and P is seeded too where both lie within NEAR_FRACTION (10% now) of
|P - COP| of the mirror (13 of 500,429 before, eleventh session), ~15 s.
"""
import math
import os
from types import SimpleNamespace

import numpy as np
import pytest

import quadproj
from quadproj import Mirror

from .fuzz_strategies import (EPS, Frame, agreement_tolerance, centring_shift, check_rows, incidence_sine,
                              surface_distance, traced_pairs)

# 4e4 pairs a kind on CI (4-8 s each on 2 cores), 1e5 with QUADPROJ_FUZZ=long (the figures above), or
# QUADPROJ_SCAN_PAIRS. The seeds are fixed, so a CI scan is the first 4e4 pairs of the long one.
PAIRS = int(float(os.environ.get("QUADPROJ_SCAN_PAIRS", 1e5 if os.environ.get("QUADPROJ_FUZZ") == "long" else 4e4)))
PER_TRACE = 400  # pairs asked of each trace kind, per configuration
TRACE_KINDS = [dict(distance=(0.02, 0.5)), dict(distance=(0.5, 5.0)), dict(distance=(5.0, 100.0)),
               dict(min_incidence_deg=70.0, max_incidence_deg=89.5)]


def _log_uniform(rng, lo, hi):
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def _near_axis(rng, cop):
    """Three COPs in ten moved to within 1e-8..1e-1 of the axis."""
    if rng.random() < 0.3:
        cop[:2] *= 10 ** rng.uniform(-8, -1)
    return cop


def ellipsoid_from_inside(rng):
    """Ellipsoids (h/a = 0.2..5), clipped or not, with the COP inside."""
    h = _log_uniform(rng, 0.2, 5.0)
    z_min, z_max = [(-math.inf, math.inf), (rng.uniform(-h, 0.8 * h), math.inf), (-math.inf, rng.uniform(-0.8 * h, h)),
                    (rng.uniform(-h, 0.0), rng.uniform(0.2 * h, h))][rng.integers(4)]
    mirror = Mirror.ellipsoid(1.0, h, z_min=z_min, z_max=z_max)
    while True:
        u = rng.uniform(-1, 1, 3)
        if u @ u < 0.9:
            return mirror, _near_axis(rng, u * [1.0, 1.0, h])


def convex_hyperboloid(rng):
    """Upper sheets (b/a = 0.1..3), unclipped or with a rim, seen from outside the solid (a convex mirror)."""
    b = _log_uniform(rng, 0.1, 3.0)
    mirror = Mirror.hyperboloid(1.0, b, z_rim=None if rng.random() < 0.4 else 1.0 + rng.uniform(0.2, 5.0))
    while True:
        cop = _near_axis(rng, np.array([rng.normal() * 3, rng.normal() * 3, rng.uniform(-4, 6)]))
        if not mirror.solid_contains(cop) and abs(mirror.radius_squared(cop[2]) - cop[0] ** 2 - cop[1] ** 2) > 1e-3:
            return mirror, cop


def flat_hyperboloid(rng):
    """Very flat upper sheets (b/a = 3..100, nearly a plane cone), seen from anywhere."""
    b = _log_uniform(rng, 3.0, 100.0)
    mirror = Mirror.hyperboloid(1.0, b, z_rim=None if rng.random() < 0.5 else 1.0 + rng.uniform(0.01, 2.0))
    while True:
        cop = _near_axis(rng, np.array([rng.normal() * b, rng.normal() * b, rng.uniform(-3, 4)]))
        if abs(mirror.radius_squared(cop[2]) - cop[0] ** 2 - cop[1] ** 2) > 1e-3 * b * b:
            return mirror, cop


def cop_just_inside_a_concave_hyperboloid(rng):
    """Upper sheets (b/a = 0.2..3) with the COP inside the solid, 3e-9..3e-6 sizes from the surface."""
    b = _log_uniform(rng, 0.2, 3.0)
    rim = None if rng.random() < 0.4 else 1.0 + rng.uniform(0.5, 5.0)
    mirror = Mirror.hyperboloid(1.0, b, z_rim=rim)
    z = 1.0 + 10 ** rng.uniform(-6, -1) if rng.random() < 0.3 else rng.uniform(1.0, rim or 4.0)
    phi = rng.uniform(0, 2 * np.pi)
    rho = math.sqrt(mirror.radius_squared(z))
    on = np.array([rho * math.cos(phi), rho * math.sin(phi), z])
    normal = np.array([2 * on[0], 2 * on[1], 2 * mirror.A * z + mirror.B])
    step = 10 ** rng.uniform(-8.5, -5.5) * mirror.size * normal / np.linalg.norm(normal)
    return mirror, on - step if mirror.solid_contains(on - step) else on + step


def cylinder_far_cop(rng):
    """Cylinders (radius 1e-3..1e3), clipped nowhere, on both sides or on one, seen from 1e1..1e7 radii away:
    off the axis, near it, or on it (inside the cylinder, far up or down the axis). F36: from 1e5 radii the
    kernels worked at the COP's height and broke the law of reflection for points next to the mirror."""
    radius = _log_uniform(rng, 1e-3, 1e3)
    k = rng.uniform(0.5, 5.0) * radius
    z_min, z_max = [(-math.inf, math.inf), (-math.inf, math.inf), (-k, k), (-k, math.inf), (-math.inf, k)][
        rng.integers(5)]
    mirror = Mirror(0.0, 0.0, radius * radius, z_min=z_min, z_max=z_max)
    distance = 10 ** rng.uniform(1, 7) * radius
    elevation = rng.uniform(-0.5 * np.pi, 0.5 * np.pi)
    azimuth = rng.uniform(0, 2 * np.pi)
    cop = distance * np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
                               math.sin(elevation)])
    if rng.random() < 0.3:  # on the axis (10^-8..1 radii off it), far up or down inside the cylinder
        cop[:2] = radius * 10 ** rng.uniform(-8, 0) * np.array([math.cos(azimuth), math.sin(azimuth)])
    return mirror, cop


def paraboloid_far_cop(rng):
    """Paraboloids (focal length 1e-2..1e2, opening up or down), unclipped or rimmed 10..200 sizes along, seen
    from 1e2..1e6 sizes away; traced out to 100 sizes along the axis (EXTRA_TRACES). F35: from 1.1e5 sizes the
    full solve said NOT_A_REFLECTION for a reflection 86 sizes out that the fast path found."""
    f = _log_uniform(rng, 1e-2, 1e2) * rng.choice([-1.0, 1.0])
    size = 4 * abs(f)
    rim = math.inf if rng.random() < 0.6 else rng.uniform(10.0, 200.0) * size
    mirror = Mirror.paraboloid(f, z_min=-rim if f < 0 else -math.inf, z_max=rim if f > 0 else math.inf)
    while True:
        direction = rng.normal(size=3)
        cop = 10 ** rng.uniform(2, 6) * size * direction / np.linalg.norm(direction)
        if rng.random() < 0.2:
            cop[:2] *= 10 ** rng.uniform(-8, -1)
        if not mirror.solid_contains(cop):
            return mirror, cop


def needle_sheet_clipped_far(rng):
    """F38's neighbourhood: one sheet of a needle-like two-sheet hyperboloid (b/a = 0.1..0.3), its vertex kept and
    its other end clipped 8..14 a along the axis, with a bound at the centre (in the gap between the sheets, where
    the fuzz had it), seen from up to 4 a off the axis between the bound and 2 a beyond the vertex (on the axis
    too). Centred at the middle of the clip range, the vertex (radius of curvature b^2/a) lay up to 0.85 sizes
    from the origin and the full solve lost reflections near it."""
    b, far = _log_uniform(rng, 0.1, 0.3), rng.uniform(8.0, 14.0)
    side = rng.choice([-1.0, 1.0])  # the upper or the lower sheet
    z_min, z_max = sorted((0.0, side * (1.0 + far)))
    mirror = Mirror(-b * b, 0.0, -b * b, z_min, z_max)
    while True:
        radius = 0.0 if rng.random() < 0.1 else rng.uniform(0.05, 4.0)
        phi = rng.uniform(0, 2 * np.pi)
        cop = _checked_cop(mirror, np.array([radius * math.cos(phi), radius * math.sin(phi),
                                             side * rng.uniform(0.0, 3.0)]))
        if cop is not None:
            return mirror, cop


def cop_far_inside_an_unbounded_mirror(rng):
    """F51 / F54: an upper two-sheet hyperboloid sheet (b/a = 0.1..3), a one-sheet hyperboloid (asymptote slope
    0.1..1), a cone cut 1 unit above its apex (half angle 0.2..1.2 rad) or an upward paraboloid (focal length
    0.1..2), none with a rim, the COP 1e2..1e6 own sizes up inside, 0..0.8 of the wall's radius off the axis;
    traced around the COP's height (``around_cop`` in TRACES_AROUND_COP), points next to the wall."""
    family = rng.integers(4)
    if family == 0:
        k = _log_uniform(rng, 0.1, 3.0)
        mirror = Mirror(-k * k, 0.0, -k * k, z_min=0.0)
    elif family == 1:
        k = _log_uniform(rng, 0.1, 1.0)
        mirror = Mirror(-k * k, 0.0, 1.0)
    elif family == 2:
        mirror = Mirror(-math.tan(rng.uniform(0.2, 1.2)) ** 2, 0.0, 0.0, z_min=1.0)  # the upper nappe above z = 1
    else:
        mirror = Mirror.paraboloid(_log_uniform(rng, 0.1, 2.0))
    z0, centred = mirror.centred()
    height = z0 + 10 ** rng.uniform(2, 6) * centred.size
    radius = math.sqrt(mirror.radius_squared(height)) * rng.uniform(0.0, 0.8)
    phi = rng.uniform(0, 2 * np.pi)
    return mirror, np.array([radius * math.cos(phi), radius * math.sin(phi), height])


def cop_next_to_the_wall_far_inside(rng):
    """F54's other side: the mirrors and heights of cop_far_inside_an_unbounded_mirror, the COP 1e-3..1e-1 of the
    wall's radius inside the wall, points traced near its height out to 100 sizes (the COP's foot point is seeded
    only within 1e-3 sizes: a relative rule would seed nearly every point of an ordinary scene)."""
    mirror, cop = cop_far_inside_an_unbounded_mirror(rng)
    wall = math.sqrt(mirror.radius_squared(float(cop[2]))) * (1.0 - 10 ** rng.uniform(-3, -1))
    phi = rng.uniform(0, 2 * np.pi)
    return mirror, np.array([wall * math.cos(phi), wall * math.sin(phi), cop[2]])


def _clipped_quadric(rng):
    """(mirror, (lo, hi)): a quadric of a random family (sphere, ellipsoid, paraboloid opening up or down, one sheet
    of a two-sheet hyperboloid, a cone's nappe, a one-sheet hyperboloid, a cylinder; unit size) clipped below, above
    or both, and the z range of the family's sheet (its vertex to 4 sizes along where it is unbounded) that the
    clip bounds cut."""
    family = rng.integers(7)
    if family == 0:
        A, B, C, lo, hi = 1.0, 0.0, 1.0, -1.0, 1.0
    elif family == 1:
        h = _log_uniform(rng, 0.3, 3.0)
        A, B, C, lo, hi = 1.0 / h ** 2, 0.0, 1.0, -h, h
    elif family == 2:
        f = _log_uniform(rng, 0.25, 1.0) * rng.choice([-1.0, 1.0])
        A, B, C, lo, hi = 0.0, -4 * f, 0.0, *((0.0, 4.0) if f > 0 else (-4.0, 0.0))
    elif family == 3:  # (z/1)^2 - rho^2/b^2 = 1, one sheet: its vertex at +-1 (F38: b = 0.2, 13 along)
        b, far = _log_uniform(rng, 0.15, 2.0), rng.choice([5.0, 14.0])
        A, B, C, lo, hi = -b * b, 0.0, -b * b, *((1.0, far) if rng.random() < 0.5 else (-far, -1.0))
    elif family == 4:
        t = math.tan(rng.uniform(0.3, 1.2))
        A, B, C, lo, hi = -t * t, 0.0, 0.0, *((0.0, 4.0) if rng.random() < 0.5 else (-4.0, 0.0))
    elif family == 5:  # one sheet: rho^2 = 1 + k z^2
        A, B, C, lo, hi = -_log_uniform(rng, 0.2, 2.0), 0.0, 1.0, -3.0, 3.0
    else:
        A, B, C, lo, hi = 0.0, 0.0, 1.0, -3.0, 3.0
    u = np.sort(rng.uniform(0.1, 0.9, 2))
    cut = rng.integers(3)  # below, above, both
    z_min = lo + u[0] * (hi - lo) if cut != 1 else -math.inf
    z_max = lo + u[1] * (hi - lo) if cut != 0 else math.inf
    if family in (3, 4):  # keep one sheet / nappe: a bound at the centre (apex) where the clip leaves it open
        z_min = max(z_min, 0.0) if lo >= 0.0 else z_min
        z_max = min(z_max, 0.0) if hi <= 0.0 else z_max
    return Mirror(A, B, C, z_min, z_max), (lo, hi)


def _checked_cop(mirror, cop):
    """cop where forward_project takes it (not on the kept mirror, a length it can square), else None."""
    try:
        quadproj.engine.parameters.check_cop(cop, mirror)
    except ValueError:
        return None
    return cop


def cop_on_a_clip_plane(rng):
    """F12's neighbourhood (a): the COP exactly at the height of a clip bound (a plane where the mirror is cut),
    on the axis, inside the rim's circle or outside it, for each family of _clipped_quadric."""
    while True:
        mirror, _ = _clipped_quadric(rng)
        z = rng.choice([bound for bound in (mirror.z_min, mirror.z_max) if math.isfinite(bound)])
        rim = math.sqrt(max(mirror.radius_squared(z), 0.0)) or 1.0
        radius = rim * [0.0, rng.uniform(0.05, 0.95), rng.uniform(1.05, 3.0)][rng.integers(3)]
        phi = rng.uniform(0, 2 * np.pi)
        cop = _checked_cop(mirror, np.array([radius * math.cos(phi), radius * math.sin(phi), z]))
        if cop is not None:
            return mirror, cop


def cop_on_the_cut_away_quadric(rng):
    """F12 (b): the COP exactly on the quadric where the clip range has cut it away (as float64 rounds
    sqrt(rho^2(z)) at its height): anywhere on the cut-away part of the sheet, or on the other sheet or nappe where
    the family has one, or (one in four) at a cut-away vertex or pole, on the axis (not a cone's apex: its rays run
    along the mirror or miss it)."""
    while True:
        mirror, (lo, hi) = _clipped_quadric(rng)
        vertices = [z for z in mirror.extent() if math.isfinite(z)]  # poles, a paraboloid's vertex
        if mirror.A < 0.0 and mirror.C < 0.0:  # a two-sheet hyperboloid: rho^2 = b^2 (z^2 - 1)
            vertices = [-1.0, 1.0]
        vertices = [z for z in vertices if not mirror.contains_height(z)]
        if vertices and rng.random() < 0.25:
            z, rho = rng.choice(vertices), 0.0
        else:
            z = rng.uniform(min(lo, -hi), max(hi, -lo))  # the sheet, and the other one where there is one
            rho2 = mirror.radius_squared(z)
            if mirror.contains_height(z) or not rho2 > 0.0:
                continue
            rho = math.sqrt(rho2)
        phi = rng.uniform(0, 2 * np.pi)
        cop = _checked_cop(mirror, np.array([rho * math.cos(phi), rho * math.sin(phi), z]))
        if cop is not None:
            return mirror, cop


def cop_near_an_equator_fold(rng):
    """Oblate ellipsoids x^2 + y^2 + A z^2 = 1 (A = 4..200), unclipped, with the COP just outside the equator,
    0.3..3 times the meridian's radius of curvature there (1/A) out and within 0.3 h of its plane: next to the fold
    where two reflections merge; traced out to 1e5 radii (EXTRA_TRACES). F39: with P 3e4 radii away the
    coefficients' rounding turned FP's two real roots into a complex pair (NO_REAL_ROOT)."""
    A = _log_uniform(rng, 4.0, 200.0)
    azimuth = rng.uniform(0, 2 * np.pi)
    radius = 1.0 + _log_uniform(rng, 0.3, 3.0) / A
    height = rng.uniform(-0.3, 0.3) / math.sqrt(A)
    return Mirror(A, 0.0, 1.0), np.array([radius * math.cos(azimuth), radius * math.sin(azimuth), height])


def axial_cop_inside_a_concave_mirror(rng):
    """Paraboloids, spheres, ellipsoids (h/a = 0.3..3) and upper hyperboloid sheets (b/a = 0.3..3), clipped or not,
    with the COP inside the quadric (a concave view, F < 0) and 1e-18..1e-5 sizes off the axis (F21: within the
    axial switch, 1e-7 sizes, pairs of images ~sqrt(offset) apart were one root of the axial equation)."""
    family = rng.integers(4)
    if family == 0:
        mirror = Mirror.paraboloid(_log_uniform(rng, 0.1, 2.0), z_max=rng.uniform(1.0, 4.0))
        z = rng.uniform(0.01, 1.2) * mirror.z_max
    elif family == 1:
        mirror = Mirror.sphere(1.0, z_max=rng.uniform(-0.5, 1.0) if rng.random() < 0.5 else math.inf)
        z = rng.uniform(-0.95, 0.95)
    elif family == 2:
        h = _log_uniform(rng, 0.3, 3.0)
        mirror = Mirror.ellipsoid(1.0, h, z_max=rng.uniform(-0.5, 1.0) * h if rng.random() < 0.5 else math.inf)
        z = rng.uniform(-0.95, 0.95) * h
    else:
        mirror = Mirror.hyperboloid(1.0, _log_uniform(rng, 0.3, 3.0), z_rim=rng.uniform(1.5, 5.0))
        z = rng.uniform(1.01, 1.2 * mirror.z_max)
    # off the axis along +x: EXTRA_TRACES also traces in the plane of COP and axis (azimuths 0 and pi)
    return mirror, np.array([10 ** rng.uniform(-18, -5) * mirror.centred()[1].size, 0.0, z])


def cop_just_outside_a_paraboloid(rng):
    """Paraboloids (focal length 0.1..2, opening up or down), unclipped or rimmed, with the COP outside the solid
    1e-7..1e-4 sizes from the surface: half next to the vertex (F6: a COP 1e-6 below the vertex missed 3.6% of
    traced pairs, NOT_A_REFLECTION for reflections next to the COP), half anywhere on the kept part."""
    f = _log_uniform(rng, 0.1, 2.0) * rng.choice([-1.0, 1.0])
    rim = math.inf if rng.random() < 0.5 else rng.uniform(1.0, 4.0) * abs(f)
    mirror = Mirror.paraboloid(f, z_min=-rim if f < 0 else -math.inf, z_max=rim if f > 0 else math.inf)
    size = mirror.centred()[1].size
    rho = 0.0 if rng.random() < 0.5 else rng.uniform(0.0, 2.0) * abs(f)
    phi = rng.uniform(0, 2 * np.pi)
    on = np.array([rho * math.cos(phi), rho * math.sin(phi), rho * rho / (4 * f)])
    normal = np.array([2 * on[0], 2 * on[1], -4 * f])
    step = 10 ** rng.uniform(-7, -4) * size * normal / np.linalg.norm(normal)
    return mirror, on + step if not mirror.solid_contains(on + step) else on - step


KINDS = {"ellipsoid_from_inside": ellipsoid_from_inside, "convex_hyperboloid": convex_hyperboloid,
         "flat_hyperboloid": flat_hyperboloid,
         "cop_just_inside_a_concave_hyperboloid": cop_just_inside_a_concave_hyperboloid,
         "cylinder_far_cop": cylinder_far_cop, "paraboloid_far_cop": paraboloid_far_cop,
         "cop_on_a_clip_plane": cop_on_a_clip_plane, "cop_on_the_cut_away_quadric": cop_on_the_cut_away_quadric,
         "needle_sheet_clipped_far": needle_sheet_clipped_far, "cop_near_an_equator_fold": cop_near_an_equator_fold,
         "axial_cop_inside_a_concave_mirror": axial_cop_inside_a_concave_mirror,
         "cop_just_outside_a_paraboloid": cop_just_outside_a_paraboloid,
         "cop_far_inside_an_unbounded_mirror": cop_far_inside_an_unbounded_mirror,
         "cop_next_to_the_wall_far_inside": cop_next_to_the_wall_far_inside}
SEEDS = {"convex_hyperboloid": 12, "cop_just_inside_a_concave_hyperboloid": 13, "ellipsoid_from_inside": 14,
         "flat_hyperboloid": 15, "cylinder_far_cop": 16, "paraboloid_far_cop": 17, "cop_on_a_clip_plane": 18,
         "cop_on_the_cut_away_quadric": 19, "needle_sheet_clipped_far": 20, "cop_near_an_equator_fold": 21,
         "axial_cop_inside_a_concave_mirror": 22, "cop_just_outside_a_paraboloid": 23,
         "cop_far_inside_an_unbounded_mirror": 24, "cop_next_to_the_wall_far_inside": 25}
EXTRA_TRACES = {"cylinder_far_cop": [dict(distance=(1e-8, 1e-3)),  # F36: points next to the mirror
                                     dict(distance=(1e3, 1e5))],  # F42: far along the ray, rays nearly axial
                "paraboloid_far_cop": [dict(distance=(5.0, 100.0), z_range=(-30.0, 30.0))],  # F35: M far out
                "cop_near_an_equator_fold": [dict(distance=(1e2, 1e5))],  # F39: P far away
                "axial_cop_inside_a_concave_mirror": [dict(distance=(0.02, 5.0), azimuths=[0.0, math.pi])] * 3}
# kinds traced only around the COP's height (heights within 10% of the COP's, in the mirror's own size)
TRACES_AROUND_COP = {"cop_far_inside_an_unbounded_mirror": [dict(distance=(0.02, 0.5), around_cop=True),
                                                            dict(distance=(0.5, 5.0), around_cop=True)],
                     "cop_next_to_the_wall_far_inside": [dict(distance=(0.5, 5.0), around_cop=True),
                                                         dict(distance=(5.0, 100.0), around_cop=True)]}


def _tolerance(frame, truth, points, cop):
    """How far (caller's units) a right answer may be from the traced M: the agreement tolerance, the centring
    shift, and the rounding floor near grazing incidence, 8 eps x path / cos (an angle known to eps moves M
    along the surface by that much)."""
    cos = np.sqrt(np.maximum(1.0 - incidence_sine(frame, truth, cop) ** 2, 1e-300))
    path = np.linalg.norm(truth - cop, axis=1) + np.linalg.norm(points - truth, axis=1)
    return agreement_tolerance(frame, truth) + centring_shift(frame, truth, cop) + 8 * EPS * path / cos


def _camera_ray_in_the_mirror(frame, cop, truth):
    """(n,) True where the camera ray COP -> M lies in the quadric (a COP on a cone, cylinder or one-sheet
    hyperboloid, M on the generator through it): F vanishes all along it (at the COP, at M, and its quadratic term
    d_x^2 + d_y^2 + A d_z^2), the ray grazes every point of the generator, and each one within the clip range
    reflects P as well as the traced M (the same path length): no single answer to recover."""
    d = frame.to_frame(truth) - frame.to_frame(np.asarray(cop, float)[None])
    quadratic = d[:, 0] ** 2 + d[:, 1] ** 2 + frame.A * d[:, 2] ** 2
    return (surface_distance(frame, cop)[0] <= 1e-9) & (np.abs(quadratic) <= 1e-9 * np.sum(d * d, axis=1))


def scan_configuration(mirror, cop, seed, traces=TRACE_KINDS):
    """(pairs, misses) for one scene: misses lists (what, status, error in sizes) for each pair not recovered,
    tracing ``traces`` (trace_backward's options, PER_TRACE pairs each)."""
    frame = Frame(mirror, cop)
    scene = SimpleNamespace(mirror=lambda: mirror, cop=lambda: np.asarray(cop, float))
    pairs, misses = 0, []
    for k, trace in enumerate(traces):
        trace = dict(trace)
        if trace.pop("around_cop", False):  # traced_pairs works in the mirror's own size, centred
            z0, centred = mirror.centred()
            height = (float(cop[2]) - z0) / centred.size
            trace["z_range"] = (0.9 * height, 1.1 * height)
        points, truth = traced_pairs(scene, PER_TRACE, seed * len(traces) + k, **trace)
        keep = ~_camera_ray_in_the_mirror(frame, cop, truth)
        points, truth = points[keep], truth[keep]
        if len(points) == 0:
            continue
        pairs += len(points)
        tol = _tolerance(frame, truth, points, cop)
        true_path = check_rows(frame, truth, points, cop).path
        every = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=True)
        default = quadproj.forward_project(points, cop, mirror, device="cpu")
        for name, result in (("default", default), ("all_solutions", every)):  # no wrong answer marked valid
            rows, slot = np.nonzero(result.valid if name == "all_solutions" else result.valid[:, None])
            m = result.mirror_points[rows, slot] if name == "all_solutions" else result.mirror_points[rows]
            bad = ~check_rows(frame, m, points[rows], cop).ok
            misses += [(f"{name}: wrong valid", 0, math.nan)] * int(bad.sum())
        err = np.where(every.valid, np.linalg.norm(every.mirror_points - truth[:, None], axis=2), np.inf).min(axis=1)
        for i in np.flatnonzero(err > tol):
            misses.append(("all_solutions: traced M not among the images", int(every.status[i]), err[i] / frame.size))
        # the default: the traced M, or an image whose path is no longer (the shortest path wins) ...
        path = check_rows(frame, np.where(default.valid[:, None], default.mirror_points, truth), points, cop).path
        near = np.linalg.norm(default.mirror_points - truth, axis=1) <= tol
        recovered = default.valid & (near | (path <= true_path + tol))
        for i in np.flatnonzero(~recovered):
            misses.append(("default: not recovered", int(default.status[i]), err[i] / frame.size))
        # ... and no longer than any image all_solutions finds
        every_path = np.where(every.valid, np.linalg.norm(every.mirror_points - cop, axis=2)
                              + np.linalg.norm(points[:, None] - every.mirror_points, axis=2), np.inf).min(axis=1)
        longer = default.valid & (path > every_path + tol)
        misses += [("default: not the shortest path", 0, math.nan)] * int(longer.sum())
    return pairs, misses


# open findings: the fraction of pairs a kind may miss (the issue's bar is 99.99% recovered). F33 and F34 (3 and 1
# in 1e5 flat hyperboloids / COPs just inside a concave one) and the far paraboloids (26 in 1e5: F13, F37) are
# fixed (sixth session): none allowed since
MISSES_ALLOWED = {  # F30's kind: a COP on a cylinder's cut-away part, a ray 3e-6 (cos) from grazing along it: an
                  # answer 5.9e-9 sizes from the traced M (allowed 3.8e-9), 1 pair in 1e5 (2026-12-16)
                  "cop_on_the_cut_away_quadric": 1e-5,
                  # F39's kind: 142 traced pairs of 1e5 missed before the fallback seeds (kernels/forward.py:
                  # seeds_from_every_root), 2 since (NO_REAL_ROOT, two scenes), 2026-12-16 (sixth session)
                  "cop_near_an_equator_fold": 1e-4}
# (F55, cop_next_to_the_wall_far_inside: all_solutions lost 1 image in 40,096 pairs (CI) and 13 in 500,429, each of
# a pair that the default recovered, none since the midpoint of COP and P is seeded and NEAR_FRACTION is 10%)
# (F54, cop_far_inside_an_unbounded_mirror: 703 of 100,238 pairs lost in the mirror's own size, 185 after the call's
# scale grew with the COP's distance, none since P's foot point is seeded within NEAR_FRACTION of |P - COP|)


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_traced_pairs_of_the_issue_12_misses_are_all_recovered(kind):
    rng = np.random.default_rng(SEEDS[kind])
    pairs, misses, configuration = 0, [], 0
    while pairs < PAIRS:
        mirror, cop = KINDS[kind](rng)
        traces = TRACES_AROUND_COP.get(kind, TRACE_KINDS + EXTRA_TRACES.get(kind, []))
        n, found = scan_configuration(mirror, cop, configuration, traces)
        pairs, configuration = pairs + n, configuration + 1
        misses += [(mirror, cop.tolist(), *miss) for miss in found]
    assert pairs >= PAIRS
    wrong = [miss for miss in misses if "wrong valid" in miss[2]]
    assert not wrong, f"{len(wrong)} wrong valid rows: {wrong[:3]}"
    allowed = math.floor(MISSES_ALLOWED.get(kind, 0.0) * pairs)
    assert len(misses) <= allowed, f"{len(misses)} of {pairs} traced pairs ({configuration} scenes): {misses[:3]}"


def test_numpy_baseline_refines_as_the_kernels_on_very_flat_hyperboloids():
    """The numpy baseline (quadproj/reference/baseline.py: refine_reflection, its trigger in polish_reflection)
    mirrors kernels/reflection.py: on very flat hyperboloids seen near grazing (F33's kind: b/a = 3..100,
    incidence 89.5..90 degrees) both find every traced M that the kernel finds, each within the scan's tolerance
    of the traced point, and they agree with each other. Before 2026-12-16 (sixth session) the baseline had 4 fixed
    finite-difference steps and no quarter steps: 1.5e-7 sizes off on F33's pair (the kernel 2.7e-7)."""
    from quadproj.reference.baseline import forward_project_numpy

    rng = np.random.default_rng(33)
    checked = 0
    for configuration in range(12):
        mirror, cop = flat_hyperboloid(rng)
        scene = SimpleNamespace(mirror=lambda: mirror, cop=lambda: np.asarray(cop, float))
        points, truth = traced_pairs(scene, 150, configuration, min_incidence_deg=89.5)
        if len(points) == 0:
            continue
        frame = Frame(mirror, cop)
        tol = _tolerance(frame, truth, points, cop)
        kernel = quadproj.forward_project(points, cop, mirror, device="cpu", all_solutions=True)
        baseline = forward_project_numpy(points, cop, mirror, all_solutions=True)
        errors = [np.where(r.valid, np.linalg.norm(r.mirror_points - truth[:, None], axis=2), np.inf).min(axis=1)
                  for r in (kernel, baseline)]
        assert (errors[0] <= tol).all() and (errors[1] <= tol).all(), (mirror, cop)
        nearest = [r.mirror_points[np.arange(len(points)), np.where(r.valid, np.linalg.norm(
            r.mirror_points - truth[:, None], axis=2), np.inf).argmin(axis=1)] for r in (kernel, baseline)]
        assert (np.linalg.norm(nearest[0] - nearest[1], axis=1) <= tol).all()
        checked += len(points)
    assert checked >= 300
    # F33's own pair, where the baseline was 1.5e-7 sizes off before
    mirror = Mirror(-4548.672879181183, 0.0, -4548.672879181183, z_min=0.0)
    cop = [20.37128681685011, -28.174755338047564, -0.447477802649082]
    point = [-538.3618613062266, 5168.737479794604, 77.05871006285166]
    m = np.array([-538.0144457849701, 5165.506083942144, 77.01053441920229])
    baseline = forward_project_numpy([point], cop, mirror)
    assert baseline.valid[0]
    assert np.linalg.norm(baseline.mirror_points[0] - m) <= 2e-9 * Frame(mirror, cop).size
