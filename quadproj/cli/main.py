"""quadproj: exact forward projection through quadric mirrors (non-central catadioptric cameras).

Commands:
  quadproj demo     project a built-in scene through a built-in mirror camera, print a summary, write pictures
  quadproj project  project points (.npy, .csv, .ply) through a camera file to pixels
  quadproj maps     remap (EXR), ST (EXR) or fixed-point (NPZ) maps from a camera file's image to a virtual view
  quadproj render   a camera file's image of an environment (EXR, HDR, PNG, ...) or a coloured point cloud
  quadproj unwarp   resample an image with maps (OpenImageIO st_warp or the Warp sampler)
  quadproj stereo   one image of a mirror rig -> depth map (EXR), coloured point cloud (PLY), depth picture
  quadproj calibrate  checkerboard images + the nominal camera file -> calibrated camera file and a report
  quadproj bench    the benchmark suite: every method on the same ground-truth points -> JSON, Markdown, plots
  quadproj info     versions and the devices Warp sees

Run `quadproj COMMAND --help` for the options of each command. Exit code 2 means bad input, told in one line
("quadproj COMMAND: error: ...") before anything is computed or written.
"""
import argparse
import sys
import time

from ..core.errors import InputError
from .options import count, number, positive


def _demo(args):
    import numpy as np

    import quadproj
    from quadproj.cli.checks import fits_in_memory, output_folder
    from quadproj.cli.demo import DEMO_COP, DEMO_MIRROR, demo_room, reflection_angle_error

    if args.out:
        output_folder(args.out)
    fits_in_memory(f"--points {args.points:,}", {"demo point": args.points})
    device = quadproj.core.device.resolve_device(args.device)
    started = time.perf_counter()
    room = demo_room()
    points, _ = room.point_cloud(args.points)
    mirror = quadproj.Mirror(**DEMO_MIRROR)
    print(f"quadproj demo: {mirror.kind} mirror {mirror.equation()}; camera centre {DEMO_COP} (metres)")
    extent = ", ".join(f"{axis} {low:g}..{high:g}" for axis, low, high in zip("xyz", room.low, room.high))
    print(f"room: {room.describe()} ({extent} m) around the mirror; checkerboard floor; walls labelled "
          "E +X, N +Y, W -X, S -Y")
    print(f"scene: {len(points):,} points spread over the room's floor, walls and ceiling")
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
        from quadproj.cli.demo import print_demo_pictures, write_demo_pictures

        pictures = write_demo_pictures(args.out, device=device, progress=sys.stderr.isatty())
        print_demo_pictures(pictures)
    print(f"demo done in {time.perf_counter() - started:.0f} s")
    return 0


def _info(args):
    import numpy as np

    import quadproj

    wp = quadproj.core.device.warp()
    print(f"quadproj {quadproj.__version__}, warp {wp.__version__}, numpy {np.__version__}, python {sys.version.split()[0]}")
    print("devices: " + ", ".join(str(d) for d in wp.get_devices()))
    print(f"default device: {quadproj.core.device.resolve_device(None)}; CPU threads: {quadproj.core.device.cpu_threads()}")
    return 0


MAPS_EXAMPLES = """examples:
  quadproj maps --camera cam.toml --out pano.exr                        # full panorama of a far scene
  quadproj maps --camera cam.toml --look 0 22.5 --fov 360 135 --width 1024 --height 384 --out pano.exr
  quadproj maps --camera cam.toml --view perspective --look 90 20 --fov 80 --width 640 --height 480 --out side.exr
  quadproj maps --camera cam.toml --view stereographic --focal 150 --scene plane --plane-point 0 0 -4 --out floor.exr
  quadproj maps --camera cam.toml --view perspective --width 640 --height 480 --scene depth --depth range.exr
  quadproj maps --camera cam.toml --format st --out pano_st.exr              # an ST map (OpenImageIO, Nuke)
  quadproj maps --camera cam.toml --format fixed-point --out pano.npz        # cv2.remap's fixed-point maps
then: quadproj unwarp image.png --maps pano.exr --out pano.png
"""

RENDER_EXAMPLES = """examples:
  quadproj render --camera cam.toml --out cata.png                          # the built-in environment
  quadproj render --camera cam.toml --environment studio.exr --radius 8 --out cata.exr
  quadproj render --camera cam.toml --points scan.ply --out cata.png
"""


class _UsageError(InputError):
    """A command line that argparse rejects; ``prog`` is the (sub)command's name ("quadproj maps")."""

    def __init__(self, message, prog):
        super().__init__(f"{message} (see '{prog} --help')")
        self.prog = prog


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise _UsageError(message, self.prog)


