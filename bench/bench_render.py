"""Dense renders on the device against the host paths they replaced, same inputs, same run.

    python -m bench.bench_render                     # --device cuda when present, else cpu; full size
    python -m bench.bench_render --device cpu --scale 0.5 --repeats 3

Camera: the shipped default (800 x 600, hyperbolic mirror; ``--scale`` multiplies its image size and focal length).
Jobs, each timed three ways: "device" (inputs already on the device, results left there: the engine functions of
quadproj/engine/render.py), "numpy" (the public function, numpy in and out), "host path" (quadproj.maps.
render_reference: numpy around one kernel a tile, as before; the same device):
- render_environment: a 2048 x 1024 procedural environment at infinity, 2 x 2 rays a pixel; megapixels/s;
- ray_map: every pixel's reflected ray; megapixels/s;
- render_point_cloud: 1e6 points on a 6 m sphere about the camera (``--points``); million points/s;
- reproject_depth: a 1-megapixel range image (equirectangular 1448 x 724 x scale^2, of the demo room, seen from
  0.3, -0.2, -1.0 m) with its colours into maps and a catadioptric image; frames/s. Its host path is
  remap_maps(SceneRange) then render_point_cloud_host of the same points; "device" starts from the points on the
  device (depth_points, host numpy, is outside the timing).
The first call of each job (kernel compile or load from the cache) runs on a tiny input and is reported apart;
then the median of ``--repeats`` warm runs (wp.synchronize() around each). The table is printed last; JSON to
bench/results/DATE-DEVICE-render.json (or --json).
"""
import json
import os
import platform
import time

from bench.timing import first_and_warm, gpu_bench_parser, start_device, timed


def scaled_camera(scale):
    """The default camera with its image size and focal lengths times ``scale``."""
    from quadproj import CatadioptricCamera, PinholeCamera
    from quadproj.cli.demo import default_camera

    cat = default_camera()
    pin = cat.camera
    K = pin.K.copy()
    K[:2] *= scale
    small = PinholeCamera(K, max(2, round(pin.width * scale)), max(2, round(pin.height * scale)), dist=pin.dist,
                          R=pin.R, t=pin.t)
    return CatadioptricCamera(cat.mirror, small, cat.mirror_R, cat.mirror_t)


def jobs(cat, tiny, device, args):
    """(name, unit, count, first_call, device_call, numpy_call, host_call) of each job."""
    import numpy as np

    from quadproj.engine.render import device_array, ray_map_warp, render_environment_warp, splat_points
    from quadproj.maps import SceneRange, depth_points, ray_map, remap_maps, reproject_depth
    from quadproj.maps.environment import subpixel_offsets
    from quadproj.maps.remap import _tile_rows
    from quadproj.maps.render_reference import ray_map_host, render_environment_host, render_point_cloud_host
    from quadproj.maps.room import Room
    from quadproj.render import environment_point_cloud, procedural_environment, render_environment
    from quadproj.render import render_point_cloud
    from quadproj.views import EquirectangularView

    wp = quadproj_warp()
    env = procedural_environment(2048, 1024)
    env_device = wp.array(env, dtype=wp.float32, device=device)
    pixels = cat.camera.width * cat.camera.height / 1e6
    rows = _tile_rows(None, cat.camera.width, device)
    offsets, black = subpixel_offsets(2), np.zeros(3, np.float32)
    yield ("render_environment", "MP/s", pixels,
           lambda: render_environment(tiny, env, device=device),
           lambda: render_environment_warp(cat, env_device, offsets, black, None, device, rows),
           lambda: render_environment(cat, env, device=device),
           lambda: render_environment_host(cat, env, device=device))
    yield ("ray_map", "MP/s", pixels, lambda: ray_map(tiny, device=device),
           lambda: ray_map_warp(cat, (0.0, 0.0), device, rows),
           lambda: ray_map(cat, device=device), lambda: ray_map_host(cat, device=device))
    points, colours = environment_point_cloud(env, args.points, 6.0, center=cat.camera.center)
    points_device, colours_device = device_array(points, device, "vec3d"), device_array(colours, device, "float32")
    yield ("render_point_cloud", "Mpts/s", args.points / 1e6,
           lambda: render_point_cloud(tiny, points[:100], colours[:100], device=device),
           lambda: splat_points(cat, [(points_device, colours_device)], 1, 3, black, device),
           lambda: render_point_cloud(cat, points, colours, device=device),
           lambda: render_point_cloud_host(cat, points, colours, device=device))
    room = Room()
    view = EquirectangularView(round(1448 * args.scale), round(724 * args.scale), center=(0.3, -0.2, -1.0))
    directions, _ = view.directions(view.pixel_grid(np.arange(view.height)))
    depth = room.distance(view.center, directions).reshape(view.height, view.width)
    frame_points = depth_points(view, depth)
    frame_colours = room.colours(frame_points)
    image = frame_colours.reshape(view.height, view.width, 3)
    frame_device = device_array(frame_points, device, "vec3d")
    frame_colours_device = device_array(frame_colours, device, "float32")
    small = EquirectangularView(16, 8, center=view.center)

    def host_reprojection():
        remap_maps(cat, view, SceneRange(depth), device=device)
        render_point_cloud_host(cat, frame_points, frame_colours, device=device)

    yield ("reproject_depth", "frames/s", 1.0,
           lambda: reproject_depth(tiny, small, np.ones((8, 16)), np.ones((8, 16, 3)), device=device),
           lambda: splat_points(cat, [(frame_device, frame_colours_device)], 1, 3, black, device),
           lambda: reproject_depth(cat, view, depth, image, device=device), host_reprojection)


