"""Shared timing helper of the benchmarks."""
import statistics
import time


def timed(fn, repeats):
    """Median wall seconds of ``repeats`` calls (after the caller's warm-up)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def timed_device(wp, fn, repeats=5):
    """Median wall seconds of ``repeats`` calls of ``fn`` with ``wp.synchronize()`` around each (GPU work
    finished inside the timing); one untimed call first."""
    fn()
    wp.synchronize()
    times = []
    for _ in range(repeats):
        wp.synchronize()
        t0 = time.perf_counter()
        fn()
        wp.synchronize()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)
