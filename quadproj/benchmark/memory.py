"""Host memory of the benchmark: the extra resident memory of each timed call (PeakMemory) and the process's
peak (process_peak_rss_mib)."""
import time


class PeakMemory:
    """Extra resident memory (MiB) of the calls it times: Linux's peak RSS (VmHWM) reset through
    /proc/self/clear_refs before each call, minus the RSS just before it. Counts numpy, Warp and LAPACK
    allocations alike (host memory only). Before each call glibc's malloc_trim hands freed memory back to the
    system, so that memory freed by an earlier call and reused does not hide. ``available`` is False where the
    kernel does not allow the reset."""

    def __init__(self):
        self.available = self._reset()
        self._trim = _malloc_trim()

    @staticmethod
    def _reset():
        try:
            with open("/proc/self/clear_refs", "w") as handle:
                handle.write("5")
            return True
        except OSError:
            return False

    @staticmethod
    def _status_kib(key):
        with open("/proc/self/status") as handle:
            for line in handle:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
        raise OSError(f"{key} not in /proc/self/status")

    def timed_call(self, run):
        """(seconds, extra MiB or None, return value) of ``run()``."""
        before = None
        if self.available:
            self._trim()
            self._reset()
            before = self._status_kib("VmRSS")
        start = time.perf_counter()
        value = run()
        seconds = time.perf_counter() - start
        extra = (self._status_kib("VmHWM") - before) / 1024 if self.available else None
        return seconds, extra, value


def _malloc_trim():
    """glibc's malloc_trim(0) as a no-argument function (a no-op elsewhere)."""
    try:
        import ctypes

        trim = ctypes.CDLL("libc.so.6").malloc_trim
    except (OSError, AttributeError):
        return lambda: None
    return lambda: trim(0)


def process_peak_rss_mib():
    """Peak RSS of this process so far (resource.getrusage; MiB), or None where unavailable."""
    try:
        import resource
        import sys

        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return peak / (1024 * 1024) if sys.platform == "darwin" else peak / 1024
    except (ImportError, OSError):
        return None
