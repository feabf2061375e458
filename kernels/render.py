"""Dense renders on the device: ray maps, environment renders (bilinear, longitude wrapped) and the pinhole of
reflection points (float64 geometry, float32 colours). The point-cloud z-buffer is in kernels/zbuffer.py.

Host wrapper: quadproj/engine/render.py. Pixels follow OpenCV (pixel centres at integers); a tile is ``rows``
image rows starting at ``row0``, launched as (rows, width) and written into whole-image outputs.
"""
import warp as wp

from .camera import CatadioptricParameters, distort, reflected_ray

PAD = wp.constant(8)
"""Columns of the other end read on either side of an environment: quadproj.maps.unwarp.EDGE_PADDING, the width of
the numpy path's padded environment, whose float32 coordinates these kernels reproduce."""


@wp.kernel(enable_backward=False)
def ray_map_kernel(
    row0: int,
    offset: wp.vec2d,
    camera: CatadioptricParameters,
    # outputs (H, W): rows row0 + i of them
    origins: wp.array2d(dtype=wp.vec3d),
    directions: wp.array2d(dtype=wp.vec3d),
    valid: wp.array2d(dtype=wp.uint8),
):
    """Per pixel (u + du, v + dv) of the tile its reflected ray (kernels/camera.py: reflected_ray), world frame;
    NaN and valid 0 where the pixel's ray misses the mirror."""
    i, j = wp.tid()
    v = row0 + i
    px = wp.vec2d(wp.float64(j) + offset[0], wp.float64(v) + offset[1])
    origin, direction, ok = reflected_ray(px, camera)
    origins[v, j] = origin
    directions[v, j] = direction
    valid[v, j] = wp.uint8(0)
    if ok:
        valid[v, j] = wp.uint8(1)


@wp.func
def sphere_direction(origin: wp.vec3d, direction: wp.vec3d, center: wp.vec3d, radius: wp.float64):
    """The unit direction from ``center`` of where the ray leaves the sphere of ``radius`` about it (solved in units
    of the radius, as quadproj.maps.remap.SceneSphere.distance); NaN where it does not."""
    oc = (origin - center) / radius
    b = wp.dot(direction, oc)
    disc = b * b - (wp.dot(oc, oc) - wp.float64(1.0))
    t = (-b + wp.sqrt(disc)) * radius
    if disc >= wp.float64(0.0) and t >= wp.float64(0.0):
        return (origin + t * direction - center) / radius
    nan = wp.float64(wp.nan)
    return wp.vec3d(nan, nan, nan)


@wp.func
def environment_coordinates(d: wp.vec3d, env_width: int, env_height: int):
    """(x + PAD, y) float32 in the padded equirectangular environment of a unit direction (the numpy path's
    environment_lookup_maps, then clamped to the edge pixels' centres as unwarp does); (NaN, NaN) where the
    coordinate is outside the padded image (the numpy path's border rule gives those the fill 0)."""
    pi = wp.float64(3.141592653589793)
    longitude = -wp.atan2(d[1], d[0])
    latitude = wp.asin(wp.clamp(d[2], wp.float64(-1.0), wp.float64(1.0)))
    x = (longitude + pi) / (wp.float64(2.0) * pi) * wp.float64(env_width) - wp.float64(0.5)
    y = (pi / wp.float64(2.0) - latitude) / pi * wp.float64(env_height) - wp.float64(0.5)
    x32 = wp.float64(wp.float32(x + wp.float64(PAD)))
    y32 = wp.float64(wp.float32(y))
    padded = env_width + 2 * PAD
    half = wp.float64(0.5)
    if not (x32 >= -half and x32 <= wp.float64(padded) - half and y32 >= -half and
            y32 <= wp.float64(env_height) - half):
        nan = wp.float32(wp.nan)
        return wp.vec2f(nan, nan)
    x32 = wp.clamp(x32, wp.float64(0.0), wp.float64(padded - 1))
    y32 = wp.clamp(y32, wp.float64(0.0), wp.float64(env_height - 1))
    return wp.vec2f(wp.float32(x32), wp.float32(y32))


@wp.func
def environment_texel(env: wp.array3d(dtype=wp.float32), row: int, padded_column: int, channel: int):
    """The environment at a column of its padded image (longitude wrapped: column PAD is the first column)."""
    width = env.shape[1]
    column = ((padded_column - PAD) % width + width) % width
    return env[row, column, channel]


@wp.func
def environment_sample(env: wp.array3d(dtype=wp.float32), xy: wp.vec2f, channel: int):
    """Bilinear sample (float32, kernels/sampling.py's arithmetic) of one channel at padded coordinates ``xy``;
    0 where they are NaN."""
    if not (wp.isfinite(xy[0]) and wp.isfinite(xy[1])):
        return wp.float32(0.0)
    height = env.shape[0]
    padded = env.shape[1] + 2 * PAD
    x0 = wp.max(wp.min(int(wp.floor(xy[0])), padded - 2), 0)
    y0 = wp.max(wp.min(int(wp.floor(xy[1])), height - 2), 0)
    fx = xy[0] - wp.float32(x0)
    fy = xy[1] - wp.float32(y0)
    one = wp.float32(1.0)
    top = environment_texel(env, y0, x0, channel) * (one - fx) + environment_texel(env, y0, x0 + 1, channel) * fx
    bottom = environment_texel(env, y0 + 1, x0, channel) * (one - fx) + \
        environment_texel(env, y0 + 1, x0 + 1, channel) * fx
    return top * (one - fy) + bottom * fy


