"""Blocks that live on a GPU (CuPy arrays on dask-cuda workers): projected where they are, without host copies.

A block that exposes ``__cuda_array_interface__`` goes to the forward kernel in place
(quadproj.engine.forward.forward_project_warp, through quadproj.core.interop's zero-copy path); the pose
transforms, the pinhole and the packing run as CuPy array operations on the same GPU, so the packed table comes
back as a CuPy array and the dask result is CuPy-backed. The same functions run on numpy arrays with Warp's CPU
device (``xp`` = numpy): tests/test_dask_gpu.py checks them there against the in-process path, bit for bit.

What the device path does not do (ValueError when asked for CuPy-backed points): the camera's pixel Jacobians
(their chain-rule kernel runs on the CPU) and precision="float32" (forward_project_warp is float64).
"""
import numpy as np

from ..core.errors import ShapeError


def on_device(block):
    """True for a block in GPU memory (it speaks ``__cuda_array_interface__``: CuPy, Numba, PyTorch)."""
    return hasattr(block, "__cuda_array_interface__")


def array_module(block):
    """cupy for a GPU block, numpy otherwise."""
    if not on_device(block):
        return np
    try:
        import cupy
    except ImportError:
        raise ValueError(f"a block of type {type(block).__name__} lives on a GPU: its device path needs CuPy "
                         "(pip install 'quadproj[dask-cuda]')") from None
    return cupy


def check_device_options(options, what):
    """ValueError for the options the device path cannot run (module docstring); ``what`` names the call."""
    unsupported = [name for name, bad in (("jacobians", what == "project" and options.get("jacobians")),
                                          ("precision='float32'", options.get("precision", "float64") != "float64"))
                   if bad]
    if unsupported:
        raise ValueError(f"{what} of GPU-backed (CuPy) points takes no {', '.join(unsupported)}: compute them from "
                         "numpy blocks (points.map_blocks(cupy.asnumpy)) or leave the option out")


def checked_rows(block, xp, name):
    """A GPU block as contiguous float64 (n, 3) rows; the in-process ShapeError for any other shape."""
    if block.ndim != 2 or block.shape[1] != 3:
        raise ShapeError(name, "(N, 3)", tuple(block.shape))
    return xp.ascontiguousarray(block, dtype=xp.float64)


def _from_warp(array, xp):
    """A Warp output array as an xp array on the same device, sharing its memory (DLPack)."""
    return xp.from_dlpack(array)


KERNEL_OPTIONS = ("all_solutions", "jacobians", "solver", "fast_path")
"""forward_project's options that forward_project_warp takes too (device and threads: the block's own)."""


def forward_on_device(rows, cop, mirror, xp, options=None):
    """{field: xp array} of a ForwardProjection of mirror-frame points ``rows`` (n, 3), kernels on the device
    that holds them; ``options`` those of KERNEL_OPTIONS given to forward_project."""
    from ..engine.forward import forward_project_warp

    options = {name: value for name, value in (options or {}).items() if name in KERNEL_OPTIONS}
    all_solutions, jacobians = options.get("all_solutions", False), options.get("jacobians", False)
    out = forward_project_warp(rows, cop, mirror, **options)
    n = len(rows)
    if all_solutions:
        fields = {"mirror_points": _from_warp(out["all_points"], xp).reshape(n, -1, 3),
                  "valid": _from_warp(out["all_valid"], xp).reshape(n, -1).astype(bool)}
    else:
        fields = {"mirror_points": _from_warp(out["mirror_points"], xp).reshape(n, 3),
                  "valid": _from_warp(out["valid"], xp).reshape(n).astype(bool)}
    fields["status"] = _from_warp(out["status"], xp).reshape(n)
    if jacobians:
        for name in ("d_m_d_points", "d_m_d_cop", "d_m_d_mirror"):
            fields[name] = _from_warp(out[name], xp).reshape(n, 3, 3)
    return fields


def project_on_device(block, camera, xp):
    """{pixels, valid, status, mirror_points} xp arrays of ``camera.project`` of world points ``block`` (n, 3):
    CatadioptricCamera.project and image_of, step for step, as xp operations (the same answers as in process)."""
    rows = checked_rows(block, xp, "points_world")
    mirror_R, mirror_t = xp.asarray(camera.mirror_R), xp.asarray(camera.mirror_t)
    forward = forward_on_device(xp.ascontiguousarray((rows - mirror_t) @ mirror_R), camera.center_in_mirror_frame(),
                                camera.mirror, xp)
    pinhole = camera.camera
    mirror_world = forward["mirror_points"] @ mirror_R.T + mirror_t
    in_camera = mirror_world @ xp.asarray(pinhole.R.T) + xp.asarray(pinhole.t)
    in_front = in_camera[:, 2] > 0
    with np.errstate(divide="ignore", invalid="ignore"):  # numpy's warnings, as in PinholeCamera.project
        xy = in_camera[:, :2] / in_camera[:, 2:3]
    K = xp.asarray(pinhole.K)
    pixels = pinhole.distort(xy) @ K[:2, :2].T + K[:2, 2]
    status, ok = forward["status"].copy(), forward["valid"]
    behind = ok & ~in_front
    outside = ok & in_front & ~pinhole.in_image(xp.nan_to_num(pixels, nan=-1.0))
    status[behind] = _status("BEHIND_CAMERA")
    status[outside] = _status("OUTSIDE_IMAGE")
    valid = ok & ~behind & ~outside
    pixels[~valid] = xp.nan
    mirror_world[~valid] = xp.nan
    return {"pixels": pixels, "valid": valid, "status": status, "mirror_points": mirror_world}


def _status(name):
    from ..core.tables import Status

    return int(getattr(Status, name))


def pack_on_device(fields, field_list, xp):
    """(n, sum of widths) float64 xp array of ``fields`` side by side (blocks.pack for any array module)."""
    columns = [fields[field.name].reshape(-1, field.width).astype(xp.float64) for field in field_list]
    return xp.concatenate(columns, axis=1)
