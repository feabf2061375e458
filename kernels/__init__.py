"""Warp device code of quadproj: ``@wp.func`` helpers and ``@wp.kernel`` s only.

Installed as the subpackage ``quadproj.kernels``; only quadproj/engine/ launches them (docs/architecture.md).
Codes and tolerances come from quadproj/core/tables.py, the one table the host and the numpy reference share.
Modules:
    precision       the float64 and float32 types (and their tolerances from the table); per-precision decorators
    parameters      the ProjectionParameters struct: a mirror and a COP by name, per precision
    geometry        the mirror and the reflection constraints (built per precision)
    polynomial      coefficients of the forward projection polynomial, deflation of known factors
    roots           per-thread root finders (companion matrix + Francis QR; Aberth-Ehrlich)
    reflection      candidate reflection points, geometric polish, implicit-function Jacobians
    fast_path       the certified fast path for mirrors bounding a convex solid (docs/fast_path.md)
    forward         the float64 forward projection kernels (single mirror, rig) that tie them together
    forward_float32 the float32 full-solve kernel
    compaction      gather/scatter of the split schedule
    camera          the CatadioptricParameters struct, distortion, backprojection and pixel Jacobians
    sampling        bilinear remap sampling
    render          ray maps, environment renders, the pinhole of reflection points (dense renders, maps/render.py)
    zbuffer         the point-splatting z-buffer (atomic min of depth, then of the point's index)
    lut             the nodes of a forward lookup table
Each of geometry, polynomial, roots, reflection, fast_path and forward has a ``make_*(precision)`` factory; the
module-level names are its float64 functions.
"""