def quadproj_warp():
    import quadproj

    return quadproj.core.device.warp()


def main(argv=None):
    parser = gpu_bench_parser(__doc__)
    parser.set_defaults(device=None)
    parser.add_argument("--scale", type=float, default=1.0, help="camera image and depth frame sizes times this")
    parser.add_argument("--points", type=int, default=1_000_000, help="points of the point-cloud render")
    parser.add_argument("--repeats", type=int, default=3, help="warm runs per way (median)")
    parser.add_argument("--json", help="output file (default bench/results/DATE-DEVICE-render.json)")
    args = parser.parse_args(argv)
    wp, device = start_device(args.device)
    import quadproj

    cat, tiny = scaled_camera(args.scale), scaled_camera(0.02)
    print(f"{platform.machine()}, {os.cpu_count()} cores, CPU threads {quadproj.core.device.cpu_threads()}, "
          f"load {os.getloadavg()[0]:.1f}, camera {cat.camera.width} x {cat.camera.height}", flush=True)
    records = []
    for name, unit, count, first, on_device, from_numpy, host in jobs(cat, tiny, device, args):
        first_s, device_s = first_and_warm(wp, first, on_device)
        numpy_s = timed(from_numpy, args.repeats)
        host_s = timed(host, max(1, args.repeats // 2))
        record = dict(job=name, unit=unit, count=count, first_call_s=first_s, device=count / device_s,
                      numpy=count / numpy_s, host_path=count / host_s, device_s=device_s, numpy_s=numpy_s,
                      host_path_s=host_s)
        records.append(record)
        print(f"{name}: first call {first_s:.2f} s; device {record['device']:.3g}, numpy {record['numpy']:.3g}, "
              f"host path {record['host_path']:.3g} {unit}", flush=True)
    out = args.json or os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                    f"{time.strftime('%Y-%m-%d')}-{device.replace(':', '')}-render.json")
    with open(out, "w") as handle:
        json.dump(dict(date=time.strftime("%Y-%m-%d"), device=device, device_name=wp.get_device(device).name,
                       machine=platform.machine(), cores=os.cpu_count(), load=os.getloadavg()[0], scale=args.scale,
                       repeats=args.repeats, records=records), handle, indent=1)
    print(f"wrote {out}\n")
    print(f"| job ({device}, {cat.camera.width} x {cat.camera.height}) | unit | device-resident | numpy in/out | "
          f"host path (before) | numpy / host path | first call s |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for r in records:
        print(f"| {r['job']} | {r['unit']} | {r['device']:.3g} | {r['numpy']:.3g} | {r['host_path']:.3g} | "
              f"{r['numpy'] / r['host_path']:.1f}x | {r['first_call_s']:.2f} |")


if __name__ == "__main__":
    main()
