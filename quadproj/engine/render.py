"""Host side of the dense render kernels (kernels/render.py, kernels/zbuffer.py): one launch per tile of rows or
chunk of points, results left on the device as Warp arrays (the maps layer copies them to numpy).

``camera`` is a quadproj.CatadioptricCamera (read by name: .camera, .mirror, .mirror_R, .mirror_t); its kernel
parameters come from engine/camera.py. Points are world frame, metres; pixels OpenCV (centres at integers).
"""
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..core.device import cpu_threads, warp
from .camera import catadioptric_parameters
from .chunks import run_in_chunks
from .forward import forward_project_warp


def run_row_tiles(run, height, tile_rows, device, threads=None):
    """Call ``run(row0, rows)`` over tiles of ``tile_rows`` image rows: one after the other on a GPU; on the CPU
    the tiles handed to ``threads`` threads (default all cores; Warp runs one CPU launch on one thread), the
    first alone (the module loads once before threads launch)."""
    tiles = [(start, min(tile_rows, height - start)) for start in range(0, height, tile_rows)]
    workers = min(threads or cpu_threads(), len(tiles)) if device == "cpu" else 1
    if workers <= 1:
        for row0, rows in tiles:
            run(row0, rows)
        return
    run(*tiles[0])
    with ThreadPoolExecutor(max_workers=workers) as pool:
        list(pool.map(lambda tile: run(*tile), tiles[1:]))


def ray_map_warp(camera, offset, device, tile_rows, threads=None, on_tile=None):
    """(origins, directions) (H, W) vec3d and valid (H, W) uint8 Warp arrays on ``device``: the reflected ray of
    every pixel (u + du, v + dv) of ``camera``'s image (``offset`` = (du, dv)), one launch a tile of ``tile_rows``
    rows; ``on_tile(rows)`` is called after each."""
    wp = warp()
    from ..kernels.render import ray_map_kernel

    shape = (camera.camera.height, camera.camera.width)
    origins = wp.empty(shape, dtype=wp.vec3d, device=device)
    directions = wp.empty(shape, dtype=wp.vec3d, device=device)
    valid = wp.empty(shape, dtype=wp.uint8, device=device)
    params, du_dv = catadioptric_parameters(camera), wp.vec2d(*offset)

    def run(row0, rows):
        wp.launch(ray_map_kernel, dim=(rows, shape[1]), inputs=[row0, du_dv, params],
                  outputs=[origins, directions, valid], device=device)
        if on_tile is not None:
            on_tile(rows)

    run_row_tiles(run, shape[0], tile_rows, device, threads)
    return origins, directions, valid


def render_environment_warp(camera, environment, offsets, background, sphere, device, tile_rows, threads=None):
    """(H, W, C) float32 Warp array on ``device``: the environment render (kernels/render.py:
    render_environment_kernel), one launch a tile of ``tile_rows`` rows. ``environment`` (He, We, C) float32,
    numpy or a Warp array; ``offsets`` (S, 2) subpixel offsets, pixels; ``background`` (C,); ``sphere`` None (the
    environment at infinity) or (center (3,) world, radius metres)."""
    wp = warp()
    from ..kernels.render import render_environment_kernel

    if not isinstance(environment, wp.array):
        environment = wp.array(np.ascontiguousarray(environment, dtype=np.float32), dtype=wp.float32, device=device)
    shape = (camera.camera.height, camera.camera.width, environment.shape[2])
    total = wp.empty(shape, dtype=wp.float64, device=device)
    image = wp.empty(shape, dtype=wp.float32, device=device)
    center, radius = (np.zeros(3), 1.0) if sphere is None else sphere
    inputs = [wp.array(np.asarray(offsets, dtype=np.float64), dtype=wp.vec2d, device=device),
              catadioptric_parameters(camera), environment, int(sphere is not None), wp.vec3d(*center),
              float(radius), wp.array(np.asarray(background, dtype=np.float32), dtype=wp.float32, device=device),
              total]

    def run(row0, rows):
        wp.launch(render_environment_kernel, dim=(rows, shape[1]), inputs=[row0] + inputs, outputs=[image],
                  device=device)

    run_row_tiles(run, shape[0], tile_rows, device, threads)
    return image


