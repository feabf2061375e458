"""The benchmark suite behind ``quadproj bench`` and ``python -m bench``: every method on the same points.

For each configuration (a mirror seen from an off-axis or an axial camera) and each size N, ground-truth points
are traced backwards (quadproj.reference.groundtruth.trace_backward: every point has a known reflection), then each method
projects them: warm runs timed (median), the first call timed apart, the answers checked against the ground
truth. Slow methods (one point at a time) run on a subset; sizes above ``chunk`` points run chunk by chunk, so
memory stays bounded whatever N. Reports (JSON, Markdown, plots) are written by quadproj.benchmark.report.

Adding a method is one function: build a ``Method`` and ``register`` it (see the ``Method`` docstring and the
slot for future methods further down).
"""
import math
import statistics
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..core.device import resolve_device, warp
from ..reference.groundtruth import trace_backward
from ..geometry.mirror import Mirror

RECOVERED_TOLERANCE = 1e-9
"""A ground-truth mirror point counts as recovered when a method returns one within this (x mirror size)."""
FLOAT32_TOLERANCE = 1e-4
"""The same for float32 methods (they stop at float32 resolution: p99.9 1e-6 to 1e-5, max 2e-4 mirror sizes)."""
IMAGE_SIZE_PX = 2000
"""Width in pixels of the ideal image used for pixel errors (see ``BenchPinhole``)."""

# name: (constructor call, off-axis COP) -- the mirrors of bench/bench_forward.py; mirror frame, mirror sizes
MIRRORS = {
    "hyperboloid": ("Mirror.hyperboloid(1.0, 0.8, sheet='lower', z_rim=-3.0)", (0.2, 0.3, 2.0)),  # degree 8
    "sphere": ("Mirror.sphere(1.0)", (0.3, 0.2, 3.0)),                                            # degree 4
    "paraboloid": ("Mirror.paraboloid(0.5, z_max=2.0)", (0.3, 0.1, 4.0)),                         # degree 7, concave
    "ellipsoid": ("Mirror.ellipsoid(1.0, 0.6)", (0.4, -0.3, 2.5)),
}
CAMERAS = ("off-axis", "axial")
"""off-axis: the COP of ``MIRRORS``; axial: the same height on the mirror axis, COP = (0, 0, z)."""


def make_mirror(name):
    """The Mirror of ``MIRRORS[name]``."""
    return eval(MIRRORS[name][0], {"Mirror": Mirror})


@dataclass
class Configuration:
    """One mirror and camera centre (mirror frame)."""

    mirror_name: str
    camera: str
    mirror: Mirror
    cop: np.ndarray
    pinhole: "BenchPinhole" = None  # set by run_suite from a sample of ground-truth points

    @property
    def name(self):
        return f"{self.mirror_name}, {self.camera}"

    @classmethod
    def build(cls, mirror_name, camera):
        if mirror_name not in MIRRORS:
            raise ValueError(f"unknown mirror {mirror_name!r}; expected one of {', '.join(MIRRORS)}")
        if camera not in CAMERAS:
            raise ValueError(f"unknown camera {camera!r}; expected one of {', '.join(CAMERAS)}")
        cop = np.array(MIRRORS[mirror_name][1], dtype=float)
        if camera == "axial":
            cop[:2] = 0.0
        return cls(mirror_name, camera, make_mirror(mirror_name), cop)


# ground truth --------------------------------------------------------------------------------------------------
class GroundTruth:
    """``count`` ground-truth pairs (points P, mirror points M) of a configuration, in chunks of at most
    ``chunk_size``. Chunk i comes from trace_backward with seed [*seed, i] (seed: a tuple of ints), so the same
    arguments give the same points; a single chunk is kept in memory, larger sets are traced again on every pass
    (bounded memory)."""

    def __init__(self, config, count, chunk_size, seed=(0,)):
        self.config, self.count, self.chunk_size, self.seed = config, int(count), int(chunk_size), tuple(seed)
        self._cached = None

    @property
    def chunk_count(self):
        return math.ceil(self.count / self.chunk_size)

    def chunks(self):
        """Yields (points (n, 3), mirror_points (n, 3)) chunk by chunk, n <= chunk_size, count points in all."""
        if self.chunk_count == 1:
            if self._cached is None:
                self._cached = self._trace(self.count, 0)
            yield self._cached
            return
        for index in range(self.chunk_count):
            start = index * self.chunk_size
            yield self._trace(min(self.chunk_size, self.count - start), index)

    def _trace(self, count, index):
        """Exactly ``count`` pairs of chunk ``index``: rays are traced with some to spare (blocked ones are dropped)."""
        mirror, cop = self.config.mirror, self.config.cop
        spare = 3
        for _ in range(6):
            points, mirror_points = trace_backward(mirror, cop, spare * count + 100, seed=[*self.seed, index])
            if len(points) >= count:
                return points[:count], mirror_points[:count]
            spare *= 2
        raise ValueError(f"{self.config.name}: only {len(points)} of {count} ground-truth points could be traced")


