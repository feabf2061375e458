"""The nodes of a forward lookup table (quadproj/maps/lut.py) generated on the device.

Host wrapper: quadproj/engine/render.py (lut_projection).
"""
import warp as wp


@wp.func
def node_value(index: int, count: int, low: wp.float64, high: wp.float64):
    """numpy.linspace(low, high, count)[index]: low + index * step, the last node exactly ``high``."""
    if index == count - 1:
        return high
    return wp.float64(index) * ((high - low) / wp.float64(count - 1)) + low


@wp.kernel(enable_backward=False)
def lut_nodes_kernel(
    first: int,
    centre: wp.vec3d,
    low: wp.vec3d,
    high: wp.vec3d,
    shape: wp.vec3i,
    # output
    points: wp.array(dtype=wp.vec3d),
):
    """World points (metres) of the grid nodes first + i, in C order over (azimuth, elevation, inverse depth):
    centre + (1 / rho) (cos e cos a, cos e sin a, sin e), angles in radians, rho in 1/m."""
    i = wp.tid()
    node = first + i
    depth_index = node % shape[2]
    elevation_index = (node / shape[2]) % shape[1]
    azimuth_index = node / (shape[2] * shape[1])
    a = node_value(azimuth_index, shape[0], low[0], high[0])
    e = node_value(elevation_index, shape[1], low[1], high[1])
    r = wp.float64(1.0) / node_value(depth_index, shape[2], low[2], high[2])
    cos_e = wp.cos(e)
    points[i] = centre + r * wp.vec3d(cos_e * wp.cos(a), cos_e * wp.sin(a), wp.sin(e))
