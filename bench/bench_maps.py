"""Megapixels/s of remap_maps (Warp on the CPU, and on CUDA when present) against the numpy baseline, same pixels.

    python -m bench.bench_maps                                  # full size, CPU (+ cuda:0 when present)
    python -m bench.bench_maps --scale 0.1 --json /tmp/maps.json  # a quick check that it runs
    python -m bench.bench_maps --device cpu cuda:0 --repeats 5

The shipped default camera (800 x 600, hyperbolic mirror); scene: a sphere of 1e4 m about the camera centre. Views
(as the demo's): equirectangular 2048 x 1024, longitude -180..180 deg, latitude -45..90 deg; perspective
1024 x 768, f = 512 px, looking sideways and 20 deg up; ``--scale`` multiplies both sizes (and f). For each view
and device: the first call on a small view is timed apart (kernel compile, or load from ~/.cache/warp), then the
median of ``--repeats`` warm runs of the whole view; numpy (remap_maps(engine=project_numpy), quadproj.reference.baseline on the
CPU) runs ``--numpy-repeats`` times on the same view. Reported: megapixels/s (target pixels, valid or not),
the Warp/numpy ratio, the largest |map difference| in pixels where both are valid, and the pixels whose validity
differs. Results go to bench/results/DATE-DEVICES-maps.json (or --json). Wall time.
"""
import argparse
import json
import os
import platform
import time

from bench.timing import timed


def views(scale, center):
    """(name, view) pairs at ``scale`` of the full sizes."""
    import numpy as np

    from quadproj.views import EquirectangularView, PerspectiveView, look_rotation

    w, h = max(2, round(2048 * scale)), max(2, round(1024 * scale))
    pano = EquirectangularView(w, h, center=center, lat_range=(np.radians(-45.0), np.radians(90.0)))
    w, h, f = max(2, round(1024 * scale)), max(2, round(768 * scale)), 512.0 * scale
    persp = PerspectiveView(w, h, R=look_rotation(0.0, np.radians(20.0)), center=center,
                            K=np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1]]))
    return [("equirectangular", pano), ("perspective", persp)]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", nargs="+", default=None, help="Warp devices (default: cpu, and cuda:0 if present)")
    parser.add_argument("--scale", type=float, default=1.0, help="view sizes times this (default 1: full size)")
    parser.add_argument("--repeats", type=int, default=3, help="warm Warp runs per view and device (median)")
    parser.add_argument("--numpy-repeats", type=int, default=1, help="numpy runs per view (median)")
    parser.add_argument("--json", help="output file (default bench/results/DATE-DEVICES-maps.json)")
    args = parser.parse_args(argv)
    import numpy as np

    import quadproj
    from quadproj.cli.demo import default_camera
    from quadproj.maps import SceneSphere, remap_maps
    from quadproj.reference.baseline_camera import project_numpy
    from quadproj.views import EquirectangularView

    wp = quadproj.core.device.warp()
    devices = args.device or ["cpu"] + [str(d) for d in wp.get_cuda_devices()][:1]
    devices = [quadproj.core.device.resolve_device(d) for d in devices]
    cat = default_camera()
    center = cat.camera.center
    scene = SceneSphere(1e4, center=center)
    print(f"remap_maps, default camera; {platform.machine()}, {os.cpu_count()} cores, CPU threads "
          f"{quadproj.core.device.cpu_threads()}, devices {devices}, {time.strftime('%Y-%m-%d')}")
    first_call = {}
    for device in devices:
        t0 = time.perf_counter()
        remap_maps(cat, EquirectangularView(16, 8, center=center), scene, device=device)
        first_call[device] = time.perf_counter() - t0
        print(f"first call on {device} (compile or cache load): {first_call[device]:.2f} s", flush=True)
    remap_maps(cat, EquirectangularView(16, 8, center=center), scene, engine=project_numpy)
    records = []
    for name, view in views(args.scale, center):
        megapixels = view.width * view.height / 1e6
        t0 = time.perf_counter()
        numpy_maps = remap_maps(cat, view, scene, engine=project_numpy)
        numpy_s = time.perf_counter() - t0  # the numpy maps are slow: one timed run is the reference too
        if args.numpy_repeats > 1:
            numpy_s = timed(lambda: remap_maps(cat, view, scene, engine=project_numpy), args.numpy_repeats)
        for device in devices:
            warp_maps = remap_maps(cat, view, scene, device=device)
            warp_s = timed(lambda: remap_maps(cat, view, scene, device=device), args.repeats)
            both = warp_maps.valid & numpy_maps.valid
            diff = max(float(np.abs(warp_maps.map_x - numpy_maps.map_x)[both].max(initial=0.0)),
                       float(np.abs(warp_maps.map_y - numpy_maps.map_y)[both].max(initial=0.0)))
            record = dict(view=name, width=view.width, height=view.height, device=device,
                          warp_mpix_s=megapixels / warp_s, numpy_mpix_s=megapixels / numpy_s,
                          ratio=numpy_s / warp_s, valid_fraction=float(warp_maps.valid.mean()),
                          max_abs_diff_px=diff, validity_differs=int(np.sum(warp_maps.valid != numpy_maps.valid)),
                          warp_s=warp_s, numpy_s=numpy_s, first_call_s=first_call[device])
            records.append(record)
            print(f"{name:15s} {view.width}x{view.height} {device:7s} warp {record['warp_mpix_s']:.3g} MP/s, "
                  f"numpy {record['numpy_mpix_s']:.3g} MP/s, ratio {record['ratio']:.1f}x, "
                  f"valid {record['valid_fraction']:.1%}, max diff {diff:.1e} px, validity differs "
                  f"{record['validity_differs']}", flush=True)
    out = args.json or os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                    f"{time.strftime('%Y-%m-%d')}-{'-'.join(d.replace(':', '') for d in devices)}"
                                    "-maps.json")
    with open(out, "w") as handle:
        json.dump(dict(date=time.strftime("%Y-%m-%d"), machine=platform.machine(), cores=os.cpu_count(),
                       threads=quadproj.core.device.cpu_threads(), scale=args.scale, repeats=args.repeats,
                       numpy_repeats=args.numpy_repeats, records=records), handle, indent=1)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