# accuracy ------------------------------------------------------------------------------------------------------
class BenchPinhole:
    """An ideal pinhole at the configuration's COP that turns mirror points into pixels, for pixel errors.

    The benchmark mirrors have their own camera centres (not the demo camera's), so each configuration gets an
    undistorted pinhole at its COP, looking along the mean direction to the ground-truth mirror points, with the
    focal length (pixels) that puts the widest ground-truth ray at the edge of an image IMAGE_SIZE_PX wide
    (field of view capped at 160 degrees). A mirror point's pixel is where the ray COP -> M meets that image.
    """

    def __init__(self, cop, sample_mirror_points):
        self.cop = np.asarray(cop, float)
        directions = _unit(np.asarray(sample_mirror_points, float) - self.cop)
        self.axis = _unit(directions.mean(axis=0))
        helper = np.eye(3)[np.argmin(np.abs(self.axis))]
        self.right = _unit(np.cross(self.axis, helper))
        self.down = np.cross(self.axis, self.right)
        half_angle = np.arccos(np.clip(directions @ self.axis, -1.0, 1.0)).max()
        half_angle = min(max(half_angle, 1e-3), np.radians(80.0))
        self.focal_px = 0.5 * IMAGE_SIZE_PX / np.tan(half_angle)

    def pixels(self, mirror_points):
        """(n, 3) mirror points -> (n, 2) pixels relative to the image centre; NaN where not in front."""
        d = np.asarray(mirror_points, float) - self.cop
        depth = d @ self.axis
        with np.errstate(invalid="ignore", divide="ignore"):
            xy = np.stack([d @ self.right, d @ self.down], axis=1) * (self.focal_px / depth)[:, None]
        xy[~(depth > 0)] = np.nan
        return xy

    def pixel_errors(self, mirror_points, true_mirror_points):
        """(n,) pixel distance between the images of two sets of mirror points; inf where either has none."""
        err = np.linalg.norm(self.pixels(mirror_points) - self.pixels(true_mirror_points), axis=1)
        return np.where(np.isfinite(err), err, np.inf)


def _unit(x):
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


class ErrorPercentile:
    """Percentiles of a stream of errors (inf = no answer) in bounded memory: exact while at most
    ``exact_limit`` values came in, then from a log histogram (BINS_PER_DECADE bins per decade from 1e-20; the
    upper edge of the bin holding the percentile, so at most 10**(1/50) - 1 = 4.7% above the exact value)."""

    BINS_PER_DECADE, LOWEST, HIGHEST = 50, 1e-20, 1e20

    def __init__(self, exact_limit=2_000_000):
        self.exact_limit = exact_limit
        self.values = []
        self.count = 0
        self.histogram = None

    def add(self, errors):
        errors = np.asarray(errors, float).ravel()
        self.count += len(errors)
        if self.histogram is None:
            self.values.append(errors)
            if self.count <= self.exact_limit:
                return
            errors, self.values = np.concatenate(self.values), []
            decades = int(round(math.log10(self.HIGHEST / self.LOWEST)))
            self.histogram = np.zeros(decades * self.BINS_PER_DECADE + 2, dtype=np.int64)  # + below, above/inf
        with np.errstate(divide="ignore"):
            position = np.floor((np.log10(np.maximum(errors, 0.0)) - math.log10(self.LOWEST)) * self.BINS_PER_DECADE)
        index = np.clip(np.nan_to_num(position, nan=np.inf, posinf=np.inf, neginf=-1), -1, len(self.histogram) - 2)
        np.add.at(self.histogram, index.astype(np.int64) + 1, 1)

    @property
    def exact(self):
        return self.histogram is None

    def percentile(self, q):
        """The q-th percentile (0..100): numpy's 'higher' method, or the histogram's bin edge; None if empty."""
        if self.count == 0:
            return None
        if self.exact:
            return float(np.percentile(np.concatenate(self.values), q, method="higher"))
        rank = math.ceil(q / 100 * self.count)
        index = int(np.searchsorted(np.cumsum(self.histogram), max(rank, 1)))
        if index >= len(self.histogram) - 1:
            return math.inf
        return self.LOWEST * 10 ** (index / self.BINS_PER_DECADE)  # upper edge of bin index - 1


