"""What the benchmark's numbers depend on: the machine (CPU model, cores, memory, GPUs), the library versions, the
git commit of the checkout, the date and the load average (written into bench.json and the heading of bench.md)."""
import os
import platform
import sys
import time
from pathlib import Path


def machine_info():
    """What the numbers depend on: CPU model, cores, memory, GPUs, library versions, date and load."""
    import numpy as np

    from ..core.version import __version__
    from ..core.device import cpu_threads, warp

    wp = warp()
    try:
        import scipy

        scipy_version = scipy.__version__
    except ImportError:
        scipy_version = None
    return dict(
        date_utc=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        cpu=_cpu_model(), cores=os.cpu_count(), threads=cpu_threads(), memory_gib=_memory_gib(),
        gpus=[wp.get_device(str(d)).name for d in wp.get_cuda_devices()],
        platform=platform.platform(), python=sys.version.split()[0], quadproj=__version__, git_commit=_git_commit(),
        warp=wp.__version__, numpy=np.__version__, scipy=scipy_version, load_average=load_average())


def _cpu_model():
    try:
        with open("/proc/cpuinfo") as handle:
            for line in handle:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _memory_gib():
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemTotal:"):
                    return round(int(line.split()[1]) / 2 ** 20, 1)
    except OSError:
        pass
    return None


def _git_commit():
    """The commit of the quadproj checkout this runs from (None for an installed copy)."""
    import subprocess

    try:
        done = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=Path(__file__).resolve().parent,
                              capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() or None if done.returncode == 0 else None


def load_average():
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None
