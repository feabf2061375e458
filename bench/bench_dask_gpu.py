"""quadproj.dask on 1..N GPU workers (dask-cuda, one worker per GPU), or on CPU worker processes for a dry run:
the measurement of issue 17 (and of issue 16's GPU-worker rate).

    python -m bench.bench_dask_gpu [--points 1e8] [--chunk 4194304] [--gpus 1,2,4,8] [--zarr DIR]
    python -m bench.bench_dask_gpu --cpu-workers 2 --points 1e6 --baseline      # a dry run without a GPU

For each worker count: a fresh cluster (its start and the kernels' load timed apart, with a warm-up job), then
the default camera's projection of ``--points`` normal points (sigma 3 m) through quadproj.dask.project, each
job reduced to the number of valid points (no output written: the rate is reading + projecting), from
- ``memory``: points generated on the workers and persisted in their host memory first (untimed); numpy blocks,
  device "cuda": the engine copies each chunk to the GPU and the answers back (PCIe both ways);
- ``memory-cupy`` (GPU only): the same blocks copied to the GPU with cupy.asarray inside the job, then
  projected in place (quadproj/dask/device_blocks.py): results stay on the GPU (PCIe in only);
- ``zarr``: a Zarr store of the same points (written once, untimed; reused when ``--zarr DIR`` holds one) read by
  the workers (quadproj.dask.open_points), numpy blocks as for ``memory``.
Where the time goes, each timed apart on the same cluster: ``read`` (the points alone: summing the persisted
blocks, or reading the Zarr store), ``h2d`` (cupy.asarray of the blocks and a sum on the GPU, minus read),
``sched`` (as many empty tasks as blocks: the scheduler's share). Peak memory per worker: resident host memory
(quadproj.dask.peak_memory) and, on a GPU, Warp's memory-pool high-water mark plus CuPy's pool. ``--baseline``
also times one process (project_chunks over the same source, all cores). The table is printed last; ``--json``
writes the rows.
"""
import argparse
import json
import os
import resource
import shutil
import tempfile
import time

import numpy as np


def parse(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=float, default=1e8, help="points per job (default 1e8)")
    parser.add_argument("--chunk", type=int, default=1 << 22, help="rows per block (default 2^22)")
    parser.add_argument("--gpus", default=None,
                        help="worker counts, e.g. 1,2,4 (default: 1, 2, 4 .. all GPUs; with --cpu-workers 1 .. N)")
    parser.add_argument("--cpu-workers", type=int, default=None, metavar="N",
                        help="a dry run on 1..N CPU worker processes (device cpu) instead of GPUs")
    parser.add_argument("--sources", default=None,
                        help="comma-separated: memory, memory-cupy, zarr (default: all that apply)")
    parser.add_argument("--zarr", default=None, metavar="DIR", help="where the Zarr store of points is (kept)")
    parser.add_argument("--baseline", action="store_true", help="also one process, project_chunks, all cores")
    parser.add_argument("--device", default=None, help="Warp device of the workers (default cuda, or cpu)")
    parser.add_argument("--json", default=None, help="write the rows to this JSON file")
    return parser.parse_args(argv)


def worker_counts(args):
    """The worker counts to run: --cpu-workers 1..N, --gpus, or 1, 2, 4 .. the GPUs present."""
    if args.gpus:
        return [int(count) for count in args.gpus.split(",")]
    if args.cpu_workers:
        return list(range(1, args.cpu_workers + 1))
    import warp as wp

    present = len(wp.get_cuda_devices())
    if present == 0:
        raise SystemExit("no CUDA device: pass --cpu-workers N for a dry run")
    counts = [1 << k for k in range(present.bit_length()) if 1 << k <= present]
    return counts + ([present] if counts[-1] != present else [])


def start(args, count):
    """(client, device) of a fresh cluster of ``count`` workers."""
    import quadproj.dask as qdask

    if args.cpu_workers:
        device = args.device or "cpu"
        return qdask.start_client(workers=count, device=device), device
    device = args.device or "cuda"
    return qdask.start_client(cuda_workers=count, device=device), device


def generated_points(n, chunk, seed=0):
    import dask.array as da

    return da.random.default_rng(seed).normal(size=(n, 3), chunks=(chunk, 3)) * 3.0


def zarr_store(args, n):
    """The path of a Zarr store of the benchmark points (written, by the current client if any, when missing)."""
    path = os.path.join(args.zarr or tempfile.gettempdir(), f"quadproj_bench_points_{n}.zarr")
    if not os.path.exists(path):
        generated_points(n, args.chunk).to_zarr(path + ".partial", overwrite=True)
        os.replace(path + ".partial", path)
    return path


def gpu_memory_high():
    """On a worker: bytes of Warp's memory-pool high-water mark plus CuPy's pool (0 without them)."""
    total = 0
    try:
        import warp as wp

        total += wp.get_mempool_used_mem_high("cuda")
    except Exception:  # no CUDA device or no pool
        pass
    try:
        import cupy

        total += cupy.get_default_memory_pool().total_bytes()
    except Exception:
        pass
    return total


def timed_job(client, job):
    """(seconds, value, {worker or "client": peak RSS bytes}) of computing the dask object ``job`` on
    ``client``."""
    import dask

    import quadproj.dask as qdask

    with qdask.peak_memory(client, here=True) as peaks:
        t0 = time.perf_counter()
        (value,) = dask.compute(job)
        seconds = time.perf_counter() - t0
    return seconds, value, {address: peak[1] for address, peak in peaks.items() if peak}


