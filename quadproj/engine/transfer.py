"""Host <-> device transfers of numpy-in / numpy-out calls (host code only, no kernels).

A call is described once as a ``Job``: the per-row arrays it copies in (``inputs``), the per-row arrays it copies
out (``outputs``), device-only buffers (``scratch``), and three callbacks: ``fill`` (caller's rows -> the host
staging of the inputs), ``launch`` (the kernels on one chunk's device arrays) and ``finish`` (the host staging of
the outputs -> the caller's result arrays). ``run_job`` runs it:

- on the CPU as before: slices of the rows on host threads (engine.chunks.run_in_chunks), the kernel on arrays
  wrapping host memory;
- on a GPU through ``run_pipelined``: SLOTS slots, each with pinned host staging (numpy views of
  ``wp.empty(..., device="cpu", pinned=True)``), device buffers and its own ``wp.Stream``. Chunk i goes to slot
  i % SLOTS: wait for that slot's event, ``finish`` its previous chunk, ``fill`` chunk i, then enqueue H2D, the
  kernels and D2H on the slot's stream and record an event. So while the GPU copies and computes chunk i, the
  host drains chunk i - SLOTS + 1 and fills chunk i + 1.

The scheduling is the same on any device: ``run_pipelined(job, n, "cpu", chunk=7)`` runs it with ordinary host
arrays and no streams (tests/test_transfer.py compares it with the plain path bit for bit).
"""
import threading
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from ..core.device import cpu_threads, warp
from .chunks import run_in_chunks

PIPELINE_CHUNK = 1 << 20
"""Points per pipelined chunk on a GPU. At ~50-80 bytes a point one chunk moves 50-80 MB each way: about 1-1.5 ms
at 55 GB/s (pinned PCIe) and 1.3 ms of the fast-path kernel (7.8e8 points/s), so the ~20 us of launch, event and
Python per chunk stay below 2 %, and the first H2D / last D2H that cannot overlap cost ~1 ms of a 2e7-point call.
Smaller chunks pay more overhead; larger ones hold more pinned memory (SLOTS x chunk x bytes a point: ~250 MB at
80 B/pt, ~1.5 GB with camera Jacobians) for no gain."""
SLOTS = 3
"""Slots in flight: one filling / draining on the host while one copies in and one computes or copies out."""
PARALLEL_COPY_ROWS = 1 << 17
"""Host copies of at least twice this many rows are split over COPY_THREADS threads (np.copyto releases the GIL);
below, one thread (a thread hand-off costs ~20-50 us)."""
COPY_THREADS = 8
"""At most this many host threads copy one chunk (memory bandwidth saturates near there)."""
CACHED_STAGING = 4
"""Staging sets (one per device, layout and capacity) kept between calls; free_staging() drops them."""


@dataclass(frozen=True)
class Field:
    """One array of a job: ``name``, Warp ``dtype`` (vec3d, uint8, ...), ``tail`` the Warp shape after the row
    axis ((8,) for an (N, 8) array), ``per_row`` False for a fixed (1, *tail) placeholder (not sliced)."""

    name: str
    dtype: Any
    tail: tuple = ()
    per_row: bool = True

    def shape(self, rows):
        """The Warp shape of this field for ``rows`` rows."""
        return ((rows if self.per_row else 1),) + tuple(self.tail)


@dataclass
class Job:
    """A numpy-in / numpy-out device call. ``fill(views, start, stop)`` writes rows start:stop of the inputs into
    ``views`` (dict name -> numpy view of those rows of the host staging); ``launch(arrays, n, start)`` enqueues
    the kernels on ``arrays`` (dict name -> Warp array of the n rows from row ``start``: inputs, outputs,
    scratch) on the current stream;
    ``finish(views, start, stop)`` copies output rows start:stop from ``views`` into the results. fill and finish
    may run on several threads at once, on disjoint rows. ``layout`` names the job for the staging cache."""

    inputs: tuple
    outputs: tuple
    fill: Callable
    launch: Callable
    finish: Callable
    scratch: tuple = ()
    layout: str = ""

    def key(self):
        """What makes two jobs' staging interchangeable."""
        return (self.layout,) + tuple((f.name, f.dtype, f.tail, f.per_row)
                                      for f in self.inputs + self.outputs + self.scratch)


