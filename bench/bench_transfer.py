"""Host transfers of numpy-in / numpy-out calls on a GPU (issue 13 item 3): the old path (per chunk of 2^24 points,
one after the other: a pageable copy in, the kernel, a fresh pageable copy out, a copy into the result) against
the pipeline of quadproj.engine.transfer (pinned staging, SLOTS chunks in flight over CUDA streams), with the raw
pinned / pageable copy rates measured in the same run with Warp (wp.copy) as the limit.

    python -m bench.bench_transfer --device cuda                   # the lead's GPU run (2e7 points)
    python -m bench.bench_transfer --device cpu --points 2e5 --repeats 1   # a dry run here

Rows: forward_project float64 and float32 (old path, pipeline) on the suite's first configuration (convex
hyperboloid, off-axis camera: float32 runs there; 2e5 ground-truth points repeated), CatadioptricCamera.project
(old path, pipeline, with Jacobians on a tenth of the points) and remap_maps equirectangular 2048 x 1024 returned
to numpy (old path: the same tile kernel, one pageable launch; pipeline: tiles over streams) with the shipped
default camera (points on a sphere of 10 m about its centre, latitudes -45..90 deg). The old path is the same
Job (same kernels, same host conversions) run serially with pageable copies and fresh arrays, as before the
pipeline. Each method's first call on 64 points is timed apart (compile or cache load); then one untimed call,
then --repeats timed ones (median, synchronised). Correctness, printed before the table: the pipeline's answers equal the old path's bit
for bit on the device, and the CPU's (valid and status equal, largest coordinate difference). The table is
printed last; --json writes the record.
"""
import argparse
import json
import platform
import statistics
import time
import traceback

import numpy as np

OLD_CHUNK = 1 << 24
"""Points per launch of the old path (engine.chunks.GPU_CHUNK before the pipeline)."""


def sphere_points(cat, count, seed=0):
    """World points (count, 3) on a sphere of 10 m about the camera centre, latitude -45..90 deg."""
    rng = np.random.default_rng(seed)
    lon = rng.uniform(-np.pi, np.pi, count)
    lat = np.arcsin(rng.uniform(np.sin(np.radians(-45.0)), 1.0, count))
    directions = np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=1)
    return cat.camera.center + 10.0 * directions


def old_path(job, count, device):
    """A transfer Job run as before the pipeline: chunks of OLD_CHUNK one after the other, pageable copies in
    (wp.array of a numpy array) and out (.numpy(), a fresh allocation), then a copy into the results."""
    import warp as wp

    for start in range(0, count, OLD_CHUNK):
        stop = min(start + OLD_CHUNK, count)
        n = stop - start
        staged = {f.name: wp.empty(f.shape(n), dtype=f.dtype, device="cpu").numpy() for f in job.inputs}
        job.fill(staged, start, stop)
        arrays = {f.name: wp.array(staged[f.name], dtype=f.dtype, device=device) for f in job.inputs}
        arrays.update({f.name: wp.empty(f.shape(n), dtype=f.dtype, device=device) for f in job.outputs + job.scratch})
        job.launch(arrays, n, start)
        job.finish({f.name: arrays[f.name].numpy() for f in job.outputs}, start, stop)


def copy_rates(wp, device, megabytes, repeats):
    """GB/s of wp.copy between host and device arrays of ``megabytes``: pinned and pageable, each way."""
    n = megabytes * (1 << 20) // 4
    on_device = wp.empty(n, dtype=wp.float32, device=device)
    rates = {}
    for kind in ("pinned", "pageable"):
        host = wp.zeros(n, dtype=wp.float32, device="cpu", pinned=(kind == "pinned" and device != "cpu"))
        for direction, (dst, src) in (("host to device", (on_device, host)), ("device to host", (host, on_device))):
            wp.copy(dst, src)
            wp.synchronize()
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                wp.copy(dst, src)
                wp.synchronize()
                times.append(time.perf_counter() - t0)
            rates[f"{kind} {direction}"] = n * 4 / statistics.median(times) / 1e9
    return rates


def hyperboloid_points(count, sample=200_000):
    """(points (count, 3), cop, mirror) of the suite's first configuration (convex hyperboloid, off-axis camera):
    ``sample`` ground-truth points traced backward, repeated to ``count`` rows."""
    from quadproj.benchmark.cases import Configuration, GroundTruth

    config = Configuration.build("hyperboloid", "off-axis")
    traced = next(GroundTruth(config, min(count, sample), min(count, sample)).chunks())[0]
    return np.resize(traced, (count, 3)), config.cop, config.mirror


