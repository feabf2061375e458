"""What runs on a Dask worker for one block of rows: project it, then pack every field of the result into one
float64 table (one column group per field), so that the fields of a job come from one task per block.

A packed table is exact: float64 fields are copied, int32 status codes and bools are small integers in float64.
"""
from dataclasses import dataclass

import numpy as np

from .device_blocks import (array_module, checked_rows, forward_on_device, on_device, pack_on_device,
                            project_on_device)
from .workers import task_threads


@dataclass(frozen=True)
class Field:
    """One field of a result: its name, the shape of one row's value (() for a scalar) and its dtype."""

    name: str
    row_shape: tuple
    dtype: type

    @property
    def width(self):
        return int(np.prod(self.row_shape, dtype=int))


CAMERA_FIELDS = (Field("pixels", (2,), np.float64), Field("valid", (), np.bool_), Field("status", (), np.int32),
                 Field("mirror_points", (3,), np.float64))
CAMERA_JACOBIANS = (Field("d_pixels_d_points", (2, 3), np.float64),
                    Field("d_pixels_d_params", (2, 24), np.float64))


def forward_fields(all_solutions, jacobians):
    """The fields of a ForwardProjection with these options (K = MAX_SOLUTIONS slots with all_solutions)."""
    from ..core.results import MAX_SOLUTIONS

    slots = (MAX_SOLUTIONS,) if all_solutions else ()
    fields = (Field("mirror_points", slots + (3,), np.float64), Field("valid", slots, np.bool_),
              Field("status", (), np.int32))
    if jacobians:
        fields += tuple(Field(name, (3, 3), np.float64) for name in ("d_m_d_points", "d_m_d_cop", "d_m_d_mirror"))
    return fields


def pack(result, fields):
    """(n, sum of widths) float64: the fields of ``result`` side by side."""
    columns = [np.asarray(getattr(result, field.name)).reshape(-1, field.width) for field in fields]
    return np.concatenate(columns, axis=1).astype(np.float64)


def field_columns(fields):
    """{name: (first column, stop column)} of each field in a packed table."""
    columns, start = {}, 0
    for field in fields:
        columns[field.name] = (start, start + field.width)
        start += field.width
    return columns


def project_block(rows, camera, fields, workers_per_host, options):
    """The packed CatadioptricCamera.project of one block of world points (n, 3); a GPU block (CuPy) stays on
    its GPU and gives a CuPy table (device_blocks.py)."""
    if on_device(rows):
        xp = array_module(rows)
        return pack_on_device(project_on_device(rows, camera, xp), fields, xp)
    result = camera.project(rows, threads=task_threads(workers_per_host, options), **_engine(options))
    return pack(result, fields)


def forward_block(rows, cop, mirror, fields, workers_per_host, options):
    """The packed forward_project of one block of mirror-frame points (n, 3); a GPU block as for
    project_block."""
    from ..engine.forward import forward_project

    if on_device(rows):
        xp = array_module(rows)
        block = forward_on_device(checked_rows(rows, xp, "points"), cop, mirror, xp, options)
        return pack_on_device(block, fields, xp)
    result = forward_project(rows, cop, mirror, threads=task_threads(workers_per_host, options),
                             **_engine(options))
    return pack(result, fields)


def _engine(options):
    """The options that go to quadproj as they are (threads is chosen per worker)."""
    return {name: value for name, value in options.items() if name != "threads"}
