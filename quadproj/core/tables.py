"""The one table of codes and tolerances, read by the Warp kernels (as ``wp.constant`` s), the host code and the
numpy reference alike, so that none of them can drift from the others. Warp-free (imports nothing but the
standard library).

Lengths are normalised by the mirror size before any of these tolerances applies, so each is a fraction of it.
"""
from dataclasses import dataclass
from enum import IntEnum


class Status(IntEnum):
    """Why a point has, or has no, valid reflection. For an invalid point: the test that its most promising
    candidate failed."""

    VALID = 0
    INVALID_POINT = 1          # the point is NaN or infinite
    NO_REAL_ROOT = 2           # no real root gives a point on the (unclipped) surface
    OFF_MIRROR = 3             # reflection points exist only outside z_min <= z <= z_max
    NOT_A_REFLECTION = 4       # on the mirror, but the rays are on opposite sides (refraction-like root)
    CAMERA_RAY_BLOCKED = 5     # the camera ray meets the mirror before M (M is not the first hit)
    POINT_RAY_BLOCKED = 6      # the mirror blocks the segment from M to the point
    DEGENERATE = 7             # camera and point on the axis and a whole ring reflects: no single answer
    SOLVER_FAILED = 8          # the root iteration did not converge
    BEHIND_CAMERA = 9          # CatadioptricCamera: the reflection point is behind the pinhole (z_cam <= 0)
    OUTSIDE_IMAGE = 10         # CatadioptricCamera: the reflection point projects outside the image


class Solver(IntEnum):
    """The root finder of the full solve (kernels/roots.py)."""

    QR = 0       # balanced companion matrix, Francis double-shift QR
    ABERTH = 1   # Aberth-Ehrlich; QR where it does not converge
    REAL_ROOTS = 2  # real roots only (derivative cascade, kernels/real_roots.py); Aberth where not certified


SOLVER_NAMES = {"qr": Solver.QR, "aberth": Solver.ABERTH, "realroots": Solver.REAL_ROOTS}
"""The ``solver=`` argument of forward_project -> the kernel's code."""


class Certified(IntEnum):
    """What the certified fast path (kernels/fast_path.py) proved for a point: the ``certified`` output."""

    NOT_CERTIFIED = 0          # left to the full solve
    REFLECTION = 1             # the only valid reflection there is
    BEYOND_RIM = 2             # no reflection on the clipped mirror: the sheet's only one lies beyond the rim
    SEGMENT_CROSSES_SOLID = 3  # no reflection: the segment COP-P passes through the mirror's solid


CERTIFIED_STATUS = {Certified.REFLECTION: Status.VALID, Certified.BEYOND_RIM: Status.OFF_MIRROR,
                    Certified.SEGMENT_CROSSES_SOLID: Status.NOT_A_REFLECTION}
"""The status of a point the fast path certified."""

FLOAT32_TO_FLOAT64 = -1
"""Internal status of the float32 kernels (never returned): a reflection at grazing incidence, handed to the
float64 solve (kernels/forward_float32.py; quadproj.engine.forward)."""
FLOAT32_MIN_STIFFNESS = 3e-3
"""float32 keeps a reflection M only where cos x H is at least this: cos that of the angle of incidence and
H = cos^2 (1/|M - COP| + 1/|M - P|) + 2 kappa cos the curvature of the path length |COP - M| + |M - P| along the
mirror in the plane of incidence (kappa the mirror's normal curvature there; lengths in mirror sizes). The float32
point moves by up to about 4 eps32 / (cos H) mirror sizes (measured on 23 configurations, 2026-12-16: near
grazing, or on nearly flat, far parts of a mirror, it reached 0.65 sizes, valid, before: issue 12, F18); the
points below the limit are solved again in float64, and the kept ones were within 8e-6 sizes of float64."""

MAX_SOLUTIONS = 8
"""K of ``all_solutions=True``: the most reflections returned per point (a quadric gives at most 8)."""

POLISH_ITERATIONS = 30
"""Newton steps of the full solve's geometric polish of each seed."""
CLUSTER_SEEDS = 12
"""Seeds around the circle of a root cluster (multi-start)."""
FAR_COP_SCALE = 1e-3
"""The size of a mirror that reaches infinity (a paraboloid, a hyperboloid or a cone without a rim on an open side,
Mirror.reaches_infinity) is no length of the scene seen from a COP far from its centre: a call takes at least this
fraction of the COP's distance from the centred frame's origin as its length scale (Mirror.working_frame; F51,
ninth session, and F54, tenth: every solver lost the nearest reflection from 1e4..1e6 sizes inside)."""
NEAR_FRACTION = 0.1
"""The full solve also seeds P's foot point on the mirror (kernels/forward.py: seeds_next_to_surface) where P's
distance from the mirror is at most this fraction of |P - COP| (as before, also within near_distance sizes): its
nearest reflection then lies next to it, and the polish converges from there; and, where the COP lies that near
too (both beyond near_distance: nearer, their foot points cover it; F57) and the midpoint of COP and P within
this fraction of |grad F| / 2 there (the scale of the radius of curvature), the midpoint's foot point (the
reflection between them). The roots do not always lead there: a COP 1e2..1e6 sizes up inside a slim unbounded
mirror, points within ~1% of the wall's radius (F54, tenth session): the heights of the reflections, a few sizes
apart 1e2+ sizes from the frame's origin, came out as one cluster, and 185 of 100,238 traced pairs were lost.
Measured on the numpy baseline (47,438 pairs of that scan):
6 lost with 0.005, 2 with 0.01, none with 0.02..0.1. The COP next to that wall too (F55, eleventh session; 5e5
pairs of tests/test_fuzz_scans.py's cop_next_to_the_wall_far_inside, kernels): 13 lost with 0.05 and no midpoint
seed, 3 with 0.05 and the midpoint (each P 5.1-5.6% of |P - COP| from the wall), none with 0.1; the curvature
bound keeps the midpoint away from a cylinder seen from 5e5 radii down its axis (cylinder_far_cop: 34 wrong valid
rows of 42,196 without it, grazing answers 5e-5 radii from the traced M; none in 500,975 with it)."""
FOLD_WINDOW = 0.3
"""The F39 fallback (kernels/forward.py: seeds_from_every_root) seeds only roots with another root this close (x
(1 + |z|)) or a complex pair: two reflections about to merge at a fold of the reflection map are two close roots,
whose rounding splits them apart or into a complex pair; an isolated real root is accurate and the main loop has
judged its seeds. Measured on the F39 scan (tests/test_fuzz_scans.py, 1e5 pairs): 0.03 recovers every pair, 0.01
does not. On the benchmark's concave paraboloid (2e5 box points, 76% without a reflection, one thread, 2026-12-16
seventh session, best of 7 alternated twice) the full solve took 10.1-13.0 us a point with the fallback on every
root, 8.8-9.0 with this one, 7.9-8.7 with none."""
FAST_POLISH_ITERATIONS = 16
"""Newton steps of the certified fast path."""


