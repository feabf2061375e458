"""Dense jobs against a bare forward_project of the same points, in the same run (issue 13): points/s of
CatadioptricCamera.project (the host path it had, fused=False, and the fused kernel) and megapixels/s of
remap_maps (host path and fused), returned to numpy and left on the device.

    python -m bench.bench_dense                       # CPU, full size
    python -m bench.bench_dense --device cuda         # the lead's GPU run
    python -m bench.bench_dense --scale 0.1 --repeats 1 --json /tmp/dense.json   # a quick check that it runs

The shipped default camera (800 x 600, hyperbolic mirror); scene: a sphere of 1e4 m about the camera centre;
views as bench/bench_maps.py: equirectangular 2048 x 1024 (latitude -45..90 deg) and perspective 1024 x 768
(f = 512 px, 20 deg up); ``--scale`` multiplies their sides. The points of project and forward_project are the
scene points of the equirectangular view (world frame for project, the mirror frame for forward_project), so
those rows and the equirectangular maps project the same points. Before the timings each kernel's first call on
a small input is timed apart (compile, or load from the kernel cache); then each row runs once untimed and
``--repeats`` rounds time every row in turn (median; wall time, synchronised on a GPU). "device" rows take and leave Warp arrays on ``--device``; the others go from numpy to
numpy. The table printed last gives the rate per wall second and per CPU second of this process (user + system,
all threads: on a shared machine the work done; on a GPU mostly the host's waiting), each with its ratio to
forward_project (numpy -> numpy), and the largest difference from the host path. Results also go to --json
(default bench/results/DATE-DEVICE-dense.json).
"""
import argparse
import json
import os
import platform
import time

import statistics

from bench.bench_maps import views


def scene_points(cat, view, scene):
    """World points (N, 3) where the view's rays meet the scene (the remap maps' points)."""
    import numpy as np

    rows = np.arange(view.height)
    directions, _ = view.directions(view.pixel_grid(rows))
    t = scene.distance(view.center, directions, rows)
    return view.center + t[:, None] * directions


def first_calls(wp, cat, scene, device):
    """Seconds of each kernel module's first call on a small input (compile or cache load), synchronised."""
    import numpy as np

    from quadproj import forward_project
    from quadproj.maps import remap_maps
    from quadproj.views import EquirectangularView

    small = np.random.default_rng(0).uniform(-2.0, 2.0, (64, 3))
    calls = dict(forward=lambda: forward_project(cat.to_mirror(small), cat.center_in_mirror_frame(), cat.mirror,
                                                 device=device),
                 dense=lambda: remap_maps(cat, EquirectangularView(16, 8, center=cat.camera.center), scene,
                                          device=device),
                 camera=lambda: cat.project(small, device=device, jacobians=True, fused=False))
    seconds = {}
    for name, call in calls.items():
        t0 = time.perf_counter()
        call()
        wp.synchronize()
        seconds[name] = time.perf_counter() - t0
        print(f"first call, {name} kernels on {device}: {seconds[name]:.2f} s", flush=True)
    return seconds


def interleaved_timings(wp, records, calls, repeats):
    """Each call once untimed, then ``repeats`` rounds that time every call in turn (synchronised): a shared
    machine's load changes between rounds, not between rows. Sets each record's seconds (median) and rate."""
    for fn in calls:
        fn()
    times, cpu_times = [[] for _ in calls], [[] for _ in calls]
    for round_ in range(repeats):
        for fn, spent, cpu_spent in zip(calls, times, cpu_times):
            wp.synchronize()
            t0, c0 = time.perf_counter(), _process_cpu_seconds()
            fn()
            wp.synchronize()
            spent.append(time.perf_counter() - t0)
            cpu_spent.append(_process_cpu_seconds() - c0)
        print(f"round {round_ + 1} of {repeats}: " + ", ".join(f"{t[-1]:.2f}" for t in times) + " s", flush=True)
    for record, spent, cpu_spent in zip(records, times, cpu_times):
        record["seconds"], record["cpu_seconds"] = statistics.median(spent), statistics.median(cpu_spent)
        record["rate"], record["rate_per_cpu_second"] = (record["count"] / record["seconds"],
                                                         record["count"] / record["cpu_seconds"])


