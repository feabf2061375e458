"""Hypothesis strategies and an independent checker for the fuzz suite (tests/test_fuzz.py, issue 12).

A *scene* is a mirror of one family built from canonical parameters (unit size, centred at z = 0), clipped,
scaled by ``scale`` and moved ``offset`` along the axis, plus a centre of projection (COP) of one kind. Points
are drawn by kinds (boxes, near the mirror, far, on the axis, in the plane of COP and axis, traced, non-finite)
from a numpy generator seeded by hypothesis, so examples are reproducible from their printed arguments.

The checker re-derives every validity rule of docs/conventions.md from the definitions, in the mirror's
normalised, centred frame with the centring done in exact rational arithmetic (``Frame``): no solver code, and
not the library's own centring. Tolerances are in sizes of the centred mirror (``Mirror.centred()[1].size``,
the convention of docs/conventions.md) and each is justified where it is defined.
"""
import json
import math
import os
from dataclasses import dataclass, field
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
from hypothesis import assume, strategies as st

import quadproj
from quadproj import Mirror
from quadproj.geometry.rays import first_hit
from quadproj.reference.groundtruth import trace_backward

EPS = 2.220446049250313e-16
ACCURACY = 1e-9        # the documented accuracy target: 1e-9 mirror sizes
FLOAT32_ACCURACY = 1e-4
FLOAT32_GRAZING = 5e-4  # F15: within 3 degrees of grazing (tests/test_float32.py asserts the same bound)
REFLECTION_TOL = 1e-7  # the kernels accept a bisector residual of 1e-8; 10x for the check's own arithmetic
RAY_TOL = 1e-7         # crossings this close to M or to the segment's end are not resolved (see check_rows)
# a rule's margin below this (sizes, or the sine of the angle to the tangent plane): a decision that rounding the
# inputs may flip. Generic scalings, rotations and shifts perturb every input by a few ulps (~1e-16 relative);
# the rules decide at tolerances of 1e-10..1e-8 on quantities whose sensitivity near a boundary (grazing rays,
# rims, tangent crossings, the axial and in-plane switches) reaches 1e6..1e8, so 1e-6 covers what can flip
BORDERLINE = 1e-6

FAMILIES = ("sphere", "ellipsoid", "paraboloid", "hyperboloid", "cone", "cylinder", "raw")
COP_KINDS = ("off_axis", "axial", "near_axial", "near_surface", "inside", "far")
POINT_KINDS = ("box", "traced", "near_mirror", "far", "axis", "cop_plane", "nonfinite")


# ---------------------------------------------------------------------------------------------------------------
# scenes
@dataclass(frozen=True)
class Scene:
    """A mirror and a COP. ``canonical`` mirror: parameters at unit scale centred at 0; ``scale`` and ``offset``
    map canonical (x, y, z) to the caller's (s x, s y, s z + offset)."""

    family: str
    params: tuple
    clip: tuple            # (lo, hi) canonical, +-inf for none
    scale: float
    offset: float
    cop_kind: str
    cop_canonical: tuple

    def mirror(self, scale=None, offset=None):
        return build_mirror(self.family, self.params, self.clip, self.scale if scale is None else scale,
                            self.offset if offset is None else offset)

    def cop(self, scale=None, offset=None):
        s = self.scale if scale is None else scale
        o = self.offset if offset is None else offset
        x, y, z = self.cop_canonical
        return np.array([s * x, s * y, s * z + o])

    def to_caller(self, canonical, scale=None, offset=None):
        s = self.scale if scale is None else scale
        o = self.offset if offset is None else offset
        return np.asarray(canonical, float) * s + [0.0, 0.0, o]

    def replace(self, **changes):
        values = dict(self.__dict__)
        values.update(changes)
        return Scene(**values)

    def describe(self):
        m = self.mirror()
        return (f"Mirror({m.A!r}, {m.B!r}, {m.C!r}, z_min={m.z_min!r}, z_max={m.z_max!r}), "
                f"cop={self.cop().tolist()!r}  [{self.family}{self.params}, clip={self.clip}, scale={self.scale!r}, "
                f"offset={self.offset!r}, cop {self.cop_kind} {self.cop_canonical}]")


def build_mirror(family, params, clip, scale, offset):
    """The caller's Mirror (named constructors where there is one, raw A, B, C otherwise), clipped to ``clip``
    (canonical, intersected with a constructor's own range). ValueError where it has no point in the range."""
    s, o = scale, offset
    if family == "sphere":
        (r,) = params
        base = Mirror.sphere(r * s, center_z=o)
    elif family == "ellipsoid":
        a, h = params
        base = Mirror.ellipsoid(a * s, h * s, center_z=o)
    elif family == "paraboloid":
        (f,) = params
        base = Mirror.paraboloid(f * s, vertex_z=o)
    elif family == "hyperboloid":
        a, b, sheet, rim = params
        base = Mirror.hyperboloid(a * s, b * s, center_z=o, sheet=sheet,
                                  z_rim=None if rim is None else rim * s + o)
    elif family == "cone":
        angle, nappe, rim = params
        base = Mirror.cone(angle, apex_z=o, nappe=nappe, z_rim=None if rim is None else rim * s + o)
    elif family == "cylinder":
        (r,) = params
        base = Mirror(0.0, 0.0, (r * s) ** 2)
    elif family == "raw":
        # canonical x^2 + y^2 + A z^2 + b z - c = 0 at unit size, moved: z -> (z - o) / s
        A, b, c = params
        base = Mirror(A, b * s - 2.0 * A * o, c * s * s - A * o * o + b * s * o)
    else:
        raise ValueError(family)
    lo, hi = clip
    z_min = max(base.z_min, lo * s + o) if math.isfinite(lo) else base.z_min
    z_max = min(base.z_max, hi * s + o) if math.isfinite(hi) else base.z_max
    return Mirror(base.A, base.B, base.C, z_min, z_max)