def _bench(args):
    """`quadproj bench`: the output folder and the suite's options checked, then the suite."""
    from ..benchmark.options import options_from_args
    from ..benchmark.suite import run_from_args
    from .checks import output_folder

    output_folder(args.out)
    try:
        options = options_from_args(args)
        _runnable_methods(options, named=args.methods is not None)
    except ValueError as exc:  # the suite's option checks raise plain ValueErrors (python -m bench catches them)
        raise InputError(str(exc)) from None
    return run_from_args(args)


def _runnable_methods(options, named):
    """InputError when a method named in --methods (``named``), or every method, cannot run on this machine (no
    CUDA device, a missing package): the suite would skip it and write an empty table."""
    from ..benchmark.suite import selected_methods

    chosen, skipped = selected_methods(options, log=lambda line: None)
    if skipped and (named or not chosen):
        reasons = "; ".join(f"{row['method']}: {row['reason']}" for row in skipped)
        raise InputError(f"--methods: {'no method' if not chosen else 'not every method'} can run here ({reasons})")


def _camera_command(commands, name, examples, **kwargs):
    """A sub-command with examples in its epilog and the required --camera option."""
    import textwrap

    kwargs["description"] = textwrap.fill(kwargs["description"], 100)  # the raw formatter keeps the examples' lines
    command = commands.add_parser(name, formatter_class=argparse.RawDescriptionHelpFormatter, epilog=examples,
                                  **kwargs)
    command.add_argument("--camera", required=True, help="camera file (quadproj TOML; see docs/camera.md)")
    return command


DEVICE_HELP = "'cpu', 'cuda' or 'cuda:N' (default: CUDA if present, else cpu)"


