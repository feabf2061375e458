"""Remap maps of a huge view as dask arrays of tiles: ``remap_maps(camera, view, scene)`` gives map_x, map_y,
valid (and status, where the in-memory RemapMaps has it), each (H, W) chunked in tiles of whole rows, every tile
made by the in-memory quadproj.maps.remap_maps on a window of the view's rows, so the maps equal the in-memory
ones bit for bit. The camera, view and scene enter the graph once (a range image travels as tiles).

Writing: ``write_zarr`` (quadproj.dask.points) writes every field, each tile by the worker that made it;
``write_maps_exr`` writes the EXR map file of quadproj.maps.exr_files from here, tiles top to bottom, a few in
flight: an EXR file has one writer, which needs its scanlines in order, so the tiles travel to this process (never
the whole map).
"""
from dataclasses import dataclass, fields as dataclass_fields

import numpy as np

from ..core.errors import as_positive_int
from .arrays import _LazyFields

DEFAULT_TILE_PIXELS = 1 << 22
"""Pixels per tile when tile_rows is not given (about 55 MB of a worker's memory while it is made)."""


@dataclass
class ViewWindow:
    """Rows first_row .. first_row + height - 1 and columns first_column .. first_column + width - 1 of ``view``,
    as a view of its own: its pixel (u, v) is the view's (first_column + u, first_row + v), with the view's
    directions and centre. What one tile of the dask maps runs the in-memory remap_maps on."""

    view: object
    first_row: int
    height: int
    first_column: int = 0
    width: int = None

    def __post_init__(self):
        if self.width is None:
            self.width = self.view.width - self.first_column

    @property
    def center(self):
        return self.view.center

    @property
    def R(self):
        return self.view.R

    def pixel_grid(self, rows):
        """(len(rows) * width, 2) the view's pixel coordinates of whole rows of the window."""
        u, v = np.meshgrid(np.arange(self.first_column, self.first_column + self.width, dtype=np.float64),
                           np.asarray(rows, dtype=np.float64) + self.first_row)
        return np.column_stack([u.ravel(), v.ravel()])

    def directions(self, pixels):
        return self.view.directions(pixels)


@dataclass
class DaskRemapMaps(_LazyFields):
    """``quadproj.dask.remap_maps``'s result: map_x, map_y (H, W) float32 (cv2.remap convention, NaN where
    invalid), valid (H, W) bool, and status (H, W) int32 where the in-memory RemapMaps has it, as dask arrays in
    tiles of whole rows. ``compute()`` gives the in-memory RemapMaps."""

    map_x: object
    map_y: object
    valid: object
    status: object = None

    def compute(self, **kwargs):
        from ..maps.remap import RemapMaps

        computed = super().compute(**kwargs)
        return RemapMaps(**{name: value for name, value in vars(computed).items() if value is not None})


def remap_maps(camera, view, scene, *, tile_rows=None, device=None, **options):
    """quadproj.maps.remap_maps of ``camera``, ``view``, ``scene`` as a DaskRemapMaps in tiles of ``tile_rows``
    whole rows (default: about 4 million pixels a tile), each made where it is computed on ``device``;
    ``options`` (engine) as for the in-memory function. A SceneRange's range image may be a dask array (read tile
    by tile where each tile is made) or a numpy one. Every argument is checked here, before anything runs."""
    import dask
    import dask.array as da

    from ..maps.remap import SceneRange

    tile_rows = _tile_rows(tile_rows, view)
    ranges = _range_tiles(scene, view, tile_rows) if isinstance(scene, SceneRange) else None
    names, dtypes = _fields(camera, view, scene, device, options)
    shared = [dask.delayed(value, pure=True) for value in (camera, view, None if ranges is not None else scene)]
    tiles = []
    for index, first in enumerate(range(0, view.height, tile_rows)):
        rows = min(tile_rows, view.height - first)
        tile_scene = shared[2] if ranges is None else ranges[index]
        tile = dask.delayed(_tile, nout=len(names), pure=True)(*shared[:2], tile_scene, first, rows, names,
                                                                dict(options, device=device))
        tiles.append([da.from_delayed(tile[i], (rows, view.width), dtypes[i]) for i in range(len(names))])
    return DaskRemapMaps(**{name: da.concatenate([tile[i] for tile in tiles]) for i, name in enumerate(names)})


