"""The GPU-worker path of quadproj.dask without a GPU: the device block functions run on numpy with Warp's CPU
device and equal the in-process answers bit for bit; blocks that speak __cuda_array_interface__ are routed to
them (a numpy array posing as a GPU block); the options the device path cannot run are refused up front. With
CuPy and a GPU, or dask-cuda, the real thing (skipped here, with the reason)."""
import numpy as np
import pytest

import quadproj
from quadproj.core.errors import ShapeError
from quadproj.core.tables import Status

da = pytest.importorskip("dask.array")
distributed = pytest.importorskip("distributed")
import dask  # noqa: E402

import quadproj.dask as qdask  # noqa: E402
from quadproj.dask import arrays, blocks, device_blocks  # noqa: E402

from .test_dask import CAMERA_FIELDS, assert_same, scene  # noqa: E402


class PosingAsGpu(np.ndarray):
    """A numpy array that claims GPU memory (only on_device() reads the interface; the data stay on the host,
    where numpy's __dlpack__ hands them to Warp's CPU device)."""

    @property
    def __cuda_array_interface__(self):
        return {"shape": self.shape, "typestr": self.dtype.str, "data": (0, False), "version": 3}


@pytest.fixture
def numpy_as_the_gpu_module(monkeypatch):
    """array_module gives numpy for PosingAsGpu blocks; returns the list of blocks the device path projected."""
    routed = []
    original = blocks.project_on_device

    def spy(block, camera, xp):
        routed.append(type(block))
        return original(block, camera, xp)

    for module in (blocks, arrays):
        monkeypatch.setattr(module, "array_module", lambda block: np)
    monkeypatch.setattr(blocks, "project_on_device", spy)
    return routed


def test_the_device_functions_on_numpy_equal_in_process():
    camera = quadproj.default_camera()
    points = scene(4000, seed=5)
    got = device_blocks.project_on_device(points, camera, np)
    want = camera.project(points)
    for name in CAMERA_FIELDS:
        assert got[name].dtype == getattr(want, name).dtype, name
        assert np.array_equal(got[name], getattr(want, name), equal_nan=True), name  # bit for bit
    statuses = set(np.unique(want.status))
    assert {Status.VALID, Status.INVALID_POINT} <= statuses and len(statuses) >= 3  # more than one way to fail
    with pytest.raises(ShapeError) as in_process:
        camera.project(np.zeros((4, 2)))
    with pytest.raises(ShapeError) as on_device:
        device_blocks.project_on_device(np.zeros((4, 2)), camera, np)
    assert str(on_device.value) == str(in_process.value)


@pytest.mark.parametrize("options", [dict(all_solutions=True), dict(jacobians=True, solver="qr")])
def test_the_device_forward_block_equals_in_process(options):
    from quadproj.benchmark.cases import CASES

    case = CASES["paraboloid_concave"]
    points = np.random.default_rng(6).uniform(-2, 2, size=(2000, 3))
    fields = blocks.forward_fields(options.get("all_solutions", False), options.get("jacobians", False))
    got = device_blocks.forward_on_device(points, case.cop, case.mirror, np, dict(options, device="cpu"))
    want = quadproj.forward_project(points, case.cop, case.mirror, **options)
    assert sorted(got) == sorted(field.name for field in fields)
    for name, value in got.items():
        assert np.array_equal(value, getattr(want, name), equal_nan=True), name
    assert np.array_equal(device_blocks.pack_on_device(got, fields, np), blocks.pack(want, fields), equal_nan=True)


def test_gpu_blocks_are_routed_to_the_device_path(numpy_as_the_gpu_module):
    camera = quadproj.default_camera()
    points = scene(3000, seed=7)
    host = da.from_array(points, chunks=(1000, 3))
    posing = host.map_blocks(lambda block: block.view(PosingAsGpu), dtype=np.float64)
    with dask.config.set(scheduler="synchronous"):
        result = qdask.project(camera, posing).compute()
        assert numpy_as_the_gpu_module == [PosingAsGpu] * 3  # one block after another, all on the device path
        qdask.project(camera, host).compute()
    assert numpy_as_the_gpu_module == [PosingAsGpu] * 3  # numpy blocks take the host path
    assert_same(result, camera.project(points), CAMERA_FIELDS)


