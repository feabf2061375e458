"""Host side of the fused dense kernels (kernels/dense_project.py): CatadioptricCamera.project and remap maps
as one launch per chunk or tile, their inputs checked once per call, their results left on the device (Warp
arrays) or copied into numpy arrays.

A camera argument is a quadproj.CatadioptricCamera; a view one of quadproj.maps.views; a scene a SceneSphere,
ScenePlane or SceneRange (duck-typed by their fields: the engine does not import the maps layer).
"""
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.device import warp
from ..core.tables import SOLVER_NAMES
from .camera import PARAMETER_COUNT, catadioptric_parameters
from .chunks import run_in_chunks
from .forward import check_solver
from .parameters import check_cop, fast_path_side, projection_parameters
from .transfer import Field, Job, copy_into, copy_rows, run_job, run_pipelined

PROJECT_OUTPUTS = ("pixels", "mirror_points", "valid", "status")
MAP_OUTPUTS = ("map_x", "map_y", "valid", "status")


@dataclass
class CameraArguments:
    """A camera's kernel arguments: the pinhole and poses (CatadioptricParameters), the mirror and COP
    (ProjectionParameters, with the fast path where forward_project would take it), the image size, the
    solver code."""

    camera: Any
    params: Any
    width: float
    height: float
    solver: int

    def inputs(self):
        """The kernel inputs after the points (dense_project_kernel) or the scene (remap_tile_kernel)."""
        return [self.camera, self.params, self.width, self.height, self.solver]


def camera_arguments(camera, solver="aberth"):
    """The CameraArguments of a CatadioptricCamera, the COP checked as forward_project checks it."""
    check_solver(solver)
    cop = check_cop(camera.center_in_mirror_frame(), camera.mirror)
    params = projection_parameters(cop, camera.mirror, fast_path_side(camera.mirror, cop, None))
    pinhole = camera.camera
    return CameraArguments(catadioptric_parameters(camera), params, float(pinhole.width), float(pinhole.height),
                           SOLVER_NAMES[solver])


def project_device(points, camera, *, jacobians=False, solver="aberth", threads=None, block_dim=256):
    """CatadioptricCamera.project on a Warp array of world points (N,) vec3d, results on its device: a dict of
    Warp arrays pixels (N,) vec2d (NaN where invalid), mirror_points (N,) vec3d (world), valid (N,) uint8,
    status (N,) int32; with ``jacobians`` also d_pixels_d_points (N,) 2x3 and d_pixels_d_params (N, 24) vec2d
    (columns: quadproj.camera.catadioptric.PARAMETER_NAMES), NaN in the rows that are not valid. On the CPU
    slices of the points run on ``threads`` threads."""
    args = camera_arguments(camera, solver)
    out = _project_outputs(points.shape[0], points.device, jacobians)
    _run_device(lambda a, b, dev: _launch_project(points, args, out, a, b, jacobians, block_dim),
                points.shape[0], str(points.device), threads)
    return out


def project_numpy_io(points, camera, device, *, jacobians=False, solver="aberth", threads=None):
    """CatadioptricCamera.project of checked float64 world points (N, 3) on ``device`` (resolved): a dict of
    numpy arrays pixels (N, 2), mirror_points (N, 3), valid (N,) bool, status (N,) int32, with ``jacobians``
    d_pixels_d_points (N, 2, 3) and d_pixels_d_params (N, 2, 24). Pipelined chunks on a GPU, slices on CPU
    threads (engine.transfer.run_job)."""
    args = camera_arguments(camera, solver)
    n = len(points)
    host = dict(pixels=np.empty((n, 2)), mirror_points=np.empty((n, 3)), valid=np.empty(n, dtype=bool),
                status=np.empty(n, dtype=np.int32))
    if jacobians:
        host.update(d_pixels_d_points=np.empty((n, 2, 3)), d_pixels_d_params=np.empty((n, PARAMETER_COUNT, 2)))

    if n:
        run_job(project_job(points, host, args, jacobians), n, device, threads)
    if jacobians:
        host["d_pixels_d_params"] = np.transpose(host["d_pixels_d_params"], (0, 2, 1))
    return host


