"""quadproj past one process: projection of dask arrays of points on a dask.distributed cluster (or dask's local
schedulers), point clouds streamed from .npy, Zarr and LAS / LAZ, results streamed to Zarr. Needs the extra
``pip install 'quadproj[dask]'``; docs/scale.md shows how to run it on a cluster.

- ``project(camera, points)`` / ``forward_project(points, cop, mirror)``: arrays.py
- ``open_points(path)``, ``write_zarr(result, path)``: points.py
- ``remap_maps(camera, view, scene)`` in tiles of rows, ``write_maps_exr``: maps.py
- ``start_client(workers=N | scheduler=ADDRESS)``, threads per task, ``WarpWarmup``: workers.py, cluster.py
"""
from .arrays import DaskForwardProjection, DaskProjection, forward_project, project
from .cluster import start_client
from .maps import DaskRemapMaps, ViewWindow, remap_maps, write_maps_exr
from .points import first_infinite_row, open_points, write_zarr
from .workers import WarpWarmup, peak_memory, task_threads

__all__ = ["DaskForwardProjection", "DaskProjection", "DaskRemapMaps", "ViewWindow", "WarpWarmup",
           "first_infinite_row", "forward_project", "open_points", "peak_memory", "project", "remap_maps",
           "start_client", "task_threads", "write_maps_exr", "write_zarr"]
