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
