"""Rotationally symmetric quadric mirrors x^2 + y^2 + A z^2 + B z - C = 0, clipped to z_min <= z <= z_max.

Lengths are in the user's unit (metres in the docs); the mirror frame has the symmetry axis along z.
"""
import math
from dataclasses import dataclass
from typing import Literal, Self

from ..core.array_types import FloatOrArray, Vector3
from ..core.errors import as_finite_float
from ..core.tables import FAR_COP_SCALE

_EPS = 2.220446049250313e-16


def _bound(value: float, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number or +-inf; got {value!r}") from exc
    if math.isnan(number):
        raise ValueError(f"{name} must be a number or +-inf; got nan")
    return number


@dataclass(frozen=True)
class Mirror:
    """The mirror surface x^2 + y^2 + A z^2 + B z - C = 0 (mirror frame), kept where z_min <= z <= z_max.

    A = 1: sphere; A > 0: ellipsoid; A = 0: paraboloid (B != 0) or cylinder (B = 0); A < 0: hyperboloid or,
    when C + B^2/(4A) = 0, a cone. Use the named constructors for geometric parameters. Raises ValueError for
    non-finite coefficients, an empty z range, or a surface with no real point in the range.
    """

    A: float
    B: float
    C: float
    z_min: float = -math.inf
    z_max: float = math.inf

    def __post_init__(self) -> None:
        for name in ("A", "B", "C"):
            object.__setattr__(self, name, as_finite_float(getattr(self, name), name))
        object.__setattr__(self, "z_min", _bound(self.z_min, "z_min"))
        object.__setattr__(self, "z_max", _bound(self.z_max, "z_max"))
        if not self.z_min < self.z_max:
            raise ValueError(f"z_min must be below z_max; got z_min={self.z_min}, z_max={self.z_max}")
        if self.A == 0.0 and self.B == 0.0 and self.C == 0.0:
            raise ValueError("A, B and C must not all be zero (x^2 + y^2 = 0 is a line, not a mirror)")
        if not self.max_radius_squared() > 0.0:
            raise ValueError(f"the surface x^2 + y^2 + A z^2 + B z = C with A = {self.A}, B = {self.B}, C = {self.C} "
                             f"has no real point with {self.z_min} <= z <= {self.z_max} (or only the axis); expected "
                             f"a sphere, ellipsoid, paraboloid, hyperboloid, cone or cylinder")

    def _memo(self, name, compute):
        """compute() once per mirror (a frozen dataclass: its fields never change); kept out of pickles and of
        equality. forward_project asks for the centred frame and the size several times a call (0.4 ms a call
        of 400 points before)."""
        memo = self.__dict__.setdefault("_cache", {})
        if name not in memo:
            memo[name] = compute()
        return memo[name]

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k != "_cache"}

    # named constructors -------------------------------------------------------------------------------------
    @classmethod
    def sphere(cls, radius: float, center_z: float = 0.0, z_min: float = -math.inf, z_max: float = math.inf) -> Self:
        """Sphere of ``radius`` centred at (0, 0, center_z)."""
        r = _positive(radius, "radius")
        c = as_finite_float(center_z, "center_z")
        return cls(1.0, -2.0 * c, r * r - c * c, z_min, z_max)

    @classmethod
    def ellipsoid(cls, radius: float, half_height: float, center_z: float = 0.0, z_min: float = -math.inf,
                  z_max: float = math.inf) -> Self:
        """Spheroid with equatorial ``radius`` (x, y) and polar semi-axis ``half_height`` (z), centred at center_z."""
        a = _positive(radius, "radius")
        c = _positive(half_height, "half_height")
        z0 = as_finite_float(center_z, "center_z")
        try:
            A = (a / c) ** 2
        except OverflowError:
            raise ValueError(f"radius / half_height must be below 1e154; got {a} / {c}") from None
        return cls(A, -2.0 * A * z0, a * a - A * z0 * z0, z_min, z_max)

    @classmethod
    def paraboloid(cls, focal_length: float, vertex_z: float = 0.0, z_min: float = -math.inf,
                   z_max: float = math.inf) -> Self:
        """x^2 + y^2 = 4 f (z - vertex_z): focus at (0, 0, vertex_z + f); f > 0 opens towards +z, f < 0 towards -z."""
        f = as_finite_float(focal_length, "focal_length")
        if f == 0.0:
            raise ValueError("focal_length must be non-zero; got 0.0")
        z0 = as_finite_float(vertex_z, "vertex_z")
        return cls(0.0, -4.0 * f, -4.0 * f * z0, z_min, z_max)

    @classmethod
    def hyperboloid(cls, a: float, b: float, center_z: float = 0.0, sheet: Literal["upper", "lower"] = "upper",
                    z_rim: float | None = None) -> Self:
        """Two-sheet hyperboloid (z - center_z)^2 / a^2 - (x^2 + y^2) / b^2 = 1, one sheet kept.

        Vertices at center_z +- a, foci at center_z +- sqrt(a^2 + b^2). ``sheet`` "upper" keeps z >= center_z + a
        up to ``z_rim`` (default unbounded), "lower" keeps z <= center_z - a down to ``z_rim``.
        """
        a = _positive(a, "a")
        b = _positive(b, "b")
        z0 = as_finite_float(center_z, "center_z")
        A = -(b / a) ** 2
        B = -2.0 * A * z0
        C = -(A * z0 * z0 + b * b)
        if sheet == "upper":
            return cls(A, B, C, z0, math.inf if z_rim is None else z_rim)
        if sheet == "lower":
            return cls(A, B, C, -math.inf if z_rim is None else z_rim, z0)
        raise ValueError(f"sheet must be 'upper' or 'lower'; got {sheet!r}")

    @classmethod
    def cone(cls, half_angle: float, apex_z: float = 0.0, nappe: Literal["upper", "lower"] = "upper",
             z_rim: float | None = None) -> Self:
        """Cone with apex (0, 0, apex_z) and ``half_angle`` (radians, 0..pi/2) between axis and surface.

        ``nappe`` "upper" keeps z >= apex_z (up to z_rim), "lower" keeps z <= apex_z (down to z_rim).
        """
        angle = as_finite_float(half_angle, "half_angle")
        if not 0.0 < angle < math.pi / 2:
            raise ValueError(f"half_angle must be in (0, pi/2) radians; got {angle}")
        z0 = as_finite_float(apex_z, "apex_z")
        A = -math.tan(angle) ** 2
        if nappe == "upper":
            return cls(A, -2.0 * A * z0, -A * z0 * z0, z0, math.inf if z_rim is None else z_rim)
        if nappe == "lower":
            return cls(A, -2.0 * A * z0, -A * z0 * z0, -math.inf if z_rim is None else z_rim, z0)
        raise ValueError(f"nappe must be 'upper' or 'lower'; got {nappe!r}")

    # derived quantities -------------------------------------------------------------------------------------
    def radius_squared(self, z: FloatOrArray) -> FloatOrArray:
        """rho^2(z) = x^2 + y^2 of the surface at height z (negative where the surface has no point)."""
        return self.C - self.A * z * z - self.B * z

    def max_radius_squared(self) -> float:
        """Largest rho^2 over the z range (inf when it grows without bound)."""
        values = []
        for z, direction in ((self.z_min, -1.0), (self.z_max, 1.0)):
            if math.isfinite(z):
                values.append(self.radius_squared(z))
            elif self.A != 0.0:
                values.append(math.inf if self.A < 0.0 else -math.inf)
            elif self.B != 0.0:
                values.append(math.inf if self.B * direction < 0.0 else -math.inf)
            else:
                values.append(self.C)
        if self.A != 0.0 and self.z_min <= -self.B / (2.0 * self.A) <= self.z_max:
            values.append(self.radius_squared(-self.B / (2.0 * self.A)))
        return max(values)

    @property
    def is_cone(self) -> bool:
        """True for a cone: A < 0 and D = C + B^2/(4A) = 0 up to the rounding of computing D (a few ulps of its
        terms), so that a hyperboloid far along its axis, whose D is tiny next to C, is still a hyperboloid."""
        if self.A >= 0.0:
            return False
        offset = self.B * self.B / (4.0 * abs(self.A))
        return abs(self.C - offset) <= 8.0 * _EPS * (abs(self.C) + offset)

    @property
    def apex_z(self) -> float | None:
        """Height of the cone's apex, or of the quadric's centre (-B / 2A) for A != 0; None for A = 0."""
        return None if self.A == 0.0 else -self.B / (2.0 * self.A)

    @property
    def kind(self) -> str:
        """'sphere', 'ellipsoid', 'paraboloid', 'cylinder', 'hyperboloid' or 'cone'."""
        if self.A == 1.0:
            return "sphere"
        if self.A > 0.0:
            return "ellipsoid"
        if self.A == 0.0:
            return "paraboloid" if self.B != 0.0 else "cylinder"
        return "cone" if self.is_cone else "hyperboloid"

    def extent(self) -> tuple[float, float]:
        """(lowest, highest) z of the whole surface, clip range aside (+-inf where it goes on forever)."""
        if self.A > 0.0:
            centre = -self.B / (2.0 * self.A)
            half = math.sqrt(max(self.C + self.B * self.B / (4.0 * self.A), 0.0) / self.A)
            return centre - half, centre + half
        if self.A == 0.0 and self.B != 0.0:  # paraboloid: rho^2 = C - B z >= 0
            return (-math.inf, self.C / self.B) if self.B > 0.0 else (self.C / self.B, math.inf)
        return -math.inf, math.inf

    def extent_rounding(self) -> float:
        """How far (z, caller's unit) the ends of ``extent`` may lie from the exact surface's poles: a few ulps of
        the centre and the half height, and the rounding of the discriminant C + B^2/4A that gives the half
        height (0 where the surface goes on forever)."""
        if self.A > 0.0:
            centre = -self.B / (2.0 * self.A)
            terms = abs(self.C) + self.B * self.B / (4.0 * self.A)
            half = math.sqrt(max(self.C + self.B * self.B / (4.0 * self.A), 0.0) / self.A)
            half = max(half, math.sqrt(_EPS * terms / self.A))
            return 8.0 * _EPS * (abs(centre) + half) + 4.0 * _EPS * terms / (2.0 * self.A * half)
        if self.A == 0.0 and self.B != 0.0:
            return 8.0 * _EPS * (abs(self.C / self.B) + abs(self.B))  # |B| = 4 f: its own length
        return 0.0

    def effective_bounds(self) -> tuple[float, float]:
        """(z_min, z_max) with a bound that cuts nothing off the surface (z_max above a sphere, say) replaced by
        +-inf: such a bound must not set the mirror's size, and with it every tolerance. A bound within the
        rounding of a pole (``extent_rounding``) cuts nothing either: kept, it opened a hole of radius
        sqrt(2 R ulp) at the pole that an axial ray went through (issue 12, F29: a bound one ulp above an
        ellipsoid's bottom vertex gave a valid reflection at the top vertex behind it)."""
        lowest, highest = self.extent()
        slack = self.extent_rounding()
        return (self.z_min if self.z_min > lowest + slack else -math.inf,
                self.z_max if self.z_max < highest - slack else math.inf)

    @property
    def size(self) -> float:
        """A characteristic length (same unit as the coefficients): lengths are divided by it in the kernels,
        and tolerances (e.g. the 1e-9 accuracy target) are relative to it. Clip bounds that cut nothing do not
        count (effective_bounds); the kernels use the size of the centred mirror (``centred``). 1.0 for a
        mirror with no length of its own (``is_scale_free``): a call takes its length from the COP instead."""
        size = self._own_length()
        return size if size > 0.0 else 1.0

    @property
    def reaches_infinity(self) -> bool:
        """True where the kept surface is unbounded: a paraboloid (A = 0, B != 0) with no effective bound on the
        side it opens to, or a hyperboloid or cone (A < 0) with an infinite effective bound (effective_bounds).
        False for spheres and ellipsoids (A > 0) and cylinders (A = B = 0: solved at each point's height)."""
        z_min, z_max = self.effective_bounds()
        if self.A < 0.0:
            return math.isinf(z_min) or math.isinf(z_max)
        if self.A == 0.0 and self.B != 0.0:  # rho^2 = C - B z grows upwards where B < 0
            return math.isinf(z_max) if self.B < 0.0 else math.isinf(z_min)
        return False

    @property
    def is_scale_free(self) -> bool:
        """True for a mirror with no length of its own: a cone clipped nowhere but at its apex (centred, it is
        x^2 + y^2 + A z^2 = 0 with bounds 0 or +-inf, the same surface in any unit). Its ``size`` is 1.0 in any
        unit, so forward_project divides lengths by the COP's distance from the apex instead (F17)."""
        return self.centred()[1]._own_length() == 0.0

    def _own_length(self) -> float:
        return self._memo("own_length", self._compute_own_length)

    def _compute_own_length(self) -> float:
        """The largest of sqrt|C|, |B|, the finite effective clip heights and the rim radii there, and for an
        ellipsoid the heights of its kept poles (a prolate one reaches farther along the axis than sqrt C: issue
        12, F7, F27), for a two-sheet hyperboloid the height of its nearer kept vertex; 0 if none."""
        parts = [math.sqrt(abs(self.C)), abs(self.B)]
        z_min, z_max = self.effective_bounds()
        for z in (z_min, z_max):
            if math.isfinite(z):
                parts.append(abs(z))
                parts.append(math.sqrt(max(self.radius_squared(z), 0.0)))
        if self.A > 0.0:
            parts += [abs(pole) for pole in self.extent() if z_min <= pole <= z_max]
        elif self.A < 0.0 and not self.is_cone and self.C + self.B * self.B / (4.0 * self.A) < 0.0:
            kept = [abs(vertex) for vertex in self._hyperboloid_vertices() if z_min <= vertex <= z_max]
            parts += [min(kept)] if kept else []  # the nearer: a sheet 1e7 away does not size the near one
        return max(parts)

    def _hyperboloid_vertices(self) -> tuple[float, float]:
        """Heights of the two vertices of a two-sheet hyperboloid (A < 0, C + B^2/4A < 0). A needle-like one
        (b/a small) centred at its centre has sqrt|C| = b^2/a, far less than the distance a of its vertices:
        the nearer kept one counts in its size, as an ellipsoid's poles do (issue 12, long fuzz run: b/a = 0.06
        had size b^2/a, and the full solve said NOT_A_REFLECTION where the fast path found valid reflections)."""
        centre = -self.B / (2.0 * self.A)
        half = math.sqrt((self.C + self.B * self.B / (4.0 * self.A)) / self.A)
        return centre - half, centre + half

    def equation(self) -> str:
        """The surface and its clip range as text, e.g. 'x^2 + y^2 - 0.64 z^2 + 0.64 = 0, -3 <= z <= 0'."""
        terms = "x^2 + y^2"
        for value, unit in ((self.A, " z^2"), (self.B, " z"), (-self.C, "")):
            if value != 0.0:
                terms += f" {'-' if value < 0 else '+'} {abs(value):g}{unit}"
        lo = "" if self.z_min == -math.inf else f"{self.z_min:g} <= "
        hi = "" if self.z_max == math.inf else f" <= {self.z_max:g}"
        return f"{terms} = 0" + (f", {lo}z{hi}" if lo or hi else "")

    def centred(self):
        """(z0, mirror): the same surface in a frame moved by z0 along the axis (z = z' + z0). z0 is, of the
        surface's centre, its vertices, the apex of a cone, the middle of a finite clip range and a cylinder's
        one finite clip bound, the one where the moved mirror's size is smallest (ties: the one nearest to
        z = 0, so that a mirror near the origin stays put), and the apex wherever it exists; a two-sheet
        hyperboloid's one kept vertex where it is sharper than its distance from that choice (_sharp_kept_vertex,
        F38). There the coefficients and the tolerances measure the surface itself: at a vertex of an ellipsoid
        |B| = 2 a^2 / h is no length of it (issue 12, F14, F22, F24, F26), and a cylinder clipped far along the
        axis is no larger (F8). The kernels work there, so that a mirror far from the origin keeps its precision.
        The moved mirror has the effective_bounds (a bound that cuts nothing becomes +-inf)."""
        return self._memo("centred", self._compute_centred)

    def _compute_centred(self):
        z_min, z_max = self.effective_bounds()
        candidates = []  # (z, "centre" | "vertex" | "middle")
        if self.is_cone:
            candidates.append((self.apex_z, "apex"))
        else:
            if self.A != 0.0:
                candidates.append((-self.B / (2.0 * self.A), "centre"))
                disc = self.B * self.B + 4.0 * self.A * self.C
                if disc >= 0.0:
                    q = -0.5 * (self.B + math.copysign(math.sqrt(disc), self.B))
                    if q != 0.0:
                        candidates += [(q / self.A, "vertex"), (-self.C / q, "vertex")]
            elif self.B != 0.0:
                candidates.append((self.C / self.B, "vertex"))
            if math.isfinite(z_min) and math.isfinite(z_max):
                candidates.append((0.5 * (z_min + z_max), "middle"))
            elif self.A == 0.0 and self.B == 0.0:  # a cylinder clipped on one side: to its rim (F8)
                candidates += [(z, "rim") for z in (z_min, z_max) if math.isfinite(z)]
        unmoved = (0.0, Mirror(self.A, self.B, self.C, z_min, z_max))
        moved, vertices = [], []
        for z0, kind in candidates:
            if z0 == 0.0:
                moved.append(unmoved)
                vertices += [unmoved] if kind == "vertex" else []
                continue
            B = 0.0 if kind in ("centre", "apex") else 2.0 * self.A * z0 + self.B
            C = 0.0 if kind in ("vertex", "apex") else self.C - self.A * z0 * z0 - self.B * z0
            try:
                moved.append((z0, Mirror(self.A, B, C, z_min - z0, z_max - z0)))
            except ValueError:
                # the move rounded a thin clipped band (a cap next to the far vertex) away: not this one
                continue
            vertices += [moved[-1]] if kind == "vertex" else []
        if not moved:
            return unmoved
        smallest = min(mirror._own_length() for _, mirror in moved)
        chosen = min((c for c in moved if c[1]._own_length() <= smallest * (1.0 + 1e-6)), key=lambda c: abs(c[0]))
        return self._sharp_kept_vertex(chosen, vertices) or chosen

    def _sharp_kept_vertex(self, chosen, vertices):
        """The (z0, mirror) of ``vertices`` (centred frames at the vertices) to use instead of ``chosen``, or None:
        a two-sheet hyperboloid that keeps one vertex is centred there where that vertex's radius of curvature
        (|B| / 2 of the mirror moved to it: b^2 / a) is shorter than its distance from ``chosen``. Near such a vertex
        rho^2 = C - A z^2 - B z is a small difference of large terms in any frame far from it, and the
        coefficients of the degree-8 polynomial lose the reflections there: roots off by ~eps (distance /
        radius)^5.5 (issue 12, F38: a needle, b/a = 0.2, clipped 13 a along, the vertex 0.85 sizes from the middle
        of the clip range: roots 1e-4..8e-4 off, 0.25% of traced pairs missed by the full solve; 1e-15 off at the
        vertex). At the vertex C = 0 and rho^2 = -z (A z + B) is a sum of terms of one sign on the kept sheet. The
        size grows by at most about 2x (the vertex lies in the clip range); a flat vertex (b / a large) is left
        where the size is smallest: there the rounding does not grow, and its radius would set the size."""
        if not (self.A < 0.0 and not self.is_cone and self.C + self.B * self.B / (4.0 * self.A) < 0.0):
            return None
        kept = [(z0, mirror) for z0, mirror in vertices if mirror.z_min <= 0.0 <= mirror.z_max]
        if len(kept) != 1:
            return None
        z0, mirror = kept[0]
        return kept[0] if abs(z0 - chosen[0]) > 0.5 * abs(mirror.B) else None

    def working_frame(self, cop: Vector3 | None = None) -> tuple[float, Self, float]:
        """(z0, centred, scale): the frame a projection from ``cop`` (3,) works in. The centring move and the
        centred mirror (``centred``), and the length (caller's unit) that every length is divided by and every
        tolerance is a fraction of: the centred mirror's size. A mirror with no length of its own
        (``is_scale_free``: a cone clipped only at its apex) takes the distance of ``cop`` from its apex (the
        scene seen from the COP is then the same in any unit, F17). A mirror with no place along its axis (a
        cylinder clipped nowhere) stays put: the kernels solve each point at its reflection's height (issue 12,
        F36: at the COP's height, F8's fix, points 1e5 sizes below lost 1e5 ulps). A mirror that reaches infinity
        (``reaches_infinity``) takes the larger of its size and FAR_COP_SCALE x the COP's distance from the centred
        frame's origin (its vertex, centre or apex): F51, ninth session, a COP 3.8e5 sizes inside a slim
        paraboloid, and the tenth session's scan of COPs 1e2..1e6 sizes up inside hyperboloids, cones and
        paraboloids (F54): in their own size every solver lost the nearest reflection of 703 of 100,238 points
        near the wall, with this scale 185 (and none since P's foot point is seeded, core/tables.py:
        NEAR_FRACTION); within 1e3 sizes nothing changes. ``cop`` may be None only for a mirror with a length."""
        z0, centred = self.centred()
        if not self.is_scale_free:
            if cop is not None and centred.reaches_infinity:
                far = FAR_COP_SCALE * math.hypot(float(cop[0]), float(cop[1]), float(cop[2]) - z0)
                return z0, centred, max(centred.size, far) if math.isfinite(far) else centred.size
            return z0, centred, centred.size
        if cop is None:
            raise ValueError("a mirror with no length of its own (Mirror.is_scale_free) takes its length scale "
                             "from the COP: pass cop")
        return z0, centred, math.hypot(float(cop[0]), float(cop[1]), float(cop[2]) - z0)  # no underflow

    def convex_solid_side(self) -> float | None:
        """Whether the clipped mirror lies on the boundary of a convex solid K (the certified fast path's
        condition, docs/fast_path.md): None where it does not (one-sheet hyperboloid, cone, cylinder, or both
        sheets of a hyperboloid in the clip range), 0.0 for K = {F <= 0} (sphere, ellipsoid, paraboloid), and for
        one sheet of a two-sheet hyperboloid +1.0 (the sheet above its centre) or -1.0 (below)."""
        if self.A > 0.0 or (self.A == 0.0 and self.B != 0.0):
            return 0.0
        if self.A == 0.0 or self.is_cone:
            return None
        z0 = -self.B / (2.0 * self.A)
        d = self.C + self.B * self.B / (4.0 * self.A)
        if d >= 0.0:  # one sheet
            return None
        h = math.sqrt(d / self.A)
        upper = self.z_max >= z0 + h
        lower = self.z_min <= z0 - h
        if upper == lower:
            return None
        return 1.0 if upper else -1.0

    def sees_only_the_outside(self, cop: Vector3) -> bool:
        """True where a camera at ``cop`` can reach the mirror only from outside the convex solid of
        ``convex_solid_side``: where the solid's boundary is cut off below z_min (above z_max), the camera is
        not below z_min (above z_max), so a camera ray that enters the solid must cross the mirror first."""
        side = self.convex_solid_side()
        if side is None or self.solid_contains(cop):
            return False
        if self.A > 0.0:
            z0 = -self.B / (2.0 * self.A)
            h = math.sqrt((self.C + self.B * self.B / (4.0 * self.A)) / self.A)
            low, high = z0 - h, z0 + h
        elif self.A == 0.0:
            low, high = (-math.inf, self.C / self.B) if self.B > 0.0 else (self.C / self.B, math.inf)
        else:
            z0 = -self.B / (2.0 * self.A)
            h = math.sqrt((self.C + self.B * self.B / (4.0 * self.A)) / self.A)
            low, high = (z0 + h, math.inf) if side > 0 else (-math.inf, z0 - h)
        z = float(cop[2])
        cut_below = self.z_min > low
        cut_above = self.z_max < high
        return (not cut_below or z >= self.z_min) and (not cut_above or z <= self.z_max)

    def solid_contains(self, point: Vector3) -> bool:
        """True where ``point`` (3,) lies in the convex solid of ``convex_solid_side`` (boundary included);
        False where it does not or there is no such solid. Decided in the kernels' frame (``centred``), where
        the mirror keeps its precision: far from the origin F's terms cancel in the caller's (F50, ninth
        session: a COP 9.5e-9 sizes inside an ellipsoid 4.3e3 sizes up the axis, |F| 13 against a rounding of
        ~20, was taken as outside and the fast path ran for a camera inside the solid)."""
        side = self.convex_solid_side()
        if side is None:
            return False
        z0, centred = self.centred()
        x, y, z = float(point[0]), float(point[1]), float(point[2]) - z0
        A, B, C = centred.A, centred.B, centred.C
        if x * x + y * y + A * z * z + B * z - C > 0.0:
            return False
        return A >= 0.0 or side * (z + B / (2.0 * A)) > 0.0

    def inner_focus_z(self) -> float | None:
        """Height of a point inside the convex solid of ``convex_solid_side`` (None where there is none): the
        centre of a sphere or ellipsoid, the focus of a paraboloid or of the hyperboloid's sheet. The fast path
        starts from the mirror point whose normal bisects the directions from there to the COP and the point."""
        side = self.convex_solid_side()
        if side is None:
            return None
        if self.A > 0.0:
            return -self.B / (2.0 * self.A)
        if self.A == 0.0:
            return self.C / self.B - self.B / 4.0
        z0 = -self.B / (2.0 * self.A)
        d = -(self.C + self.B * self.B / (4.0 * self.A))  # > 0: (z - z0)^2 / (d / -A) - r^2 / d = 1
        return z0 + side * math.sqrt(d / -self.A + d)

    def contains_height(self, z: float) -> bool:
        """True where z_min <= z <= z_max."""
        return self.z_min <= z <= self.z_max


def _positive(value: float, name: str) -> float:
    number = as_finite_float(value, name)
    if number <= 0.0:
        raise ValueError(f"{name} must be positive; got {number}")
    return number