def canonical_mirror(scene):
    return build_mirror(scene.family, scene.params, scene.clip, 1.0, 0.0)


def _range_of(family, params):
    """A canonical z range where the family has its surface (for clip bounds, surface points)."""
    if family == "sphere":
        return -params[0], params[0]
    if family == "ellipsoid":
        return -params[1], params[1]
    if family == "paraboloid":
        return (0.0, 4.0) if params[0] > 0 else (-4.0, 0.0)
    if family == "hyperboloid":
        a, _, sheet, rim = params
        if sheet == "upper":
            return a, rim if rim is not None else a + 4.0
        return rim if rim is not None else -a - 4.0, -a
    if family == "cone":
        _, nappe, rim = params
        if nappe == "upper":
            return 0.0, rim if rim is not None else 3.0
        return rim if rim is not None else -3.0, 0.0
    return -3.0, 3.0


def log_uniform(lo_exp, hi_exp):
    return st.floats(lo_exp, hi_exp).map(lambda e: 10.0 ** e)


@st.composite
def family_params(draw, family):
    size = log_uniform(-0.7, 0.7)  # 0.2 .. 5 canonical
    if family == "sphere":
        return (draw(size),)
    if family == "ellipsoid":
        a = draw(size)
        return (a, a / draw(log_uniform(-1.3, 1.3)))  # 0.05 .. 20 flattening either way
    if family == "paraboloid":
        return (draw(size) * draw(st.sampled_from([1.0, -1.0])),)
    if family == "hyperboloid":
        a = draw(size)
        b = a * draw(log_uniform(-1.5, 1.5))  # from needle-like to very flat
        sheet = draw(st.sampled_from(["upper", "lower"]))
        rim = draw(st.one_of(st.none(), st.floats(0.1, 5.0)))
        if rim is not None:
            rim = a + rim if sheet == "upper" else -a - rim
        return (a, b, sheet, rim)
    if family == "cone":
        angle = draw(st.floats(0.05, 1.5))
        nappe = draw(st.sampled_from(["upper", "lower"]))
        rim = draw(st.one_of(st.none(), st.floats(0.2, 4.0)))
        if rim is not None and nappe == "lower":
            rim = -rim
        return (angle, nappe, rim)
    if family == "cylinder":
        return (draw(size),)
    # raw A, B, C: any sign of A, the special values and their near neighbours, one-sheet hyperboloids
    # canonical coefficients are 0 or at least 1e-6 (tiny mirrors are the scale's job; see F10 in scenes)
    normal = lambda v: v == 0.0 or abs(v) >= 1e-6
    A = draw(st.one_of(st.floats(-5.0, 5.0), st.sampled_from([0.0, 1.0, -1.0, 1.0 + 1e-9, 1e-9, -1e-9])))
    b = draw(st.floats(-3.0, 3.0).filter(normal))
    c = draw(st.floats(-3.0, 3.0).filter(normal))
    return (A if A == 0.0 or abs(A) >= 1e-12 else 0.0, b, c)


@st.composite
def clips(draw, family, params):
    lo, hi = _range_of(family, params)
    kind = draw(st.sampled_from(["none", "below", "above", "band"]))
    if kind == "none":
        return (-math.inf, math.inf)
    u = sorted(draw(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=2)))
    z_lo, z_hi = lo + u[0] * (hi - lo), lo + u[1] * (hi - lo)
    if kind == "below":
        return (z_lo, math.inf)
    if kind == "above":
        return (-math.inf, z_hi)
    assume(z_hi - z_lo > 1e-3)
    return (z_lo, z_hi)


def _surface_point(mirror, z, phi):
    rho2 = mirror.radius_squared(z)
    if not rho2 > 0:
        return None
    rho = math.sqrt(rho2)
    return np.array([rho * math.cos(phi), rho * math.sin(phi), z])


def _clipped_range(mirror, family, params):
    lo, hi = _range_of(family, params)
    return max(lo, mirror.z_min), min(hi, mirror.z_max)


@st.composite
def cops(draw, kind, mirror, family, params):
    """A canonical COP of ``kind`` for the canonical ``mirror``."""
    if kind == "off_axis":
        return tuple(draw(st.floats(-4.0, 4.0)) for _ in range(3))
    if kind == "axial":
        return (0.0, 0.0, draw(st.floats(-5.0, 5.0)))
    if kind == "near_axial":
        return (draw(log_uniform(-10, -5)), 0.0, draw(st.floats(-5.0, 5.0)))
    if kind == "far":
        d = np.array([draw(st.floats(-1.0, 1.0)) for _ in range(3)])
        assume(np.linalg.norm(d) > 0.1)
        return tuple(d / np.linalg.norm(d) * draw(log_uniform(2, 6)))
    lo, hi = _clipped_range(mirror, family, params)
    assume(lo < hi)
    z = lo + draw(st.floats(0.0, 1.0)) * (hi - lo)
    phi = draw(st.floats(0.0, 2 * math.pi))
    point = _surface_point(mirror, z, phi)
    assume(point is not None)
    if kind == "near_surface":
        n = np.array([point[0], point[1], mirror.A * z + mirror.B / 2])
        n /= np.linalg.norm(n)
        return tuple(point + n * draw(log_uniform(-5.9, -3)) * draw(st.sampled_from([1.0, -1.0])))
    # inside: towards the axis at the same height, where F < 0 (inside a sphere, an ellipsoid, a paraboloid,
    # a hyperboloid's sheet or the waist of a one-sheet hyperboloid, a cone's nappe, a cylinder)
    lam = draw(st.floats(0.0, 0.98))
    return (lam * point[0], lam * point[1], z)


