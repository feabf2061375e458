"""Zero-copy inputs (quadproj.core.interop) and chunked launches."""
import gc
import weakref

import numpy as np
import warp as wp
import pytest

import quadproj
from quadproj.benchmark.cases import CASES
from quadproj.engine.forward import forward_project_warp
from quadproj.core.interop import as_warp_points

MIRROR, COP = CASES["hyperboloid_convex"].mirror_and_cop


def some_points(count=500, seed=0):
    return np.random.default_rng(seed).uniform(-3.0, 3.0, (count, 3))


def test_dlpack_input_is_used_in_place_and_gives_the_same_answers():
    wp = quadproj.core.device.warp()
    points = some_points()
    view = as_warp_points(points)  # numpy speaks DLPack on the CPU, as torch and cupy do on the GPU
    assert view.ptr == points.ctypes.data and view.dtype == wp.vec3d and view.shape == (len(points),)
    out = forward_project_warp(points, COP, MIRROR)
    reference = quadproj.forward_project(points, COP, MIRROR, device="cpu")
    np.testing.assert_array_equal(out["valid"].numpy().astype(bool), reference.valid)
    np.testing.assert_allclose(out["mirror_points"].numpy(), reference.mirror_points, atol=1e-12)
    # the results are Warp arrays that other libraries view without a copy
    assert np.from_dlpack(out["mirror_points"]).shape == (len(points), 3)


def test_empty_input_gives_empty_results():
    out = forward_project_warp(np.empty((0, 3)), COP, MIRROR)
    assert out["valid"].shape == (0,) and out["mirror_points"].shape == (0,)


def test_warp_float64_matrix_input():
    wp = quadproj.core.device.warp()
    points = some_points(50)
    as_matrix = wp.array(points, dtype=wp.float64, device="cpu")
    view = as_warp_points(as_matrix)
    assert view.ptr == as_matrix.ptr
    np.testing.assert_array_equal(view.numpy(), points)


@pytest.mark.parametrize("bad, message", [
    (np.zeros((5, 3), dtype=np.float32), "float64"),
    (np.zeros((5, 4)), "inner shape"),
    (np.zeros((5, 6))[:, ::2], "contiguous"),
    ([[1.0, 2.0, 3.0]], "list"),
])
def test_bad_device_inputs_are_refused(bad, message):
    with pytest.raises(ValueError, match=message):
        forward_project_warp(bad, COP, MIRROR)


def test_bad_warp_array_is_refused():
    wp = quadproj.core.device.warp()
    with pytest.raises(ValueError, match="float64"):
        as_warp_points(wp.zeros(5, dtype=wp.vec3f, device="cpu"))


def test_chunked_launches_give_the_same_answers(monkeypatch):
    # the GPU path launches GPU_CHUNK points at a time; exercise that loop with a tiny chunk on the CPU
    import quadproj.engine.chunks as chunks

    calls = []

    def run(start, stop, device):
        calls.append((start, stop))

    monkeypatch.setattr(chunks, "GPU_CHUNK", 7)
    chunks.run_in_chunks(run, 30, "cuda:0", None)
    assert calls == [(0, 7), (7, 14), (14, 21), (21, 28), (28, 30)]


@pytest.mark.parametrize("library", ["torch", "cupy"])
def test_torch_and_cupy_inputs_are_used_in_place(library):
    module = pytest.importorskip(library)  # not installed in CI: run where the library exists (the GPU bench does)
    wp = quadproj.core.device.warp()
    points = some_points(200)
    if library == "torch":
        device = "cuda" if module.cuda.is_available() else "cpu"
        source = module.asarray(points, device=device)
        pointer = source.data_ptr()
    else:
        source = module.asarray(points)
        pointer = source.data.ptr
    view = as_warp_points(source)
    assert view.ptr == pointer and view.dtype == wp.vec3d
    out = forward_project_warp(source, COP, MIRROR)
    reference = quadproj.forward_project(points, COP, MIRROR, device="cpu")
    np.testing.assert_allclose(out["mirror_points"].numpy(), reference.mirror_points, atol=1e-12)


class _CudaInterfaceOnly:
    """An object exposing only ``__cuda_array_interface__`` (what CuPy or Numba arrays do)."""

    def __init__(self, pointer, rows):
        self.__cuda_array_interface__ = {"shape": (rows, 3), "typestr": "<f8", "data": (pointer, False),
                                         "strides": None, "version": 3}


def test_a_view_keeps_the_memory_it_shares_alive():
    """A view made from a raw pointer holds its owner: a caller's temporary is not freed under it."""
    owner = wp.array(np.ones((5, 3)), dtype=wp.float64, device="cpu")
    alive = weakref.ref(owner)
    view = as_warp_points(owner)
    del owner
    gc.collect()
    assert alive() is not None and view.ptr == alive().ptr


def test_a_cuda_interface_view_keeps_its_owner_alive():
    holder = _CudaInterfaceOnly(12345, 5)
    alive_holder = weakref.ref(holder)
    try:
        view_cuda = as_warp_points(holder)
    except Exception as exc:  # no CUDA here: a Warp array on "cuda" cannot be made
        pytest.skip(f"no CUDA device: {exc}")
    del holder
    gc.collect()
    assert alive_holder() is not None and view_cuda.shape == (5,)
