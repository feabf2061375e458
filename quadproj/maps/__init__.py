"""Dense work on a camera's image: remap maps to virtual views (remap.py, views.py), ray maps, forward lookup
tables (lut.py), resampling (unwarp.py), synthetic renders (render.py) and EXR map files (exr_files.py).

``quadproj.maps`` itself is the remap API (as before the subpackage existed): remap_maps, ray_map, the scene
surfaces, st_map and fixed-point maps.
"""
from .remap import (CPU_TILE_ROWS, GPU_TILE_PIXELS, INTER_BITS, RayMap, RemapMaps, SceneRange, ScenePlane,
                    SceneSphere, ray_map, remap_maps, remap_maps_warp, st_map, to_fixed_point)
from .reproject import DepthReprojection, depth_points, reproject_depth

__all__ = ["remap_maps", "remap_maps_warp", "RemapMaps", "ray_map", "RayMap", "SceneSphere", "ScenePlane", "SceneRange",
           "st_map", "to_fixed_point", "INTER_BITS", "CPU_TILE_ROWS", "GPU_TILE_PIXELS", "reproject_depth",
           "DepthReprojection", "depth_points"]
