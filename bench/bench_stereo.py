"""Plane sweep through a mirror rig: projected samples/s (pixels x depths x mirrors) and seconds per depth map of
quadproj.stereo.plane_sweep (Warp, any device), against a straightforward Python loop over the depths with the
public rig API (CatadioptricRig.project, numpy sampling and ZNCC) on the same problem.

    python -m bench.bench_stereo                          # CPU: 96 x 72 view, 64 depths, four mirror balls
    python -m bench.bench_stereo --device cuda:0 --width 640 --height 480 --depths 128 --loop-depths 0
    python -m bench.bench_stereo --scale 0.5 --repeats 1  # a quick check that it runs

The rig and scene are those of tests/test_stereo.py (quadproj.stereo.rigs.four_balls at 640 x 480, the tilted
wall and ball rendered by backward tracing; --rig hyperboloids for the three off-axis hyperbolic mirrors). The
first sweep (a 4 x 3 view: kernel compile or load from ~/.cache/warp) is timed apart; then the median of
--repeats warm sweeps of the whole view (Warp synchronised). The loop runs --loop-depths of the depths (all by
default; 0 skips it) and its time is scaled to all of them; it runs in the same process right after the sweep,
so the ratio compares the two under the same load. Printed last: a table; --json writes the numbers.
Wall time and the process's CPU seconds (os.times, all threads: on a shared machine the CPU-second ratio is the
steadier figure); note the machine's load.
"""
import argparse
import json
import os
import statistics
import time



def wall_and_cpu(fn, repeats):
    """(median wall seconds, median process CPU seconds, user + system of all threads) of ``repeats`` calls."""
    walls, cpus = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), os.times()
        fn()
        c1 = os.times()
        walls.append(time.perf_counter() - t0)
        cpus.append(c1.user + c1.system - c0.user - c0.system)
    return statistics.median(walls), statistics.median(cpus)