def build_parser():
    from ..core.version import __version__
    from .options import FOV_DEFAULTS, MAPS_DEFAULTS

    parser = _Parser(prog="quadproj", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"quadproj {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = commands.add_parser("demo", help="project a built-in room, print a summary, write pictures",
                               description="Project a labelled 10 x 10 x 6 m room (checkerboard floor) through the "
                                           "built-in hyperbolic mirror camera and print what came out; with --out, "
                                           "write its mirror image, a panorama and a perspective view unwarped "
                                           "from it, and what a pinhole at the camera centre sees, with the "
                                           "difference printed.")
    demo.add_argument("--points", type=count, default=1_000_000, help="number of scene points (default: 1,000,000)")
    demo.add_argument("--device", default=None, help=DEVICE_HELP)
    demo.add_argument("--out", default="quadproj-demo",
                      help="folder for the pictures and maps; '' writes none (default: ./quadproj-demo)")
    demo.set_defaults(run=_demo)
    from .commands import maps_command, project_command, render_command, unwarp_command
    from ..core.rows import DEFAULT_CHUNK_POINTS

    project = commands.add_parser("project", help="points -> pixels through a camera file",
                                  description="Project world points through a catadioptric camera file (TOML), "
                                              "chunk by chunk: a .npy input is memory-mapped and the output "
                                              "written as it comes, so any number of points needs the memory of "
                                              "one chunk.")
    project.add_argument("points",
                         help="points: .npy (N, 3), .csv (x, y, z rows), .ply (ASCII or binary; vertex x, y, z), "
                              ".las / .laz; with --workers / --scheduler also .zarr (an array (N, 3) or a group "
                              "holding 'points')")
    project.add_argument("--camera", required=True, help="camera file (quadproj TOML; see docs/camera.md)")
    project.add_argument("--out", default="pixels.csv",
                         help="pixels, .csv or .npy: columns u, v (pixels), valid (0/1), status; with --workers / "
                              "--scheduler also .zarr: arrays pixels, valid, status, mirror_points (default: "
                              "pixels.csv)")
    project.add_argument("--chunk", type=count, default=DEFAULT_CHUNK_POINTS,
                         help=f"points per chunk, about 200 bytes each (default: {DEFAULT_CHUNK_POINTS:,})")
    project.add_argument("--device", default=None, help=DEVICE_HELP)
    project.add_argument("--workers", type=count, default=None, metavar="N",
                         help="project on a Dask LocalCluster of N worker processes (quadproj[dask]; also reads "
                              ".zarr and .las / .laz block by block and writes .zarr; docs/scale.md) (default: none, one "
                              "process)")
    project.add_argument("--scheduler", default=None, metavar="ADDRESS",
                         help="project on a running Dask cluster, e.g. tcp://head:8786 (as --workers) (default: "
                              "none)")
    project.add_argument("--cuda-workers", type=count, default=None, metavar="N",
                         help="project on a dask-cuda LocalCUDACluster of N workers, one per GPU (quadproj[dask-cuda]; "
                              "as --workers) (default: none)")
    project.set_defaults(run=project_command)
    maps = _camera_command(
        commands, "maps", MAPS_EXAMPLES, help="remap, ST or fixed-point maps to a virtual view",
        description="Maps from a camera file's image to a virtual view centred at the camera's centre (OpenCV remap "
                    "convention: map_x, map_y in source pixels, (0, 0) the centre of the top-left pixel, NaN where "
                    "the view sees no mirror; docs/maps.md). A non-central camera has no single viewpoint, so the "
                    "maps hold for one scene surface: a sphere, a plane, or a range image of the view. An option "
                    "that does nothing for the chosen --view or --scene is refused.")
    maps.add_argument("--view", default="equirectangular",
                      choices=["equirectangular", "cylindrical", "stereographic", "perspective"],
                      help="the virtual view (default: equirectangular)")
    maps.add_argument("--width", type=count, default=1024, help="view width, pixels (default: 1024)")
    maps.add_argument("--height", type=count, default=512, help="view height, pixels (default: 512)")
    look = " ".join(f"{v:g}" for v in MAPS_DEFAULTS["look"])
    maps.add_argument("--look", type=number, nargs=2, default=None, metavar=("AZIMUTH", "ELEVATION"),
                      help="degrees: where the perspective view looks, or the centre of an equirectangular / "
                           f"cylindrical view's field of view (azimuth from world +x towards +y) (default: {look})")
    fovs = "; ".join(f"{view} {h:g} {v:g}" for view, (h, v) in FOV_DEFAULTS.items())
    maps.add_argument("--fov", type=positive, nargs="+", default=None, metavar="DEG",
                      help="field of view, degrees: equirectangular / cylindrical 'H [V]', perspective 'H' "
                           f"(horizontal; instead of --focal) (default: {fovs})")
    maps.add_argument("--focal", type=positive, default=None,
                      help=f"pixels: stereographic, perspective (default: {MAPS_DEFAULTS['focal']:g})")
    maps.add_argument("--scene", default="sphere", choices=["sphere", "plane", "depth"],
                      help="the scene surface (default: sphere)")
    maps.add_argument("--radius", type=positive, default=None,
                      help=f"sphere: radius, metres (default: {MAPS_DEFAULTS['radius']:g}, far away)")
    maps.add_argument("--centre", type=number, nargs=3, default=None, metavar=("X", "Y", "Z"),
                      help="sphere: centre, world metres (default: the camera's centre)")
    maps.add_argument("--plane-point", type=number, nargs=3, default=None, metavar=("X", "Y", "Z"),
                      help="plane: a point on it, world metres (required with --scene plane)")
    normal = " ".join(f"{v:g}" for v in MAPS_DEFAULTS["plane_normal"])
    maps.add_argument("--plane-normal", type=number, nargs=3, default=None, metavar=("X", "Y", "Z"),
                      help=f"plane: its normal, world (default: {normal})")
    maps.add_argument("--depth", default=None, metavar="FILE",
                      help="depth: an image of the view's size (EXR, ...) whose first channel is the distance in "
                           "metres along each view pixel's ray from the camera centre (<= 0, NaN or inf: no scene; "
                           "required with --scene depth)")
    maps.add_argument("--format", default="remap", choices=["remap", "st", "st-nuke", "fixed-point"],
                      help="remap: .exr map_x, map_y, valid (what 'quadproj unwarp' reads); st / st-nuke: .exr ST "
                           "map R = s, G = t, A = valid, t down (OpenImageIO st_warp) / up (Nuke STMap); "
                           "fixed-point: .npz of OpenCV's CV_16SC2 maps xy, fraction, valid (default: remap)")
    maps.add_argument("--out", default=None,
                      help="the maps file: .exr (remap, st, st-nuke) or .npz (fixed-point) (default: maps.exr or "
                           "maps.npz)")
    maps.add_argument("--device", default=None, help=DEVICE_HELP)
    maps.set_defaults(run=maps_command)
    render = _camera_command(
        commands, "render", RENDER_EXAMPLES, help="render an environment or a point cloud through a camera file",
        description="The camera file's image of a scene. An equirectangular environment (longitude -180..180 deg "
                    "left to right, latitude 90..-90 deg top to bottom) is traced backwards from every pixel: at "
                    "infinity, or painted on a sphere of --radius metres about the camera centre. A coloured point "
                    "cloud is projected exactly, one pixel per point, the nearest point winning each pixel. An "
                    "environment file's bit depth is kept where the output format holds it.")
    render.add_argument("--environment", default=None, metavar="FILE",
                        help="equirectangular image (any format OpenImageIO reads), or 'procedural' for the built-in "
                             "test environment (default: procedural, when --points is not given)")
    render.add_argument("--radius", type=positive, default=None,
                        help="environment: sphere radius, metres (default: at infinity)")
    render.add_argument("--points", default=None, metavar="FILE",
                        help="coloured point cloud: .npy / .csv with columns x, y, z, colours..., or .ply (ASCII or "
                             "binary) with vertex x, y, z, red, green, blue (uchar colours are divided by 255) (default: none, an "
                             "environment is rendered)")
    render.add_argument("--background", type=number, default=0.0, help="value of pixels that see nothing (default: 0)")
    render.add_argument("--samples", type=count, default=None,
                        help="rays per pixel side, averaged (supersampling) (default: 2 for an environment, 1 for a "
                             "point cloud)")
    render.add_argument("--out", default="render.png", help="image file; the format follows the name; use .exr to "
                                                            "keep floats (default: render.png)")
    render.add_argument("--device", default=None, help=DEVICE_HELP)
    render.set_defaults(run=render_command)
    unwarp = commands.add_parser("unwarp", help="resample an image with EXR maps",
                                 description="Resample an image (any format OpenImageIO reads) with remap maps from "
                                             "'quadproj maps' (--format remap) or 'quadproj demo'. The image must "
                                             "have the size of the maps' camera image; its bit depth is kept where "
                                             "the output format holds it.")
    unwarp.add_argument("image", help="the camera's image")
    unwarp.add_argument("--maps", required=True, help="maps .exr written by quadproj maps or demo")
    unwarp.add_argument("--out", default="unwarped.png",
                        help="image file; the format follows the name (default: unwarped.png)")
    unwarp.add_argument("--method", default="oiio", choices=["oiio", "warp"],
                        help="oiio: OpenImageIO st_warp on the CPU; warp: the Warp bilinear sampler on --device "
                             "(default: oiio)")
    unwarp.add_argument("--filter", default=None, metavar="NAME",
                        help="oiio: an OpenImageIO filter (box, triangle, gaussian, catmull-rom, lanczos3, mitchell, "
                             "...); warp: bilinear (default: triangle for oiio, bilinear for warp)")
    unwarp.add_argument("--device", default=None, help="--method warp: " + DEVICE_HELP)
    unwarp.set_defaults(run=unwarp_command)
    from .stereo import STEREO_EXAMPLES, add_arguments as add_stereo_arguments, stereo_command

    stereo = _camera_command(commands, "stereo", STEREO_EXAMPLES, help="depth map and point cloud by plane sweeping",
                             description="Plane sweeping through a rig's mirrors (docs/stereo.md): a reference "
                                         "view's depth from one image, by exact projection of every pixel and depth "
                                         "into every mirror; writes depth.exr, points.ply and depth.png in --out.")
    add_stereo_arguments(stereo, DEVICE_HELP)
    stereo.set_defaults(run=stereo_command)
    import textwrap

    from .calibrate import CALIBRATE_EXAMPLES, add_arguments as add_calibrate_arguments, calibrate_command

    calibrate = commands.add_parser(
        "calibrate", help="checkerboard images -> calibrated camera file and report",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=CALIBRATE_EXAMPLES,
        description=textwrap.fill("Calibrate a mirror camera with the exact model (docs/calibration.md): the board's "
                                  "corners detected in each image (OpenCV, directly and through the nominal "
                                  "camera's virtual views), the chosen parameters refined from the nominal design "
                                  "with every board pose, the camera file written with a report folder "
                                  "(summary.txt, residuals.png, uncertainty.png).", 100))
    add_calibrate_arguments(calibrate, DEVICE_HELP)
    calibrate.set_defaults(run=calibrate_command)
    from ..benchmark.options import add_arguments as add_bench_arguments

    bench = commands.add_parser("bench", help="benchmark suite -> bench.json, bench.md, plots",
                                description="Run every projection method on the same ground-truth points of each "
                                            "mirror and camera and write bench.json, bench.md and PNG plots "
                                            "(docs/perf.md explains the columns). A method named in --methods that "
                                            "cannot run here (no CUDA device) is an error.")
    add_bench_arguments(bench)
    bench.set_defaults(run=_bench)
    info = commands.add_parser("info", help="versions and devices")
    info.set_defaults(run=_info)
    return parser


def main(argv=None):
    """Run the quadproj command on ``argv`` (default sys.argv[1:]); returns the exit code. Bad input of any kind
    (an InputError: a rejected command line, an unusable file or option) is one line on stderr and exit code 2;
    other exceptions are bugs and propagate with their traceback."""
    parser = build_parser()
    prog = parser.prog
    try:
        args, extra = parser.parse_known_args(argv)
        prog = parser.prog if args.command is None else f"{parser.prog} {args.command}"
        if extra:  # parse_args would report them as the top-level parser's
            raise _UsageError(f"unrecognized arguments: {' '.join(extra)}", prog)
        if args.command is None:
            parser.print_help()
            return 2
        return args.run(args)
    except _UsageError as exc:
        return _refuse(exc.prog, exc)
    except InputError as exc:
        return _refuse(prog, exc)


def _refuse(prog, exc):
    print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