@dataclass
class Accuracy:
    """Accuracy of one method on all its points: recovered fraction and p99.9 errors (mirror sizes, pixels)."""

    count: int = 0
    recovered: int = 0
    tolerance: float = RECOVERED_TOLERANCE
    mirror_errors: ErrorPercentile = field(default_factory=ErrorPercentile)
    pixel_errors: ErrorPercentile = field(default_factory=ErrorPercentile)

    def add(self, solutions, true_mirror_points, mirror, pinhole):
        """solutions: (n, K, 3) mirror points a method returned for n points (NaN rows: none); the one nearest
        the ground truth is compared (a concave mirror shows some points several times: any image counts)."""
        distance = np.linalg.norm(solutions - true_mirror_points[:, None], axis=2) / mirror.size
        distance = np.where(np.isfinite(distance), distance, np.inf)
        nearest = np.argmin(distance, axis=1)
        rows = np.arange(len(distance))
        error = distance[rows, nearest]
        self.count += len(error)
        self.recovered += int(np.sum(error <= self.tolerance))
        self.mirror_errors.add(error)
        self.pixel_errors.add(pinhole.pixel_errors(solutions[rows, nearest], true_mirror_points))

    def summary(self):
        return dict(recovered=self.recovered / self.count if self.count else None,
                    p999_mirror_error=self.mirror_errors.percentile(99.9),
                    p999_pixel_error=self.pixel_errors.percentile(99.9),
                    percentiles_exact=self.mirror_errors.exact)


# memory --------------------------------------------------------------------------------------------------------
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


# methods -------------------------------------------------------------------------------------------------------
@dataclass
class Method:
    """One way of projecting, as the suite runs it.

    prepare(points (n, 3), cop (3,), mirror, device) -> run: untimed set-up (e.g. copying the points to the
        GPU); ``run()`` is what is timed, and returns (n, 3) mirror points (NaN: no answer) or None.
    solutions(points, cop, mirror, device) -> (n, K, 3): every reflection the method finds, for the accuracy
        columns (untimed). None: the (n, 3) answer of the first timed run is used.
    target: "cpu" or "cuda" for Warp methods (what --device selects); "host" for numpy and the peers.
    subset_only: a slow method (one point at a time): it runs once per configuration, on the first --peer-points
        points (or the largest N, if smaller), next to numpy on those same points, instead of on every N.
    accuracy_key: methods with the same key give the same answers, so their accuracy is computed once.
    recovered_tolerance: "recovered" within this many mirror sizes (float32 methods: FLOAT32_TOLERANCE).
    unavailable() -> None, or why the method cannot run here (a missing package or device).
    """

    name: str
    label: str
    prepare: Callable
    solutions: Callable = None
    target: str = "host"
    subset_only: bool = False
    accuracy_key: str = None
    unavailable: Callable = lambda: None
    recovered_tolerance: float = RECOVERED_TOLERANCE


METHODS = {}
"""name -> Method, in table order."""


def register(method):
    """Add a Method to the suite (its name is what --methods takes)."""
    if method.name in METHODS:
        raise ValueError(f"a benchmark method named {method.name!r} is already registered")
    METHODS[method.name] = method
    return method


def _warp_cpu(threads, solver, fast_path=False, precision="float64"):
    """Warp on the CPU: the full solve (fast_path=False), the certified fast path (None) or float32."""
    options = dict(solver=solver, fast_path=fast_path, precision=precision)

    def prepare(points, cop, mirror, device):
        from ..engine.forward import forward_project

        return lambda: forward_project(points, cop, mirror, device="cpu", threads=threads, **options).mirror_points

    def solutions(points, cop, mirror, device):
        from ..engine.forward import forward_project

        if precision == "float32":
            return _float32_solutions(points, cop, mirror, "cpu")
        return forward_project(points, cop, mirror, device="cpu", solver=solver, all_solutions=True,
                               fast_path=fast_path).mirror_points

    return prepare, solutions