def project_job(points, host, args, jacobians):
    """The engine.transfer Job of dense_project_kernel (and the Jacobian launches): checked world ``points``
    (N, 3) in, the numpy arrays of ``host`` (names of _project_outputs; d_pixels_d_params as (N, 24, 2)) out."""
    wp = warp()
    from ..kernels.camera import mat23d

    outputs = [Field("pixels", wp.vec2d), Field("mirror_points", wp.vec3d), Field("valid", wp.uint8),
               Field("status", wp.int32)]
    if jacobians:
        outputs += [Field("d_pixels_d_points", mat23d), Field("d_pixels_d_params", wp.vec2d, (PARAMETER_COUNT,))]
    scratch = tuple(Field(f"mirror_jacobian_{i}", wp.mat33d, (), jacobians) for i in range(3))

    def launch(arrays, n, start):
        out = {f.name: arrays[f.name] for f in outputs}
        out["mirror_jacobians"] = [arrays[f.name] for f in scratch]
        _launch_project(arrays["points"], args, out, 0, n, jacobians, 256)

    return Job(inputs=(Field("points", wp.vec3d),), outputs=tuple(outputs), scratch=scratch,
               fill=copy_rows(dict(points=points)), launch=launch, finish=copy_into(host), layout="project")


def _project_outputs(n, device, jacobians):
    """Empty Warp outputs of dense_project_kernel for n points (Jacobian arrays of one row unless asked)."""
    wp = warp()
    from ..kernels.camera import mat23d

    rows = n if jacobians else 1
    out = dict(pixels=wp.empty(n, dtype=wp.vec2d, device=device), mirror_points=wp.empty(n, dtype=wp.vec3d,
               device=device), valid=wp.empty(n, dtype=wp.uint8, device=device),
               status=wp.empty(n, dtype=wp.int32, device=device),
               mirror_jacobians=[wp.empty(rows, dtype=wp.mat33d, device=device) for _ in range(3)])
    if jacobians:
        out.update(d_pixels_d_points=wp.empty(n, dtype=mat23d, device=device),
                   d_pixels_d_params=wp.empty((n, PARAMETER_COUNT), dtype=wp.vec2d, device=device))
    return out


def _launch_project(points, args, out, start, stop, jacobians, block_dim):
    """dense_project_kernel on points[start:stop] into out[...][start:stop]; with ``jacobians`` then
    pixel_jacobians_kernel (kernels/camera.py) and the NaN of the invalid rows, on the same device."""
    wp = warp()
    from ..kernels.camera import pixel_jacobians_kernel
    from ..kernels.dense_project import dense_project_kernel, nan_invalid_jacobians_kernel

    if stop <= start:
        return
    dev = points.device
    rows = slice(start, stop)
    jac = [a[rows] if jacobians else a for a in out["mirror_jacobians"]]
    wp.launch(dense_project_kernel, dim=stop - start, inputs=[points[rows]] + args.inputs() + [int(jacobians)],
              outputs=[out[name][rows] for name in PROJECT_OUTPUTS] + jac, device=dev, block_dim=block_dim)
    if jacobians:
        d_points, d_params = out["d_pixels_d_points"][rows], out["d_pixels_d_params"][rows]
        wp.launch(pixel_jacobians_kernel, dim=stop - start,
                  inputs=[out["mirror_points"][rows], points[rows]] + jac + [args.camera],
                  outputs=[d_points, d_params], device=dev, block_dim=block_dim)
        wp.launch(nan_invalid_jacobians_kernel, dim=stop - start, inputs=[out["valid"][rows]],
                  outputs=[d_points, d_params], device=dev, block_dim=block_dim)


