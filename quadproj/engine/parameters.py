"""The kernels' ProjectionParameters (kernels/parameters.py) from a checked COP and Mirror, filled by name.

The mirror is moved along its axis to its centre (Mirror.centred) and every length divided by the call's length
scale (``kernel_frame``: the moved mirror's size, or for a mirror with no length of its own the COP's distance
from its apex), in float64, before anything reaches a kernel; ``z_shift`` and ``inv_scale`` take the caller's
points there.
"""

import numpy as np

from ..core.device import warp
from ..core.errors import as_finite_vector3
from ..core.tables import COP_ON_SURFACE, TOLERANCES


MIN_MIRROR_SIZE, MAX_MIRROR_SIZE = 1e-150, 1e150
"""Length scales forward_project takes: the kernels square lengths in these units (issue 12, F10: below ~1e-154
the square underflowed and check_cop raised ZeroDivisionError)."""


def kernel_frame(cop, mirror):
    """(z0, centred, scale) for a call from ``cop`` (3,): Mirror.working_frame (the centring move, the centred
    mirror, and the length every length is divided by and every tolerance is a fraction of). ``cop`` may be
    None only for a mirror with a length."""
    return mirror.working_frame(None if cop is None else np.asarray(cop, dtype=np.float64))


def check_cop(cop, mirror):
    """cop as a finite (3,) array off the (clipped) mirror surface (farther than COP_ON_SURFACE length scales of
    the call, kernel_frame, to first order), for a length scale the kernels can square; ValueError otherwise."""
    cop = as_finite_vector3(cop, "cop")
    z0, centred, scale = kernel_frame(cop, mirror)
    if scale == 0.0 and mirror.is_scale_free:  # the COP at the apex of a cone with no length of its own
        raise ValueError(f"cop must not lie on the mirror surface (it is the cone's apex); got {cop.tolist()}")
    # the mirror's own size is checked, and the call's scale, which may exceed it (a mirror that reaches infinity
    # seen from far): the coefficients are divided by both and squared
    if mirror.is_scale_free:
        what, bad = "the COP's distance from the apex (the length scale of a cone with no length of its own)", scale
    elif not MIN_MIRROR_SIZE <= centred.size <= MAX_MIRROR_SIZE:
        what, bad = "the mirror's size (its length scale, Mirror.size)", centred.size
    else:
        what, bad = ("the call's length scale (FAR_COP_SCALE x the COP's distance from the mirror, which reaches "
                     "infinity: Mirror.working_frame)"), scale
    if not MIN_MIRROR_SIZE <= bad <= MAX_MIRROR_SIZE:
        raise ValueError(f"{what} must lie within {MIN_MIRROR_SIZE:g}..{MAX_MIRROR_SIZE:g} (squared lengths must "
                         f"neither underflow nor overflow); got {bad:g}: express the scene in other units")
    if mirror.is_scale_free and np.finfo(np.float64).eps * abs(z0) > COP_ON_SURFACE * scale:
        # the apex's height -B/2A is known to an ulp of z0: a COP that close to it (relative to its distance,
        # the call's length) is on the surface as far as float64 can tell (issue 12: a COP 1.8e-10 from an apex
        # at z = 8e5 gave valid answers on the wrong side of the cone)
        raise ValueError(f"cop must lie farther from the cone's apex (z = {z0:g}) than 1e9 times the rounding of "
                         f"the apex's height ({np.finfo(np.float64).eps * abs(z0):.2g}); got {scale:.3g} away: "
                         f"move the COP or put the apex nearer z = 0")
    # within COP_ON_SURFACE of the kept surface also just beyond a clip bound: a paraboloid clipped at its vertex,
    # a COP 1e-10 sizes off the vertex and 3e-127 below it (long fuzz, seventh session: fast path and full solve
    # disagreed on every row)
    slack = COP_ON_SURFACE * scale
    if distance_to_surface(cop, mirror) <= COP_ON_SURFACE and mirror.z_min - slack <= cop[2] <= mirror.z_max + slack:
        raise ValueError(f"cop must not lie on the mirror surface; got {cop.tolist()}")
    return cop


def check_fast_path(fast_path):
    """``fast_path`` must be None (auto), True (the same; no error where it cannot run) or False (never)."""
    if fast_path is not None and not isinstance(fast_path, (bool, np.bool_)):
        raise ValueError(f"fast_path must be None, True or False; got {fast_path!r}")


def fast_path_side(mirror, cop, fast_path):
    """The kernel's ``sheet_side`` (0.0, +1.0 or -1.0) where the certified fast path runs for this mirror and
    COP, else None: the mirror must bound a convex solid (Mirror.convex_solid_side) seen only from outside (else
    the camera may see the mirror from inside the solid, and the proof of docs/fast_path.md fails)."""
    check_fast_path(fast_path)
    if fast_path is False:
        return None
    side = mirror.convex_solid_side()
    if side is not None and not mirror.sees_only_the_outside(cop):
        return None
    return side