def _float32_solutions(points, cop, mirror, device):
    """float32 gives one answer per point; where it runs the float64 solve instead (no convex solid seen from
    outside: concave views, where points show several times) every float64 reflection is scored, as for the
    float64 methods."""
    from ..engine.forward import forward_project

    if mirror.convex_solid_side() is None or not mirror.sees_only_the_outside(cop):
        return forward_project(points, cop, mirror, device=device, all_solutions=True).mirror_points
    return forward_project(points, cop, mirror, device=device, precision="float32").mirror_points[:, None]


def _warp_cuda_kernel(fast_path):
    def prepare(points, cop, mirror, device):
        """Points copied to the device first; the timed run is the launch and its completion (no host copies)."""
        from ..engine.forward import forward_project_warp

        wp = warp()
        on_device = wp.array(points, dtype=wp.vec3d, device=device)
        wp.synchronize_device(device)

        def run():
            forward_project_warp(on_device, cop, mirror, fast_path=fast_path)
            wp.synchronize_device(device)

        return run

    return prepare


def _warp_cuda_end_to_end(precision):
    def prepare(points, cop, mirror, device):
        from ..engine.forward import forward_project

        return lambda: forward_project(points, cop, mirror, device=device, precision=precision).mirror_points

    return prepare


def _warp_cuda_solutions(fast_path):
    def solutions(points, cop, mirror, device):
        from ..engine.forward import forward_project

        return forward_project(points, cop, mirror, device=device, all_solutions=True,
                               fast_path=fast_path).mirror_points

    return solutions


def _numpy_baseline(points, cop, mirror, device):
    from ..reference.baseline import forward_project_numpy

    return lambda: forward_project_numpy(points, cop, mirror).mirror_points


def _numpy_solutions(points, cop, mirror, device):
    from ..reference.baseline import forward_project_numpy

    return forward_project_numpy(points, cop, mirror, all_solutions=True).mirror_points


def _toolbox(points, cop, mirror, device):
    from ..reference.peers import toolbox_project

    return lambda: toolbox_project(points, cop, mirror)


def _iterative(points, cop, mirror, device):
    from ..reference.peers import iterative_project

    return lambda: iterative_project(points, cop, mirror)


def _needs_scipy():
    try:
        import scipy  # noqa: F401
    except ImportError:
        return "needs scipy (pip install 'quadproj[bench]')"
    return None


PEER_POINTS = 2000
"""Default subset size of the one-point-at-a-time methods (about 1000x slower than quadproj)."""

register(Method("warp-cpu-1", "quadproj, CPU, 1 thread, full solve", *_warp_cpu(1, "aberth"), target="cpu",
                accuracy_key="warp-cpu-aberth"))
register(Method("warp-cpu", "quadproj, CPU, all cores, full solve", *_warp_cpu(None, "aberth"), target="cpu",
                accuracy_key="warp-cpu-aberth"))
register(Method("warp-cpu-qr", "quadproj, CPU, all cores, full solve, QR", *_warp_cpu(None, "qr"), target="cpu",
                accuracy_key="warp-cpu-qr"))
register(Method("warp-cpu-fast-1", "quadproj, CPU, 1 thread, fast path", *_warp_cpu(1, "aberth", None),
                target="cpu", accuracy_key="warp-cpu-fast"))
register(Method("warp-cpu-fast", "quadproj, CPU, all cores, fast path (default)", *_warp_cpu(None, "aberth", None),
                target="cpu", accuracy_key="warp-cpu-fast"))
register(Method("warp-cpu-f32", "quadproj, CPU, all cores, float32 (recovered: within 1e-4)",
                *_warp_cpu(None, "aberth", None, "float32"), target="cpu", recovered_tolerance=FLOAT32_TOLERANCE))
register(Method("warp-cuda-kernel", "quadproj, CUDA float64, full solve, kernel only", _warp_cuda_kernel(False),
                _warp_cuda_solutions(False), target="cuda", accuracy_key="warp-cuda-aberth"))
