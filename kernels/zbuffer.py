"""A device z-buffer for splatting projected points (the two-pass pattern of gsplat / pulsar, exact in float64).

The buffer has ``samples`` x ``samples`` cells per image pixel, row-major over the samples-times finer grid
(cell (cx, cy) = floor((pixel + 0.5) * samples)). Per chunk of points:
1. ``depth_kernel``: each point's cell and light-path length |COP - M| + |M - P|; atomic min into ``depth``.
2. ``claim_kernel``: where a point holds a cell's new minimum, the cell's winner is reset (its depth changed).
3. ``winner_kernel``: among the points at the minimum, the smallest global index wins (atomic min, int64): the
   same winner as a stable sort by (cell, depth), chunk after chunk.
4. ``colour_kernel``: the winners write their colours.
After the last chunk ``resolve_kernel`` averages each pixel's cells that got a point.
"""
import warp as wp

NO_POINT = wp.constant(wp.int64(9223372036854775807))
"""A cell's winner before any point lands in it."""


@wp.kernel(enable_backward=False)
def depth_kernel(
    pixels: wp.array(dtype=wp.vec2d),
    mirror_world: wp.array(dtype=wp.vec3d),
    points_world: wp.array(dtype=wp.vec3d),
    valid: wp.array(dtype=wp.uint8),
    cop: wp.vec3d,
    samples: int,
    width: int,
    height: int,
    # outputs
    cells: wp.array(dtype=wp.int64),
    paths: wp.array(dtype=wp.float64),
    depth: wp.array(dtype=wp.float64),
):
    """Cell (-1 where not valid) and path length of each point; atomic min of the path into its cell's depth."""
    i = wp.tid()
    cells[i] = wp.int64(-1)
    if valid[i] == wp.uint8(0):
        return
    m = mirror_world[i]
    path = wp.length(m - cop) + wp.length(points_world[i] - m)
    k = wp.float64(samples)
    pixel = pixels[i]
    # valid pixels lie in -0.5 <= u < W - 0.5; u + 0.5 may round up to W: the last cell then
    cx = wp.min(wp.int64(wp.floor((pixel[0] + wp.float64(0.5)) * k)), wp.int64(width * samples - 1))
    cy = wp.min(wp.int64(wp.floor((pixel[1] + wp.float64(0.5)) * k)), wp.int64(height * samples - 1))
    cell = cy * wp.int64(width * samples) + cx
    cells[i] = cell
    paths[i] = path
    wp.atomic_min(depth, int(cell), path)


@wp.kernel(enable_backward=False)
def claim_kernel(
    cells: wp.array(dtype=wp.int64),
    paths: wp.array(dtype=wp.float64),
    depth: wp.array(dtype=wp.float64),
    # outputs
    winner_depth: wp.array(dtype=wp.float64),
    winner: wp.array(dtype=wp.int64),
):
    """Where a point's path is its cell's depth and nearer than the depth of the cell's winner, the winner is reset
    (every such thread writes the same values)."""
    i = wp.tid()
    cell = int(cells[i])
    if cell < 0:
        return
    if paths[i] == depth[cell] and paths[i] < winner_depth[cell]:
        winner[cell] = NO_POINT
        winner_depth[cell] = paths[i]


@wp.kernel(enable_backward=False)
def winner_kernel(
    cells: wp.array(dtype=wp.int64),
    paths: wp.array(dtype=wp.float64),
    depth: wp.array(dtype=wp.float64),
    first_index: wp.int64,
    # output
    winner: wp.array(dtype=wp.int64),
):
    """Atomic min of the global index (first_index + i) of the points at their cell's depth."""
    i = wp.tid()
    cell = int(cells[i])
    if cell < 0:
        return
    if paths[i] == depth[cell]:
        wp.atomic_min(winner, cell, first_index + wp.int64(i))


@wp.kernel(enable_backward=False)
def colour_kernel(
    cells: wp.array(dtype=wp.int64),
    winner: wp.array(dtype=wp.int64),
    colours: wp.array2d(dtype=wp.float32),
    first_index: wp.int64,
    # output
    cell_colours: wp.array2d(dtype=wp.float32),
):
    """The winning point of each cell writes its colours (C,)."""
    i = wp.tid()
    cell = int(cells[i])
    if cell < 0:
        return
    if winner[cell] == first_index + wp.int64(i):
        for c in range(colours.shape[1]):
            cell_colours[cell, c] = colours[i, c]


@wp.kernel(enable_backward=False)
def resolve_kernel(
    depth: wp.array(dtype=wp.float64),
    cell_colours: wp.array2d(dtype=wp.float32),
    background: wp.array(dtype=wp.float32),
    samples: int,
    # outputs (H, W, C) and (H, W)
    image: wp.array3d(dtype=wp.float32),
    nearest: wp.array2d(dtype=wp.float64),
):
    """Per pixel the mean colour of its cells that got a point (``background`` where none did) and the shortest
    of their depths (NaN where none)."""
    y, x = wp.tid()
    width = image.shape[1]
    channels = image.shape[2]
    count = int(0)
    best = wp.float64(wp.inf)
    for c in range(channels):
        image[y, x, c] = wp.float32(0.0)
    for sy in range(samples):
        for sx in range(samples):
            cell = (y * samples + sy) * (width * samples) + x * samples + sx
            if depth[cell] < wp.float64(wp.inf):
                count += 1
                best = wp.min(best, depth[cell])
                for c2 in range(channels):
                    image[y, x, c2] = image[y, x, c2] + cell_colours[cell, c2]
    nearest[y, x] = wp.float64(wp.nan)
    if count == 0:
        for c3 in range(channels):
            image[y, x, c3] = background[c3]
        return
    nearest[y, x] = best
    for c4 in range(channels):
        image[y, x, c4] = image[y, x, c4] / wp.float32(count)
