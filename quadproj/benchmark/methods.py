"""The benchmark's methods: each way of projecting as the suite runs it (a ``Method``), registered by name in
``METHODS`` (table order). Adding a method is one function and one ``register(Method(...))``.
"""
from dataclasses import dataclass
from typing import Callable

from ..core.device import warp
from .accuracy import FLOAT32_TOLERANCE, RECOVERED_TOLERANCE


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
