"""A dask.distributed client for quadproj: a LocalCluster of worker processes on this machine, a LocalCUDACluster
of one worker per GPU (dask-cuda), or a running scheduler's address (a real cluster: docs/scale.md). Each worker
loads the kernels once when it starts (workers.WarpWarmup)."""
from .workers import WarpWarmup, usable_cores


def start_client(workers=None, scheduler=None, threads_per_worker=1, memory_limit="auto", device=None,
                 cuda_workers=None):
    """A distributed.Client: connected to ``scheduler`` ("tcp://host:8786"), to a new LocalCluster of
    ``workers`` processes with ``threads_per_worker`` task threads each (each task then gives Warp
    cores // (workers x threads_per_worker) threads; workers.task_threads, and QUADPROJ_THREADS in the workers'
    environment for the calls that take no threads=, such as remap_maps' tiles), or to a new LocalCUDACluster of
    ``cuda_workers`` processes, one per GPU ("all": every GPU; each worker sees its GPU as "cuda", so pass
    device="cuda"; needs dask-cuda). ``memory_limit`` per worker (Dask's; "auto" shares the machine's memory
    out). Closing the client closes a cluster it started."""
    from distributed import Client

    if sum(option is not None for option in (workers, scheduler, cuda_workers)) != 1:
        raise ValueError("give one of workers (a LocalCluster of that many processes), cuda_workers (one process "
                         "per GPU: a number or 'all') or scheduler (an address)")
    if scheduler is not None:
        client = Client(scheduler)
    elif cuda_workers is not None:
        client = _client_owning(_cuda_cluster(cuda_workers, memory_limit))
    else:
        threads = str(max(1, usable_cores() // (workers * threads_per_worker)))
        client = Client(n_workers=workers, threads_per_worker=threads_per_worker, processes=True,
                        memory_limit=memory_limit, dashboard_address=None, env={"QUADPROJ_THREADS": threads})
    client.register_plugin(WarpWarmup(device))
    return client


def _cuda_cluster(cuda_workers, memory_limit):
    """A dask_cuda.LocalCUDACluster of ``cuda_workers`` GPUs (the first ones) or of all ("all")."""
    try:
        from dask_cuda import LocalCUDACluster
    except ImportError:
        raise ValueError("cuda_workers needs dask-cuda and CuPy: pip install 'quadproj[dask-cuda]'") from None
    count = None if cuda_workers == "all" else int(cuda_workers)
    return LocalCUDACluster(n_workers=count, threads_per_worker=1, memory_limit=memory_limit,
                            dashboard_address=None)


def _client_owning(cluster):
    """A distributed.Client of ``cluster`` that closes the cluster when it closes (as Client(n_workers=...) does
    the LocalCluster it starts)."""
    from distributed import Client

    class OwningClient(Client):
        def close(self, *args, **kwargs):
            try:
                return super().close(*args, **kwargs)
            finally:
                cluster.close()

    return OwningClient(cluster)
