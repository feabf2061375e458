"""The file-based commands of the quadproj CLI (project, maps, render, unwarp); argument parsing stays in main.py,
images and point clouds are read and written by quadproj.io. Each command first checks its output, its options
and files and the memory the job needs (checks.py), then computes, then writes; bad input is an InputError."""
import sys
from pathlib import Path

import numpy as np

from ..core.device import resolve_device
from ..core.errors import InputError
from ..io import image_dtype, read_coloured_points, read_image, write_image
from .checks import fits_in_memory, option_name, output_file, output_image, refuse_inapplicable
from .options import FOV_DEFAULTS, MAPS_APPLIES, MAPS_DEFAULTS


def _catadioptric(path, command):
    from ..camera.files import load_camera
    from ..camera.catadioptric import CatadioptricCamera
    from ..engine.parameters import check_cop

    camera = load_camera(path)
    if not isinstance(camera, CatadioptricCamera):
        raise InputError(f"{path}: {command} needs a camera with one mirror")
    try:  # a file may hold such a camera; it cannot project
        check_cop(camera.center_in_mirror_frame(), camera.mirror)
    except ValueError:
        raise InputError(f"{path}: the camera's centre lies on its mirror's surface") from None
    return camera


def project_command(args):
    """`quadproj project`: points -> pixels, streamed chunk by chunk (project_stream.py)."""
    from .project_dask import check_suffixes, cluster_output, on_cluster, project_on_cluster
    from .project_stream import check_points, open_points, project_to_file

    check_suffixes(args)
    if on_cluster(args):
        out = cluster_output(args.out)
        camera = _catadioptric(args.camera, "project")
        count, valid = project_on_cluster(camera, args, out, resolve_device(args.device))
        print(f"projected {count:,} points on Dask: {valid / count:.1%} valid; wrote {out}")
        return 0
    out = output_file(args.out, (".npy", ".csv"))
    camera = _catadioptric(args.camera, "project")
    device = resolve_device(args.device)
    points = open_points(args.points)
    chunk = min(args.chunk, len(points))
    fits_in_memory(f"{args.points} ({len(points):,} points, in chunks of {chunk:,})", {"projected point": chunk})
    check_points(args.points, points, chunk)
    valid = project_to_file(camera, points, out, chunk, progress=sys.stderr.isatty(), device=device)
    print(f"projected {len(points):,} points: {valid / len(points):.1%} valid; wrote {out} (columns u, v, valid, "
          "status)")
    return 0


def _or_default(args, name):
    """The value of a `quadproj maps` option that applies: the given one, else MAPS_DEFAULTS'."""
    value = getattr(args, name)
    return MAPS_DEFAULTS[name] if value is None else value


def _view(args, camera):
    """The target view of `quadproj maps`, centred at the camera's centre."""
    from ..maps import views

    center = camera.camera.center
    if args.view == "stereographic":
        return views.StereographicView(args.width, args.height, center=center, f=_or_default(args, "focal"))
    azimuth, elevation = np.radians(_or_default(args, "look"))
    if args.view == "perspective":
        return views.PerspectiveView(args.width, args.height, R=views.look_rotation(azimuth, elevation),
                                     center=center, K=_perspective_K(args))
    fov = list(FOV_DEFAULTS[args.view] if args.fov is None else args.fov)
    if len(fov) not in (1, 2):
        raise InputError(f"--fov takes one or two positive angles in degrees; got {args.fov}")
    width, height = np.radians(fov + [FOV_DEFAULTS[args.view][1]] * (2 - len(fov)))
    if width > 2 * np.pi + 1e-12:
        raise InputError(f"--fov: the horizontal field of view is at most 360 degrees; got {fov[0]:g}")
    lon = (-azimuth - width / 2, -azimuth + width / 2)  # a panorama's longitude is -azimuth (docs/conventions.md)
    low, high = elevation - height / 2, elevation + height / 2
    if args.view == "cylindrical":
        if not (-np.pi / 2 < low and high < np.pi / 2):
            raise InputError("cylindrical view: --look elevation +- half the vertical --fov must stay within "
                             f"(-90, 90) degrees; got {np.degrees(low):g}..{np.degrees(high):g}")
        return views.CylindricalView(args.width, args.height, center=center, lon_range=lon,
                                     tan_range=(np.tan(low), np.tan(high)))
    if not (-np.pi / 2 - 1e-12 <= low and high <= np.pi / 2 + 1e-12):
        raise InputError("equirectangular view: --look elevation +- half the vertical --fov must stay within "
                         f"-90..90 degrees; got {np.degrees(low):g}..{np.degrees(high):g}")
    return views.EquirectangularView(args.width, args.height, center=center, lon_range=lon,
                                     lat_range=(max(low, -np.pi / 2), min(high, np.pi / 2)))