def empty_tasks(blocks):
    """A job of ``blocks`` tasks that do nothing (what the scheduler costs per task)."""
    import dask.array as da

    return da.zeros(blocks, chunks=1).map_blocks(lambda block: block).sum()


def source_points(source, args, n, client, persisted):
    import quadproj.dask as qdask

    if source == "zarr":
        return qdask.open_points(zarr_store(args, n), args.chunk)
    points = persisted
    if source == "memory-cupy":
        import cupy

        points = points.map_blocks(cupy.asarray, dtype=np.float64, meta=cupy.empty((0, 3)))
    return points


def run_count(args, count, sources, camera, n):
    """The rows of one worker count."""
    from distributed import wait

    import quadproj.dask as qdask

    t0 = time.perf_counter()
    client, device = start(args, count)
    client.wait_for_workers(count)
    warm_up = qdask.project(camera, generated_points(count * 4096, 4096), device=device).valid.sum()
    warm_up.compute()
    started = time.perf_counter() - t0
    persisted = None
    if any(source.startswith("memory") for source in sources):  # held in the workers' memory only when used
        persisted = client.persist(generated_points(n, args.chunk))
        wait(persisted)
    blocks = -(-n // args.chunk)
    sched, _, _ = timed_job(client, empty_tasks(blocks))
    rows = []
    for source in sources:
        points = source_points(source, args, n, client, persisted)
        read, _, _ = timed_job(client, (persisted if source != "zarr" else points).sum())
        h2d = None
        if source == "memory-cupy":
            moved, _, _ = timed_job(client, points.sum())
            h2d = max(0.0, moved - read)
        result = qdask.project(camera, points, device=device)
        seconds, valid, peaks = timed_job(client, result.valid.sum())
        here = peaks.pop("client")
        gpu = client.run(gpu_memory_high) if not args.cpu_workers else None
        rows.append(dict(workers=count, source=source, device=device, points=n, seconds=seconds,
                         rate=n / seconds, valid=float(valid) / n, read=read, h2d=h2d, sched=sched,
                         start=started, rss_peak_mib=max(peaks.values(), default=0) / 2**20,
                         client_peak_mib=here / 2**20,
                         gpu_peak_mib=None if gpu is None else max(gpu.values(), default=0) / 2**20))
        print(f"{count} workers, {source}: {n / seconds:.3g} points/s ({seconds:.1f} s)", flush=True)
    client.close()
    return rows


def baseline(args, sources, camera, n):
    """Rows of one process: project_chunks over the Zarr store (or generated chunks), all cores."""
    import zarr

    device = args.device or ("cpu" if args.cpu_workers else "cuda")
    rows = []
    for source in [s for s in sources if s in ("memory", "zarr")]:
        if source == "zarr":
            points = zarr.open(zarr_store(args, n), mode="r")
        else:
            points = np.random.default_rng(0).normal(size=(n, 3)) * 3.0
        t0 = time.perf_counter()
        valid = sum(int(part.valid.sum()) for _, _, part in
                    camera.project_chunks(points, chunk_points=args.chunk, device=device))
        seconds = time.perf_counter() - t0
        rows.append(dict(workers=0, source=source, device=device, points=n, seconds=seconds, rate=n / seconds,
                         valid=valid / n, read=None, h2d=None, sched=None, start=None,
                         rss_peak_mib=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                         client_peak_mib=None, gpu_peak_mib=None))
        print(f"one process, {source}: {n / seconds:.3g} points/s ({seconds:.1f} s)", flush=True)
    return rows


def table(rows):
    """The rows as a Markdown table, with the scaling efficiency against 1 worker of the same source."""
    one = {row["source"]: row["rate"] for row in rows if row["workers"] == 1}
    lines = ["| workers | source | device | points/s | per worker | efficiency | wall s | read s | h2d s | "
             "sched s | start s | peak RSS/worker MiB | client RSS MiB | peak GPU/worker MiB |", "|" + " --- |" * 14]
    number = lambda value, spec: "-" if value is None else format(value, spec)  # noqa: E731
    for row in rows:
        count = row["workers"]
        efficiency = row["rate"] / (count * one[row["source"]]) if count and row["source"] in one else None
        lines.append(f"| {count or 'one process'} | {row['source']} | {row['device']} | {row['rate']:.3g} | "
                     f"{number(row['rate'] / count if count else None, '.3g')} | {number(efficiency, '.2f')} | "
                     f"{row['seconds']:.1f} | {number(row['read'], '.1f')} | {number(row['h2d'], '.2f')} | "
                     f"{number(row['sched'], '.2f')} | {number(row['start'], '.1f')} | "
                     f"{row['rss_peak_mib']:.0f} | {number(row['client_peak_mib'], '.0f')} | "
                     f"{number(row['gpu_peak_mib'], '.0f')} |")
    return "\n".join(lines)


def main(argv=None):
    import quadproj

    args = parse(argv)
    n = int(args.points)
    gpu = not args.cpu_workers
    sources = args.sources.split(",") if args.sources else ["memory"] + (["memory-cupy"] if gpu else []) + ["zarr"]
    camera = quadproj.default_camera()
    rows = []
    for count in worker_counts(args):
        rows += run_count(args, count, sources, camera, n)
    if args.baseline:
        rows += baseline(args, sources, camera, n)
    if args.zarr is None:
        shutil.rmtree(os.path.join(tempfile.gettempdir(), f"quadproj_bench_points_{n}.zarr"), ignore_errors=True)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=1)
    print(f"\n{n:.3g} points, blocks of {args.chunk} rows, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
          f"load average {os.getloadavg()[0]:.1f}")
    print(table(rows))


if __name__ == "__main__":
    main()