def _run_device(run, count, device, threads):
    """run(start, stop, device) over [0, count): one launch on a GPU (the arrays are there already), slices on
    CPU threads (engine.chunks)."""
    if count == 0:
        return
    if device != "cpu":
        run(0, count, device)
        return
    run_in_chunks(run, count, "cpu", threads)


def view_parameters(view):
    """The kernels' ViewParameters of a quadproj.maps.views view (by class name: the maps layer is above)."""
    wp = warp()
    from ..kernels import views as kv

    kinds = dict(PerspectiveView=kv.VIEW_PERSPECTIVE, EquirectangularView=kv.VIEW_EQUIRECTANGULAR,
                 CylindricalView=kv.VIEW_CYLINDRICAL, StereographicView=kv.VIEW_STEREOGRAPHIC)
    kind = kinds.get(type(view).__name__)
    if kind is None:
        raise ValueError(f"view must be one of {sorted(kinds)}; got {type(view).__name__}")
    params = kv.ViewParameters()
    params.kind, params.width, params.height = int(kind), int(view.width), int(view.height)
    params.R, params.center = wp.mat33d(*np.asarray(view.R, dtype=np.float64).ravel()), wp.vec3d(*view.center)
    params.K_inv = wp.mat33d(*(np.linalg.inv(view.K).ravel() if hasattr(view, "K") else np.zeros(9)))
    params.horizontal = wp.vec2d(*[float(v) for v in getattr(view, "lon_range", (0.0, 0.0))])
    vertical = getattr(view, "lat_range", getattr(view, "tan_range", (0.0, 0.0)))
    params.vertical = wp.vec2d(*[float(v) for v in vertical])
    params.f = float(getattr(view, "f", 0.0))
    return params


def scene_arguments(scene, view, device):
    """(SceneParameters, range image (H, W) float64 Warp array on ``device``, or a (1, 1) placeholder) of a
    SceneSphere, ScenePlane or SceneRange. A range image already on ``device`` (a Warp array, DLPack or
    __cuda_array_interface__ producer of float64) is used in place."""
    wp = warp()
    from ..kernels import scenes as ks

    params = ks.SceneParameters()
    range_image = None
    name = type(scene).__name__
    if name == "SceneSphere":
        params.kind, params.center, params.radius = int(ks.SCENE_SPHERE), wp.vec3d(*scene.center), scene.radius
    elif name == "ScenePlane":
        params.kind, params.point, params.normal = int(ks.SCENE_PLANE), wp.vec3d(*scene.point), \
            wp.vec3d(*scene.normal)
    elif name == "SceneRange":
        params.kind = int(ks.SCENE_RANGE)
        range_image = _range_on_device(scene.range_image, (view.height, view.width), device)
    else:
        raise ValueError(f"scene must be SceneSphere, ScenePlane or SceneRange; got {name}")
    if range_image is None:
        range_image = wp.zeros((1, 1), dtype=wp.float64, device=device)
    return params, range_image


def _range_on_device(image, shape, device):
    """A range image (H, W) as a float64 Warp array on ``device``: device arrays in place, anything else copied
    from numpy; ValueError for another shape or dtype."""
    wp = warp()
    on_a_device = isinstance(image, wp.array) or hasattr(image, "__cuda_array_interface__") or (
        hasattr(image, "__dlpack__") and not isinstance(image, np.ndarray))
    if on_a_device:
        if isinstance(image, wp.array):
            array = image
        elif hasattr(image, "__dlpack__"):
            array = wp.from_dlpack(image)
        else:  # __cuda_array_interface__ alone (Numba): Warp reads it in place
            array = wp.array(image, device=device)
        if array.dtype != wp.float64 or tuple(array.shape) != tuple(shape):
            raise ValueError(f"range_image must be float64 with the view's shape {tuple(shape)}; got "
                             f"{wp.types.type_repr(array.dtype)} {tuple(array.shape)}")
        if str(array.device) != str(device):
            raise ValueError(f"range_image is on {array.device}, the maps on {device}: put them on one device")
        return array
    array = np.asarray(image, dtype=np.float64)
    if array.shape != tuple(shape):
        raise ValueError(f"range_image must have the view's shape {tuple(shape)}; got {array.shape}")
    return wp.array(np.ascontiguousarray(array), dtype=wp.float64, device=device)


