"""Bilinear sampling of an image at remap-map coordinates (cv2.remap convention), float32."""
import warp as wp


@wp.kernel(enable_backward=False)
def bilinear_remap_kernel(
    image: wp.array3d(dtype=wp.float32),
    map_x: wp.array2d(dtype=wp.float32),
    map_y: wp.array2d(dtype=wp.float32),
    fill: wp.float32,
    # outputs
    out: wp.array3d(dtype=wp.float32),
):
    """out[i, j, c] = image bilinearly sampled at (map_x[i, j], map_y[i, j]) (pixel centres at integers);
    ``fill`` where the map is NaN or the 2x2 neighbourhood leaves the image."""
    i, j = wp.tid()
    x = map_x[i, j]
    y = map_y[i, j]
    height = image.shape[0]
    width = image.shape[1]
    channels = image.shape[2]
    inside = wp.isfinite(x) and wp.isfinite(y)
    if inside:
        inside = x >= wp.float32(0.0) and y >= wp.float32(0.0) and x <= wp.float32(width - 1) and y <= wp.float32(height - 1)
    if not inside:
        for c in range(channels):
            out[i, j, c] = fill
        return
    x0 = wp.min(int(wp.floor(x)), width - 2)
    y0 = wp.min(int(wp.floor(y)), height - 2)
    x0 = wp.max(x0, 0)
    y0 = wp.max(y0, 0)
    fx = x - wp.float32(x0)
    fy = y - wp.float32(y0)
    for c2 in range(channels):
        top = image[y0, x0, c2] * (wp.float32(1.0) - fx) + image[y0, x0 + 1, c2] * fx
        bottom = image[y0 + 1, x0, c2] * (wp.float32(1.0) - fx) + image[y0 + 1, x0 + 1, c2] * fx
        out[i, j, c2] = top * (wp.float32(1.0) - fy) + bottom * fy
