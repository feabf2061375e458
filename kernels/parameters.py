"""The parameters of one projection (a mirror and a COP) as a Warp struct, passed to the kernels by name.

Built per precision (kernels/precision.py); the host fills it in quadproj/engine/parameters.py. Frame and units:
the mirror moved along its axis to its centre (by ``z_shift``) and every length divided by its size, so the
kernels see x^2 + y^2 + A z^2 + B z - C = 0 with lengths of order 1 (kernels/geometry.py).
"""
from functools import lru_cache

import warp as wp

from .precision import FLOAT32, FLOAT64


@lru_cache(maxsize=None)
def make_projection_parameters(precision):
    """The ``ProjectionParameters`` struct type in ``precision``."""
    T, vec3 = precision.scalar, precision.vec3

    class ProjectionParameters:
        cop: vec3          # centre of projection, normalised frame
        A: T               # the mirror x^2 + y^2 + A z^2 + B z - C = 0, normalised frame
        B: T
        C: T
        z_min: T           # clip range, normalised frame
        z_max: T
        inv_scale: T       # 1 / mirror size: caller's points -> normalised frame (1 where the host normalised)
        z_shift: T         # the centring move along the axis, caller's units (0 where the host normalised)
        is_cone: int       # 1 for a cone (A < 0, vertex at apex_z), else 0
        apex_z: T
        axial_tol: T       # a COP this close to the axis uses the axial equation (quadproj.core.tables)
        plane_tol: T       # a point this close to the plane of COP and axis uses the degree 6 equation
        fast_path: int     # 1: try the certified fast path first (a convex solid seen from outside)
        fast_args: vec3    # the fast path's (sheet_side, focus_z, far_z), kernels/fast_path.py

    ProjectionParameters.__name__ = ProjectionParameters.__qualname__ = f"ProjectionParameters_{precision.name}"
    return wp.struct(ProjectionParameters, module=precision.module)


ProjectionParameters = make_projection_parameters(FLOAT64)
ProjectionParametersFloat32 = make_projection_parameters(FLOAT32)