def _perspective_K(args):
    """K (3, 3) of the perspective view: from --fov H (degrees) or --focal (pixels), the centre in the middle."""
    if args.fov is not None and args.focal is not None:
        raise InputError("perspective view: give --fov or --focal, not both (--fov H sets the focal length)")
    focal = _or_default(args, "focal")
    if args.fov is not None:
        if len(args.fov) != 1 or args.fov[0] >= 180:
            raise InputError(f"perspective view: --fov takes one horizontal angle below 180 degrees; got {args.fov}")
        focal = args.width / 2 / np.tan(np.radians(args.fov[0]) / 2)
    return np.array([[focal, 0, (args.width - 1) / 2], [0, focal, (args.height - 1) / 2], [0, 0, 1]])


def _scene(args, camera, view):
    """The scene surface of `quadproj maps` and its description for the map file."""
    from ..maps.remap import SceneRange, ScenePlane, SceneSphere

    if args.scene == "sphere":
        centre = camera.camera.center if args.centre is None else args.centre
        radius = _or_default(args, "radius")
        return SceneSphere(radius, center=centre), {"sphere_radius": radius,
                                                     "sphere_centre": np.asarray(centre, float).tolist()}
    if args.scene == "plane":
        if args.plane_point is None:
            raise InputError("--scene plane needs --plane-point X Y Z (and --plane-normal, default 0 0 1)")
        normal = _or_default(args, "plane_normal")
        if not any(normal):
            raise InputError("--plane-normal must not be 0 0 0")
        plane = ScenePlane(args.plane_point, normal)
        return plane, {"plane_point": plane.point.tolist(), "plane_normal": plane.normal.tolist()}
    if args.depth is None:
        raise InputError("--scene depth needs --depth FILE (a range image of the target view, e.g. EXR)")
    depth = read_image(args.depth, np.float32, what="image of ranges")[..., 0].astype(np.float64)
    if depth.shape != (view.height, view.width):
        raise InputError(f"{args.depth}: the depth image must be {view.width} x {view.height} (the view's --width x "
                         f"--height); got {depth.shape[1]} x {depth.shape[0]}")
    return SceneRange(depth), {"depth_file": str(args.depth)}


def maps_command(args):
    """`quadproj maps`: maps of a camera file's image to a virtual view, written in --format (map_formats.py)."""
    from ..maps.remap import remap_maps
    from .map_formats import SUFFIXES, write_maps

    out = output_file(args.out or "maps" + SUFFIXES[args.format][0], SUFFIXES[args.format])
    for chooser, applies in MAPS_APPLIES.items():
        refuse_inapplicable(args, chooser, applies)
    fits_in_memory(f"--width {args.width:,} x --height {args.height:,}", {"maps pixel": args.width * args.height})
    camera = _catadioptric(args.camera, "maps")
    view = _view(args, camera)
    scene, description = _scene(args, camera, view)
    device = resolve_device(args.device)
    maps = remap_maps(camera, view, scene, device=device, progress=True)
    source_size = (camera.camera.width, camera.camera.height)
    given = {name: getattr(args, name) for name in ("look", "fov", "focal") if getattr(args, name) is not None}
    write_maps(out, args.format, maps, source_size, {"camera": str(args.camera), "view": args.view,
                                                     "size": [args.width, args.height], "view_options": given,
                                                     "scene": description})
    print(f"wrote {out} ({args.format} maps of a {source_size[0]} x {source_size[1]} source image): {args.view} "
          f"{args.width} x {args.height}, {args.scene} scene, {maps.valid.mean():.1%} of its pixels see the mirror")
    return 0


