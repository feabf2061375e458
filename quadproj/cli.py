"""quadproj: exact forward projection through quadric mirrors (non-central catadioptric cameras).

Commands:
  quadproj demo     project a built-in scene through a built-in mirror camera, print a summary, write pictures
  quadproj project  project points (.npy, .csv, .ply) through a camera file to pixels
  quadproj maps     remap maps (EXR) from a camera file's image to a virtual view
  quadproj unwarp   resample an image with maps (OpenImageIO st_warp or the Warp sampler)
  quadproj bench    the benchmark suite: every method on the same ground-truth points -> JSON, Markdown, plots
  quadproj info     versions and the devices Warp sees

Run `quadproj COMMAND --help` for the options of each command. Exit code 2 means bad input.
"""
import argparse
import sys
import time


def _demo(args):
    import numpy as np

    import quadproj
    from quadproj.demo import DEMO_COP, DEMO_MIRROR, demo_scene, reflection_angle_error

    device = quadproj.device.resolve_device(args.device)
    points = demo_scene(args.points)
    mirror = quadproj.Mirror(**DEMO_MIRROR)
    print(f"quadproj demo: {mirror.kind} mirror {mirror.equation()}; camera centre {DEMO_COP} (metres)")
    print(f"scene: {len(points):,} points on the floor, walls and ceiling of a 10 x 10 x 4 room around the mirror")
    t0 = time.perf_counter()
    quadproj.forward_project(points[:16], DEMO_COP, mirror, device=device)
    load = time.perf_counter() - t0
    t0 = time.perf_counter()
    result = quadproj.forward_project(points, DEMO_COP, mirror, device=device)
    seconds = time.perf_counter() - t0
    print(f"projected on {device} in {seconds:.2f} s ({len(points) / seconds:,.0f} points/s); "
          f"first call (kernel compile or cache load) {load:.2f} s")
    counts = np.bincount(result.status, minlength=len(quadproj.Status))
    print(f"valid: {result.valid.mean():.1%}; the others:")
    for status in quadproj.Status:
        if status != quadproj.Status.VALID and counts[status]:
            print(f"  {status.name:20s} {counts[status] / len(points):6.1%}")
    error = reflection_angle_error(result.mirror_points[result.valid], points[result.valid], DEMO_COP, mirror)
    print(f"law of reflection on the valid points: max |angle in - angle out| = {error:.1e} rad")
    if args.out:
        from quadproj.demo import write_demo_pictures

        for path in write_demo_pictures(args.out, device=device, progress=sys.stderr.isatty()):
            print(f"wrote {path}")
    return 0


def _info(args):
    import numpy as np

    import quadproj

    wp = quadproj.device.warp()
    print(f"quadproj {quadproj.__version__}, warp {wp.__version__}, numpy {np.__version__}, python {sys.version.split()[0]}")
    print("devices: " + ", ".join(str(d) for d in wp.get_devices()))
    print(f"default device: {quadproj.device.resolve_device(None)}; CPU threads: {quadproj.device.cpu_threads()}")
    return 0


def build_parser():
    parser = argparse.ArgumentParser(prog="quadproj", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = commands.add_parser("demo", help="project a built-in scene and print a summary",
                               description="Project a procedurally generated room through the built-in hyperbolic "
                                           "mirror camera and print what came out.")
    demo.add_argument("--points", type=int, default=1_000_000, help="number of scene points (default 1,000,000)")
    demo.add_argument("--device", default=None, help="'cpu', 'cuda', 'cuda:N' (default: CUDA if present, else cpu)")
    demo.add_argument("--out", default="quadproj-demo",
                      help="folder for the pictures and maps (default ./quadproj-demo; '' writes none)")
    demo.set_defaults(run=_demo)
    from .cli_commands import maps_command, project_command, unwarp_command

    project = commands.add_parser("project", help="points -> pixels through a camera file",
                                  description="Project world points through a catadioptric camera file (TOML).")
    project.add_argument("points", help="points: .npy (N, 3), .csv (x, y, z rows) or ASCII .ply")
    project.add_argument("--camera", required=True, help="camera file (quadproj TOML; see docs/camera.md)")
    project.add_argument("--out", default="pixels.csv", help="pixels .csv or .npy: columns u, v, valid, status")
    project.add_argument("--device", default=None, help="'cpu', 'cuda', 'cuda:N'")
    project.set_defaults(run=project_command)
    maps = commands.add_parser("maps", help="remap maps to a virtual view, as EXR",
                               description="Maps from a camera file's image to a virtual view centred at the camera, "
                                           "for a scene sphere of --radius metres around it (OpenCV remap convention).")
    maps.add_argument("--camera", required=True, help="camera file (quadproj TOML)")
    maps.add_argument("--view", default="equirectangular",
                      choices=["equirectangular", "cylindrical", "stereographic", "perspective"])
    maps.add_argument("--width", type=int, default=1024)
    maps.add_argument("--height", type=int, default=512)
    maps.add_argument("--focal", type=float, default=300.0, help="pixels (perspective, stereographic)")
    maps.add_argument("--radius", type=float, default=1e4, help="scene sphere radius, metres")
    maps.add_argument("--out", default="maps.exr")
    maps.add_argument("--device", default=None)
    maps.set_defaults(run=maps_command)
    unwarp = commands.add_parser("unwarp", help="resample an image with EXR maps",
                                 description="Resample an image (any format OpenImageIO reads) with maps from "
                                             "'quadproj maps'.")
    unwarp.add_argument("image")
    unwarp.add_argument("--maps", required=True, help="maps .exr written by quadproj maps or demo")
    unwarp.add_argument("--out", default="unwarped.png")
    unwarp.add_argument("--method", default="oiio", choices=["oiio", "warp"])
    unwarp.add_argument("--device", default=None)
    unwarp.set_defaults(run=unwarp_command)
    from .benchmark import add_arguments as add_bench_arguments
    from .benchmark import run_from_args as bench_command

    bench = commands.add_parser("bench", help="benchmark suite -> bench.json, bench.md, plots",
                                description="Run every projection method on the same ground-truth points of each "
                                            "mirror and camera and write bench.json, bench.md and PNG plots "
                                            "(docs/perf.md explains the columns).")
    add_bench_arguments(bench)
    bench.set_defaults(run=bench_command)
    info = commands.add_parser("info", help="versions and devices")
    info.set_defaults(run=_info)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    if args.command == "demo" and args.points < 1:
        print("quadproj: error: --points must be at least 1", file=sys.stderr)
        return 2
    try:
        return args.run(args)
    except ValueError as exc:  # user errors: one line, exit code 2
        print(f"quadproj: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