@st.composite
def scenes(draw, families=FAMILIES, cop_kinds=COP_KINDS):
    family = draw(st.sampled_from(families))
    params = draw(family_params(family))
    clip = draw(clips(family, params))
    try:
        canonical = build_mirror(family, params, clip, 1.0, 0.0)
    except ValueError:
        assume(False)
    cop_kind = draw(st.sampled_from(cop_kinds))
    cop = draw(cops(cop_kind, canonical, family, params))
    scale = draw(st.one_of(st.just(1.0), log_uniform(-6, 6), st.integers(-20, 20).map(lambda k: 2.0 ** k)))
    # offsets: none, a few sizes, up to 1e6 sizes; near-surface COPs only where the caller's coefficients
    # represent the surface to well below the COP's distance (far offsets round C by eps x offset^2)
    offset_kind = draw(st.sampled_from(["zero", "near", "far"] if cop_kind != "near_surface" else ["zero", "near"]))
    offset = 0.0
    if offset_kind == "near":
        offset = draw(st.floats(-3.0, 3.0)) * scale
    elif offset_kind == "far":
        offset = draw(st.sampled_from([1.0, -1.0])) * draw(log_uniform(2, 6)) * scale
    # coordinates below 1e-200 are 0 (hypothesis likes subnormals; a scaled subnormal is not a scaled input)
    cop = tuple(0.0 if abs(float(v)) < 1e-200 else float(v) for v in cop)
    scene = Scene(family, params, clip, scale, offset, cop_kind, cop)
    try:
        mirror = scene.mirror()
    except ValueError:
        assume(False)
    assume(abs(offset) <= 1e6 * mirror.centred()[1].size)  # offsets up to 1e6 sizes
    # F10 (test_fuzz_findings.py): a size below ~1e-154 (its square underflows: tiny coefficients, a clip bound
    # at a subnormal height) makes forward_project divide by zero
    assume(mirror.centred()[1].size >= 1e-150)
    try:
        quadproj.engine.parameters.check_cop(scene.cop(), mirror)
    except ValueError:
        assume(False)
    frame = Frame(mirror)
    assume(frame.working is not None)  # a mirror whose kept part is a point up to rounding
    assume(known_scene(scene, frame) is None)
    if cop_kind == "near_surface":
        assume(frame.allow_C + frame.allow_B * 5 < 1e-3 * 1e-6)
    assume(np.all(np.isfinite(scene.cop())))
    return scene


# ---------------------------------------------------------------------------------------------------------------
# the exact, normalised, centred frame and the independent checker
def _frac(x):
    return Fraction(float(x))


class Frame:
    """The mirror in the kernels' convention (moved by z0 = Mirror.centred()[0], divided by the centred size),
    with the moved coefficients computed exactly (Fractions) from the caller's float A, B, C, then rounded once.

    allow_B, allow_C: how far the library's own float64 centring (Mirror.centred) is from the exact one,
    normalised; the library solves on that surface, so its answers are held to ACCURACY of it, and the
    distance between the two surfaces (|dB w - dC| / |grad F|) is allowed on top. ``centring_bound`` is what
    float64 can do (a few ulps of the terms A z0^2, B z0, C): test_fuzz checks the library stays within it.
    """

    def __init__(self, mirror, cop=None):
        z0, centred = mirror.centred()
        self.mirror, self.z0, self.size = mirror, float(z0), call_size(mirror, cop)
        A, B, C, Z, S = (_frac(v) for v in (mirror.A, mirror.B, mirror.C, z0, self.size))
        b_exact, c_exact = 2 * A * Z + B, C - A * Z * Z - B * Z
        self.A = float(mirror.A)
        self.B, self.C = float(b_exact / S), float(c_exact / (S * S))
        self.allow_B = float(abs(_frac(centred.B) - b_exact) / S)
        self.allow_C = float(abs(_frac(centred.C) - c_exact) / (S * S))
        # how well float64 coefficients hold an intended quadric this far from the origin (normalised F, about
        # twice the distance in sizes): a scene built anew elsewhere (scaled, shifted) is another such rounding
        self.coefficient_rounding = EPS * float((abs(A) * Z * Z + abs(B * Z) + abs(C)) / (S * S))
        # normalised: an ulp of unit-size terms at least
        self.centring_bound = 8 * (self.coefficient_rounding + EPS * (abs(self.B) + 1.0))
        # the bounds that cut something (Mirror.effective_bounds, docs/conventions.md): one within the rounding of
        # a pole cuts nothing (F29), and M may lie that rounding beyond it (long fuzz, seventh session: 7e-6
        # sizes below a z_min 1.3e-6 units above an ellipsoid's pole 9e5 sizes out, flagged 'clip')
        z_low, z_high = mirror.effective_bounds()
        self.z_min = (z_low - self.z0) / self.size
        self.z_max = (z_high - self.z0) / self.size
        # (first_hit reads A, B, C, z_min, z_max; a speck of a mirror may not pass Mirror's checks once moved)
        self.normalised = SimpleNamespace(A=self.A, B=self.B, C=self.C, z_min=self.z_min, z_max=self.z_max)
        try:
            self.working = Mirror(centred.A, centred.B / self.size, centred.C / self.size ** 2,
                                  centred.z_min / self.size, centred.z_max / self.size)
        except ValueError:
            self.working = None

    def to_frame(self, x):
        return (np.asarray(x, float) - [0.0, 0.0, self.z0]) / self.size

    def to_caller(self, x):
        return np.asarray(x, float) * self.size + [0.0, 0.0, self.z0]

    def rounding(self, x):
        """Normalised rounding of caller coordinates x (N, 3): eps |x| / size (the representation of M, P)."""
        return EPS * np.linalg.norm(np.asarray(x, float), axis=-1) / self.size

    def value_gradient(self, m):
        f = m[:, 0] ** 2 + m[:, 1] ** 2 + self.A * m[:, 2] ** 2 + self.B * m[:, 2] - self.C
        g = np.stack([2 * m[:, 0], 2 * m[:, 1], 2 * self.A * m[:, 2] + self.B], 1)
        return f, g

    def surface_allowance(self, m):
        """|F_library - F_exact| at normalised points m: the rounding of the library's centring."""
        return self.allow_C + self.allow_B * np.abs(m[:, 2])


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / n


