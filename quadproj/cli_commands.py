"""The file-based commands of the quadproj CLI (project, maps, unwarp); argument parsing stays in cli.py."""
from pathlib import Path

import numpy as np


def read_points(path):
    """(N, 3) points from .npy, .csv (x, y, z per row; a header row is skipped) or ASCII .ply (vertex x y z)."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        points = np.load(path, allow_pickle=False)
    elif suffix == ".csv":
        try:
            points = np.loadtxt(path, delimiter=",", ndmin=2)
        except ValueError:  # a header row
            points = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    elif suffix == ".ply":
        points = _read_ascii_ply(path)
    else:
        raise ValueError(f"{path}: points must be .npy, .csv or .ply; got '{suffix}'")
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] < 3:
        raise ValueError(f"{path}: points must have shape (N, 3); got {points.shape}")
    return points[:, :3]


def _read_ascii_ply(path):
    with open(path, "rb") as handle:
        header = []
        while True:
            line = handle.readline()
            if not line:
                raise ValueError(f"{path}: PLY header has no end_header")
            line = line.decode("ascii", errors="replace").strip()
            header.append(line)
            if line == "end_header":
                break
        if "format ascii 1.0" not in header:
            raise ValueError(f"{path}: only ASCII PLY files are read (convert binary ones first)")
        count = next(int(h.split()[2]) for h in header if h.startswith("element vertex"))
        names = []
        in_vertex = False
        for h in header:
            if h.startswith("element"):
                in_vertex = h.startswith("element vertex")
            elif h.startswith("property") and in_vertex:
                names.append(h.split()[-1])
        data = np.loadtxt(handle, max_rows=count, ndmin=2)
    return data[:, [names.index("x"), names.index("y"), names.index("z")]]


def project_command(args):
    from .camera_file import load_camera
    from .catadioptric import CatadioptricCamera

    camera = load_camera(args.camera)
    if not isinstance(camera, CatadioptricCamera):
        raise ValueError(f"{args.camera}: project needs a camera with one mirror")
    points = read_points(args.points)
    result = camera.project(points, device=args.device)
    table = np.column_stack([result.pixels, result.valid, result.status])
    out = Path(args.out)
    if out.suffix.lower() == ".npy":
        np.save(out, table)
    elif out.suffix.lower() == ".csv":
        np.savetxt(out, table, delimiter=",", header="u,v,valid,status", comments="", fmt="%.9g")
    else:
        raise ValueError(f"--out must end in .npy or .csv; got '{out.suffix}'")
    print(f"projected {len(points):,} points: {result.valid.mean():.1%} valid; wrote {out} (columns u, v, valid, status)")
    return 0


def _view(args, camera):
    from . import views

    center = camera.camera.center
    if args.view == "equirectangular":
        return views.EquirectangularView(args.width, args.height, center=center)
    if args.view == "cylindrical":
        return views.CylindricalView(args.width, args.height, center=center)
    if args.view == "stereographic":
        return views.StereographicView(args.width, args.height, center=center, f=args.focal)
    K = np.array([[args.focal, 0, (args.width - 1) / 2], [0, args.focal, (args.height - 1) / 2], [0, 0, 1]])
    return views.PerspectiveView(args.width, args.height, center=center, K=K)


def maps_command(args):
    from .camera_file import load_camera
    from .catadioptric import CatadioptricCamera
    from .map_files import write_maps_exr
    from .maps import SceneSphere, remap_maps

    camera = load_camera(args.camera)
    if not isinstance(camera, CatadioptricCamera):
        raise ValueError(f"{args.camera}: maps needs a camera with one mirror")
    view = _view(args, camera)
    maps = remap_maps(camera, view, SceneSphere(args.radius, center=camera.camera.center), device=args.device,
                      progress=True)
    write_maps_exr(args.out, maps, {"camera": str(args.camera), "view": args.view, "size": [args.width, args.height],
                                     "focal_px": args.focal, "scene": {"sphere_radius": args.radius}})
    print(f"wrote {args.out}: {args.view} {args.width} x {args.height}, {maps.valid.mean():.1%} of its pixels "
          f"see the mirror")
    return 0


def unwarp_command(args):
    import OpenImageIO as oiio

    from .map_files import read_maps_exr
    from .unwarp import unwarp

    if not Path(args.image).exists():
        raise ValueError(f"{args.image}: no such file")
    source = oiio.ImageBuf(str(args.image))
    if source.has_error:
        raise ValueError(f"{args.image}: cannot be read ({source.geterror()})")
    image = source.get_pixels(oiio.FLOAT)
    maps, _ = read_maps_exr(args.maps)
    out = unwarp(image, maps, method=args.method, device=args.device)
    if not oiio.ImageBuf(np.ascontiguousarray(out)).write(str(args.out)):
        raise ValueError(f"{args.out}: cannot be written ({oiio.geterror()})")
    print(f"wrote {args.out} ({out.shape[1]} x {out.shape[0]}, {args.method})")
    return 0
