"""The plane sweep's photo-consistency cost over a window of the samples of kernels/stereo.py (a module of its
own: it compiles in seconds, without the reflection solver). Host wrapper: quadproj/engine/stereo.py.

The window sums are separable running box sums, O(1) work per pixel and depth whatever the window (summing each
window anew took window^2 reads per pair of mirrors): ``row_moments_kernel`` sums each pixel's moments over the
window's columns (a running sum along each row), ``window_score_kernel`` those over the window's rows (a running
sum down each column) and scores the window, ``sweep_cost_kernel`` combines the scores. A group's moments
(Moments, six numbers) at a pixel:
COST_ZNCC: group k is the pair of mirrors (i, j), i < j, k in the order (0, 1), (0, 2), ..., (1, 2), ...:
(1, a, b, a^2, b^2, a b) where both see the pixel (a = mirror i's sample, b = mirror j's), else zeros;
COST_VARIANCE: one group, (variance across the mirrors that see the pixel, 1, 0, 0, 0, 0) where two mirrors at
least see it, else zeros.
Running sums are float64 (the float32 inputs and their products are exact there, so they do not drift); row sums
are stored as float32 (the old direct sums were float32 throughout).
"""
import warp as wp

COST_ZNCC = wp.constant(0)
COST_VARIANCE = wp.constant(1)

Moments = wp.types.vector(length=6, dtype=wp.float64)
RowMoments = wp.types.vector(length=6, dtype=wp.float32)


@wp.func
def pair_of_group(k: int, mirrors: int):
    """The mirrors (i, j), i < j, of pair k in the order (0, 1), (0, 2), ..., (1, 2), ..."""
    i = int(0)
    first = int(0)  # the index of pair (i, i + 1)
    while k >= first + mirrors - 1 - i:
        first += mirrors - 1 - i
        i += 1
    return i, i + 1 + k - first


@wp.func
def pixel_moments(samples: wp.array3d(dtype=wp.float32), p: int, d: int, cost_kind: int, i: int, j: int):
    """The Moments (module docstring) of reference pixel p at depth d for the pair (i, j) or the variance."""
    zero = wp.float64(0.0)
    one = wp.float64(1.0)
    if cost_kind == COST_ZNCC:
        a = wp.float64(samples[p, d, i])
        b = wp.float64(samples[p, d, j])
        if wp.isfinite(a) and wp.isfinite(b):
            return Moments(one, a, b, a * a, b * b, a * b)
        return Moments()
    n = zero
    s = zero
    ss = zero
    for m in range(samples.shape[2]):
        a = wp.float64(samples[p, d, m])
        if wp.isfinite(a):
            n += one
            s += a
            ss += a * a
    if n >= wp.float64(2.0):
        return Moments(wp.max(ss / n - (s / n) * (s / n), zero), one, zero, zero, zero, zero)
    return Moments()


@wp.kernel(enable_backward=False)
def row_moments_kernel(
    samples: wp.array3d(dtype=wp.float32),
    width: int,
    half: int,
    cost_kind: int,
    # output
    row_sums: wp.array3d(dtype=RowMoments),
):
    """row_sums[p, d, k]: group k's Moments summed over the pixels of p's row, columns col - half .. col + half
    inside the view, at depth d; ``samples`` (P, D, M), P = h x w row-major reference pixels. One thread per
    (row, depth, group)."""
    row, d, k = wp.tid()
    i, j = pair_of_group(k, samples.shape[2])
    first = row * width
    total = Moments()
    for c in range(0, wp.min(half, width - 1) + 1):  # the window of column 0
        total += pixel_moments(samples, first + c, d, cost_kind, i, j)
    row_sums[first, d, k] = RowMoments(total)
    for c in range(1, width):
        if c + half < width:
            total += pixel_moments(samples, first + c + half, d, cost_kind, i, j)
        if c - half - 1 >= 0:
            total -= pixel_moments(samples, first + c - half - 1, d, cost_kind, i, j)
        row_sums[first + c, d, k] = RowMoments(total)


@wp.func
def window_score(total: Moments, cost_kind: int, min_window: int):
    """A group's score from its window Moments: COST_ZNCC: the pair's ZNCC, NaN where fewer than ``min_window``
    pixels are seen by both or either side is flat (the pair does not count); COST_VARIANCE: the mean variance,
    NaN where fewer than ``min_window`` pixels have one."""
    nan = wp.float32(wp.nan)
    if cost_kind != COST_ZNCC:
        if total[1] >= wp.float64(min_window):
            return wp.float32(total[0] / total[1])
        return nan
    n = total[0]
    if n < wp.float64(min_window) or n < wp.float64(2.0):
        return nan
    vi = total[3] - total[1] * total[1] / n
    vj = total[4] - total[2] * total[2] / n
    if vi <= wp.float64(1e-12) * n or vj <= wp.float64(1e-12) * n:
        return nan
    return wp.float32((total[5] - total[1] * total[2] / n) / wp.sqrt(vi * vj))


@wp.kernel(enable_backward=False)
def window_score_kernel(
    row_sums: wp.array3d(dtype=RowMoments),
    width: int,
    height: int,
    half: int,
    cost_kind: int,
    min_window: int,
    # output
    scores: wp.array3d(dtype=wp.float32),
):
    """scores[p, d, k]: window_score of group k over the (2 half + 1)^2 window about p (rows row - half ..
    row + half of row_sums inside the view). One thread per (column, depth, group)."""
    col, d, k = wp.tid()
    total = Moments()
    for r in range(0, wp.min(half, height - 1) + 1):  # the window of row 0
        total += Moments(row_sums[r * width + col, d, k])
    scores[col, d, k] = window_score(total, cost_kind, min_window)
    for r in range(1, height):
        p = r * width + col
        if r + half < height:
            total += Moments(row_sums[p + half * width, d, k])
        if r - half - 1 >= 0:
            total -= Moments(row_sums[p - (half + 1) * width, d, k])
        scores[p, d, k] = window_score(total, cost_kind, min_window)


@wp.kernel(enable_backward=False)
def sweep_cost_kernel(
    samples: wp.array3d(dtype=wp.float32),
    scores: wp.array3d(dtype=wp.float32),
    cost_kind: int,
    # outputs
    cost: wp.array2d(dtype=wp.float32),
    seen_by: wp.array2d(dtype=wp.int32),
):
    """cost[p, d]: COST_ZNCC: 1 - the mean ZNCC over the pairs of mirrors that count (0 best, 2 worst);
    COST_VARIANCE: the mean variance over the window. NaN where no pair counts. seen_by[p, d]: the mirrors that
    see pixel p there."""
    p, d = wp.tid()
    count = int(0)
    for m in range(samples.shape[2]):
        if wp.isfinite(samples[p, d, m]):
            count += 1
    seen_by[p, d] = count
    if cost_kind != COST_ZNCC:
        cost[p, d] = scores[p, d, 0]
        return
    total = float(0.0)
    pairs = int(0)
    for k in range(scores.shape[2]):
        if wp.isfinite(scores[p, d, k]):
            total += scores[p, d, k]
            pairs += 1
    cost[p, d] = wp.float32(wp.nan)
    if pairs > 0:
        cost[p, d] = 1.0 - total / float(pairs)