def run_job(job, count, device, threads=None):
    """Run ``job`` over rows [0, count) on ``device`` (resolved): pipelined on a GPU (run_pipelined), slices on CPU
    threads otherwise (``threads``: default all cores)."""
    if count == 0:
        return
    if device != "cpu":
        run_pipelined(job, count, device)
        return
    wp = warp()

    def run(start, stop, dev):
        n = stop - start
        arrays = {f.name: wp.empty(f.shape(n), dtype=f.dtype, device="cpu") for f in job.inputs + job.outputs}
        arrays.update({f.name: wp.empty(f.shape(n), dtype=f.dtype, device="cpu") for f in job.scratch})
        job.fill({f.name: arrays[f.name].numpy() for f in job.inputs}, start, stop)
        job.launch(arrays, n, start)
        job.finish({f.name: arrays[f.name].numpy() for f in job.outputs}, start, stop)

    run_in_chunks(run, count, "cpu", threads)


class _Slot:
    """Host staging, device buffers, stream and event of one chunk in flight; ``rows`` the (start, stop) whose
    outputs are still to be finished (None: free)."""

    def __init__(self, job, capacity, device):
        wp = warp()
        cuda = device != "cpu"

        def host(f):
            return wp.empty(f.shape(capacity), dtype=f.dtype, device="cpu", pinned=cuda)

        def on_device(f):
            return wp.empty(f.shape(capacity), dtype=f.dtype, device=device)

        self.host_in = {f.name: host(f) for f in job.inputs}
        self.host_out = {f.name: host(f) for f in job.outputs}
        self.views_in = {name: a.numpy() for name, a in self.host_in.items()}
        self.views_out = {name: a.numpy() for name, a in self.host_out.items()}
        self.device = {f.name: on_device(f) for f in job.inputs + job.outputs + job.scratch}
        self.per_row = {f.name: f.per_row for f in job.inputs + job.outputs + job.scratch}
        self.stream = wp.Stream(device) if cuda else None
        self.event = None
        self.rows = None

    def rows_of(self, arrays, n):
        """The first n rows of each per-row Warp array (placeholders whole)."""
        return {name: a[:n] if self.per_row[name] else a for name, a in arrays.items()}


@dataclass
class _Staging:
    slots: list = field(default_factory=list)


_CACHE = OrderedDict()
_CACHE_LOCK = threading.Lock()
_POOL = None


def free_staging():
    """Drop every cached staging set (pinned host and device buffers are freed when no call holds them)."""
    with _CACHE_LOCK:
        _CACHE.clear()


def cached_staging_bytes():
    """Bytes of pinned host staging held by the cache (for tests and benchmarks)."""
    with _CACHE_LOCK:
        return sum(a.capacity for sets in _CACHE.values() for staging in sets for slot in staging.slots
                   for a in list(slot.host_in.values()) + list(slot.host_out.values()))


def _take_staging(job, capacity, device, slots):
    """A staging set for this job: from the cache (removed there while in use: concurrent calls get their own)
    or new."""
    key = (str(device), capacity, slots) + job.key()
    with _CACHE_LOCK:
        sets = _CACHE.get(key)
        if sets:
            staging = sets.pop()
            if not sets:
                del _CACHE[key]
            return key, staging
    return key, _Staging([_Slot(job, capacity, device) for _ in range(slots)])


def _give_back(key, staging):
    """Return a staging set to the bounded cache (the least recently used sets go first)."""
    with _CACHE_LOCK:
        _CACHE.setdefault(key, []).append(staging)
        _CACHE.move_to_end(key)
        while sum(len(sets) for sets in _CACHE.values()) > CACHED_STAGING:
            oldest = next(iter(_CACHE))
            _CACHE[oldest].pop(0)
            if not _CACHE[oldest]:
                del _CACHE[oldest]


def staging_capacity(count, chunk):
    """Rows a staging set holds for ``count`` rows: ``chunk``, or for fewer rows the next power of two (so that
    calls of similar sizes share a cached set)."""
    if count >= chunk:
        return chunk
    return min(chunk, 1 << max(0, int(count - 1).bit_length()))