@dataclass
class MapArguments:
    """Everything remap_tile_kernel takes besides the tile: the view, the scene (and range image), the camera."""

    view: Any
    scene: Any
    range_image: Any
    camera: CameraArguments

    def launch(self, first_pixel, count, out, out_first, device, threads=None):
        """Target pixels first_pixel .. first_pixel + count (row-major over the view) into the flat outputs
        ``out`` (dict of MAP_OUTPUTS, index pixel - out_first); CPU slices on threads."""
        wp = warp()
        from ..kernels.dense_project import remap_tile_kernel

        def run(start, stop, dev):
            offset = first_pixel + start - out_first
            wp.launch(remap_tile_kernel, dim=stop - start,
                      inputs=[self.view, self.scene, self.range_image, first_pixel + start]
                      + self.camera.inputs(),
                      outputs=[out[name][offset:offset + stop - start] for name in MAP_OUTPUTS], device=dev)

        _run_device(run, count, device, threads)


def maps_to_host(arguments, shape, device, tile_pixels, progress=None):
    """Remap maps of ``shape`` (H, W) on a GPU ``device`` into numpy arrays (a dict of MAP_OUTPUTS): tiles of
    ``tile_pixels`` pixels pipelined over streams (engine.transfer.run_pipelined); ``progress(pixels)`` per tile."""
    host = dict(map_x=np.empty(shape, np.float32), map_y=np.empty(shape, np.float32), valid=np.empty(shape, bool),
                status=np.empty(shape, np.int32))
    flat = {name: array.reshape(-1) for name, array in host.items()}
    run_pipelined(maps_job(arguments, flat), shape[0] * shape[1], device, chunk=tile_pixels, progress=progress)
    return host


def maps_job(arguments, host):
    """The engine.transfer Job of remap_tile_kernel: no inputs (row r of the job is target pixel r, row-major
    over the view), ``host`` flat numpy map_x, map_y (float32), valid (bool), status (int32) of H * W pixels out."""
    wp = warp()
    from ..kernels.dense_project import remap_tile_kernel

    outputs = (Field("map_x", wp.float32), Field("map_y", wp.float32), Field("valid", wp.uint8),
               Field("status", wp.int32))

    def launch(arrays, n, start):
        wp.launch(remap_tile_kernel, dim=n, inputs=[arguments.view, arguments.scene, arguments.range_image,
                                                    start] + arguments.camera.inputs(),
                  outputs=[arrays[name] for name in MAP_OUTPUTS], device=arrays["map_x"].device)

    return Job(inputs=(), outputs=outputs, fill=lambda views, start, stop: None, launch=launch,
               finish=copy_into(host), layout="maps")


def map_arguments(camera, view, scene, device, solver="aberth"):
    """The MapArguments of a camera, view and scene on ``device`` (resolved)."""
    scene_params, range_image = scene_arguments(scene, view, device)
    return MapArguments(view_parameters(view), scene_params, range_image, camera_arguments(camera, solver))


def map_outputs(count, device):
    """Empty flat Warp outputs of remap_tile_kernel for ``count`` pixels."""
    wp = warp()
    return dict(map_x=wp.empty(count, dtype=wp.float32, device=device),
                map_y=wp.empty(count, dtype=wp.float32, device=device),
                valid=wp.empty(count, dtype=wp.uint8, device=device),
                status=wp.empty(count, dtype=wp.int32, device=device))