def _tile_rows(tile_rows, view):
    if not hasattr(view, "directions") or not hasattr(view, "height"):
        raise ValueError(f"view must be one of the quadproj.maps.views classes; got {type(view).__name__}")
    if tile_rows is None:
        return max(1, min(view.height, DEFAULT_TILE_PIXELS // view.width))
    return as_positive_int(tile_rows, "tile_rows")


def _range_tiles(scene, view, tile_rows):
    """The range image as one delayed (tile_rows, W) block per tile; ValueError when its shape is not the view's
    (the in-memory message)."""
    import dask.array as da

    image = scene.range_image
    if np.shape(image) != (view.height, view.width):
        raise ValueError(f"range_image must have the view's shape ({view.height}, {view.width}); "
                         f"got {np.shape(image)}")
    image = image if isinstance(image, da.Array) else da.from_array(np.asarray(image))
    return list(image.rechunk((tile_rows, -1)).to_delayed()[:, 0])


def _fields(camera, view, scene, device, options):
    """(names, dtypes) of the in-memory RemapMaps' array fields, from the maps of the view's top-left pixel made
    here (which checks camera, scene and options as the in-memory call does; the device is checked by name)."""
    from ..core.device import resolve_device
    from ..maps.remap import SceneRange, remap_maps as remap_in_memory

    resolve_device(device)
    if isinstance(scene, SceneRange):
        scene = SceneRange(np.asarray(scene.range_image[:1, :1], dtype=np.float64))
    corner = remap_in_memory(camera, ViewWindow(view, 0, 1, 0, 1), scene, device="cpu", **options)
    present = [f.name for f in dataclass_fields(corner) if getattr(corner, f.name) is not None]
    return present, [getattr(corner, name).dtype for name in present]


def _tile(camera, view, scene, first_row, rows, names, options):
    """The fields ``names`` of the in-memory maps of rows first_row .. first_row + rows - 1 (on a worker)."""
    from ..maps.remap import SceneRange, remap_maps as remap_in_memory

    if not hasattr(scene, "distance"):  # a block of the range image
        scene = SceneRange(np.asarray(scene, dtype=np.float64))
    maps = remap_in_memory(camera, ViewWindow(view, first_row, rows), scene, **options)
    return tuple(getattr(maps, name) for name in names)


def write_maps_exr(path, maps, description=None, source_size=None, tiles_in_flight=4):
    """Write a DaskRemapMaps to the EXR map file of quadproj.maps.exr_files.write_maps_exr (the same file,
    read back by read_maps_exr), tiles computed ``tiles_in_flight`` at a time (on the current client, if any)
    and written here as scanlines top to bottom: memory here is bounded by those tiles."""
    import dask

    from ..maps.exr_files import CHANNELS, MapFileError, maps_attributes, maps_pixels, open_exr
    from ..maps.remap import RemapMaps

    if not isinstance(maps, DaskRemapMaps):
        raise ValueError(f"maps must be a quadproj.dask.DaskRemapMaps; got {type(maps).__name__}")
    tiles_in_flight = as_positive_int(tiles_in_flight, "tiles_in_flight")
    height, width = maps.map_x.shape
    attributes = maps_attributes(description, source_size)
    blocks = [[array.to_delayed()[i, 0] for array in (maps.map_x, maps.map_y, maps.valid)]
              for i in range(len(maps.map_x.chunks[0]))]
    out = open_exr(path, width, height, CHANNELS, attributes)
    first, ok = 0, True
    try:
        for start in range(0, len(blocks), tiles_in_flight):
            for map_x, map_y, valid in dask.compute(*blocks[start:start + tiles_in_flight]):
                pixels = np.ascontiguousarray(maps_pixels(RemapMaps(map_x, map_y, valid)))
                ok = ok and out.write_scanlines(first, first + len(map_x), 0, pixels)
                first += len(map_x)
    finally:
        out.close()
    if not ok:
        raise MapFileError(f"{path}: writing failed")