def project_points(camera, points_world, threads=None):
    """CatadioptricCamera.project of a Warp array of world points (N,) vec3d, on its device, without Jacobians:
    (pixels (N,) vec2d, mirror_world (N,) vec3d, valid (N,) uint8) Warp arrays, NaN where not valid. The
    forward kernel is forward_project_warp's (same answers as forward_project, float64); on the CPU in slices over
    ``threads`` threads."""
    wp = warp()
    from ..kernels.render import image_of_kernel, to_mirror_kernel

    device, n = points_world.device, points_world.shape[0]
    points_mirror = wp.empty(n, dtype=wp.vec3d, device=device)
    pixels = wp.empty(n, dtype=wp.vec2d, device=device)
    mirror_world = wp.empty(n, dtype=wp.vec3d, device=device)
    valid = wp.empty(n, dtype=wp.uint8, device=device)
    rotation, translation = wp.mat33d(*camera.mirror_R.ravel()), wp.vec3d(*camera.mirror_t)
    cop, params, pin = camera.center_in_mirror_frame(), catadioptric_parameters(camera), camera.camera

    def run(start, stop, dev):
        wp.launch(to_mirror_kernel, dim=stop - start, inputs=[points_world[start:stop], rotation, translation],
                  outputs=[points_mirror[start:stop]], device=dev)
        forward = forward_project_warp(points_mirror[start:stop], cop, camera.mirror)
        wp.launch(image_of_kernel, dim=stop - start, inputs=[forward["mirror_points"], forward["valid"], params,
                                                             pin.width, pin.height],
                  outputs=[pixels[start:stop], mirror_world[start:stop], valid[start:stop]], device=dev)

    if n:
        run_in_chunks(run, n, str(device), threads)
    return pixels, mirror_world, valid


class ZBuffer:
    """The device z-buffer of kernels/zbuffer.py for ``camera``'s image with ``samples`` x ``samples`` cells a
    pixel and ``channels`` colours; ``add`` chunks of points in their global order, then ``resolve``."""

    def __init__(self, camera, samples, channels, device, threads=None):
        wp = warp()
        from ..kernels.zbuffer import NO_POINT

        self.camera, self.samples, self.device, self.threads = camera, int(samples), device, threads
        pin = camera.camera
        count = pin.width * pin.height * self.samples ** 2
        self.depth = wp.full(count, np.inf, dtype=wp.float64, device=device)
        self.winner_depth = wp.full(count, np.inf, dtype=wp.float64, device=device)
        self.winner = wp.full(count, NO_POINT, 
                              dtype=wp.int64, device=device)
        self.cell_colours = wp.zeros((count, channels), dtype=wp.float32, device=device)
        self.added = 0

    def add(self, points_world, colours):
        """Splat a chunk: ``points_world`` (N,) vec3d and ``colours`` (N, C) float32 Warp arrays on the device.
        Returns the projection (pixels, mirror_world, valid) of the chunk (project_points)."""
        wp = warp()
        from ..kernels.zbuffer import claim_kernel, colour_kernel, depth_kernel, winner_kernel

        n, device, pin = points_world.shape[0], self.device, self.camera.camera
        pixels, mirror_world, valid = project_points(self.camera, points_world, self.threads)
        if n:
            cells = wp.empty(n, dtype=wp.int64, device=device)
            paths = wp.empty(n, dtype=wp.float64, device=device)
            wp.launch(depth_kernel, dim=n, inputs=[pixels, mirror_world, points_world, valid,
                                                   wp.vec3d(*pin.center), self.samples, pin.width, pin.height],
                      outputs=[cells, paths, self.depth], device=device)
            wp.launch(claim_kernel, dim=n, inputs=[cells, paths, self.depth],
                      outputs=[self.winner_depth, self.winner], device=device)
            first = wp.int64(self.added)
            wp.launch(winner_kernel, dim=n, inputs=[cells, paths, self.depth, first], outputs=[self.winner],
                      device=device)
            wp.launch(colour_kernel, dim=n, inputs=[cells, self.winner, colours, first],
                      outputs=[self.cell_colours], device=device)
        self.added += n
        return pixels, mirror_world, valid

    def resolve(self, background):
        """(image (H, W, C) float32, nearest path length (H, W) float64, NaN where no point) Warp arrays."""
        wp = warp()
        from ..kernels.zbuffer import resolve_kernel

        pin = self.camera.camera
        image = wp.empty((pin.height, pin.width, self.cell_colours.shape[1]), dtype=wp.float32, device=self.device)
        nearest = wp.empty((pin.height, pin.width), dtype=wp.float64, device=self.device)
        wp.launch(resolve_kernel, dim=(pin.height, pin.width),
                  inputs=[self.depth, self.cell_colours,
                          wp.array(np.asarray(background, dtype=np.float32), dtype=wp.float32, device=self.device),
                          self.samples], outputs=[image, nearest], device=self.device)
        return image, nearest


