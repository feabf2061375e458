"""Dask workers for quadproj: how many CPU threads one task gives Warp, and a plugin that loads the kernels once
per worker process.

Threads: a Dask worker runs ``nthreads`` tasks at once, and each quadproj call splits its block over ``threads``
CPU threads (Warp runs one CPU launch per thread). So that a host is not oversubscribed, a task takes
``max(1, cores // (nthreads * workers on the host))``, where cores are those this process may run on
(os.sched_getaffinity). Dask's defaults (nthreads x workers = cores) give 1; ``dask worker --nworkers 1
--nthreads 1`` on a 16-core node gives 16. Off a distributed worker (dask's threaded scheduler, one task per
core) a task takes 1. ``threads=`` passed by the caller wins.

Kernels: Warp compiles a kernel module once per *machine* into its kernel cache (``warp.config.kernel_cache_dir``,
~/.cache/warp by default) and loads it once per *process*. ``WarpWarmup`` projects one point when a worker
starts (and when a killed worker's nanny restarts it), so the first block does not pay the load and compiling
never runs in several task threads at once.
"""
import os

try:  # a plugin is a class the worker knows; without distributed, dask's local schedulers need none
    from distributed import WorkerPlugin
except ImportError:  # pragma: no cover
    WorkerPlugin = object


def usable_cores():
    """The CPU cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def current_worker():
    """The distributed Worker running this task, or None (a local scheduler, or no distributed)."""
    try:
        from distributed import get_worker

        return get_worker()
    except (ImportError, ValueError):
        return None


def task_threads(workers_per_host, options):
    """CPU threads for one quadproj call in this task (module docstring); ``options["threads"]`` if given."""
    if options.get("threads") is not None:
        return options["threads"]
    worker = current_worker()
    if worker is None:
        return 1
    sharing = worker.state.nthreads * workers_per_host.get(_host(worker.address), 1)
    return max(1, usable_cores() // sharing)


def workers_per_host():
    """{host: number of workers} of the current distributed client's cluster ({} without one): what
    task_threads divides a host's cores by."""
    try:
        from distributed import default_client

        client = default_client()
    except (ImportError, ValueError):
        return {}
    try:
        workers = client.scheduler_info(n_workers=-1)["workers"]  # newer distributed lists 5 by default
    except TypeError:
        workers = client.scheduler_info()["workers"]
    counts = {}
    for address in workers:
        counts[_host(address)] = counts.get(_host(address), 0) + 1
    return counts


def _host(address):
    """'tcp://10.0.0.5:4711' -> '10.0.0.5'."""
    return address.split("://")[-1].rsplit(":", 1)[0]


class WarpWarmup(WorkerPlugin):
    """Loads quadproj's kernels on each worker when it starts: ``client.register_plugin(WarpWarmup())``
    (quadproj.dask.start_client does it). ``device``: where the workers project (None: CUDA if present, else
    cpu; a dask-cuda worker sees its one GPU as "cuda")."""

    name = "quadproj-warp-warmup"

    def __init__(self, device=None):
        self.device = device

    def setup(self, worker):
        import numpy as np

        from ..camera.shipped import default_camera

        default_camera().project(np.zeros((1, 3)), device=self.device, threads=1)


_SAMPLING = {}  # on a worker: the running peak-memory sampler (peak_memory)


def _start_sampling(interval, key="state"):
    import threading
    import time

    import psutil  # a dependency of distributed

    process = psutil.Process()
    state = {"start": process.memory_info().rss, "run": True}
    state["peak"] = state["start"]

    def sample():
        while state["run"]:
            state["peak"] = max(state["peak"], process.memory_info().rss)
            time.sleep(interval)

    state["thread"] = threading.Thread(target=sample, name="quadproj-peak-memory", daemon=True)
    state["thread"].start()
    _SAMPLING[key] = state


def _stop_sampling(key="state"):
    state = _SAMPLING.pop(key, None)
    if state is None:  # a worker that started after peak_memory began (a restarted one)
        return None
    state["run"] = False
    state["thread"].join()
    return state["start"], state["peak"]


class peak_memory:
    """``with peak_memory(client) as peaks: ...`` samples each worker's resident memory (psutil, every
    ``interval`` s) while the block runs; afterwards ``peaks`` is {worker address: (RSS at the start, peak RSS)}
    in bytes (None for a worker that joined meanwhile), and with ``here=True`` also {"client": ...} of this
    process. Resident memory, not getrusage's ru_maxrss: a worker process inherits the high-water mark of the
    process it was forked from."""

    def __init__(self, client, interval=0.005, here=False):
        self.client, self.interval, self.here, self.peaks = client, interval, here, {}

    def __enter__(self):
        self.client.run(_start_sampling, self.interval)
        if self.here:
            _start_sampling(self.interval, key="client")
        return self.peaks

    def __exit__(self, *exc):
        self.peaks.update(self.client.run(_stop_sampling))
        if self.here:
            self.peaks["client"] = _stop_sampling(key="client")
        return False