def methods(cat, world, forward_case, device):
    """name -> (call, points, bytes moved a point): the timed calls, each numpy in and numpy out."""
    from quadproj import forward_project
    from quadproj.engine.dense import camera_arguments, map_arguments, maps_job, project_job
    from quadproj.engine.float32 import float32_job
    from quadproj.engine.forward import float64_job
    from quadproj.engine.parameters import fast_path_side, projection_parameters
    from quadproj.maps import SceneSphere, remap_maps
    from quadproj.views import EquirectangularView

    points, cop, mirror = forward_case
    n = len(points)
    side = fast_path_side(mirror, cop, None)

    def old64():
        host = dict(mirror_points=np.full((n, 3), np.nan), valid=np.zeros(n, bool), status=np.zeros(n, np.int32))
        old_path(float64_job(points, host, projection_parameters(cop, mirror, side), "aberth", False, False), n,
                 device)
        return host

    def old32():
        host = dict(mirror_points=np.full((n, 3), np.nan), valid=np.zeros(n, bool), status=np.zeros(n, np.int32))
        old_path(float32_job(points, host, cop, mirror, side, "aberth"), n, device)
        return host

    def old_project():
        m = len(world)
        host = dict(pixels=np.full((m, 2), np.nan), mirror_points=np.full((m, 3), np.nan), valid=np.zeros(m, bool),
                    status=np.zeros(m, np.int32))
        old_path(project_job(world, host, camera_arguments(cat), False), len(world), device)
        return host

    tenth = world[: max(1, n // 10)]
    view = EquirectangularView(2048, 1024, center=cat.camera.center)
    scene = SceneSphere(radius=1e4, center=cat.camera.center)
    pixels = view.width * view.height

    def old_maps():
        flat = dict(map_x=np.full(pixels, np.nan, np.float32), map_y=np.full(pixels, np.nan, np.float32),
                    valid=np.zeros(pixels, bool), status=np.zeros(pixels, np.int32))
        old_path(maps_job(map_arguments(cat, view, scene, device), flat), pixels, device)
        return flat
    return {
        "forward_project f64, old path": (old64, n, 24 + 29),
        "forward_project f64, pipeline": (lambda: vars(forward_project(points, cop, mirror, device=device)), n,
                                          24 + 29),
        "forward_project f32, old path": (old32, n, 12 + 18),
        "forward_project f32, pipeline": (lambda: vars(forward_project(points, cop, mirror, device=device,
                                                                       precision="float32")), n, 12 + 18),
        "project, old path": (old_project, len(world), 24 + 45),
        "project, pipeline": (lambda: vars(cat.project(world, device=device)), len(world), 24 + 45),
        "project + Jacobians, pipeline": (lambda: vars(cat.project(tenth, device=device, jacobians=True)),
                                          len(tenth), 24 + 45 + 48 + 384),
        "remap_maps 2048 x 1024, old path": (old_maps, pixels, 13),
        "remap_maps 2048 x 1024, pipeline": (lambda: vars(remap_maps(cat, view, scene, device=device)), pixels, 13),
    }


def _arrays(result):
    return {k: v for k, v in result.items() if isinstance(v, np.ndarray)}


def correctness(cat, world, forward_case, device, calls, log):
    """Checks printed before the table: pipeline == old path bit for bit (same device), and == the CPU."""
    from quadproj import forward_project

    checks = {}
    for label in ("forward_project f64", "forward_project f32", "project"):
        try:
            old, new = _arrays(calls[f"{label}, old path"][0]()), _arrays(calls[f"{label}, pipeline"][0]())
            if label == "forward_project f32":  # the old path leaves the float64 hand-over rows to its caller
                keep = old["status"] != -1
                old = {k: v[keep] for k, v in old.items()}
                new = {k: new[k][keep] for k in old}
            same = all(np.asarray(old[k]).tobytes() == np.asarray(new[k]).tobytes() for k in old)
            checks[f"{label}: pipeline == old path, bit for bit"] = bool(same)
        except Exception as exc:  # reported, not fatal: the bench runs once
            checks[f"{label}: pipeline == old path"] = f"error {type(exc).__name__}: {exc}"
    subset = world[:200_000]
    try:
        points, cop, mirror = forward_case
        for precision in ("float64", "float32"):
            gpu = forward_project(points[:200_000], cop, mirror, device=device, precision=precision)
            cpu = forward_project(points[:200_000], cop, mirror, device="cpu", precision=precision)
            agree = np.array_equal(gpu.valid, cpu.valid) and np.array_equal(gpu.status, cpu.status)
            diff = np.nanmax(np.abs(gpu.mirror_points - cpu.mirror_points)) if gpu.valid.any() else 0.0
            checks[f"forward_project {precision} {device} vs cpu: valid+status equal"] = bool(agree)
            checks[f"forward_project {precision} {device} vs cpu: max |dM| (m)"] = float(diff)
        gpu, cpu = cat.project(subset, device=device), cat.project(subset, device="cpu")
        checks[f"project {device} vs cpu: valid+status equal"] = bool(
            np.array_equal(gpu.valid, cpu.valid) and np.array_equal(gpu.status, cpu.status))
        checks[f"project {device} vs cpu: max |dpixel| (px)"] = float(
            np.nanmax(np.abs(gpu.pixels - cpu.pixels)) if gpu.valid.any() else 0.0)
    except Exception as exc:
        checks["cpu comparison"] = f"error {type(exc).__name__}: {exc}"
    for name, value in checks.items():
        log(f"check: {name}: {value}")
    return checks


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cuda", help="'cuda' (default) or 'cpu' for a dry run")
    parser.add_argument("--points", type=float, default=2e7, help="points per call (default 2e7)")
    parser.add_argument("--repeats", type=int, default=3, help="timed calls per row (median; default 3)")
    parser.add_argument("--copy-mb", type=int, default=256, help="MB per raw copy (default 256)")
    parser.add_argument("--json", default=None, help="write the record here")
    args = parser.parse_args(argv)

    import quadproj
    from quadproj.engine import transfer

    wp = quadproj.core.device.warp()
    device = quadproj.core.device.resolve_device(args.device)
    card = wp.get_device(device).name
    print(f"device: {card}; warp {wp.__version__}; numpy {np.__version__}; {time.strftime('%Y-%m-%d')}; "
          f"PIPELINE_CHUNK {transfer.PIPELINE_CHUNK}, SLOTS {transfer.SLOTS}", flush=True)
    cat = quadproj.default_camera()
    count = int(args.points)
    world = sphere_points(cat, count)
    record = dict(bench="bench_transfer", device=device, card=card, warp=wp.__version__, numpy=np.__version__,
                  host=platform.node(), date=time.strftime("%Y-%m-%d %H:%M:%S"), points=count, repeats=args.repeats,
                  pipeline_chunk=transfer.PIPELINE_CHUNK, slots=transfer.SLOTS)
    try:
        record["copy_gb_s"] = copy_rates(wp, device, args.copy_mb, max(args.repeats, 3))
    except Exception as exc:
        record["copy_gb_s"] = {"error": f"{type(exc).__name__}: {exc}"}
    print("raw copies (wp.copy), GB/s:", record["copy_gb_s"], flush=True)

    forward_case = hyperboloid_points(count)
    small = sphere_points(cat, 64, seed=1)
    first = {}
    small_case = (forward_case[0][:64],) + forward_case[1:]
    for name, (call, _, _) in methods(cat, small, small_case, device).items():  # compile or cache load, apart
        try:
            t0 = time.perf_counter()
            call()
            wp.synchronize()
            first[name] = time.perf_counter() - t0
        except Exception as exc:
            first[name] = f"error {type(exc).__name__}: {exc}"
    record["first_call_s"] = first
    calls = methods(cat, world, forward_case, device)
    record["checks"] = correctness(cat, world, forward_case, device, calls, print)
    rows = {}
    for name, (call, n, bytes_per_point) in calls.items():
        try:
            call()
            wp.synchronize()
            times = []
            for _ in range(args.repeats):
                wp.synchronize()
                t0 = time.perf_counter()
                call()
                wp.synchronize()
                times.append(time.perf_counter() - t0)
            seconds = statistics.median(times)
            rows[name] = dict(seconds=seconds, n=n, rate=n / seconds, bytes_per_point=bytes_per_point,
                              pcie_gb_s=n * bytes_per_point / seconds / 1e9, runs_s=times)
        except Exception:
            rows[name] = dict(error=traceback.format_exc().strip().splitlines()[-1])
        print(f"{name}: {rows[name]}", flush=True)
    record["rows"] = rows
    transfer.free_staging()
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(record, handle, indent=1)
    copies = record["copy_gb_s"]
    if "pinned host to device" in copies:
        limit = min(copies["pinned host to device"], copies["pinned device to host"])
        print(f"\nlimit: pinned copies {copies['pinned host to device']:.1f} GB/s in, "
              f"{copies['pinned device to host']:.1f} GB/s out; pageable {copies['pageable host to device']:.1f} in, "
              f"{copies['pageable device to host']:.1f} out (overlapped, in and out run at once)")
    else:
        limit = None
    print(f"\n{card}, {count:.3g} points, median of {args.repeats}")
    if device == "cpu":
        print("(a dry run: on the CPU the 'pipeline' rows run the threaded CPU path; the pipeline is for GPUs)")
    print("| call | s | points/s (maps: px/s) | bytes/pt | GB/s moved | vs old path |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, row in rows.items():
        if "error" in row:
            print(f"| {name} | error: {row['error']} | | | | |")
            continue
        old = rows.get(name.replace("pipeline", "old path"), {})
        ratio = f"{row['rate'] / old['rate']:.2f}x" if "pipeline" in name and "rate" in old else ""
        print(f"| {name} | {row['seconds']:.4f} | {row['rate']:.3g} | {row['bytes_per_point']} | "
              f"{row['pcie_gb_s']:.2f} | {ratio} |")
    if limit:
        print(f"(the copy limit at 53 bytes a point, one way at a time: {limit * 1e9 / 53:.3g} points/s)")
    print("targets (issue 13): forward_project >= 3e8 points/s, project >= 2e8, remap maps to numpy >= 5e7 px/s; "
          "float32 at least as fast as float64")


if __name__ == "__main__":
    main()
