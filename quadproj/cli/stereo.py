"""`quadproj stereo`: one image of a mirror rig -> a depth map (EXR), a coloured point cloud (PLY) and a depth
picture (PNG) of a reference view, by plane sweeping (quadproj.stereo.plane_sweep; docs/stereo.md)."""
from pathlib import Path

import numpy as np

from ..core.errors import InputError

STEREO_EXAMPLES = """examples:
  quadproj stereo rig.png --camera rig.toml --depths 0.5:3:64 --out depth/
  quadproj stereo rig.png --camera rig.toml --view perspective --look 0 -90 --fov 70 --width 160 --height 120 \\
      --centre 0 0 0.6 --depths 0.5:3:96 --window 7 --out depth/
  quadproj stereo rig.exr --camera rig.toml --view equirectangular --fov 360 90 --depths 1:10:128 --out pano/
"""


def add_arguments(command, device_help):
    """The options of `quadproj stereo` (``command`` has --camera already)."""
    from .options import count, number, positive

    command.add_argument("image", help="the rig's image (any OpenImageIO format), the camera file's size")
    command.add_argument("--view", default="perspective", choices=["perspective", "equirectangular"],
                         help="the reference view (default: perspective)")
    command.add_argument("--width", type=count, default=128, help="view width, pixels (default: 128)")
    command.add_argument("--height", type=count, default=96, help="view height, pixels (default: 96)")
    command.add_argument("--look", type=number, nargs=2, default=(0.0, -90.0), metavar=("AZIMUTH", "ELEVATION"),
                         help="degrees: where the view looks (azimuth from world +x towards +y, elevation up) "
                              "(default: 0 -90, world -z)")
    command.add_argument("--fov", type=positive, nargs="+", default=None, metavar="DEG",
                         help="field of view, degrees: perspective 'H', equirectangular 'H V' (default: perspective 60, "
                              "equirectangular 360 90)")
    command.add_argument("--centre", type=number, nargs=3, default=None, metavar=("X", "Y", "Z"),
                         help="the view's centre, world metres (default: the mirrors' centroid)")
    command.add_argument("--depths", required=True, metavar="A:B:N",
                         help="N depths from A to B metres, even in inverse depth (z in the view for a perspective "
                              "view, distance from its centre for a panorama)")
    command.add_argument("--window", type=count, default=5, help="odd side of the cost window, pixels (default: 5)")
    command.add_argument("--cost", default="zncc", choices=["zncc", "variance"], help="the cost (default: zncc)")
    command.add_argument("--out", default="stereo", help="output folder (default: ./stereo)")
    command.add_argument("--device", default=None, help=device_help)


def parse_depths(text):
    """"A:B:N" -> N depths from A to B, evenly spaced in 1/depth (equal steps of disparity)."""
    parts = text.split(":")
    try:
        near, far, n = float(parts[0]), float(parts[1]), int(parts[2])
        if len(parts) != 3:
            raise ValueError
    except (ValueError, IndexError):
        raise InputError(f"--depths must be A:B:N (metres, metres, a count); got {text!r}") from None
    if not (np.isfinite(near) and np.isfinite(far) and 0 < near < far) or n < 3:
        raise InputError(f"--depths A:B:N needs 0 < A < B and N >= 3; got {text!r}")
    return 1.0 / np.linspace(1.0 / near, 1.0 / far, n)


def reference_view(args, rig):
    """The reference view of the options, centred at --centre or the mirrors' centroid."""
    from ..maps import views

    center = np.mean([camera.mirror_t for camera in rig.mirrors], axis=0) if args.centre is None else args.centre
    azimuth, elevation = np.radians(args.look)
    if args.view == "perspective":
        fov = [60.0] if args.fov is None else list(args.fov)
        if len(fov) != 1 or fov[0] >= 180:
            raise InputError(f"perspective view: --fov takes one horizontal angle below 180 degrees; got {fov}")
        focal = args.width / 2 / np.tan(np.radians(fov[0]) / 2)
        K = np.array([[focal, 0, (args.width - 1) / 2], [0, focal, (args.height - 1) / 2], [0, 0, 1]])
        return views.PerspectiveView(args.width, args.height, R=views.look_rotation(azimuth, elevation),
                                     center=center, K=K)
    fov = [360.0, 90.0] if args.fov is None else list(args.fov)
    if len(fov) != 2 or fov[0] > 360 or fov[1] > 180:
        raise InputError(f"equirectangular view: --fov takes 'H V' degrees, H <= 360, V <= 180; got {fov}")
    h, v = np.radians(fov)
    low, high = max(elevation - v / 2, -np.pi / 2), min(elevation + v / 2, np.pi / 2)
    return views.EquirectangularView(args.width, args.height, center=center,
                                     lon_range=(-azimuth - h / 2, -azimuth + h / 2), lat_range=(low, high))


def stereo_command(args):
    """Run `quadproj stereo`; exit code 0."""
    from ..camera.files import load_camera
    from ..camera.rig import CatadioptricRig
    from ..io.images import read_image
    from ..stereo import plane_sweep
    from ..stereo.outputs import depth_picture, write_depth_exr, write_point_cloud

    depths = parse_depths(args.depths)
    if args.window % 2 == 0:
        raise InputError(f"--window must be odd; got {args.window}")
    rig = load_camera(args.camera)
    if not isinstance(rig, CatadioptricRig) or len(rig.mirrors) < 2:
        raise InputError(f"{args.camera}: stereo needs a rig of two or more mirrors (a [[mirrors]] list)")
    image = read_image(args.image, np.float32)
    if image.shape[:2] != (rig.camera.height, rig.camera.width):
        raise InputError(f"{args.image}: {image.shape[1]} x {image.shape[0]} pixels; the camera file's image is "
                         f"{rig.camera.width} x {rig.camera.height}")
    view = reference_view(args, rig)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = plane_sweep(rig, image, view, depths, window=args.window, cost=args.cost, device=args.device,
                         progress=True)
    write_depth_exr(out / "depth.exr", result, view)
    points = write_point_cloud(out / "points.ply", result)
    depth_picture(out / "depth.png", result.depth, title=f"depth ({result.valid.mean():.0%} determined)",
                  vmin=depths[0], vmax=depths[-1])
    print(f"{view.width} x {view.height} pixels, {len(depths)} depths {depths[0]:g}..{depths[-1]:g} m, "
          f"{len(rig.mirrors)} mirrors: {result.valid.mean():.1%} determined; wrote {out / 'depth.exr'}, "
          f"{out / 'points.ply'} ({points} points), {out / 'depth.png'}")
    return 0
