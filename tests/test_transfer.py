"""engine.transfer: the pipelined schedule (slots, chunks, staging cache) gives the plain path's answers bit for
bit. Its scheduling runs on the CPU here (plain host arrays, no streams); the CUDA parts skip without a GPU."""
import threading

import numpy as np
import pytest
import warp as wp

import quadproj
from quadproj.engine import transfer
from quadproj.engine.dense import camera_arguments, map_arguments, maps_job, project_job
from quadproj.engine.float32 import float32_job
from quadproj.engine.forward import JACOBIAN_NAMES, float64_job, forward_project
from quadproj.engine.parameters import fast_path_side, normalise_points, projection_parameters
from quadproj.engine.transfer import Field, Job, copy_into, copy_rows, run_job, run_pipelined
from quadproj.maps.remap import SceneSphere, remap_maps
from quadproj.maps.views import EquirectangularView

CUDA = wp.is_cuda_available()
SCHEDULES = [(1, 1), (7, 2), (7, 3), (64, 3), (1000, 2), (5000, 3)]
"""(chunk rows, slots): one-row chunks, a partial last chunk, fewer chunks than slots, N smaller than a chunk."""


@pytest.fixture(scope="module")
def camera():
    return quadproj.default_camera()


@pytest.fixture(scope="module")
def points(camera):
    """Mirror-frame points around the default camera's mirror: valid, invalid and NaN rows."""
    rng = np.random.default_rng(13)
    pts = rng.normal(size=(211, 3)) * 3.0
    pts[[0, 17, 100]] = np.nan
    pts[5, 0], pts[6, :2] = -0.0, (0.0, -0.0)  # signed zeros keep their sign through the normalisation
    return pts