def _crossing_margin(frame, m, direction, length):
    """For segments from M (on the surface) along unit ``direction`` over ``length`` (normalised): how close the
    quadric's other crossing comes to deciding blocking: its distance to M, to the end, to the clip bounds."""
    A = frame.A
    q = direction[:, 0] ** 2 + direction[:, 1] ** 2 + A * direction[:, 2] ** 2
    _, g = frame.value_gradient(m)
    lin = np.einsum("ij,ij->i", g, direction)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(np.abs(q) > 1e-14, -lin / q, np.inf)
    z = m[:, 2] + t * direction[:, 2]
    inside = (t > -BORDERLINE) & (t < length + BORDERLINE)
    with np.errstate(invalid="ignore"):
        to_clip = np.minimum(np.abs(z - frame.z_min), np.abs(frame.z_max - z))
    margin = np.minimum(np.minimum(np.abs(t), np.abs(length - t)), to_clip)
    return np.where(inside, margin, np.inf)


def own_crossing(frame, m, u):
    """|t| of the crossing of the exact quadric nearest to M (normalised, (N, 3)) along unit u (N, 3): the root
    of F(m + t u) = f + l t + q t^2 nearest t = 0 (M's own crossing: M is on the library's surface, within the
    centring allowance of this one); 0 where the line does not cross it."""
    f, g = frame.value_gradient(m)
    lin = np.einsum("ij,ij->i", g, u)
    q = u[:, 0] ** 2 + u[:, 1] ** 2 + frame.A * u[:, 2] ** 2
    disc = lin * lin - 4 * q * f
    s = -0.5 * (lin + np.copysign(np.sqrt(np.maximum(disc, 0.0)), lin))  # the larger root is s / q
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where((disc >= 0) & (s != 0), np.abs(f / s), 0.0)
    return np.where(np.isfinite(t), t, 0.0)


@dataclass
class Check:
    """Per-row results of the independent check (all (N,) arrays)."""

    surface: np.ndarray
    clip: np.ndarray
    reflection: np.ndarray
    same_side: np.ndarray
    camera_ray: np.ndarray
    point_ray: np.ndarray
    margin: np.ndarray
    path: np.ndarray
    details: dict = field(default_factory=dict)

    @property
    def ok(self):
        return self.surface & self.clip & self.reflection & self.same_side & self.camera_ray & self.point_ray

    def failures(self):
        names = ("surface", "clip", "reflection", "same_side", "camera_ray", "point_ray")
        return {name: np.flatnonzero(~getattr(self, name)) for name in names if not getattr(self, name).all()}