register(Method("warp-cuda-fast-kernel", "quadproj, CUDA float64, fast path, kernel only", _warp_cuda_kernel(None),
                _warp_cuda_solutions(None), target="cuda", accuracy_key="warp-cuda-fast"))
register(Method("warp-cuda", "quadproj, CUDA float64, fast path, end to end", _warp_cuda_end_to_end("float64"),
                _warp_cuda_solutions(None), target="cuda", accuracy_key="warp-cuda-fast"))
register(Method("warp-cuda-f32", "quadproj, CUDA float32, end to end (recovered: within 1e-4)",
                _warp_cuda_end_to_end("float32"), _float32_solutions, target="cuda",
                recovered_tolerance=FLOAT32_TOLERANCE))
register(Method("numpy", "numpy baseline", _numpy_baseline, _numpy_solutions, accuracy_key="numpy"))
register(Method("toolbox", "toolbox one-at-a-time", _toolbox, subset_only=True))
register(Method("iterative", "iterative least squares", _iterative, subset_only=True, unavailable=_needs_scipy))


# options -------------------------------------------------------------------------------------------------------
DEFAULT_SIZES = (1_000, 10_000, 100_000)
QUICK = dict(sizes=(1000,), repeats=1, peer_points=60, cold_compile=False)
MAX_SIZE = 10 ** 10


def parse_count(text, option, low=1, high=MAX_SIZE):
    """A whole number written as '1000', '1e5' or '1_000' in [low, high]; ValueError naming ``option``."""
    try:
        value = float(str(text).replace("_", ""))
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value == int(value) and low <= value <= high):
        raise ValueError(f"{option} takes whole numbers from {low:g} to {high:g} (like 1000 or 1e5); got {text!r}")
    return int(value)


@dataclass
class Options:
    """What one suite run does (the CLI options, checked)."""

    sizes: tuple = DEFAULT_SIZES
    mirrors: tuple = ("hyperboloid", "sphere", "paraboloid")
    cameras: tuple = CAMERAS
    methods: tuple = None  # None: every registered method
    device: str = "auto"
    repeats: int = 3
    chunk: int = 1_000_000
    peer_points: int = PEER_POINTS
    numpy_max: int = 1_000_000
    max_seconds: float = 10.0
    seed: int = 0
    cold_compile: bool = True

    def __post_init__(self):
        if isinstance(self.sizes, (str, int, float)):
            self.sizes = (self.sizes,)
        self.sizes = tuple(sorted({parse_count(s, "--sizes") for s in self.sizes}))
        if self.methods is None:
            self.methods = tuple(METHODS)
        self.mirrors, self.cameras, self.methods = (tuple(dict.fromkeys([names] if isinstance(names, str) else names))
                                                    for names in (self.mirrors, self.cameras, self.methods))
        if not self.sizes:
            raise ValueError("--sizes needs at least one size")
        for name, known, option in ((self.mirrors, MIRRORS, "--mirrors"), (self.cameras, CAMERAS, "--cameras"),
                                    (self.methods, METHODS, "--methods")):
            unknown = [n for n in name if n not in known]
            if unknown or not name:
                raise ValueError(f"{option}: unknown {unknown[0]!r}; expected some of {', '.join(known)}"
                                 if unknown else f"{option} needs at least one name")
        if not isinstance(self.device, str) or not (self.device in ("auto", "cpu", "cuda")
                                                    or self.device.startswith("cuda:")):
            raise ValueError(f"--device must be 'auto', 'cpu', 'cuda' or 'cuda:N'; got {self.device!r}")
        self.repeats = parse_count(self.repeats, "--repeats", high=1000)
        self.chunk = parse_count(self.chunk, "--chunk", low=1000)
        self.peer_points = parse_count(self.peer_points, "--peer-points", low=10)
        self.numpy_max = parse_count(self.numpy_max, "--numpy-max")
        self.seed = parse_count(self.seed, "--seed", low=0)
        try:
            self.max_seconds = float(self.max_seconds)
        except (TypeError, ValueError):
            self.max_seconds = math.nan
        if not self.max_seconds > 0:
            raise ValueError(f"--max-seconds must be a positive number of seconds; got {self.max_seconds!r}")


