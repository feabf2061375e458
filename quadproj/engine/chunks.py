"""One chunk runner for every host launch: chunks of GPU_CHUNK points on a GPU (bounded device memory for any
N), or slices handed to CPU threads."""
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..core.device import cpu_threads

GPU_CHUNK = 1 << 24
"""Points per launch on a GPU (about 1.4 GB of device memory for the kernel's inputs and outputs)."""
MIN_POINTS_PER_THREAD = 4096
"""Below this many points per thread, fewer CPU threads run (a launch costs ~10 us)."""


def run_in_chunks(run, count, device, threads=None):
    """Call ``run(start, stop, device)`` over [0, count): chunks of GPU_CHUNK points one after the other on a GPU;
    on the CPU a few slices per thread (``threads``: default all cores, or QUADPROJ_THREADS), handed out as
    threads free up, so that a slower core (a busy VM) does fewer of them."""
    if device != "cpu":
        for start in range(0, count, GPU_CHUNK):
            run(start, min(start + GPU_CHUNK, count), device)
        return
    workers = max(1, min(threads or cpu_threads(), count // MIN_POINTS_PER_THREAD))
    if workers == 1:
        run(0, count, "cpu")
        return
    run(0, 1, "cpu")  # load the module once before threads launch (compiling from several threads is untested)
    slices = max(workers, min(4 * workers, count // MIN_POINTS_PER_THREAD))
    bounds = [int(b) for b in np.linspace(0, count, slices + 1)]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        list(pool.map(lambda b: run(b[0], b[1], "cpu"), zip(bounds[:-1], bounds[1:])))
