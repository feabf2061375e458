"""`quadproj project --workers N` / `--cuda-workers N` / `--scheduler ADDRESS`: the points as a dask array read block by block where
they are projected (.npy memory-mapped, .zarr, .las / .laz; quadproj.dask.points), projected on a
dask.distributed cluster (a LocalCluster of N worker processes, a dask-cuda LocalCUDACluster of N GPU workers, or
a running scheduler) with a progress bar.

A .zarr output is a group (pixels (N, 2), valid (N,), status (N,), mirror_points (N, 3) world) written by the
workers themselves, block by block, into a folder every worker can reach (the same machine, or a shared file
system). A .npy / .csv output (the columns u, v, valid, status of the single-process path) is written here in
order, a few blocks at a time (2 per worker in flight). Either way no process holds more than a few blocks, and
the output appears under its name only when complete (a ".partial" name until then).
"""
import os
import sys
from pathlib import Path

import numpy as np

from ..core.errors import InputError
from .checks import output_file, output_folder
from ..io.point_errors import PointFileError
from .project_stream import _write_header, _write_rows

DASK_INPUTS = (".npy", ".zarr", ".las", ".laz", ".csv", ".txt", ".ply")
DASK_OUTPUTS = (".zarr", ".npy", ".csv")


def project_on_cluster(camera, args, out, device):
    """Project args.points through ``camera`` on the cluster that --workers / --scheduler name into ``out``;
    returns (number of points, number valid)."""
    from ..dask import first_infinite_row, open_points, project, start_client

    try:
        import distributed  # noqa: F401
    except ImportError:
        raise InputError("--workers, --cuda-workers and --scheduler need Dask: pip install 'quadproj[dask]'") from None
    try:
        client = start_client(workers=args.workers, scheduler=args.scheduler, cuda_workers=args.cuda_workers,
                              device=device)
    except OSError as exc:  # a scheduler that does not answer
        raise InputError(f"--scheduler {args.scheduler}: cannot connect ({exc})") from None
    except ValueError as exc:  # no dask-cuda
        raise InputError(f"--cuda-workers: {exc}") from None
    with client:
        points = open_points(args.points, args.chunk)
        row = first_infinite_row(points)
        if row is not None:
            raise PointFileError(f"{args.points}: x, y, z must be finite numbers (or NaN for a missing point); row "
                                 f"{row} holds inf")
        result = project(camera, points, device=device)
        if out.suffix.lower() == ".zarr":
            valid = _to_zarr(client, result, out)
        else:
            valid = _to_table_file(client, result, out)
    return len(points), valid


def _to_zarr(client, result, out):
    from ..dask.points import finish_zarr, write_zarr

    job = client.compute([write_zarr(result, out), result.valid.sum()])
    _progress(job)
    _, valid = client.gather(job)
    finish_zarr(out)
    return int(valid)


def _to_table_file(client, result, out):
    """Columns u, v, valid, status into ``out`` (.npy / .csv), blocks computed a few at a time and written in
    order."""
    import dask.array as da

    columns = [result.pixels, result.valid[:, None], result.status[:, None]]
    table = da.concatenate(columns, axis=1).rechunk({1: -1})  # one block of 4 columns per block of rows
    blocks = list(table.astype(np.float64).to_delayed().ravel())
    in_flight = 2 * max(1, len(client.scheduler_info()["workers"]))
    partial = out.with_name(out.name + ".partial")
    suffix, valid = out.suffix.lower(), 0
    bar = _bar(len(blocks))
    try:
        with open(partial, "wb") as handle:
            _write_header(handle, suffix, table.shape[0])
            for first in range(0, len(blocks), in_flight):
                for rows in client.gather(client.compute(blocks[first:first + in_flight])):
                    _write_rows(handle, suffix, rows)
                    valid += int(rows[:, 2].sum())
                    bar.update(1) if bar else None
        os.replace(partial, out)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    finally:
        bar.close() if bar else None
    return valid


def _progress(futures):
    """distributed's text progress bar on a terminal."""
    if sys.stderr.isatty():
        from distributed import progress

        progress(futures)


def _bar(total):
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="project", unit="block")


def cluster_output(name):
    """--out of the cluster path as a Path: a .zarr folder, or a .npy / .csv file, that can be written."""
    if Path(name).suffix.lower() == ".zarr":
        return output_folder(name)
    return output_file(name, DASK_OUTPUTS)


def on_cluster(args):
    """True when --workers, --cuda-workers or --scheduler asks for the Dask path."""
    return any(option is not None for option in (args.workers, args.cuda_workers, args.scheduler))


def check_suffixes(args):
    """InputError for a point file or --out that the cluster path cannot read or write, a .zarr without
    --workers / --cuda-workers / --scheduler, or more than one of them."""
    distributed_run = on_cluster(args)
    if sum(option is not None for option in (args.workers, args.cuda_workers, args.scheduler)) > 1:
        raise InputError("give --workers N (a local cluster), --cuda-workers N (one worker per GPU) or --scheduler "
                         "ADDRESS (a running one), not both")
    for option, name in (("points", args.points), ("--out", args.out)):
        if Path(name).suffix.lower() == ".zarr" and not distributed_run:
            raise InputError(f"{option} {name}: Zarr needs --workers N or --scheduler ADDRESS (quadproj.dask)")
    if distributed_run and Path(args.points).suffix.lower() not in DASK_INPUTS:
        raise InputError(f"points must end in {', '.join(DASK_INPUTS)}; got '{Path(args.points).name}'")
