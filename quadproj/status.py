"""Per-point status codes of a projection (the same numbers as kernels/forward.py's STATUS_* constants)."""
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
    DEGENERATE = 7             # camera and point both on the axis: a whole ring reflects, no single answer
    SOLVER_FAILED = 8          # the root iteration did not converge
    BEHIND_CAMERA = 9          # CatadioptricCamera: the reflection point is behind the pinhole (z_cam <= 0)
    OUTSIDE_IMAGE = 10         # CatadioptricCamera: the reflection point projects outside the image