def loop_sweep(rig, grey, view, depths, window=5):
    """The loop baseline: per depth, the scene points -> rig.project (all mirrors) -> bilinear grey samples
    (numpy) -> 1 - mean ZNCC over mirror pairs in a window x window patch; returns the cost (h * w, D)."""
    import numpy as np
    from numpy.lib.stride_tricks import sliding_window_view

    from quadproj.stereo.sweep import bilinear_colours
    from quadproj.stereo.view_rays import depth_rays

    rays, _ = depth_rays(view)
    half = window // 2
    cost = np.full((len(rays), len(depths)), np.nan)
    for d, depth in enumerate(depths):
        projection = rig.project(view.center + depth * rays)
        samples = np.full((len(rays), len(rig.mirrors)), np.nan)
        for m in range(len(rig.mirrors)):
            ok = projection.valid[m]
            samples[ok, m] = bilinear_colours(grey[..., None], projection.pixels[m, ok])[:, 0]
        patches = sliding_window_view(np.pad(samples.reshape(view.height, view.width, -1),
                                             ((half, half), (half, half), (0, 0)), constant_values=np.nan),
                                      (window, window), axis=(0, 1)).reshape(view.height * view.width, -1,
                                                                             window * window)
        scores = []
        for i in range(len(rig.mirrors)):
            for j in range(i + 1, len(rig.mirrors)):
                a, b = patches[:, i], patches[:, j]
                both = np.isfinite(a) & np.isfinite(b)
                n = both.sum(axis=1)
                a, b = np.where(both, a, 0.0), np.where(both, b, 0.0)
                with np.errstate(invalid="ignore", divide="ignore"):
                    ma, mb = a.sum(1) / n, b.sum(1) / n
                    cov = (a * b).sum(1) / n - ma * mb
                    score = cov / np.sqrt(((a * a).sum(1) / n - ma ** 2) * ((b * b).sum(1) / n - mb ** 2))
                scores.append(np.where(n >= (window * window + 1) // 2, score, np.nan))
        with np.errstate(invalid="ignore"):
            cost[:, d] = 1.0 - np.nanmean(np.stack(scores), axis=0)
    return cost


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cpu", help="Warp device: cpu, cuda, cuda:N (default cpu)")
    parser.add_argument("--rig", default="balls", choices=["balls", "hyperboloids"])
    parser.add_argument("--width", type=int, default=96, help="reference view width, pixels (default 96)")
    parser.add_argument("--height", type=int, default=72, help="reference view height (default 72)")
    parser.add_argument("--depths", type=int, default=64, help="depths swept (default 64)")
    parser.add_argument("--scale", type=float, default=1.0, help="view size times this")
    parser.add_argument("--repeats", type=int, default=3, help="warm sweeps (median)")
    parser.add_argument("--loop-depths", type=int, default=None,
                        help="depths the Python loop runs (default all; 0: no loop), scaled to all")
    parser.add_argument("--json", default=None, help="write the numbers here")
    args = parser.parse_args(argv)
    import numpy as np

    from quadproj.core.device import resolve_device, warp
    from quadproj.stereo import plane_sweep, rigs, scenes
    from quadproj.stereo.sweep import grey as grey_of

    wp = warp()
    device = resolve_device(args.device)
    make = rigs.four_balls if args.rig == "balls" else rigs.off_axis_hyperboloids
    rig = make(width=640, height=480, focal=440.0)
    width, height = max(4, round(args.width * args.scale)), max(3, round(args.height * args.scale))
    view = rigs.view_behind(rig, width=width, height=height)
    scene = scenes.tilted_wall_and_ball(view.center, view.R[2])
    t0 = time.perf_counter()
    image = scene.render(rig, samples=2, device=device)
    render_s = time.perf_counter() - t0
    depths = 1.0 / np.linspace(1 / 0.5, 1 / 2.0, args.depths)

    t0 = time.perf_counter()
    plane_sweep(rig, image, rigs.view_behind(rig, width=4, height=3), depths[:8], device=device)
    wp.synchronize()
    first_s = time.perf_counter() - t0

    def sweep():
        result = plane_sweep(rig, image, view, depths, device=device)
        wp.synchronize()
        return result

    result = sweep()
    sweep_s, sweep_cpu_s = wall_and_cpu(sweep, args.repeats)
    samples = width * height * len(depths) * len(rig.mirrors)
    truth = scene.depth(view)
    errors = np.abs(result.depth - truth)[result.valid] / truth[result.valid]
    row = dict(device=device, rig=args.rig, view=f"{width}x{height}", depths=len(depths), mirrors=len(rig.mirrors),
               samples=samples, first_s=first_s, sweep_s=sweep_s, sweep_cpu_s=sweep_cpu_s,
               samples_per_s=samples / sweep_s,
               kept=float(result.valid.mean()), median_error=float(np.median(errors)), render_s=render_s,
               threads=os.environ.get("QUADPROJ_THREADS") or os.cpu_count(), load=os.getloadavg()[0])
    loop_depths = len(depths) if args.loop_depths is None else args.loop_depths
    if loop_depths:
        grey = grey_of(image[None])[0]
        chosen = depths[np.linspace(0, len(depths) - 1, loop_depths).round().astype(int)]
        loop_s, loop_cpu_s = wall_and_cpu(lambda: loop_sweep(rig, grey, view, chosen), 1)
        loop_s, loop_cpu_s = loop_s * len(depths) / loop_depths, loop_cpu_s * len(depths) / loop_depths
        row.update(loop_s=loop_s, loop_cpu_s=loop_cpu_s, speedup=loop_s / sweep_s,
                   cpu_speedup=loop_cpu_s / sweep_cpu_s, loop_depths=loop_depths)
    row["load_end"] = os.getloadavg()[0]
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(row, handle, indent=2)
    print(f"\nplane sweep, {args.rig}: view {row['view']}, {row['depths']} depths, {row['mirrors']} mirrors "
          f"({samples:.3g} samples); render {render_s:.1f} s; load average {row['load']:.1f} at the start, "
          f"{row['load_end']:.1f} at the end")
    print("| device | first call (s) | s per depth map (CPU s) | samples/s | kept | median rel. error "
          "| Python loop (s) (CPU s) | speed-up wall | speed-up CPU s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    loop = f"{row['loop_s']:.2f} ({row['loop_cpu_s']:.2f})" if loop_depths else "not run"
    speedup = f"{row['speedup']:.1f}x | {row['cpu_speedup']:.1f}x" if loop_depths else " | "
    print(f"| {device} | {first_s:.1f} | {sweep_s:.3f} ({sweep_cpu_s:.3f}) | {row['samples_per_s']:.3g} "
          f"| {row['kept']:.1%} | {row['median_error']:.2%} | {loop} | {speedup} |")


if __name__ == "__main__":
    main()
