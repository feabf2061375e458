"""quadproj on dask.array: ``project(camera, points)`` and ``forward_project(points, cop, mirror)`` for points
(N, 3) chunked along rows, returning the in-memory result's fields as dask arrays.

Each block of rows is one task (``map_blocks``) that projects the block and packs every field into one float64
table (blocks.py); each field is a slice of that table, so computing several fields together runs each block
once. The camera (or mirror) enters the graph once, as one ``dask.delayed`` key that every block task depends
on: the scheduler ships it to each worker once and the graph grows with the number of blocks only.
"""
from dataclasses import dataclass, fields as dataclass_fields

import numpy as np

from ..core.errors import ShapeError
from .blocks import CAMERA_FIELDS, CAMERA_JACOBIANS, field_columns, forward_block, forward_fields, project_block
from .device_blocks import array_module, check_device_options, on_device
from .workers import workers_per_host


class _LazyFields:
    """The shared part of the dask result types: their fields as a dict, and compute()."""

    def arrays(self):
        """{name: dask array} of the fields that were computed (the Jacobians only when asked)."""
        return {f.name: getattr(self, f.name) for f in dataclass_fields(self) if getattr(self, f.name) is not None}

    def compute(self, **kwargs):
        """The same dataclass with numpy arrays (one dask.compute: each block runs once)."""
        import dask

        names = list(self.arrays())
        values = dask.compute(*self.arrays().values(), **kwargs)
        return type(self)(**dict(zip(names, values)))


@dataclass
class DaskProjection(_LazyFields):
    """``quadproj.dask.project``'s result: the fields of a CatadioptricProjection as lazy dask arrays, chunked
    along rows like the points (pixels (N, 2), valid (N,), status (N,) int32, mirror_points (N, 3) world; with
    jacobians d_pixels_d_points (N, 2, 3), d_pixels_d_params (N, 2, 24)). ``compute()`` gives them as numpy
    arrays, each block projected once."""

    pixels: object
    valid: object
    status: object
    mirror_points: object
    d_pixels_d_points: object = None
    d_pixels_d_params: object = None


@dataclass
class DaskForwardProjection(_LazyFields):
    """``quadproj.dask.forward_project``'s result: a ForwardProjection's fields as dask arrays (mirror_points
    (N, 3) mirror frame, or (N, K, 3) with all_solutions; valid (N,) or (N, K); status (N,) int32; with jacobians
    d_m_d_points, d_m_d_cop, d_m_d_mirror (N, 3, 3))."""

    mirror_points: object
    valid: object
    status: object
    d_m_d_points: object = None
    d_m_d_cop: object = None
    d_m_d_mirror: object = None


def project(camera, points, **options):
    """``camera.project`` (a CatadioptricCamera) of world points ``points``, a dask array (N, 3) chunked along
    rows, as a DaskProjection of dask arrays. ``options`` as for CatadioptricCamera.project (device, jacobians,
    precision, threads; threads default: quadproj.dask.workers). Every option is checked here, before anything
    runs (a bad one is the same ValueError as in process); a block's rows are checked where it runs (NaN and
    inf rows come back invalid, Status.INVALID_POINT, as in process)."""
    import dask

    from ..camera.catadioptric import CatadioptricCamera

    if not isinstance(camera, CatadioptricCamera):
        raise ValueError(f"camera must be a quadproj.CatadioptricCamera; got {type(camera).__name__}")
    points = _row_chunked(points, "points_world")
    camera.project(np.empty((0, 3)), **options)  # every option checked once, in process
    if on_device(points._meta):
        check_device_options(options, "project")
    fields = CAMERA_FIELDS + (CAMERA_JACOBIANS if options.get("jacobians") else ())
    table = _blocks(project_block, points, [dask.delayed(camera, pure=True)], fields, options)
    return DaskProjection(**_unpack(table, fields))


def forward_project(points, cop, mirror, **options):
    """``quadproj.forward_project`` of mirror-frame points ``points``, a dask array (N, 3) chunked along rows, as
    a DaskForwardProjection of dask arrays; ``cop``, ``mirror`` and ``options`` as for forward_project (checked
    here, before anything runs)."""
    import dask

    from ..engine.forward import forward_project as forward_in_process
    from ..engine.parameters import check_cop

    points = _row_chunked(points, "points")
    forward_in_process(np.empty((0, 3)), cop, mirror, **options)
    if on_device(points._meta):
        check_device_options(options, "forward_project")
    fields = forward_fields(options.get("all_solutions", False), options.get("jacobians", False))
    inputs = [check_cop(cop, mirror), dask.delayed(mirror, pure=True)]
    table = _blocks(forward_block, points, inputs, fields, options)
    return DaskForwardProjection(**_unpack(table, fields))


def _row_chunked(points, name):
    """``points`` as a dask array (N, 3) in one column chunk; ValueError for anything else."""
    import dask.array as da

    if not isinstance(points, da.Array):
        raise ValueError(f"{name} must be a dask.array (N, 3) chunked along rows (dask.array.from_array, "
                         f"quadproj.dask.open_points); got {type(points).__name__} (use quadproj's in-memory "
                         "functions for numpy arrays)")
    if points.ndim != 2 or points.shape[1] != 3:
        raise ShapeError(name, "(N, 3)", tuple(points.shape))
    if len(points.chunks[1]) != 1:
        raise ValueError(f"{name} must be chunked along rows only, each block holding all 3 columns; got column "
                         f"chunks {points.chunks[1]} (rechunk with points.rechunk({{1: 3}}))")
    if not (np.issubdtype(points.dtype, np.floating) or np.issubdtype(points.dtype, np.integer)):
        raise ValueError(f"{name} must hold real numbers; got dtype {points.dtype}")
    return points


def _blocks(block_function, points, inputs, fields, options):
    """The packed table (N, width) float64: ``block_function(rows, *inputs, fields, workers per host,
    options)`` on each block of rows; CuPy-backed when the points are (device_blocks.py)."""
    width = sum(field.width for field in fields)
    meta = array_module(points._meta).empty((0, width))
    return points.map_blocks(block_function, *inputs, fields, workers_per_host(), options, dtype=np.float64,
                             chunks=(points.chunks[0], (width,)), meta=meta)


def _unpack(table, fields):
    """{name: dask array of that field} sliced out of the packed table."""
    arrays = {}
    for field in fields:
        start, stop = field_columns(fields)[field.name]
        column = table[:, start:stop]
        shape = (table.shape[0],) + field.row_shape
        column = column[:, 0] if field.row_shape == () else column.reshape(shape)
        arrays[field.name] = column.astype(field.dtype)
    return arrays