def test_options_the_device_path_cannot_run_are_refused_up_front(numpy_as_the_gpu_module):
    camera = quadproj.default_camera()
    posing = da.from_array(np.zeros((10, 3)), chunks=(5, 3)).map_blocks(lambda b: b.view(PosingAsGpu))
    for option, name in ((dict(jacobians=True), "jacobians"), (dict(precision="float32"), "precision='float32'")):
        with pytest.raises(ValueError, match=rf"project of GPU-backed \(CuPy\) points takes no {name}:"):
            qdask.project(camera, posing, **option)
    case_mirror = quadproj.Mirror.sphere(1.0)
    with pytest.raises(ValueError, match=r"takes no precision='float32'"):
        qdask.forward_project(posing, (0, 0, 5.0), case_mirror, precision="float32")
    qdask.forward_project(posing, (0, 0, 5.0), case_mirror, jacobians=True)  # the forward kernel has them


def test_a_gpu_block_without_cupy_is_a_clear_error():
    try:
        import cupy  # noqa: F401
        pytest.skip("CuPy is installed: the error is for machines without it")
    except ImportError:
        pass
    with pytest.raises(ValueError, match=r"lives on a GPU: its device path needs CuPy"):
        device_blocks.array_module(np.zeros((2, 3)).view(PosingAsGpu))


def test_a_started_cluster_closes_with_its_client():
    from distributed import LocalCluster

    from quadproj.dask.cluster import _client_owning

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None)
    with _client_owning(cluster) as client:
        assert client.submit(sum, [1, 2]).result() == 3
    assert cluster.status.name == "closed"
    with pytest.raises(ValueError, match="give one of workers"):
        qdask.start_client(workers=2, cuda_workers=1)


def _cupy_with_a_gpu():
    cupy = pytest.importorskip("cupy", reason="CuPy is not installed (the lead's GPU run: bench/bench_dask_gpu.py)")
    try:
        cupy.cuda.runtime.getDeviceCount()
    except cupy.cuda.runtime.CUDARuntimeError:
        pytest.skip("CuPy is installed but no CUDA device is present")
    return cupy


def test_cupy_blocks_on_a_gpu_give_cupy_results():
    cupy = _cupy_with_a_gpu()
    camera = quadproj.default_camera()
    points = scene(20_000, seed=8)
    on_gpu = da.from_array(points, chunks=(5000, 3)).map_blocks(cupy.asarray)
    result = qdask.project(camera, on_gpu)
    assert isinstance(result.pixels._meta, cupy.ndarray)
    computed = result.compute()
    want = camera.project(points, device="cuda")
    assert np.array_equal(cupy.asnumpy(computed.valid), want.valid)
    assert np.array_equal(cupy.asnumpy(computed.status), want.status)
    np.testing.assert_allclose(cupy.asnumpy(computed.pixels), want.pixels, rtol=0, atol=1e-9)  # cuBLAS poses


def test_dask_cuda_workers():
    _cupy_with_a_gpu()
    pytest.importorskip("dask_cuda", reason="dask-cuda is not installed")
    camera = quadproj.default_camera()
    points = scene(20_000, seed=9)
    with qdask.start_client(cuda_workers=1, device="cuda"):
        computed = qdask.project(camera, da.from_array(points, chunks=(5000, 3)), device="cuda").compute()
    assert_same(computed, camera.project(points, device="cuda"), CAMERA_FIELDS)


def test_cli_cuda_workers_without_dask_cuda_and_with_workers(camera_file, tmp_path, capsys):
    from quadproj.cli.main import main

    np.save(tmp_path / "points.npy", scene(100))
    args = ["project", str(tmp_path / "points.npy"), "--camera", str(camera_file), "--out", str(tmp_path / "p.npy"),
            "--cuda-workers", "1"]
    assert main(args + ["--workers", "2"]) == 2
    assert "not both" in capsys.readouterr().err
    try:
        import dask_cuda  # noqa: F401
    except ImportError:
        assert main(args) == 2
        assert "--cuda-workers: cuda_workers needs dask-cuda and CuPy" in capsys.readouterr().err
    assert not (tmp_path / "p.npy").exists()