def render_command(args):
    """`quadproj render`: the camera file's image of an environment or a coloured point cloud."""
    from ..maps.render import procedural_environment, render_environment, render_point_cloud

    if args.points is not None and args.environment is not None:
        raise InputError("give either --environment or --points, not both")
    if args.points is not None and args.radius is not None:
        raise InputError("--radius does nothing for a point cloud (--points); it places an --environment")
    out = output_image(args.out)
    camera = _catadioptric(args.camera, "render")
    pixels = camera.camera.width * camera.camera.height
    image_size = f"{args.camera}'s {camera.camera.width:,} x {camera.camera.height:,} image"
    device = resolve_device(args.device)
    samples = {} if args.samples is None else {"samples": args.samples}  # else each render's own default
    source = None  # the image whose bit depth the render keeps (an environment file)
    if args.points is not None:
        cells = pixels * (args.samples or 1) ** 2  # the z-buffer's cells: samples x samples a pixel
        fits_in_memory(image_size, {"camera pixel of a point render": cells})
        points, colours = read_coloured_points(args.points)
        fits_in_memory(f"{image_size} of {args.points} ({len(points):,} points)",
                       {"camera pixel of a point render": cells, "rendered point": len(points)})
        image = render_point_cloud(camera, points, colours, background=args.background, device=device,
                                   progress=True, **samples)
        what = f"{len(points):,} points"
    else:
        fits_in_memory(image_size, {"camera pixel of an environment render": pixels})
        name = args.environment or "procedural"
        source = None if name == "procedural" else name
        env = procedural_environment(2048, 1024) if source is None else read_image(source, np.float32,
                                                                                    what="environment")
        image = render_environment(camera, env, radius=args.radius, background=args.background, device=device,
                                   **samples)
        what = f"environment {name}" + ("" if args.radius is None else f" on a sphere of {args.radius:g} m")
    write_image(out, image, dtype=None if source is None else image_dtype(source, "environment"))
    print(f"wrote {out}: {image.shape[1]} x {image.shape[0]}, {what}")
    return 0


WARP_FILTER = "bilinear"
OIIO_DEFAULT_FILTER = "triangle"


def _unwarp_filter(args):
    """The --filter of `quadproj unwarp`: one of OpenImageIO's filters for --method oiio (default triangle, the
    bilinear-like tent), bilinear for --method warp (its only one)."""
    if args.method == "warp":
        if args.filter not in (None, WARP_FILTER):
            raise InputError(f"--filter {args.filter}: --method warp samples {WARP_FILTER} only (OpenImageIO's "
                             "filters need --method oiio)")
        return WARP_FILTER
    import OpenImageIO as oiio

    names = oiio.get_string_attribute("filter_list").split(";")
    name = args.filter or OIIO_DEFAULT_FILTER
    if name not in names:
        raise InputError(f"--filter {name}: --method oiio takes one of OpenImageIO's filters: {', '.join(names)}")
    return name


def _check_source_size(args, image, description):
    """InputError when the image is not the size the maps were made for; False where the file records no size (an
    older file: nothing to check), else True."""
    from ..maps.exr_files import source_size

    height, width = image.shape[:2]
    expected = source_size(description, args.maps)
    if expected is not None and tuple(expected) != (width, height):
        raise InputError(f"{args.image}: the maps {args.maps} sample a {expected[0]} x {expected[1]} source image "
                         f"(their camera's); this image is {width} x {height}")
    return expected is not None


def unwarp_command(args):
    """`quadproj unwarp`: resample an image with a map file of `quadproj maps` (--format remap)."""
    from ..maps.exr_files import read_maps_exr
    from ..maps.unwarp import unwarp

    out = output_image(args.out)
    if args.method == "oiio" and args.device is not None:
        raise InputError(f"{option_name('device')} does nothing for --method oiio (it runs on the CPU); it applies "
                         "to --method warp")
    filtername = _unwarp_filter(args)
    device = resolve_device(args.device) if args.method == "warp" else None
    image = read_image(args.image, np.float32)
    maps, description = read_maps_exr(args.maps)
    checked = _check_source_size(args, image, description)
    height, width = maps.valid.shape
    fits_in_memory(f"{args.maps}'s {width:,} x {height:,} maps of a {image.shape[2]}-channel image",
                   {"unwarped pixel and channel": width * height * image.shape[2]})
    result = unwarp(image, maps, method=args.method, filtername=filtername, device=device)
    write_image(out, result, dtype=image_dtype(args.image))  # the input's bit depth
    print(f"wrote {out} ({result.shape[1]} x {result.shape[0]}, {args.method}, {filtername} filter)"
          + ("" if checked else f"; {args.maps} records no source image size (an older file), so the image's was not "
                                "checked"))
    return 0
