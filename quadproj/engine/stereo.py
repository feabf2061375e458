"""Host side of the plane-sweep kernels (kernels/stereo.py): the mirrors' parameters, the depth tiles and the
copies. Called by quadproj.stereo.plane_sweep, which checks the inputs."""
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..core.device import cpu_threads, resolve_device, warp
from ..core.tables import SOLVER_NAMES
from .camera import catadioptric_parameters
from .parameters import check_cop, fast_path_side, projection_parameters

COST_KINDS = {"zncc": 0, "variance": 1}
"""The cost names of plane_sweep and their codes in kernels/stereo_cost.py (COST_ZNCC, COST_VARIANCE)."""
GPU_TILE_SAMPLES = 1 << 26
"""Samples (pixels x depths x mirrors, 4 bytes each) held on a GPU at once: depths are swept in tiles of this."""
CPU_COST_TILE = 1 << 22
"""(pixel, depth, pair) moments (24 bytes each) that one CPU thread's cost tile holds at most."""


def mirror_tables(cameras, device):
    """Warp arrays of the mirrors' ProjectionParameters (COP in each mirror's frame; the fast path where
    forward_project would use it) and of their CatadioptricParameters (pinhole and pose), one row a camera."""
    wp = warp()
    from ..kernels.camera import CatadioptricParameters
    from ..kernels.parameters import ProjectionParameters

    projections, poses = [], []
    for camera in cameras:
        cop = check_cop(camera.center_in_mirror_frame(), camera.mirror)
        projections.append(projection_parameters(cop, camera.mirror, fast_path_side(camera.mirror, cop, None)))
        poses.append(catadioptric_parameters(camera))
    return (wp.array(projections, dtype=ProjectionParameters, device=device),
            wp.array(poses, dtype=CatadioptricParameters, device=device))


def sweep_costs(center, rays, view_shape, depths, cameras, image_of_mirror, grey_images, *, window, cost, device=None,
                threads=None, solver="aberth", progress=False):
    """The cost volume of a plane sweep.

    center: (3,) the view's centre, world; rays: (P, 3) world, P = h * w row-major reference pixels, each scaled
    so that center + depth * ray is the scene point at that depth (NaN rows: pixels that see nothing); view_shape:
    (h, w); depths: (D,); cameras: M CatadioptricCamera; image_of_mirror: (M,) which of ``grey_images`` (I, H, W)
    float32 shows mirror m; window: odd side of the cost window (pixels); cost: a key of COST_KINDS.
    progress: a tqdm bar over the depths.
    Returns (cost (P, D) float32, NaN where undetermined; seen_by (P, D) int32: the mirrors that see the point).
    """
    device = resolve_device(device)
    count, n_depths, n_mirrors = len(rays), len(depths), len(cameras)
    cost_volume = np.full((count, n_depths), np.nan, dtype=np.float32)
    seen_by = np.zeros((count, n_depths), dtype=np.int32)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_depths, desc="plane sweep", unit="depth")
    lock = threading.Lock()

    done = [0.0]  # depths' worth of work finished (fractions from the CPU's blocks), shown rounded down

    def step(depths_done):
        if bar is not None:
            with lock:
                done[0] += depths_done
                bar.update(int(done[0] + 1e-9) - bar.n)

    if device != "cpu":
        # tiles of depths, each one launch of all pixels (warm along the tile's depths), its samples kept there
        for start, stop in depth_tiles(n_depths, count * n_mirrors):
            samples = launch_samples(center, rays, depths[start:stop], cameras, image_of_mirror, grey_images,
                                     device, solver)
            cost_volume[:, start:stop], seen_by[:, start:stop] = launch_costs(samples, view_shape, window, cost)
            step(stop - start)
    else:
        cpu_sweep(center, rays, view_shape, depths, cameras, image_of_mirror, grey_images, window, cost,
                  threads or cpu_threads(), solver, cost_volume, seen_by, step)
    if bar is not None:
        bar.close()
    return cost_volume, seen_by