@dataclass(frozen=True)
class Tolerances:
    """The tolerances of one precision (fractions of the mirror size, or dimensionless)."""

    eps: float             # machine epsilon
    # validity of a reflection point M (kernels/geometry.py, reflection.py, fast_path.py)
    surface: float         # |F(M)| / |grad F(M)|: distance to the surface
    reflection: float      # |unit(P - M) - reflected camera ray|: radians by which the reflected ray misses P
    clip: float            # beyond z_min, z_max
    blocking: float        # a crossing this close to M is M itself (segment_blocked)
    converged_step: float  # the fast path's Newton has converged once a step is below this x (1 + |M|)
    polish_step: float     # the full solve's polish stops below this step (x (1 + |M|)); also "zero" leading terms
    tiny: float            # a degenerate plane of reflection (|c1, c2| below this x (|c3| + 1))
    rim_slack: float       # rho^2 = x^2 + y^2 this far below 0 still counts as on the circle
    farthest_point: float  # the fast path certifies nothing for a point this far (squares overflow beyond)
    # the full solve's candidate handling (kernels/forward.py): seeds this close are one solution; roots with
    # |imaginary part| below imag x (1 + |z|) count as real; a root within pair_window of c1's root also gets E3
    # seeds; roots within clip_margin outside the rim are still polished; three roots within cluster_window form
    # a cluster; seeds with COP and P more than side on opposite sides, or a reflection residual above seed, are
    # rejected before the polish unless within near_distance of COP or P; coefficients below degree x max drop
    duplicate: float
    imag: float
    pair_window: float
    clip_margin: float
    cluster_window: float
    side: float
    seed: float
    near_distance: float
    degree: float
    # the host's choice of equation (quadproj.engine.arguments)
    axial: float           # a COP this close to the axis uses the axial (degree 6) equation
    plane: float           # a point this close to the plane of COP and axis uses the degree 6 equation


FLOAT64 = Tolerances(
    eps=2.220446049250313e-16, surface=1e-10, reflection=1e-8, clip=1e-12, blocking=1e-10, converged_step=1e-13,
    polish_step=1e-14, tiny=1e-12, rim_slack=1e-9, farthest_point=1e150,
    duplicate=1e-8, imag=1e-3, pair_window=1e-2, clip_margin=1e-2, cluster_window=1e-2, side=1e-6, seed=1e-2,
    near_distance=1e-3, degree=1e-12,
    axial=1e-7, plane=1e-7)
# float32 resolves 6e-8: residuals of a converged Newton are ~1e-7, so the validity tests are 100x looser, and
# float32 roots are ~1e-4 accurate where float64's are ~1e-8: wider windows, looser pre-checks
FLOAT32 = Tolerances(
    eps=1.1920929e-07, surface=1e-5, reflection=1e-4, clip=1e-6, blocking=1e-5, converged_step=2e-6,
    polish_step=1e-7, tiny=1e-6, rim_slack=1e-5, farthest_point=1e18,
    duplicate=1e-5, imag=1e-2, pair_window=3e-2, clip_margin=1e-2, cluster_window=3e-2, side=1e-4, seed=3e-2,
    near_distance=1e-3, degree=1e-6,
    axial=1e-6, plane=1e-5)
TOLERANCES = {"float64": FLOAT64, "float32": FLOAT32}

COP_ON_SURFACE = 1e-9
"""forward_project refuses a COP within this (x mirror size, first order) of the clipped surface."""
COP_CLEARANCE_FLOAT32 = 1e-3
"""A COP closer than this (x mirror size) to the mirror surface takes the float64 solve in precision="float32":
float32's blocking tolerance would otherwise call camera rays blocked (measured: 54% of points at 1e-6)."""
FLOAT32_FARTHEST_COP = 1e4
"""A COP farther than this (x the centred mirror's own size: engine.parameters.cop_distance) from the centred
mirror takes the float64 solve in precision="float32": float32's answers there erred by ~0.01-0.03 float32
roundings of the COP's distance (long fuzz, ninth session: 1e-3 sizes for a COP 2.9e5 sizes away, 17.7 float32
roundings of M's distance from the centre; the eighth session's 9e-4 at 7e5), beyond float32's 1e-4 sizes."""