def check_rows(frame, mirror_points, points, cop):
    """The rules of docs/conventions.md for rows (M, P) in the caller's frame; COP (3,).

    - on the surface: |F(M)| <= (ACCURACY + rounding of M) |grad F| + the library's centring allowance;
      in the clip range within ACCURACY + rounding (both normalised: sizes).
    - the law of reflection: |unit(P - M) - R unit(COP - M)| <= REFLECTION_TOL + the rounding of the two
      directions (eps |X| / |X - M| each, |X| here and in the caller's frame, x 8) + the normal's error from the
      centring allowance; R reflects about the normal. COP and P strictly on the same side of the tangent plane.
    - the first hit of the COP's ray is M, and M -> P is not blocked: ``first_hit`` of the clipped mirror, cast
      from M (RAY_TOL along) towards the COP and towards P, finds no crossing before RAY_TOL short of the end.
      Cast from M rather than from the COP: the crossings near M are roots near 0 there, well conditioned,
      where from a COP 1e6 sizes away a grazing ray's double root is only known to sqrt(eps) x 1e6 sizes.
      RAY_TOL (1e-7 sizes) is the resolution of a near-double root, ~sqrt(eps) in normalised units; the kernels
      block at 1e-10, so this check only flags clear violations.
    """
    m_caller = np.asarray(mirror_points, float)
    p_caller = np.asarray(points, float)
    cop_caller = np.broadcast_to(np.asarray(cop, float), m_caller.shape)
    m, p, c = frame.to_frame(m_caller), frame.to_frame(p_caller), frame.to_frame(cop_caller)
    round_m = frame.rounding(m_caller) + EPS * np.linalg.norm(m, axis=1)
    f, g = frame.value_gradient(m)
    grad = np.linalg.norm(g, axis=1)
    allowance = frame.surface_allowance(m)
    surface = np.abs(f) <= (ACCURACY + 4 * round_m) * grad + allowance + 8 * EPS * (1 + np.sum(m * m, axis=1))
    slack = ACCURACY + 4 * round_m + 8 * EPS * abs(frame.z0) / frame.size
    clip = (m[:, 2] >= frame.z_min - slack) & (m[:, 2] <= frame.z_max + slack)
    n = _unit(g)
    to_cop, to_p = c - m, p - m
    len_cop, len_p = np.linalg.norm(to_cop, axis=1), np.linalg.norm(to_p, axis=1)
    u_c, u_p = _unit(to_cop), _unit(to_p)
    cos_c, cos_p = np.einsum("ij,ij->i", u_c, n), np.einsum("ij,ij->i", u_p, n)
    reflected = 2 * cos_c[:, None] * n - u_c
    residual = np.linalg.norm(u_p - reflected, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        # eps |X| in this (the kernels') frame too, as kernels/geometry.py: reflection_tolerance allows: X is
        # rounded there when it is moved in (F49, ninth session: P 3.8e-11 sizes from M, 1 size from the centre,
        # residual 8e-5 against the 4.7e-5 this allowed without it, 9.3e-5 the kernels' own bound)
        e_c = (round_m + frame.rounding(cop_caller) + EPS * np.linalg.norm(c, axis=1)) / len_cop
        e_p = (round_m + frame.rounding(p_caller) + EPS * np.linalg.norm(p, axis=1)) / len_p
        dist_allow = allowance / grad
        tol = REFLECTION_TOL + 8 * (e_c + e_p) + 2 * frame.allow_B / grad + 10 * dist_allow
    reflection = residual <= tol
    same_side = cos_c * cos_p > 0
    blocked = {}
    for name, u, length, cos in (("camera_ray", u_c, len_cop, cos_c), ("point_ray", u_p, len_p, cos_p)):
        # M is on the library's surface, which is dist_allow from the exact one: the ray crosses the exact
        # surface within about dist_allow / |cos| of M, and that crossing is M itself. Near grazing the ray
        # leaves along the surface, and its own crossing lies up to ~sqrt(2 dist_allow x curvature radius)
        # along (issue 12: 1e-2 sizes at an offset of 1e6 sizes and 0.35 degrees from grazing): the cast
        # starts past that crossing, computed (own_crossing), where there is a centring allowance at all
        with np.errstate(divide="ignore", invalid="ignore"):
            near = RAY_TOL + np.minimum(np.where(dist_allow > 0, 4 * dist_allow / np.abs(cos), 0.0), 1e-2)
        start = np.maximum(near, np.where(dist_allow > 0, RAY_TOL + 2 * own_crossing(frame, m, u), 0.0))
        t = first_hit(m + start[:, None] * u, u, frame.normalised)
        blocked[name] = np.isfinite(t) & (t + start < length - near)  # near: the same at the far end (P on it)
    # margins: how close this row is to a decision that rounding of the inputs could flip
    rim = np.minimum(m[:, 2] - frame.z_min, frame.z_max - m[:, 2])
    margin = np.minimum(rim, np.abs(cos_c))
    margin = np.minimum(margin, _crossing_margin(frame, m, u_c, len_cop))
    margin = np.minimum(margin, _crossing_margin(frame, m, u_p, len_p))
    # P within BORDERLINE of M: the side of the surface it lies on is decided at the solver's accuracy (eighth
    # session: P 8.5e-13 sizes behind a far cone near its apex, QR's M 1.4e-12 sizes inside put it in front)
    margin = np.minimum(margin, len_p)
    cop_r = math.hypot(c[0, 0], c[0, 1]) if len(c) else 0.0
    if cop_r < BORDERLINE:  # the axial equation and DEGENERATE decide by the point's distance to the axis
        margin = np.minimum(margin, np.hypot(p[:, 0], p[:, 1]))
    elif len(c):  # the degree-6 equation for points within plane_tol of the plane of COP and axis
        normal = np.array([-c[0, 1], c[0, 0], 0.0]) / cop_r
        margin = np.minimum(margin, np.abs(p @ normal))
    path = (len_cop + len_p) * frame.size
    return Check(surface, clip, reflection, same_side, ~blocked["camera_ray"], ~blocked["point_ray"], margin, path,
                 details=dict(residual=residual, tol=tol, f=f, grad=grad, cos_c=cos_c, cos_p=cos_p,
                              dist_allow=dist_allow))


def incidence_sine(frame, mirror_points, cop):
    """Sine of the angle between the camera ray COP -> M and the normal at M (0: normal incidence)."""
    m = frame.to_frame(mirror_points)
    c = frame.to_frame(np.asarray(cop, float)[None])
    _, g = frame.value_gradient(m)
    return np.linalg.norm(np.cross(_unit(c - m), _unit(g)), axis=1)


def agreement_tolerance(frame, m_caller):
    """|M_a - M_b| allowed between two answers of the same problem: ACCURACY sizes each, plus the rounding of the
    caller's coordinates (eps |M| each)."""
    return (2 * ACCURACY + 4 * frame.rounding(m_caller)) * frame.size


def centring_shift(frame, m_caller, cop):
    """How far (caller's units) the library's reflection may sit from the exact one because its surface is the
    centred mirror's, which differs from the caller's by the rounding of the move (surface_allowance): that
    distance over the grad, divided by the cosine of incidence (the reflection slides along the surface), x 4.
    Zero for a mirror that was not moved."""
    m = frame.to_frame(np.asarray(m_caller, float))
    c = frame.to_frame(np.broadcast_to(np.asarray(cop, float), m.shape))
    _, g = frame.value_gradient(m)
    with np.errstate(invalid="ignore", divide="ignore"):
        distance = frame.surface_allowance(m) / np.linalg.norm(g, axis=1)
        cos = np.abs(np.einsum("ij,ij->i", _unit(c - m), _unit(g)))
        shift = np.where(distance > 0, 4 * distance / cos, 0.0)
    return np.where(np.isfinite(shift), shift, 0.0) * frame.size


# ---------------------------------------------------------------------------------------------------------------
# known findings (tests/test_fuzz_findings.py has a strict xfail regression test for each): the regions kept out
# of the properties, as narrow as the measurements allowed. Scene-level ones are filtered in ``scenes``.
# (F3 P next to the quadric, F4 P near a cylinder, F5 a COP near a cylinder and F25 a near ring of images were fixed on
# 2026-12-16: no longer excluded)
BASELINE_NEAR_COP = 1e-3  # F16: the numpy baseline with a COP this close to the surface (its near_distance)
BASELINE_NEAR_POINT = 1e-6  # F16: the numpy baseline with P this close to the surface (measured: missed at 2e-8)
# F19 (flat hyperboloids), F20 (a COP within 1e-6 sizes of the surface) and F30 (a COP within 1e-2 sizes of a
# cylinder) are no longer kept out (eighth session): their exclusions had stayed for a shift test that flagged
# points within its coefficients' rounding of the surface (test_fuzz._compare_transformed's surface_rounding since);
# a 2000-example long run without them flagged no row in their regions. F23 and F28 stay: without them that run
# flagged a cone of half angle 1.5 rad (3.4e-9 sizes off at 9.5e3 sizes out), F23's region (docs/reliability.md).
WIDE_CONE_A = -30.0       # F23: cones wider than this (half angle > 1.39 rad): grazing answers 4e-7 sizes off
CONE_NEAR_COP = 1e-3      # F28: COP this close to a cone's surface (grazing along a generator)


def surface_distance(frame, x_caller):
    """First-order distance |F| / |grad F| of caller points to the (unclipped) quadric, in sizes (inf: non-finite)."""
    x = frame.to_frame(np.asarray(x_caller, float).reshape(-1, 3))
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        f, g = frame.value_gradient(x)
        d = np.abs(f) / np.linalg.norm(g, axis=1)
    return np.where(np.isfinite(d), d, np.inf)


def is_cylinder(mirror):
    return mirror.A == 0.0 and mirror.B == 0.0


def known_rows(scene, frame, points, mirror_points, valid):
    """Boolean (n,): rows in a known failing region, judged on P and, where ``valid``, on the reflection point
    (the traced truth, or the answer of whichever run found one).

    (F1 normal incidence, F2 COP and P on the axis, F3 P next to the quadric, F4 P near a cylinder and F25 a near
    ring of images were fixed on 2026-12-16, F13 reflection points far out in the sixth session: no longer
    excluded; F21, a near-axial COP inside a concave mirror, and F32, a needle-like hyperboloid with a near-axial
    COP, were fixed on 2026-12-16, sixth session: no longer excluded; F48, the fast path near grazing on a
    near-paraboloid hyperboloid, in the eighth.)
    """
    known = np.zeros(len(points), bool)
    return known


def known_scene(scene, frame):
    """The name of the scene-level known finding this scene falls in, or None.

    (F5 a COP near a cylinder, F7 prolate ellipsoids, F24 oblate ones, F27 a COP next to a prolate one, F8 cylinders
    with the COP far along the axis (its last exclusion, clipped ones > 10 sizes along, went on 2026-12-16, sixth
    session: a targeted fuzz of that region found nothing), and F11, a COP next to a cone's apex, were fixed on
    2026-12-16; F12, a COP on the quadric where the clip range has cut it away, was fixed in the sixth session:
    tests/test_fuzz_scans.py scans COPs exactly on it; F6, a COP just outside a paraboloid, in the sixth session.)
    F17 an unclipped cone (no length of its own: size 1.0 in any unit) at a scale away
    from 1 (0.25..4 kept); F23 a cone wider than WIDE_CONE_A; F28 a COP within CONE_NEAR_COP sizes of a cone's
    surface or apex. (F19 flat hyperboloids, F20 a COP within 1e-6 sizes of the quadric and F30 a COP next to a
    cylinder are no longer kept out: eighth session.)
    F10 (tiny sizes) is filtered in ``scenes``.
    """
    mirror, cop = frame.mirror, scene.cop()
    d = surface_distance(frame, cop[None])[0]
    if mirror.is_cone and min(d, _apex_distance(frame, cop)) < CONE_NEAR_COP:
        return "F28"
    if scale_free(mirror) and not 0.25 <= scene.scale <= 4:
        return "F17"
    if mirror.is_cone and mirror.A < WIDE_CONE_A:
        return "F23"
    return None


def _apex_distance(frame, cop):
    """A cone's COP distance from the apex, in sizes. Next to the apex the first-order distance |F| / |grad F|
    says nothing: the caller's float coefficients describe, exactly, a hyperboloid with a neck of ~sqrt(ulp(C))
    that the library takes as the cone (long fuzz, seventh session: a COP 1e-8 sizes from the apex measured
    0.07 sizes from the surface, and its grazing camera rays were judged blocked by the exact neck)."""
    apex = frame.mirror.apex_z
    return float(np.linalg.norm(np.asarray(cop, float) - [0.0, 0.0, apex])) / frame.size


def two_sheet(mirror):
    return mirror.A < 0.0 and not mirror.is_cone and mirror.C + mirror.B ** 2 / (4.0 * mirror.A) < 0.0


def scale_free(mirror):
    """F17: a cone clipped nowhere but at its apex has no length of its own; the library takes size 1.0 in any
    unit."""
    return mirror.is_cone and all(not math.isfinite(z) or z == mirror.apex_z for z in mirror.effective_bounds())


def call_size(mirror, cop):
    """The length tolerances are fractions of: the centred mirror's size, or, where ``cop`` is given, for a
    scale-free mirror (an unclipped cone) the COP's distance from the apex, as the library takes it since F17's fix
    (the properties of test_fuzz.py pass no COP and keep such scenes at scales near 1: F17 in known_scene), and for
    a mirror whose kept surface is unbounded (a paraboloid open on its open side, a hyperboloid or cone with an
    infinite bound) at least 1e-3 of the COP's distance from the centred frame's origin (F51, tenth session)."""
    z0, centred = mirror.centred()
    if cop is None:
        return float(centred.size)
    x, y, z = (float(v) for v in cop)
    if scale_free(mirror):
        return math.hypot(x, y, z - mirror.apex_z)
    lo, hi = centred.effective_bounds()
    if centred.A < 0.0:  # hyperboloid or cone: both ends open
        unbounded = math.isinf(lo) or math.isinf(hi)
    elif centred.A == 0.0 and centred.B != 0.0:  # paraboloid: rho^2 = C - B z opens upwards where B < 0
        unbounded = math.isinf(hi) if centred.B < 0.0 else math.isinf(lo)
    else:  # sphere, ellipsoid, cylinder
        unbounded = False
    if unbounded:
        return max(float(centred.size), 1e-3 * math.hypot(x, y, z - z0))
    return float(centred.size)


# ---------------------------------------------------------------------------------------------------------------
# points
POINT_COUNT = {"quick": 24, "long": 60}


@st.composite
def point_specs(draw):
    """(seed, kinds, box radius, noise exponent, twist) for ``make_points``."""
    kinds = draw(st.lists(st.sampled_from(POINT_KINDS), min_size=1, max_size=len(POINT_KINDS), unique=True))
    return dict(seed=draw(st.integers(0, 2 ** 31 - 1)), kinds=tuple(sorted(kinds)),
                box=draw(st.sampled_from([1.5, 4.0, 20.0])), noise=draw(st.floats(-9.0, -1.0)),
                twist=draw(st.sampled_from([0.0, 1e-9, 1e-6, 1e-3])))


def make_points(scene, spec, per_kind):
    """Caller-frame points (n, 3) of the kinds in ``spec``: drawn in the canonical frame, then scaled/moved."""
    rng = np.random.default_rng(spec["seed"])
    canonical = canonical_mirror(scene)
    cop = np.asarray(scene.cop_canonical)
    parts = []
    for kind in spec["kinds"]:
        k = per_kind
        if kind == "box":
            parts.append(rng.uniform(-spec["box"], spec["box"], (k, 3)))
        elif kind == "traced":
            p, _ = traced_pairs(scene, k, int(rng.integers(2 ** 31)), distance=(0.02, 5.0))
            p = (p - [0.0, 0.0, scene.offset]) / scene.scale
            parts.append(p + rng.normal(size=p.shape) * 10.0 ** spec["noise"])
        elif kind == "near_mirror":
            lo, hi = _clipped_range(canonical, scene.family, scene.params)
            z = rng.uniform(lo, hi, k)
            rho2 = canonical.radius_squared(z)
            z = z[rho2 > 0]
            rho = np.sqrt(rho2[rho2 > 0])
            phi = rng.uniform(0, 2 * np.pi, len(z))
            s = np.stack([rho * np.cos(phi), rho * np.sin(phi), z], 1)
            nrm = _unit(np.stack([s[:, 0], s[:, 1], canonical.A * z + canonical.B / 2], 1))
            h = 10.0 ** rng.uniform(-9, -2, len(z)) * rng.choice([-1.0, 1.0], len(z))
            parts.append(s + h[:, None] * nrm)
        elif kind == "far":
            d = _unit(rng.normal(size=(k, 3)))
            parts.append(d * 10.0 ** rng.uniform(2, 8, (k, 1)))
        elif kind == "axis":
            parts.append(np.stack([np.zeros(k), np.zeros(k), rng.uniform(-5, 5, k)], 1))
        elif kind == "cop_plane":
            phi0 = math.atan2(cop[1], cop[0]) if math.hypot(cop[0], cop[1]) > 0 else 0.0
            phi = phi0 + rng.choice([0.0, np.pi], k) + spec["twist"]
            r = rng.uniform(0, 4, k)
            parts.append(np.stack([r * np.cos(phi), r * np.sin(phi), rng.uniform(-4, 4, k)], 1))
        elif kind == "nonfinite":
            bad = rng.uniform(-2, 2, (4, 3))
            bad[0, 0], bad[1, 1], bad[2, 2], bad[3] = np.nan, np.inf, -np.inf, np.nan
            parts.append(bad)
    points = np.concatenate(parts) if parts else np.zeros((0, 3))
    return scene.to_caller(points)


def rounding_shift(frame, m_caller, p_caller, cop):
    """How far (sizes, (N,)) the exact reflection of P seen from the COP moves when P and the COP are rounded as
    they are on their way to the library (eps per coordinate, in the caller's frame and in the normalised one),
    to first order: M stays on the quadric and keeps the reflected ray through P, miss(M, P, COP) = unit(P - M) -
    R(n) unit(COP - M) = 0 with R = 2 n n^T - I, so dM = -T (J_M T)^+ (J_P dP + J_COP dCOP) on the tangent plane
    T, each coordinate's rounding taken with its worst sign. Written as matrices (not the library's
    reflection_miss_slope). Where the miss hardly changes along the mirror, this exceeds what any solver can do."""
    m, p = frame.to_frame(m_caller), frame.to_frame(p_caller)
    c = np.broadcast_to(frame.to_frame(np.asarray(cop, float)[None]), m.shape)
    eye = np.eye(3)
    _, g = frame.value_gradient(m)
    len_g = np.linalg.norm(g, axis=1)[:, None, None]
    n = g / len_g[:, :, 0]
    len_p = np.linalg.norm(p - m, axis=1)[:, None, None]
    len_c = np.linalg.norm(c - m, axis=1)[:, None, None]
    u_p, u_c = _unit(p - m), _unit(c - m)
    outer = lambda a, b: a[:, :, None] * b[:, None, :]
    across_p, across_c = (eye - outer(u_p, u_p)) / len_p, (eye - outer(u_c, u_c)) / len_c
    reflect = 2 * outer(n, n) - eye
    hessian = np.diag([2.0, 2.0, 2.0 * frame.A])
    d_n = (eye - outer(n, n)) @ hessian / len_g
    turn = 2 * (np.einsum("ij,ij->i", n, u_c)[:, None, None] * eye + outer(n, u_c))
    j_m = -across_p - turn @ d_n + reflect @ across_c
    tangent = np.linalg.svd(n[:, None, :])[2][:, 1:].transpose(0, 2, 1)  # (N, 3, 2): the null space of n^T
    solve = tangent @ np.linalg.pinv(j_m @ tangent)  # dM per unit of miss
    rounding = lambda x_caller, x: EPS * (np.abs(np.asarray(x_caller, float)) / frame.size + np.abs(x))
    shift_p = np.abs(solve @ across_p) @ rounding(p_caller, p)[:, :, None]
    shift_c = np.abs(solve @ reflect @ across_c) @ rounding(np.broadcast_to(cop, m.shape), c)[:, :, None]
    return np.linalg.norm(shift_p[:, :, 0], axis=1) + np.linalg.norm(shift_c[:, :, 0], axis=1)


def traced_pairs(scene, count, seed, **trace):
    """Backward-traced (P, M) in the caller's frame, traced on the library's working surface (the centred,
    normalised mirror: so the pairs test the solver, not the representation of the caller's coefficients).

    trace_backward's M comes from ``first_hit`` cast from the COP, which from a COP 2000 sizes away is only on
    the surface to ~1e-9 sizes (measured 1.2e-9): too coarse for a 1e-9 target. So M is moved onto the surface
    along its camera ray (two Newton steps on F(COP + t d) from M's side, well conditioned away from grazing) and
    P re-derived at the same distance along the reflected ray; pairs that move more than 1e-6 sizes, or whose
    new segment M -> P is blocked, are dropped. So are pairs that the caller's float64 P and COP do not hold to
    the accuracy target: where their rounding alone moves the exact M by more than ACCURACY (rounding_shift;
    issue 12, F42: 1e-9..1e-8 sizes for a cylinder seen from 2e5 sizes up its axis, or one P 6e4 sizes away
    whose reflection is that flat across the generator too), no solver can find the traced M to that accuracy."""
    frame = Frame(scene.mirror())
    work = frame.working
    cop = frame.to_frame(scene.cop()[None])[0]
    p, m = trace_backward(work, cop, count, seed=seed, **trace)
    if len(p) == 0:
        return frame.to_caller(p), frame.to_caller(m)
    d = _unit(m - cop)
    moved = np.zeros(len(m))
    for _ in range(2):
        f = m[:, 0] ** 2 + m[:, 1] ** 2 + work.A * m[:, 2] ** 2 + work.B * m[:, 2] - work.C
        g = np.stack([2 * m[:, 0], 2 * m[:, 1], 2 * work.A * m[:, 2] + work.B], 1)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = f / np.einsum("ij,ij->i", g, d)
        step = np.where(np.isfinite(step), step, np.inf)
        moved += np.abs(step)
        m = m - np.where(np.isfinite(step), step, 0.0)[:, None] * d
    distance = np.linalg.norm(p - m, axis=1)
    n = _unit(np.stack([m[:, 0], m[:, 1], work.A * m[:, 2] + work.B / 2], 1))
    r = d - 2 * np.einsum("ij,ij->i", d, n)[:, None] * n
    p = m + distance[:, None] * r
    blocked = first_hit(m + 1e-9 * r, r, work) < distance
    keep = (moved < 1e-6) & ~blocked & (m[:, 2] >= work.z_min) & (m[:, 2] <= work.z_max)
    p, m = frame.to_caller(p[keep]), frame.to_caller(m[keep])
    with np.errstate(all="ignore"):
        held = rounding_shift(frame, m, p, scene.cop()) <= ACCURACY  # NaN (no tangent plane, M at P): dropped
    return p[held], m[held]


# ---------------------------------------------------------------------------------------------------------------
# failures: raised (pytest) or logged (survey mode) and counted
STATS = {}


def count(test, **values):
    entry = STATS.setdefault(test, {})
    for key, value in values.items():
        entry[key] = entry.get(key, 0) + value
    if "examples" in values and entry["examples"] % 100 == 0:
        dump_stats()  # a long run cut short keeps its counts


SURVEY = os.environ.get("QUADPROJ_FUZZ_SURVEY")  # a path: log failures there (JSON lines) and go on


def fail(test, kind, scene, message, rows=None, points=None):
    """A property failed: raise AssertionError with a reproducer, or log it in survey mode."""
    count(test, failures=1)
    text = f"{test}: {kind}: {message}\n  scene: {scene.describe()}"
    if rows is not None and points is not None and len(rows):
        text += f"\n  rows {list(rows[:5])}: points {np.asarray(points)[rows[:5]].tolist()!r}"
    if SURVEY:
        with open(SURVEY, "a") as log:
            log.write(json.dumps(dict(test=test, kind=kind, message=message, scene=scene.describe(),
                                      family=scene.family, cop_kind=scene.cop_kind, clip=str(scene.clip),
                                      offset_sizes=scene.offset / Frame(scene.mirror()).size,
                                      scene_args=repr(scene),
                                      points=None if rows is None or points is None else
                                      np.asarray(points)[rows[:20]].tolist())) + "\n")
        return
    raise AssertionError(text)


def dump_stats():
    path = os.environ.get("QUADPROJ_FUZZ_STATS")
    if path and STATS:
        with open(path, "w") as out:
            json.dump(STATS, out, indent=1, sort_keys=True)
