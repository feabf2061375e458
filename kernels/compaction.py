"""Compaction for the split schedule of the forward projection (quadproj.engine.forward.forward_project_warp,
schedule="split"): the fast-path kernel answers most points, the points it leaves are gathered into a dense
array for the full solve (so that GPU warps run it without idle lanes), and its answers are scattered back.
"""
import warp as wp

from .fast_path import CERTIFIED_BEYOND_RIM, CERTIFIED_REFLECTION, CERTIFIED_SEGMENT_CROSSES_SOLID, NOT_CERTIFIED
from .forward import STATUS_NOT_A_REFLECTION, STATUS_OFF_MIRROR, STATUS_VALID


@wp.kernel(enable_backward=False)
def not_certified_kernel(certified: wp.array(dtype=wp.uint8), flags: wp.array(dtype=wp.int32)):
    """flags[i] = 1 where the fast path left point i, else 0 (input of the exclusive scan)."""
    i = wp.tid()
    flags[i] = wp.where(int(certified[i]) != NOT_CERTIFIED, 0, 1)


@wp.kernel(enable_backward=False)
def gather_kernel(points: wp.array(dtype=wp.vec3d), flags: wp.array(dtype=wp.int32),
                  offsets: wp.array(dtype=wp.int32), rest_points: wp.array(dtype=wp.vec3d),
                  rest_index: wp.array(dtype=wp.int32)):
    """rest_points[offsets[i]] = points[i] for the flagged points; rest_index maps back."""
    i = wp.tid()
    if flags[i] != 0:
        rest_points[offsets[i]] = points[i]
        rest_index[offsets[i]] = i


@wp.kernel(enable_backward=False)
def merge_kernel(fast_points: wp.array(dtype=wp.vec3d), certified: wp.array(dtype=wp.uint8),
                 mirror_points: wp.array(dtype=wp.vec3d), valid: wp.array(dtype=wp.uint8),
                 status: wp.array(dtype=wp.int32)):
    """The fast path's answers into the outputs: certified 1 -> its M, valid, status 0; 2 or 3 -> no reflection
    on the clipped mirror, status OFF_MIRROR or NOT_A_REFLECTION."""
    i = wp.tid()
    outcome = int(certified[i])
    if outcome == CERTIFIED_REFLECTION:
        mirror_points[i] = fast_points[i]
        valid[i] = wp.uint8(1)
        status[i] = STATUS_VALID
    elif outcome == CERTIFIED_BEYOND_RIM:
        status[i] = STATUS_OFF_MIRROR
    elif outcome == CERTIFIED_SEGMENT_CROSSES_SOLID:
        status[i] = STATUS_NOT_A_REFLECTION


@wp.kernel(enable_backward=False)
def scatter_kernel(rest_index: wp.array(dtype=wp.int32), rest_points: wp.array(dtype=wp.vec3d),
                   rest_valid: wp.array(dtype=wp.uint8), rest_status: wp.array(dtype=wp.int32),
                   mirror_points: wp.array(dtype=wp.vec3d), valid: wp.array(dtype=wp.uint8),
                   status: wp.array(dtype=wp.int32)):
    """The full solve's answers for the gathered points back to their places."""
    j = wp.tid()
    i = rest_index[j]
    mirror_points[i] = rest_points[j]
    valid[i] = rest_valid[j]
    status[i] = rest_status[j]
