"""Zero-copy inputs for GPU (and CPU) pipelines: Warp arrays, and any array that speaks DLPack (PyTorch, CuPy,
JAX, numpy) or __cuda_array_interface__ (Numba, CuPy). Outputs stay Warp arrays; ``wp.to_torch(a)``,
``wp.to_dlpack(a)`` or ``cupy.from_dlpack(a)`` view them without a copy."""
from .device import warp


def _keeping_alive(view, owner):
    """``view`` (a Warp array made from a raw pointer) holding a reference to ``owner``, the array whose memory
    it shares: without it a caller's temporary (``as_warp_points(wp.array(...))``) is freed under the view."""
    view._memory_owner = owner
    return view


def as_warp_points(points):
    """``points`` as a Warp array of vec3d on the device that holds them, sharing their memory.

    Accepts a Warp array of vec3d, a Warp float64 array of shape (N, 3), or a C-contiguous float64 (N, 3) array
    from any library with ``__dlpack__`` or ``__cuda_array_interface__``. Raises ValueError (what was wrong,
    what is expected) for other dtypes, shapes or strides: nothing is converted silently.
    """
    wp = warp()
    expected = "a float64 (N, 3) C-contiguous array (Warp, or any DLPack / __cuda_array_interface__ producer)"
    if isinstance(points, wp.array):
        if points.dtype == wp.vec3d and points.ndim == 1:
            return points
        if points.dtype == wp.float64 and points.ndim == 2 and points.shape[1] == 3 and points.is_contiguous:
            view = wp.array(ptr=points.ptr, shape=points.shape[0], dtype=wp.vec3d, device=points.device,
                            copy=False)
            return _keeping_alive(view, points)
        raise ValueError(f"points must be {expected}; got a Warp array of {points.dtype.__name__} with shape "
                         f"{points.shape}")
    if hasattr(points, "__dlpack__"):
        shape = tuple(getattr(points, "shape", ()))
        if len(shape) == 2 and shape[0] == 0 and shape[1] == 3:  # DLPack reports odd strides for empty arrays
            device_type, device_id = points.__dlpack_device__()
            return wp.empty(0, dtype=wp.vec3d, device="cpu" if device_type == 1 else f"cuda:{device_id}")
        try:
            return wp.from_dlpack(points, dtype=wp.vec3d)
        except (RuntimeError, TypeError, BufferError) as exc:
            raise ValueError(f"points must be {expected}; {exc}") from exc
    if hasattr(points, "__cuda_array_interface__"):
        interface = points.__cuda_array_interface__
        shape, typestr = tuple(interface["shape"]), interface["typestr"]
        if typestr != "<f8" or len(shape) != 2 or shape[1] != 3 or interface.get("strides") not in (None, (24, 8)):
            raise ValueError(f"points must be {expected}; got typestr {typestr!r}, shape {shape}, strides "
                             f"{interface.get('strides')}")
        view = wp.array(ptr=interface["data"][0], shape=shape[0], dtype=wp.vec3d, device="cuda", copy=False)
        return _keeping_alive(view, points)
    raise ValueError(f"points must be {expected}; got {type(points).__name__} (use forward_project for numpy "
                     f"arrays and lists)")
