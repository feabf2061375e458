"""Warp start-up and device names. Warp is imported on first use, so ``import quadproj`` stays fast."""
import os

from .errors import InputError

_VALID_HINT = "None, 'cpu', 'cuda' or 'cuda:N'"


def warp():
    """The warp module, initialised quietly (kernels compile on first use and are cached in ~/.cache/warp)."""
    import warp as wp

    wp.config.log_level = 30  # warnings and errors only: no start-up banner or module-load lines
    wp.init()
    return wp


def resolve_device(device=None):
    """A Warp device name: None -> 'cuda:0' when a CUDA device is present, else 'cpu'.

    Raises InputError (a ValueError) for anything else than None, 'cpu', 'cuda' or 'cuda:N' with N a present device.
    """
    if device is not None and not isinstance(device, str):
        raise InputError(f"device must be {_VALID_HINT}; got {device!r}")
    wp = warp()
    cuda_names = [str(d) for d in wp.get_cuda_devices()]
    if device is None:
        return cuda_names[0] if cuda_names else "cpu"
    name = device.strip().lower()
    if name == "cpu":
        return "cpu"
    if name == "cuda":
        name = "cuda:0"
    if name.startswith("cuda:") and name[5:].isdigit():
        if name in cuda_names:
            return name
        present = ", ".join(cuda_names) or "none"
        raise InputError(f"device {device!r} is not present (CUDA devices: {present})")
    raise InputError(f"device must be {_VALID_HINT}; got {device!r}")


def cpu_threads():
    """Number of host threads used for CPU launches (QUADPROJ_THREADS overrides the core count; InputError when it
    is not a positive integer)."""
    value = os.environ.get("QUADPROJ_THREADS")
    if value:
        if not value.strip().isdigit() or int(value) < 1:
            raise InputError(f"QUADPROJ_THREADS must be a positive integer; got {value!r}")
        return int(value)
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))