def _same(a, b):
    """Bit for bit: shape, dtype and bytes (NaN payloads and -0.0 included)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def _float64_host(count, all_solutions, jacobians):
    k = (quadproj.MAX_SOLUTIONS,) if all_solutions else ()
    host = dict(status=np.empty(count, np.int32))
    host["all_points" if all_solutions else "mirror_points"] = np.empty((count,) + k + (3,))
    host["all_valid" if all_solutions else "valid"] = np.empty((count,) + k, bool)
    if jacobians:
        host.update({name: np.empty((count, 3, 3)) for name in JACOBIAN_NAMES})
    return host


@pytest.mark.parametrize("chunk, slots", SCHEDULES)
@pytest.mark.parametrize("mode", ["best", "all_solutions", "jacobians"])
def test_float64_pipeline_equals_plain_path(camera, points, chunk, slots, mode):
    all_solutions, jacobians = mode == "all_solutions", mode == "jacobians"
    cop, mirror = camera.center_in_mirror_frame(), camera.mirror
    plain = forward_project(points, cop, mirror, device="cpu", all_solutions=all_solutions, jacobians=jacobians)
    host = _float64_host(len(points), all_solutions, jacobians)
    params = projection_parameters(cop, mirror, fast_path_side(mirror, cop, None))
    run_pipelined(float64_job(points, host, params, "aberth", all_solutions, jacobians), len(points), "cpu",
                  chunk=chunk, slots=slots)
    assert _same(host["all_points" if all_solutions else "mirror_points"], plain.mirror_points)
    assert _same(host["all_valid" if all_solutions else "valid"], plain.valid)
    assert _same(host["status"], plain.status)
    for name in JACOBIAN_NAMES if jacobians else ():
        assert _same(host[name], getattr(plain, name))
    assert plain.valid.any() and not plain.valid.all()  # the points test both kinds of rows


@pytest.mark.parametrize("chunk, slots", SCHEDULES)
def test_float32_pipeline_equals_plain_path(camera, points, chunk, slots):
    cop, mirror = camera.center_in_mirror_frame(), camera.mirror
    side = fast_path_side(mirror, cop, None)
    assert side is not None  # the float32 fast path runs: its verdicts are merged as rows are copied out
    count = len(points)
    reference = dict(mirror_points=np.empty((count, 3)), valid=np.empty(count, bool), status=np.empty(count, np.int32))
    run_job(float32_job(points, reference, cop, mirror, side, "aberth"), count, "cpu")
    host = {name: np.empty_like(array) for name, array in reference.items()}
    run_pipelined(float32_job(points, host, cop, mirror, side, "aberth"), count, "cpu", chunk=chunk, slots=slots)
    for name in reference:
        assert _same(host[name], reference[name])
    # the rows copied in are normalise_points' (float64, then float32), whole or in parts
    job = float32_job(points, reference, cop, mirror, side, "aberth")
    staged = np.empty((count, 3), np.float32)
    job.fill(dict(points=staged[:100]), 0, 100)
    job.fill(dict(points=staged[100:]), 100, count)
    assert _same(staged, normalise_points(points, mirror, np.float32, cop)[0])


@pytest.mark.parametrize("chunk, slots", SCHEDULES)
@pytest.mark.parametrize("jacobians", [False, True])
def test_project_pipeline_equals_plain_path(camera, chunk, slots, jacobians):
    world = np.random.default_rng(5).normal(size=(157, 3)) * 4.0
    world[3] = np.nan
    plain = camera.project(world, device="cpu", jacobians=jacobians)
    n = len(world)
    host = dict(pixels=np.empty((n, 2)), mirror_points=np.empty((n, 3)), valid=np.empty(n, bool),
                status=np.empty(n, np.int32))
    if jacobians:
        host.update(d_pixels_d_points=np.empty((n, 2, 3)), d_pixels_d_params=np.empty((n, 24, 2)))
    run_pipelined(project_job(world, host, camera_arguments(camera), jacobians), n, "cpu", chunk=chunk, slots=slots)
    for name in ("pixels", "mirror_points", "valid", "status"):
        assert _same(host[name], getattr(plain, name))
    if jacobians:
        assert _same(host["d_pixels_d_points"], plain.d_pixels_d_points)
        assert _same(np.transpose(host["d_pixels_d_params"], (0, 2, 1)), plain.d_pixels_d_params)


@pytest.mark.parametrize("chunk", [1000, 4096, 5000, 32 * 16])
def test_maps_pipeline_equals_tile_loop(camera, chunk):
    view = EquirectangularView(64, 32)
    scene = SceneSphere(radius=5.0)
    plain = remap_maps(camera, view, scene, device="cpu", tile_rows=5)
    flat = dict(map_x=np.empty(64 * 32, np.float32), map_y=np.empty(64 * 32, np.float32),
                valid=np.empty(64 * 32, bool), status=np.empty(64 * 32, np.int32))
    run_pipelined(maps_job(map_arguments(camera, view, scene, "cpu"), flat), 64 * 32, "cpu", chunk=chunk)
    for name in ("map_x", "map_y", "valid", "status"):
        assert _same(flat[name].reshape(32, 64), getattr(plain, name))
    assert plain.valid.any() and not plain.valid.all()


def _tracing_job(source, target, log):
    """A kernel-free job: rows copied in, device copy, out; ``log`` records (event, start, stop)."""

    def fill(views, start, stop):
        log.append(("fill", start, stop))
        copy_rows(dict(values=source))(views, start, stop)

    def launch(arrays, n, start):
        log.append(("launch", start, start + n))
        wp.copy(arrays["result"], arrays["values"], count=n)

    def finish(views, start, stop):
        log.append(("finish", start, stop))
        copy_into(dict(result=target))(views, start, stop)

    return Job(inputs=(Field("values", wp.float64),), outputs=(Field("result", wp.float64),), fill=fill,
               launch=launch, finish=finish, layout="test-trace")


@pytest.mark.parametrize("count, chunk, slots", [(23, 5, 2), (23, 5, 3), (20, 5, 3), (4, 5, 3), (1, 1, 2),
                                                  (0, 5, 3)])
def test_slots_are_reused_in_order_and_every_row_finished_once(count, chunk, slots):
    source = np.arange(count, dtype=np.float64) * 1.5 - 7.0
    target = np.full(count, np.nan)
    log = []
    run_pipelined(_tracing_job(source, target, log), count, "cpu", chunk=chunk, slots=slots)
    assert _same(target, source)
    capacity = transfer.staging_capacity(count, chunk) if count else chunk
    chunks = [(a, min(a + capacity, count)) for a in range(0, count, capacity)]
    assert [(a, b) for event, a, b in log if event == "fill"] == chunks
    assert [(a, b) for event, a, b in log if event == "launch"] == chunks
    assert sorted((a, b) for event, a, b in log if event == "finish") == chunks
    position = {(event, a): i for i, (event, a, _) in enumerate(log)}
    for i, (a, _) in enumerate(chunks):
        assert position[("fill", a)] < position[("launch", a)] < position[("finish", a)]
        if i + slots < len(chunks):  # a slot is drained before its next chunk is filled
            assert position[("finish", a)] < position[("fill", chunks[i + slots][0])]
    if len(chunks) > 1 and slots > 1:  # ... and not before: a chunk stays in flight while the next one fills
        assert position[("finish", chunks[0][0])] > position[("fill", chunks[1][0])]


def test_staging_is_cached_bounded_and_freed():
    transfer.free_staging()
    assert transfer.cached_staging_bytes() == 0
    source = np.arange(100, dtype=np.float64)
    for count in (100, 90):  # both use 128-row staging: one set, reused
        target = np.empty(count)
        run_pipelined(_tracing_job(source[:count], target, []), count, "cpu", chunk=1000)
        assert _same(target, source[:count])
    held = transfer.cached_staging_bytes()
    assert held == 3 * 2 * 128 * 8  # SLOTS slots, an input and an output of 128 float64 rows
    for count in (3, 9, 17, 33, 65, 200):  # more layouts than the cache keeps
        target = np.empty(count)
        run_pipelined(_tracing_job(np.arange(count, dtype=np.float64), target, []), count, "cpu", chunk=1000)
    assert sum(len(sets) for sets in transfer._CACHE.values()) == transfer.CACHED_STAGING
    transfer.free_staging()
    assert transfer.cached_staging_bytes() == 0


def test_concurrent_calls_get_their_own_staging():
    transfer.free_staging()
    results, errors = {}, []

    def call(seed):
        try:
            source = np.random.default_rng(seed).normal(size=300)
            target = np.empty(300)
            for _ in range(20):
                run_pipelined(_tracing_job(source, target, []), 300, "cpu", chunk=16)
            results[seed] = _same(target, source)
        except Exception as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=call, args=(seed,)) for seed in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors and results == {seed: True for seed in range(4)}


def test_large_chunks_copy_on_several_threads(monkeypatch):
    monkeypatch.setattr(transfer, "PARALLEL_COPY_ROWS", 8)
    monkeypatch.setattr(transfer, "cpu_threads", lambda: 4)
    source = np.random.default_rng(1).normal(size=1000)
    target = np.empty(1000)
    log = []
    run_pipelined(_tracing_job(source, target, log), 1000, "cpu", chunk=256, slots=2)
    assert _same(target, source)
    fills = [(a, b) for event, a, b in log if event == "fill"]
    assert len(fills) > 4 and sorted(fills)[0] == (0, fills[0][1]) and sum(b - a for a, b in fills) == 1000


def test_float32_loads_the_float64_fallback_first(monkeypatch):
    """The float64 module is loaded by the first float32 call, whether or not a row is handed over (else its
    compilation falls in a later, timed call: issue 13's 3.75e5 points/s)."""
    from quadproj.engine import float32, forward
    from quadproj.kernels.forward import forward_project_kernel

    monkeypatch.setattr(float32, "_LOADED", set())
    sphere, cop = quadproj.Mirror.sphere(1.0), np.array([0.3, 0.0, 4.0])
    seen = np.array([[3.0, 2.0, 1.0], [-2.0, 3.0, 0.5], [0.5, -3.0, 2.0]])
    monkeypatch.setattr(forward, "_project_float64", lambda *args: pytest.fail("no row should be handed over"))
    forward_project_kernel.module.unload()
    assert forward_project(seen, cop, sphere, device="cpu", precision="float32").valid.all()
    assert forward_project_kernel.module.execs


@pytest.mark.skipif(not CUDA, reason="needs a CUDA device")
@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_cuda_pipeline_equals_cpu(camera, precision, monkeypatch):
    monkeypatch.setattr(transfer, "PIPELINE_CHUNK", 1000)
    rng = np.random.default_rng(2)
    pts = rng.normal(size=(10_007, 3)) * 3.0
    cop, mirror = camera.center_in_mirror_frame(), camera.mirror
    gpu = forward_project(pts, cop, mirror, device="cuda", precision=precision)
    cpu = forward_project(pts, cop, mirror, device="cpu", precision=precision)
    assert np.array_equal(gpu.valid, cpu.valid) and np.array_equal(gpu.status, cpu.status)
    np.testing.assert_allclose(gpu.mirror_points, cpu.mirror_points, rtol=0, atol=1e-9 * mirror.size)


@pytest.mark.skipif(not CUDA, reason="needs a CUDA device")
def test_cuda_staging_is_pinned():
    transfer.free_staging()
    target = np.empty(50)
    run_pipelined(_tracing_job(np.arange(50.0), target, []), 50, "cuda:0", chunk=16)
    assert _same(target, np.arange(50.0))
    slots = next(iter(transfer._CACHE.values()))[0].slots
    assert all(a.pinned for slot in slots for a in list(slot.host_in.values()) + list(slot.host_out.values()))
    assert all(slot.stream is not None for slot in slots) and len({id(s.stream) for s in slots}) == len(slots)


@pytest.mark.skipif(not CUDA, reason="needs a CUDA device")
@pytest.mark.parametrize("chunk, slots", [(1000, 3), (997, 2), (1, 3)])
def test_cuda_chunks_and_slots_do_not_change_answers(camera, points, chunk, slots):
    """On one device the schedule changes nothing: many small chunks over streams == one chunk, bit for bit."""
    cop, mirror = camera.center_in_mirror_frame(), camera.mirror
    params = projection_parameters(cop, mirror, fast_path_side(mirror, cop, None))
    pts = np.resize(points, (5000 if chunk > 1 else 50, 3))
    results = []
    for c, s in ((chunk, slots), (1 << 20, 1)):
        host = _float64_host(len(pts), False, True)
        run_pipelined(float64_job(pts, host, params, "aberth", False, True), len(pts), "cuda:0", chunk=c, slots=s)
        results.append(host)
    for name in results[0]:
        assert _same(results[0][name], results[1][name])
