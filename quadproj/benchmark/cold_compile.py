"""The cost of a GPU's or CPU's first use: the first projection in a fresh process with an empty kernel cache
(Warp's codegen, the C++ or CUDA compile and the module load included).

    python -m quadproj.benchmark.cold_compile DEVICE   # prints the seconds of that first projection

``cold_compile_seconds`` starts that process for each device, with WARP_CACHE_PATH pointing to an empty folder.
"""
import sys
import time

MODULE = "quadproj.benchmark.cold_compile"


def first_projection_seconds(device):
    """Seconds of one small projection on ``device`` (the first in this process: the compile is in it)."""
    from ..engine.forward import forward_project
    from ..geometry.mirror import Mirror

    start = time.perf_counter()
    forward_project([[3.0, 0.5, 0.2]], (0.0, 0.5, 4.0), Mirror.sphere(1.0), device=device)
    return time.perf_counter() - start


def cold_compile_seconds(devices, log=print):
    """{device: seconds of the first projection in a fresh process with an empty kernel cache} (compile
    included); a device whose compile fails gets None."""
    import os
    import subprocess
    import tempfile

    seconds = {}
    for device in devices:
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, WARP_CACHE_PATH=cache)
            done = subprocess.run([sys.executable, "-m", MODULE, device], env=env, capture_output=True, text=True)
        try:
            seconds[device] = float(done.stdout.strip().splitlines()[-1])
            log(f"kernel compile on {device} (fresh process, empty cache): {seconds[device]:.1f} s")
        except (IndexError, ValueError):
            seconds[device] = None
            log(f"kernel compile on {device} failed: {(done.stderr.strip().splitlines() or ['?'])[-1]}")
    return seconds


if __name__ == "__main__":
    print(first_projection_seconds(sys.argv[1]))