def add_arguments(parser):
    """The suite's options on an argparse parser (shared by ``quadproj bench`` and ``python -m bench``)."""
    parser.add_argument("--sizes", nargs="+", metavar="N", help=f"numbers of points N (default {' '.join(map(str, DEFAULT_SIZES))}; "
                                                   "1e6 and more run in chunks of --chunk points)")
    parser.add_argument("--mirrors", nargs="+", metavar="MIRROR", help=f"of {', '.join(MIRRORS)} (default hyperboloid sphere paraboloid)")
    parser.add_argument("--cameras", nargs="+", metavar="CAMERA", help="off-axis and/or axial (COP on the mirror axis); default both")
    parser.add_argument("--methods", nargs="+", metavar="METHOD", help=f"of {', '.join(METHODS)} (default all)")
    parser.add_argument("--device", default="auto",
                        help="Warp methods to run: 'auto' (CPU, and CUDA when present), 'cpu', 'cuda' or 'cuda:N'")
    parser.add_argument("--repeats", help="warm runs per measurement, median reported (default 3)")
    parser.add_argument("--max-seconds", help="no further warm runs once a measurement has taken this long (default 10)")
    parser.add_argument("--chunk", help="points per batch; bounds memory for large N (default 1e6)")
    parser.add_argument("--peer-points", help=f"points for the one-at-a-time methods (default {PEER_POINTS})")
    parser.add_argument("--numpy-max", help="largest N run through the numpy baseline (default 1e6)")
    parser.add_argument("--seed", help="seed of the ground-truth points (default 0)")
    parser.add_argument("--no-cold-compile", action="store_true",
                        help="skip timing a kernel compile in a fresh process with an empty cache")
    parser.add_argument("--quick", action="store_true", help="a seconds-long smoke run (N = 1000, 1 run, 60 peer points)")
    parser.add_argument("--out", default="bench-results",
                        help="folder for bench.json, bench.md and plots (default ./bench-results)")
    return parser


def options_from_args(args):
    """Options from parsed arguments: --quick sets small defaults; options given explicitly still win."""
    given = {name: getattr(args, name) for name in ("sizes", "mirrors", "cameras", "methods", "repeats", "chunk",
                                                    "peer_points", "numpy_max", "max_seconds", "seed")}
    values = dict(QUICK) if args.quick else {}
    values.update({name: value for name, value in given.items() if value is not None})
    if args.no_cold_compile:
        values["cold_compile"] = False
    return Options(device=args.device, **values)


# running -------------------------------------------------------------------------------------------------------
def selected_methods(options, log=print):
    """[(Method, device)] to run, and [{method, reason}] of those skipped (no CUDA device, missing package)."""
    wp = warp()
    cuda = [str(d) for d in wp.get_cuda_devices()]
    if options.device.startswith("cuda"):
        cuda_device = resolve_device(options.device)  # ValueError when absent
    else:
        cuda_device = cuda[0] if cuda else None
    chosen, skipped = [], []
    for name in options.methods:
        method = METHODS[name]
        reason = method.unavailable()
        if method.target == "cpu" and options.device.startswith("cuda"):
            reason = reason or f"--device {options.device}"
        if method.target == "cuda" and options.device == "cpu":
            reason = reason or "--device cpu"
        if method.target == "cuda" and cuda_device is None:
            reason = reason or "no CUDA device"
        if reason:
            skipped.append(dict(method=name, reason=reason))
            log(f"skipping {name}: {reason}")
            continue
        chosen.append((method, cuda_device if method.target == "cuda" else "cpu"))
    return chosen, skipped


