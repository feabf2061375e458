"""Point-cloud files of the CLI (`quadproj project`, `quadproj render --points`) as numpy arrays: .npy, .csv and
.ply (ASCII, binary little- or big-endian, read with plyfile). Every failure is a ValueError that names the file."""
from pathlib import Path

import numpy as np
import plyfile

INTEGER_SCALE = {np.dtype("u1"): 255.0, np.dtype("i1"): 255.0, np.dtype("u2"): 65535.0}
"""PLY colour properties stored as these integer types are divided by these (to [0, 1]); other types are kept."""

XYZ = ("x", "y", "z")
RGB = ("red", "green", "blue")


def read_points(path):
    """(N, 3) float64 points: .npy (N, >= 3), .csv (x, y, z per row; a header row is skipped) or .ply (vertex
    x, y, z)."""
    path = Path(path)
    if path.suffix.lower() == ".ply":
        return _ply_columns(path, XYZ, "")
    data = _read_table(path)
    if data.ndim != 2 or data.shape[1] < 3:
        raise ValueError(f"{path}: points must have shape (N, 3); got {data.shape}")
    return data[:, :3]


def read_coloured_points(path):
    """Points (N, 3) and colours (N, C) float64: .npy / .csv (columns x, y, z, then the colour channels) or .ply
    (vertex x, y, z and red, green, blue; 8-bit colours / 255, 16-bit / 65535, float colours as they are)."""
    path = Path(path)
    if path.suffix.lower() == ".ply":
        columns = _ply_columns(path, XYZ + RGB, " for a render")
        return columns[:, :3], columns[:, 3:]
    data = _read_table(path)
    if data.ndim != 2 or data.shape[1] < 4:
        raise ValueError(f"{path}: a coloured point cloud must have shape (N, 3 + C) (x, y, z, colours); "
                         f"got {data.shape}")
    return data[:, :3], data[:, 3:]


def _read_table(path):
    """(N, K) float64 rows of a .npy or .csv file."""
    suffix = path.suffix.lower()
    if suffix not in (".npy", ".csv"):
        raise ValueError(f"{path}: points must be .npy, .csv or .ply; got '{suffix}'")
    try:
        if suffix == ".npy":
            return np.asarray(np.load(path, allow_pickle=False), dtype=np.float64)
        try:
            return np.loadtxt(path, delimiter=",", ndmin=2)
        except ValueError:  # a header row
            return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except OSError as exc:
        raise _unreadable(path, exc) from None
    except ValueError as exc:
        raise ValueError(f"{path}: not a table of numbers ({exc})") from None


def _ply_columns(path, names, purpose):
    """(N, len(names)) float64 columns of the PLY file's vertex element, colours scaled by INTEGER_SCALE."""
    try:
        ply = plyfile.PlyData.read(str(path))
    except OSError as exc:
        raise _unreadable(path, exc) from None
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a PLY file (its header is not ASCII text)") from None
    except (plyfile.PlyParseError, ValueError) as exc:  # ValueError: what numpy raises on a malformed body
        raise ValueError(f"{path}: not a readable PLY file ({exc})") from None
    if "vertex" not in ply:
        raise ValueError(f"{path}: the PLY file has no vertex element")
    vertex = ply["vertex"]
    present = [p.name for p in vertex.properties]
    missing = [name for name in names if name not in present]
    if missing:
        raise ValueError(f"{path}: the PLY vertices need {', '.join(names)} properties{purpose}; "
                         f"missing {', '.join(missing)}")
    columns = []
    for name in names:
        prop = vertex.ply_property(name)
        if isinstance(prop, plyfile.PlyListProperty):
            raise ValueError(f"{path}: the PLY vertex property '{name}' must be a number, not a list")
        values = np.asarray(vertex[name], dtype=np.float64)
        columns.append(values / INTEGER_SCALE.get(np.dtype(prop.val_dtype), 1.0) if name in RGB else values)
    return np.column_stack(columns)


def _unreadable(path, exc):
    if isinstance(exc, FileNotFoundError):
        return ValueError(f"{path}: no such file")
    return ValueError(f"{path}: cannot be read ({exc.strerror or exc})")