def _process_cpu_seconds():
    """User + system CPU seconds of this process, all threads: on a shared, overloaded machine the work done,
    where wall time also counts the other processes' share of the cores."""
    t = os.times()
    return t.user + t.system


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu", help="Warp device: cpu (default), cuda, cuda:N")
    parser.add_argument("--scale", type=float, default=1.0, help="view sides times this (default 1: full size)")
    parser.add_argument("--repeats", type=int, default=3, help="warm runs per row (median)")
    parser.add_argument("--json", help="output file (default bench/results/DATE-DEVICE-dense.json)")
    args = parser.parse_args(argv)
    import numpy as np

    import quadproj
    from quadproj import forward_project
    from quadproj.engine.forward import forward_project_warp
    from quadproj.maps import SceneSphere, remap_maps, remap_maps_warp

    wp = quadproj.core.device.warp()
    device = quadproj.core.device.resolve_device(args.device)
    cat = quadproj.default_camera()
    scene = SceneSphere(1e4, center=cat.camera.center)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"bench_dense: default camera; {platform.machine()}, {os.cpu_count()} cores, CPU threads "
          f"{quadproj.core.device.cpu_threads()}, device {device} ({wp.get_device(device).name}), warp "
          f"{wp.__version__}, {time.strftime('%Y-%m-%d %H:%M')}, load average {load:.1f}", flush=True)
    compile_s = first_calls(wp, cat, scene, device)
    pano, persp = views(args.scale, cat.camera.center)
    points = scene_points(cat, pano[1], scene)
    mirror_points, cop = cat.to_mirror(points), cat.center_in_mirror_frame()
    on_device = wp.array(points, dtype=wp.vec3d, device=device)
    mirror_on_device = wp.array(mirror_points, dtype=wp.vec3d, device=device)
    n = len(points)
    host_project = cat.project(points, device=device, fused=False)
    records, calls = [], []

    def row(job, path, what, count, unit, fn, differs=None):
        records.append(dict(job=job, path=path, io=what, count=count, unit=unit, max_diff_px=differs))
        calls.append(fn)

    def pixel_diff(projection):
        both = projection.valid & host_project.valid
        return float(np.abs(projection.pixels[both] - host_project.pixels[both]).max(initial=0.0))

    row("forward_project", "kernel", "numpy -> numpy", n, "pts",
        lambda: forward_project(mirror_points, cop, cat.mirror, device=device))
    row("forward_project_warp", "kernel", "device", n, "pts",
        lambda: forward_project_warp(mirror_on_device, cop, cat.mirror))
    row("CatadioptricCamera.project", "host", "numpy -> numpy", n, "pts",
        lambda: cat.project(points, device=device, fused=False), 0.0)
    row("CatadioptricCamera.project", "fused", "numpy -> numpy", n, "pts",
        lambda: cat.project(points, device=device), pixel_diff(cat.project(points, device=device)))
    row("CatadioptricCamera.project", "fused", "device", n, "pts", lambda: cat.project_warp(on_device))
    for name, view in ((f"remap_maps {pano[0]}", pano[1]), (f"remap_maps {persp[0]}", persp[1])):
        pixels = view.width * view.height
        old = remap_maps(cat, view, scene, engine=lambda c, p: c.project(p, device=device, fused=False))
        new = remap_maps(cat, view, scene, device=device)
        both = old.valid & new.valid
        diff = float(max(np.abs(old.map_x - new.map_x)[both].max(initial=0.0),
                         np.abs(old.map_y - new.map_y)[both].max(initial=0.0)))
        if not np.array_equal(old.valid, new.valid):
            diff = float("inf")  # validity differs: no number says it
        label = f"{name} {view.width}x{view.height}"
        # (view=view: each lambda keeps this loop's view; a bare name would see the last one when it runs)
        row(label, "host", "numpy -> numpy", pixels, "px",
            lambda view=view: remap_maps(cat, view, scene,
                                         engine=lambda c, p: c.project(p, device=device, fused=False)), 0.0)
        row(label, "fused", "numpy -> numpy", pixels, "px",
            lambda view=view: remap_maps(cat, view, scene, device=device), diff)
        row(label, "fused", "device", pixels, "px",
            lambda view=view: remap_maps_warp(cat, view, scene, device=device))
    interleaved_timings(wp, records, calls, args.repeats)
    forward_rate = records[0]["rate"]
    print(f"\nsame run, {device} ({wp.get_device(device).name}), {time.strftime('%Y-%m-%d')}; first calls: "
          + ", ".join(f"{k} {v:.1f} s" for k, v in compile_s.items()) + f"; {n} points ({pano[1].width}x"
          f"{pano[1].height} scene points); ratio = rate / forward_project numpy -> numpy")
    forward_per_cpu = records[0]["rate_per_cpu_second"]
    print("| job | path | in/out | rate (wall) | ratio | per CPU second | ratio | max diff from host path (px) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in records:
        diff = "" if r["max_diff_px"] is None else f"{r['max_diff_px']:.1e}"
        print(f"| {r['job']} | {r['path']} | {r['io']} | {r['rate']:.3g} {r['unit']}/s | "
              f"{r['rate'] / forward_rate:.2f} | {r['rate_per_cpu_second']:.3g} | "
              f"{r['rate_per_cpu_second'] / forward_per_cpu:.2f} | {diff} |")
    out = args.json or os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                    f"{time.strftime('%Y-%m-%d')}-{device.replace(':', '')}-dense.json")
    with open(out, "w") as handle:
        json.dump(dict(date=time.strftime("%Y-%m-%d %H:%M"), machine=platform.machine(), cores=os.cpu_count(),
                       device=device, device_name=wp.get_device(device).name, warp=wp.__version__,
                       threads=quadproj.core.device.cpu_threads(), load_average=load, scale=args.scale,
                       repeats=args.repeats, first_call_s=compile_s, records=records), handle, indent=1)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