def measure(method, device, truth, options, memory, accuracy_cache):
    """Times ``method`` on every point of ``truth``: one warm-up call (timed apart), then up to options.repeats
    passes over all chunks (the median pass reported), the first pass also scoring the answers unless
    ``accuracy_cache`` (a dict) already holds the summary for the method's accuracy_key and N. Returns a record
    dict, or one with an ``error`` where the method failed."""
    config = truth.config
    cop, mirror = config.cop, config.mirror
    warm_points = next(truth.chunks())[0][:100]
    start = time.perf_counter()
    try:
        method.prepare(warm_points, cop, mirror, device)()
    except Exception as exc:  # a method that cannot run here (e.g. no CPU compiler) is reported, not fatal
        return dict(error=f"{type(exc).__name__}: {exc}".splitlines()[0])
    first_call_s = time.perf_counter() - start
    key = (method.accuracy_key or method.name, truth.count)
    fresh_accuracy = key not in accuracy_cache
    accuracy = Accuracy(tolerance=method.recovered_tolerance)
    passes, peak_extra = [], None
    for repeat in range(options.repeats):
        seconds = 0.0
        for points, true_m in truth.chunks():
            run = method.prepare(points, cop, mirror, device)
            chunk_s, extra, answer = memory.timed_call(run)
            seconds += chunk_s
            if extra is not None:
                peak_extra = max(peak_extra or 0.0, extra)
            if repeat == 0 and fresh_accuracy:
                if method.solutions is not None:
                    answer = method.solutions(points, cop, mirror, device)
                answer = answer if answer.ndim == 3 else answer[:, None]
                accuracy.add(answer, true_m, mirror, config.pinhole)
        passes.append(seconds)
        if sum(passes) >= options.max_seconds:
            break
    if fresh_accuracy:
        accuracy_cache[key] = accuracy.summary()
    median = statistics.median(passes)
    return dict(points_per_s=truth.count / median, median_s=median, runs_s=passes, first_call_s=first_call_s,
                peak_extra_rss_mib=peak_extra, chunks=truth.chunk_count, **accuracy_cache[key])


def run_suite(options, log=print):
    """Runs every selected method on every configuration and size; returns the report dict (see
    quadproj.benchmark.report.write_reports for what is in it)."""
    from .report import load_average, machine_info

    started = time.time()
    machine = machine_info()
    chosen, skipped = selected_methods(options, log)
    memory = PeakMemory()
    warp_devices = sorted({device for method, device in chosen if method.target != "host"})
    cold = cold_compile_seconds(warp_devices, log) if options.cold_compile else {}
    configurations, records, first_calls = [], [], {}
    for mirror_name in options.mirrors:
        for camera in options.cameras:
            config = Configuration.build(mirror_name, camera)
            sample = GroundTruth(config, 20_000, 20_000, seed=(options.seed, 10_000))
            config.pinhole = BenchPinhole(config.cop, next(sample.chunks())[1])
            configurations.append(dict(name=config.name, mirror=mirror_name, camera=camera,
                                       mirror_expression=MIRRORS[mirror_name][0], cop=config.cop.tolist(),
                                       mirror_size=config.mirror.size, pinhole_focal_px=config.pinhole.focal_px))
            records += _run_configuration(config, chosen, options, memory, first_calls, log)
    return dict(suite="quadproj.benchmark.suite", format_version=1, started_utc=_utc(started), finished_utc=_utc(time.time()),
                seconds=time.time() - started, options=_options_dict(options), machine=machine,
                machine_after=dict(load_average=load_average()), process_peak_rss_mib=process_peak_rss_mib(),
                memory_measure="peak RSS (VmHWM, reset per call, after malloc_trim) minus RSS before the call"
                if memory.available
                else "not measured (no /proc/self/clear_refs)",
                cold_compile_s=cold, first_call_s=first_calls, configurations=configurations, records=records,
                skipped=skipped)


def _run_configuration(config, chosen, options, memory, first_calls, log):
    """Records of every (size, method) of one configuration. The subset_only methods run once, on
    min(peer_points, largest N) points, together with numpy on those same points (the reference of their ratio)."""
    subset = min(options.peer_points, max(options.sizes))
    records, accuracy_cache = [], {}
    sizes = list(options.sizes)  # then the subset, unless it is one of the sizes
    if any(method.subset_only for method, _ in chosen) and subset not in sizes:
        sizes.append(subset)
    for n in sizes:
        seed = (options.seed, list(MIRRORS).index(config.mirror_name), CAMERAS.index(config.camera))
        truth = GroundTruth(config, n, options.chunk, seed=seed)
        numpy_speed = None
        for method, device in chosen:
            runs_here = (n == subset) if method.subset_only else (
                n in options.sizes or (method.name == "numpy" and n == subset))
            if not runs_here or (method.name == "numpy" and n > options.numpy_max):
                continue
            result = measure(method, device, truth, options, memory, accuracy_cache)
            record = dict(configuration=config.name, mirror=config.mirror_name, camera=config.camera, n=n,
                          subset=method.subset_only or n not in options.sizes, method=method.name, label=method.label,
                          device=device, **result)
            if "error" not in result:
                first_calls.setdefault(method.name, result["first_call_s"])
                if method.name == "numpy":
                    numpy_speed = result["points_per_s"]
            records.append(record)
        for record in records:
            if record["n"] == n and "error" not in record:
                record["numpy_points_per_s"] = numpy_speed
                record["ratio_to_numpy"] = record["points_per_s"] / numpy_speed if numpy_speed else None
        for record in (r for r in records if r["n"] == n):
            log(_progress_line(record))
    return records


