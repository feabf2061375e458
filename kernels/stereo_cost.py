"""The plane sweep's photo-consistency cost over a window of the samples of kernels/stereo.py (a module of its
own: it compiles in seconds, without the reflection solver). Host wrapper: quadproj/engine/stereo.py."""
import warp as wp

COST_ZNCC = wp.constant(0)
COST_VARIANCE = wp.constant(1)


@wp.func
def zncc_of_pair(samples: wp.array3d(dtype=wp.float32), row: int, col: int, width: int, height: int, d: int,
                 half: int, i: int, j: int):
    """(ZNCC, window pixels used) of mirrors i and j over the window about (row, col) at depth d: only pixels
    that both see count; (0, 0) for a flat window."""
    n = float(0.0)
    si = float(0.0)
    sj = float(0.0)
    sii = float(0.0)
    sjj = float(0.0)
    sij = float(0.0)
    for dr in range(-half, half + 1):
        for dc in range(-half, half + 1):
            r = row + dr
            c = col + dc
            if r >= 0 and r < height and c >= 0 and c < width:
                a = samples[r * width + c, d, i]
                b = samples[r * width + c, d, j]
                if wp.isfinite(a) and wp.isfinite(b):
                    n += 1.0
                    si += a
                    sj += b
                    sii += a * a
                    sjj += b * b
                    sij += a * b
    if n < 2.0:
        return float(0.0), int(0)
    vi = sii - si * si / n
    vj = sjj - sj * sj / n
    if vi <= 1e-12 * n or vj <= 1e-12 * n:
        return float(0.0), int(0)
    return (sij - si * sj / n) / wp.sqrt(vi * vj), int(n)


@wp.kernel(enable_backward=False)
def sweep_cost_kernel(
    samples: wp.array3d(dtype=wp.float32),
    width: int,
    height: int,
    half: int,
    cost_kind: int,
    min_window: int,
    # outputs
    cost: wp.array2d(dtype=wp.float32),
    seen_by: wp.array2d(dtype=wp.int32),
):
    """cost[p, d] over the (2 half + 1)^2 window about reference pixel p (row-major, ``width`` x ``height``) at
    depth d: COST_ZNCC: 1 - the mean ZNCC over the pairs of mirrors that both see at least ``min_window`` window
    pixels (0 best, 2 worst); COST_VARIANCE: the mean over the window of the variance across the mirrors that
    see a pixel (two at least). NaN where no pair qualifies. seen_by[p, d]: the mirrors that see pixel p there."""
    p, d = wp.tid()
    mirrors = samples.shape[2]
    row = p // width
    col = p - row * width
    count = int(0)
    for m in range(mirrors):
        if wp.isfinite(samples[p, d, m]):
            count += 1
    seen_by[p, d] = count
    cost[p, d] = wp.float32(wp.nan)
    if cost_kind == COST_ZNCC:
        total = float(0.0)
        pairs = int(0)
        for i in range(mirrors):
            for j in range(i + 1, mirrors):
                score, used = zncc_of_pair(samples, row, col, width, height, d, half, i, j)
                if used >= min_window:
                    total += score
                    pairs += 1
        if pairs > 0:
            cost[p, d] = wp.float32(1.0 - total / float(pairs))
        return
    spread = float(0.0)
    used_pixels = int(0)
    for dr in range(-half, half + 1):
        for dc in range(-half, half + 1):
            r = row + dr
            c = col + dc
            if r >= 0 and r < height and c >= 0 and c < width:
                n = float(0.0)
                s = float(0.0)
                ss = float(0.0)
                for m2 in range(mirrors):
                    a = samples[r * width + c, d, m2]
                    if wp.isfinite(a):
                        n += 1.0
                        s += a
                        ss += a * a
                if n >= 2.0:
                    spread += wp.max(ss / n - (s / n) * (s / n), 0.0)
                    used_pixels += 1
    if used_pixels >= min_window:
        cost[p, d] = wp.float32(spread / float(used_pixels))