def run_pipelined(job, count, device, *, chunk=None, slots=SLOTS, progress=None):
    """Run ``job`` over rows [0, count) in chunks of ``chunk`` rows through ``slots`` slots (see the module
    docstring). On "cpu" the same order with plain host arrays and synchronous copies (for tests).
    ``chunk`` None: PIPELINE_CHUNK. ``progress(rows)``, if given, is called as each chunk is enqueued."""
    if count == 0:
        return
    wp = warp()
    chunk = PIPELINE_CHUNK if chunk is None else chunk
    capacity = staging_capacity(count, chunk)
    key, staging = _take_staging(job, capacity, device, slots)
    try:
        if device != "cpu":
            wp.synchronize_device(device)  # parameters and placeholders made on the default stream are ready
        for index, start in enumerate(range(0, count, capacity)):
            stop = min(start + capacity, count)
            slot = staging.slots[index % slots]
            _finish(job, slot)
            _in_parallel(job.fill, slot.views_in, start, stop)
            _enqueue(job, slot, start, stop - start)
            slot.rows = (start, stop)
            if progress is not None:
                progress(stop - start)
        for offset in range(1, slots + 1):  # the slots in the order their chunks were enqueued
            _finish(job, staging.slots[(index + offset) % slots])
    except BaseException:
        if device != "cpu":
            wp.synchronize_device(device)  # nothing in flight may write into staging handed out again
        raise
    _give_back(key, staging)


def _enqueue(job, slot, start, n):
    """H2D of n rows, the job's kernels and D2H, on the slot's stream; then an event (GPU), or all at once (CPU)."""
    wp = warp()
    device_rows = slot.rows_of(slot.device, n)
    if slot.stream is None:
        _copy_and_launch(job, slot, device_rows, start, n)
        return
    with wp.ScopedStream(slot.stream, sync_enter=False):
        _copy_and_launch(job, slot, device_rows, start, n)
        slot.event = slot.stream.record_event()


def _copy_and_launch(job, slot, device_rows, start, n):
    wp = warp()
    for name, host in slot.host_in.items():
        wp.copy(device_rows[name], host, count=device_rows[name].size)
    job.launch(device_rows, n, start)
    for name, host in slot.host_out.items():
        wp.copy(host, device_rows[name], count=device_rows[name].size)


def _finish(job, slot):
    """Wait for the slot's chunk and copy its outputs into the results; the slot is free after."""
    if slot.rows is None:
        return
    if slot.event is not None:
        warp().synchronize_event(slot.event)
        slot.event = None
    start, stop = slot.rows
    slot.rows = None
    _in_parallel(job.finish, slot.views_out, start, stop)


def _in_parallel(step, views, start, stop):
    """step(views of rows a:b, a, b) over [start, stop) (staging row 0 = row ``start``): one call, or for large
    chunks disjoint parts on COPY_THREADS host threads."""
    n = stop - start
    parts = min(COPY_THREADS, cpu_threads(), n // PARALLEL_COPY_ROWS)
    if parts < 2:
        step({name: v[:n] for name, v in views.items()}, start, stop)
        return
    bounds = [start + int(b) for b in np.linspace(0, n, parts + 1)]

    def part(a, b):
        step({name: v[a - start:b - start] for name, v in views.items()}, a, b)

    list(_pool().map(part, bounds[:-1], bounds[1:]))


def _pool():
    global _POOL
    with _CACHE_LOCK:
        if _POOL is None:
            _POOL = ThreadPoolExecutor(max_workers=COPY_THREADS, thread_name_prefix="quadproj-copy")
        return _POOL


def copy_rows(sources):
    """A ``fill`` that copies rows start:stop of each numpy array in ``sources`` (dict name -> (N, ...)) into the
    staging view of the same name."""

    def fill(views, start, stop):
        for name, view in views.items():
            np.copyto(view, sources[name][start:stop].reshape(view.shape))

    return fill


def copy_into(targets):
    """A ``finish`` that copies each staging view into rows start:stop of ``targets`` (dict name -> result array;
    uint8 flags into bool arrays as nonzero). Views without a target are not copied."""

    def finish(views, start, stop):
        for name, target in targets.items():
            rows = target[start:stop]
            np.copyto(rows, views[name].reshape(rows.shape), casting="unsafe")

    return finish