def _progress_line(record):
    if "error" in record:
        return f"{record['configuration']:24s} {record['n']:>10,} {record['method']:18s} failed: {record['error']}"
    ratio = record["ratio_to_numpy"]
    return (f"{record['configuration']:24s} {record['n']:>10,} {record['method']:18s} "
            f"{record['points_per_s']:10.3g} pts/s {'' if ratio is None else f'{ratio:7.2f}x'} "
            f"recovered {record['recovered']:.5f} p99.9 {record['p999_mirror_error']:.1e} size "
            f"{record['p999_pixel_error']:.1e} px")


COMPILE_SNIPPET = """
import sys, time, quadproj
device = sys.argv[1]
start = time.perf_counter()
quadproj.forward_project([[3.0, 0.5, 0.2]], (0.0, 0.5, 4.0), quadproj.Mirror.sphere(1.0), device=device)
print(time.perf_counter() - start)
"""


def cold_compile_seconds(devices, log=print):
    """{device: seconds of the first projection in a fresh process with an empty kernel cache} (compile
    included); a device whose compile fails gets None."""
    import os
    import subprocess
    import sys
    import tempfile

    seconds = {}
    for device in devices:
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, WARP_CACHE_PATH=cache)
            done = subprocess.run([sys.executable, "-c", COMPILE_SNIPPET, device], env=env, capture_output=True,
                                  text=True)
        try:
            seconds[device] = float(done.stdout.strip().splitlines()[-1])
            log(f"kernel compile on {device} (fresh process, empty cache): {seconds[device]:.1f} s")
        except (IndexError, ValueError):
            seconds[device] = None
            log(f"kernel compile on {device} failed: {(done.stderr.strip().splitlines() or ['?'])[-1]}")
    return seconds


def _options_dict(options):
    return {name: (list(value) if isinstance(value, tuple) else value) for name, value in vars(options).items()}


def _utc(seconds):
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(seconds))


def command_line(options, out, prog="quadproj bench"):
    """The command that repeats a run with these options: the options that differ from the defaults (for the
    reports)."""
    import shlex

    defaults = Options()
    words = prog.split()
    for name, value in vars(options).items():
        if name == "cold_compile":
            words += [] if value else ["--no-cold-compile"]
        elif value != getattr(defaults, name):
            values = value if isinstance(value, tuple) else (value,)
            words += ["--" + name.replace("_", "-"), *(f"{v:g}" if isinstance(v, float) else str(v) for v in values)]
    return shlex.join(words + ["--out", str(out)])


def run_from_args(args, prog="quadproj bench", log=print):
    """The command behind ``quadproj bench`` / ``python -m bench``: check the options, run the suite, write the
    reports; returns 0. Raises ValueError for bad options (the callers turn it into exit code 2)."""
    from .report import write_reports

    options = options_from_args(args)
    report = run_suite(options, log)
    report["command"] = command_line(options, args.out, prog)
    for path in write_reports(report, args.out):
        log(f"wrote {path}")
    return 0


def main(argv=None, prog="quadproj bench"):
    """Parse ``argv``, run, write; returns the exit code (2 with a one-line error for bad options)."""
    import argparse
    import sys

    parser = add_arguments(argparse.ArgumentParser(prog=prog, description=__doc__,
                                                   formatter_class=argparse.RawDescriptionHelpFormatter))
    args = parser.parse_args(argv)
    try:
        return run_from_args(args, prog)
    except ValueError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2


__all__ = ["Method", "METHODS", "register", "Options", "run_suite", "measure", "GroundTruth", "Accuracy",
           "BenchPinhole", "ErrorPercentile", "PeakMemory", "MIRRORS", "CAMERAS", "add_arguments", "main",
           "run_from_args", "RECOVERED_TOLERANCE", "IMAGE_SIZE_PX"]