def cpu_sweep(center, rays, view_shape, depths, cameras, image_of_mirror, grey_images, window, cost, threads,
              solver, cost_volume, seen_by, step):
    """sweep_costs on the CPU, where Warp runs one launch on one thread: the samples of every depth in blocks
    of pixels (so each pixel's depths are warm-started along its whole ray), a few blocks per thread, then the
    costs in tiles of depths (the window needs every pixel; one per thread at least, CPU_COST_TILE moments at
    most); fills cost_volume and seen_by (P, D); ``step(depths)`` reports progress (the samples count for half
    the depths, the costs for the other half)."""
    wp = warp()
    from ..kernels import stereo as sample_kernels, stereo_cost as cost_kernels

    count, n_depths = len(rays), len(depths)
    samples = np.empty((count, n_depths, len(cameras)), dtype=np.float32)

    groups = len(cameras) * (len(cameras) - 1) // 2 if cost == "zncc" else 1
    blocks = even_parts(count, 4 * threads)
    tiles = even_parts(n_depths, max(threads, -(-count * n_depths * groups // CPU_COST_TILE)))

    def sample_block(block):
        samples[block[0]:block[1]] = launch_samples(center, rays[block[0]:block[1]], depths, cameras,
                                                    image_of_mirror, grey_images, "cpu", solver).numpy()
        step(n_depths / 2 / len(blocks))

    def cost_tile(tile):
        tile_samples = wp.array(np.ascontiguousarray(samples[:, tile[0]:tile[1]]), dtype=wp.float32, device="cpu")
        cost_volume[:, tile[0]:tile[1]], seen_by[:, tile[0]:tile[1]] = launch_costs(tile_samples, view_shape,
                                                                                    window, cost)
        step((tile[1] - tile[0]) / 2)

    for module in (sample_kernels, cost_kernels):  # load (compile) the modules once before threads launch
        wp.load_module(module, device="cpu")
    with ThreadPoolExecutor(max_workers=threads) as pool:
        list(pool.map(sample_block, blocks))
        list(pool.map(cost_tile, tiles))


def launch_costs(samples, view_shape, window, cost):
    """The window cost of a (P, D, M) Warp array of samples (on its device) by separable running box sums
    (kernels/stereo_cost.py: each row's, then each column's with the window's score, then the cost): (cost
    (P, D) float32, seen_by (P, D) int32) on the host; arguments as for sweep_costs."""
    wp = warp()
    from ..kernels import stereo_cost

    height, width = view_shape
    dev, (count, n_depths, n_mirrors) = samples.device, samples.shape
    min_window = max(2, (window * window + 1) // 2)  # at least half the window seen by both mirrors of a pair
    groups = n_mirrors * (n_mirrors - 1) // 2 if cost == "zncc" else 1  # pairs of mirrors, or all mirrors at once
    row_sums = wp.empty((count, n_depths, groups), dtype=stereo_cost.RowMoments, device=dev)
    scores = wp.empty((count, n_depths, groups), dtype=wp.float32, device=dev)
    wp.launch(stereo_cost.row_moments_kernel, dim=(height, n_depths, groups),
              inputs=[samples, width, window // 2, COST_KINDS[cost]], outputs=[row_sums], device=dev)
    wp.launch(stereo_cost.window_score_kernel, dim=(width, n_depths, groups),
              inputs=[row_sums, width, height, window // 2, COST_KINDS[cost], min_window], outputs=[scores],
              device=dev)
    cost_out = wp.empty((count, n_depths), dtype=wp.float32, device=dev)
    seen_out = wp.empty((count, n_depths), dtype=wp.int32, device=dev)
    wp.launch(stereo_cost.sweep_cost_kernel, dim=(count, n_depths), inputs=[samples, scores, COST_KINDS[cost]],
              outputs=[cost_out, seen_out], device=dev)
    return cost_out.numpy(), seen_out.numpy()


def costs_of_samples(samples, view_shape, *, window, cost, device=None):
    """The cost volume (P, D) and seen_by (P, D) of host samples (P, D, M) float32 (NaN: not seen), by the
    sweep's cost kernel: for sweeps whose projection runs elsewhere (the central approximation)."""
    wp = warp()
    samples = wp.array(np.ascontiguousarray(samples, dtype=np.float32), dtype=wp.float32,
                       device=resolve_device(device))
    return launch_costs(samples, view_shape, window, cost)


def launch_samples(center, rays, depths, cameras, image_of_mirror, grey_images, device, solver="aberth"):
    """sweep_samples_kernel, then full_solve_samples_kernel on ``device``: the (P, D, M) Warp array of grey
    samples (NaN: mirror m shows no reflection of the point in its image); arguments as for sweep_costs."""
    wp = warp()
    from ..kernels.stereo import SweepInputs, full_solve_samples_kernel, sweep_samples_kernel

    sweep = SweepInputs()
    sweep.center = wp.vec3d(*center)
    sweep.rays = wp.array(rays, dtype=wp.vec3d, device=device)
    sweep.depths = wp.array(np.asarray(depths, dtype=np.float64), dtype=wp.float64, device=device)
    sweep.mirrors, sweep.cameras = mirror_tables(cameras, device)
    sweep.image_of_mirror = wp.array(np.asarray(image_of_mirror, dtype=np.int32), device=device)
    sweep.images = wp.array(grey_images, dtype=wp.float32, device=device)
    samples = wp.empty((len(rays), len(depths), len(cameras)), dtype=wp.float32, device=device)
    wp.launch(sweep_samples_kernel, dim=(len(rays), len(cameras)), inputs=[sweep], outputs=[samples], device=device)
    wp.launch(full_solve_samples_kernel, dim=samples.shape, inputs=[sweep, SOLVER_NAMES[solver]], outputs=[samples],
              device=device)
    return samples


def sweep_samples(center, rays, depths, cameras, image_of_mirror, grey_images, *, device=None, solver="aberth"):
    """The grey samples (P, D, M) float32 that the sweep compares, on the host (NaN where mirror m shows no
    reflection of center + depths[d] * rays[p] inside its image); arguments as for sweep_costs. For tests and
    for looking at one sweep's samples."""
    return launch_samples(center, rays, depths, cameras, image_of_mirror, grey_images, resolve_device(device),
                          solver).numpy()


def depth_tiles(n_depths, samples_per_depth):
    """[(start, stop)] tiles of the depth axis on a GPU: as few as fit GPU_TILE_SAMPLES."""
    per_tile = max(1, GPU_TILE_SAMPLES // max(samples_per_depth, 1))
    return [(start, min(start + per_tile, n_depths)) for start in range(0, n_depths, per_tile)]


def even_parts(length, parts):
    """[(start, stop)]: range(length) cut into ``parts`` (or fewer) nearly equal pieces."""
    size = -(-length // max(parts, 1))
    return [(start, min(start + size, length)) for start in range(0, length, size)]