def distance_to_surface(cop, mirror):
    """|F(COP)| / |grad F(COP)| in the normalised, centred frame of the kernels (first-order distance, in length
    scales of the call: kernel_frame)."""
    z0, centred, scale = kernel_frame(cop, mirror)
    x, y, z = (np.asarray(cop, dtype=np.float64) - [0.0, 0.0, z0]) / scale
    A, B, C = centred.A, centred.B / scale, centred.C / (scale * scale)
    value = x * x + y * y + A * z * z + B * z - C
    gradient = np.hypot(np.hypot(2 * x, 2 * y), 2 * A * z + B)
    if gradient > 0:
        return abs(value) / gradient
    return 0.0 if value == 0 else np.inf


def cop_distance(cop, mirror):
    """|COP| from the centred frame's origin in the centred mirror's own size (a scale-free cone: the call's
    length scale): float32 holds the geometry to eps32 of that unit, however large the call's scale is (a mirror
    that reaches infinity seen from far takes a larger one, Mirror.working_frame)."""
    z0, centred, scale = kernel_frame(cop, mirror)
    x, y, z = np.asarray(cop, dtype=np.float64) - [0.0, 0.0, z0]
    return float(np.hypot(np.hypot(x, y), z) / (scale if mirror.is_scale_free else centred.size))


def _float32(value):
    """A float64 scalar as the nearest float32 (infinities kept; finite values beyond float32's range clipped)."""
    value = float(value)
    return float(np.float32(np.clip(value, -3e38, 3e38))) if np.isfinite(value) else value


def projection_parameters(cop, mirror, sheet_side=None, precision="float64"):
    """The kernel's ProjectionParameters for a checked ``cop`` (3,) and ``mirror`` (both mirror frame, caller's
    units). ``sheet_side``: from fast_path_side (None: no fast path). float64: the kernel takes the caller's
    points (``inv_scale`` = 1 / the length scale of kernel_frame, ``z_shift`` = the centring move). float32: the
    host normalises the points itself in float64 (normalise_points), so ``inv_scale`` = 1 and ``z_shift`` = 0."""
    wp = warp()
    from ..kernels.parameters import make_projection_parameters
    from ..kernels.precision import FLOAT32, FLOAT64

    z0, centred, size = kernel_frame(cop, mirror)
    tolerances = TOLERANCES[precision]
    single = precision == "float32"
    scalar = _float32 if single else float
    params = make_projection_parameters(FLOAT32 if single else FLOAT64)()
    vec3 = wp.vec3f if single else wp.vec3d
    params.cop = vec3(*[scalar(v) for v in (np.asarray(cop, dtype=np.float64) - [0.0, 0.0, z0]) / size])
    params.A, params.B, params.C = scalar(centred.A), scalar(centred.B / size), scalar(centred.C / (size * size))
    params.z_min, params.z_max = scalar(centred.z_min / size), scalar(centred.z_max / size)
    params.inv_scale, params.z_shift = (1.0, 0.0) if single else (1.0 / size, z0)
    params.is_cone = int(centred.is_cone)
    params.apex_z = scalar(centred.apex_z / size if centred.is_cone else 0.0)
    params.axial_tol, params.plane_tol = tolerances.axial, tolerances.plane
    params.fast_path = int(sheet_side is not None)
    params.fast_args = vec3(*[scalar(v) for v in fast_path_arguments(cop, mirror, sheet_side)])
    return params


def fast_path_arguments(cop, mirror, sheet_side):
    """The fast path's (sheet_side, focus_z, far_z) in the normalised, centred frame: far_z is the rim where the
    normals turn sideways (the open end of a paraboloid or hyperboloid sheet); zeros without a fast path."""
    if sheet_side is None:
        return (0.0, 0.0, 0.0)
    z0, _, size = kernel_frame(cop, mirror)
    opens_down = sheet_side < 0 or (mirror.A == 0.0 and mirror.B > 0.0)
    far_z = mirror.z_min if opens_down else mirror.z_max
    return (float(sheet_side), (mirror.inner_focus_z() - z0) / size, (far_z - z0) / size)


def normalise_points(points, mirror, dtype=np.float64, cop=None):
    """Points (N, 3) in the caller's mirror frame -> the kernels' normalised, centred frame (computed in float64,
    then cast to ``dtype``), and back: returns (normalised, to_caller) with to_caller(m) the inverse. ``cop``
    (3,): the call's COP, which sets the length scale of a mirror with no length of its own (kernel_frame)."""
    z0, _, size = kernel_frame(cop, mirror)
    normalised = ((np.asarray(points, dtype=np.float64) - [0.0, 0.0, z0]) / size).astype(dtype)
    return normalised, lambda m: np.asarray(m, dtype=np.float64) * size + [0.0, 0.0, z0]
