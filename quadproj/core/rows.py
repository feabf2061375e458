"""Bounded-memory access to big point arrays: the rows of an (N, 3) array-like in chunks, never all at once.

Any array that slices cheaply works: a numpy array, a ``numpy.memmap`` / ``np.load(..., mmap_mode="r")`` of a
.npy file, a Zarr or HDF5 dataset. Each chunk is checked and converted on its own (quadproj.core.errors), so a
float32 file is not copied whole to float64.
"""
import numpy as np

from .errors import ShapeError, as_positive_int

DEFAULT_CHUNK_POINTS = 1 << 18
"""Rows per chunk of the *_chunks functions: with Jacobians a CatadioptricCamera chunk peaks at about 3.5 kB a
point (1e8 points, 2^20-point chunks: 3.97 GiB peak RSS, 2026-12-16), so 2^18 points keep it near 1 GB."""


def row_chunks(points, chunk_points=DEFAULT_CHUNK_POINTS, name="points"):
    """Yield (start, stop, rows) over ``points`` (N, 3) in chunks of ``chunk_points`` rows; ``rows`` is the
    slice itself (convert it with as_points). Raises ShapeError before the first chunk for a wrong shape."""
    chunk_points = as_positive_int(chunk_points, "chunk_points")
    shape = getattr(points, "shape", None)
    if shape is None:
        points = np.asarray(points)
        shape = points.shape
    if len(shape) != 2 or shape[1] != 3:
        raise ShapeError(name, "(N, 3)", tuple(shape))
    for start in range(0, shape[0], chunk_points):
        stop = min(start + chunk_points, shape[0])
        yield start, stop, points[start:stop]