@wp.kernel(enable_backward=False)
def render_environment_kernel(
    row0: int,
    offsets: wp.array(dtype=wp.vec2d),
    camera: CatadioptricParameters,
    environment: wp.array3d(dtype=wp.float32),
    on_sphere: int,
    sphere_center: wp.vec3d,
    sphere_radius: wp.float64,
    background: wp.array(dtype=wp.float32),
    total: wp.array3d(dtype=wp.float64),
    # output (H, W, C): rows row0 + i of it
    image: wp.array3d(dtype=wp.float32),
):
    """One pixel of the catadioptric image of an equirectangular ``environment`` (He, We, C): the mean over the
    subpixel ``offsets`` of the environment in each reflected ray's direction (``on_sphere`` 0: at infinity) or in
    the direction from ``sphere_center`` of where it meets that sphere (``on_sphere`` 1); ``background`` (C,) for a
    ray that misses. ``total`` (H, W, C) float64 is scratch."""
    tile_row, j = wp.tid()
    i = row0 + tile_row
    channels = environment.shape[2]
    for c in range(channels):
        total[i, j, c] = wp.float64(0.0)
    for s in range(offsets.shape[0]):
        px = wp.vec2d(wp.float64(j) + offsets[s][0], wp.float64(i) + offsets[s][1])
        origin, direction, ok = reflected_ray(px, camera)
        if ok and on_sphere == 1:
            direction = sphere_direction(origin, direction, sphere_center, sphere_radius)
        seen = ok and wp.isfinite(direction[0]) and wp.isfinite(direction[1]) and wp.isfinite(direction[2])
        xy = wp.vec2f(wp.float32(0.0), wp.float32(0.0))
        if seen:
            xy = environment_coordinates(direction, environment.shape[1], environment.shape[0])
        for c2 in range(channels):
            value = background[c2]
            if seen:
                value = environment_sample(environment, xy, c2)
            total[i, j, c2] = total[i, j, c2] + wp.float64(value)
    for c3 in range(channels):
        image[i, j, c3] = wp.float32(total[i, j, c3] / wp.float64(offsets.shape[0]))


@wp.func
def pixel_of(mirror_world: wp.vec3d, camera: CatadioptricParameters):
    """The pinhole pixel (OpenCV: K distort(x / z)) of a world point, and whether it is in front (z_cam > 0)."""
    x_cam = camera.R * mirror_world + camera.t
    xy, jac = distort(x_cam[0] / x_cam[2], x_cam[1] / x_cam[2], camera.dist)
    K = camera.K
    pixel = wp.vec2d(K[0, 0] * xy[0] + K[0, 1] * xy[1] + K[0, 2], K[1, 1] * xy[1] + K[1, 2])
    return pixel, x_cam[2] > wp.float64(0.0)


@wp.kernel(enable_backward=False)
def to_mirror_kernel(
    points_world: wp.array(dtype=wp.vec3d),
    mirror_R: wp.mat33d,
    mirror_t: wp.vec3d,
    # output
    points_mirror: wp.array(dtype=wp.vec3d),
):
    """World -> mirror frame: R^T (X - t)."""
    i = wp.tid()
    points_mirror[i] = wp.transpose(mirror_R) * (points_world[i] - mirror_t)


@wp.kernel(enable_backward=False)
def image_of_kernel(
    mirror_points: wp.array(dtype=wp.vec3d),
    reflected: wp.array(dtype=wp.uint8),
    camera: CatadioptricParameters,
    width: int,
    height: int,
    # outputs
    pixels: wp.array(dtype=wp.vec2d),
    mirror_world: wp.array(dtype=wp.vec3d),
    valid: wp.array(dtype=wp.uint8),
):
    """CatadioptricCamera.image_of per point: the forward kernel's mirror points (mirror frame) to the world and
    through the pinhole; valid where reflected, in front of the camera and -0.5 <= u < W - 0.5, -0.5 <= v < H - 0.5.
    NaN pixels and points where not valid."""
    i = wp.tid()
    nan = wp.float64(wp.nan)
    pixels[i] = wp.vec2d(nan, nan)
    mirror_world[i] = wp.vec3d(nan, nan, nan)
    valid[i] = wp.uint8(0)
    if reflected[i] == wp.uint8(0):
        return
    m = camera.mirror_R * mirror_points[i] + camera.mirror_t
    pixel, in_front = pixel_of(m, camera)
    half = wp.float64(0.5)
    inside = pixel[0] >= -half and pixel[0] < wp.float64(width) - half and pixel[1] >= -half and \
        pixel[1] < wp.float64(height) - half
    if in_front and inside:
        pixels[i] = pixel
        mirror_world[i] = m
        valid[i] = wp.uint8(1)
