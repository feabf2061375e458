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


def first_and_warm(wp, first_call, warm_call):
    """(seconds of ``first_call`` synchronised: the first launch, with any load or compile; median warm seconds
    of ``warm_call`` by timed_device)."""
    t0 = time.perf_counter()
    first_call()
    wp.synchronize()
    return time.perf_counter() - t0, timed_device(wp, warm_call)


def gpu_bench_parser(doc):
    """The argparse parser shared by the GPU scripts: --device (default cuda; 'cpu' for a dry run) and --out."""
    import argparse

    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cuda", help="'cuda' (default) or 'cpu' for a dry run")
    parser.add_argument("--out", default=".", help="folder for the JSON records")
    return parser


def start_device(device):
    """(warp module, resolved device name), after printing the device, the Warp version and the date."""
    import quadproj

    wp = quadproj.core.device.warp()
    device = quadproj.core.device.resolve_device(device)
    print(f"device: {wp.get_device(device).name}; warp {wp.__version__}; {time.strftime('%Y-%m-%d')}", flush=True)
    return wp, device