def device_array(values, device, dtype):
    """A Warp array on ``device`` of host ``values``: "vec3d" (N, 3) float64 rows, or "float32" (N, C); a Warp
    array comes back as it is."""
    wp = warp()
    if isinstance(values, wp.array):
        return values
    if dtype == "vec3d":
        return wp.array(np.ascontiguousarray(values, dtype=np.float64), dtype=wp.vec3d, device=device)
    return wp.array(np.ascontiguousarray(values, dtype=np.float32), dtype=wp.float32, device=device)


def splat_points(camera, chunks, samples, channels, background, device, threads=None):
    """(image (H, W, C) float32, nearest path length (H, W) float64) Warp arrays: the ZBuffer of ``chunks``, an
    iterable of (points (N,) vec3d, colours (N, C) float32) Warp arrays on ``device``, in the cloud's order."""
    zbuffer = ZBuffer(camera, samples, channels, device, threads)
    for points, colours in chunks:
        zbuffer.add(points, colours)
    return zbuffer.resolve(background)


def lut_projection(camera, centre, ranges, shape, first, count, device):
    """(pixels (count, 2) float64, valid (count,) bool) numpy: CatadioptricCamera.project of the forward LUT's
    nodes first .. first + count - 1 (kernels/lut.py), generated and projected on ``device``. ``ranges``: the
    (low, high) of azimuth, elevation (radians) and inverse depth (1/m); ``shape`` (na, ne, nd)."""
    wp = warp()
    from ..kernels.lut import lut_nodes_kernel

    points = wp.empty(count, dtype=wp.vec3d, device=device)
    low, high = zip(*ranges)
    wp.launch(lut_nodes_kernel, dim=count, inputs=[int(first), wp.vec3d(*centre), wp.vec3d(*low), wp.vec3d(*high),
                                                   wp.vec3i(*shape)], outputs=[points], device=device)
    pixels, _, valid = project_points(camera, points)
    return pixels.numpy().reshape(count, 2), valid.numpy().astype(bool)


def is_device_array(values):
    """Whether ``values`` is a Warp array, or another library's array (PyTorch, CuPy, JAX) seen through DLPack or
    ``__cuda_array_interface__``: an input to use in place rather than a numpy array or a list."""
    wp = warp()
    if isinstance(values, wp.array):
        return True
    return not isinstance(values, np.ndarray) and (hasattr(values, "__dlpack__") or
                                                   hasattr(values, "__cuda_array_interface__"))


def as_device_colours(colours, count, device):
    """Colours (N, C) float32 as a Warp array on ``device``, in place: a Warp float32 array (N, C) or (N,), or a
    DLPack producer of one. ValueError (what was expected) otherwise."""
    wp = warp()
    expected = f"a float32 (N, C) or (N,) array with N = {count}, on the points' device ({device})"
    try:
        array = colours if isinstance(colours, wp.array) else wp.from_dlpack(colours)
    except (RuntimeError, TypeError, BufferError, AttributeError) as exc:
        raise ValueError(f"colours must be {expected}; {exc}") from exc
    if array.ndim == 1:
        array = array.reshape((array.shape[0], 1))
    if array.dtype != wp.float32 or array.ndim != 2 or array.shape[0] != count or str(array.device) != device:
        raise ValueError(f"colours must be {expected}; got a Warp array of {array.dtype.__name__}, shape "
                         f"{array.shape}, on {array.device}")
    return array
