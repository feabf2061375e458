"""Bundle adjustment with the exact catadioptric model: unknown 3D points (and optionally poses) from their pixels.

Frames: the points live in a scene frame (a board, an object, the first view); pose f places that frame in the
cameras' common world frame, X_world = R_f X + t_f (for a moving camera, pose f is the scene seen from view f).
Each observation k is the pixel of point ``point[k]`` at pose ``pose[k]`` through camera (or rig mirror)
``camera[k]``. Residuals are predicted - observed pixels from CatadioptricCamera.project; the Jacobian is the
kernels' d_pixels_d_points by the chain rule, a scipy.sparse CSR matrix with 9 non-zeros per residual row.

The gauge: the cameras are known, so the world frame and the scale are fixed by them; with free poses the
scene frame is not (moving every point by (R0, t0) and every pose by its inverse leaves every pixel), so one pose
(default the first) or at least three non-collinear points must be held fixed. A free point needs two
observations (one ray leaves its depth free).
"""
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..camera.rig import CatadioptricRig
from ..core.array_types import ArrayLike, BoolArray, Device, FloatArray, IntArray
from ..core.errors import ShapeError, as_points, as_rotation, as_finite_vector3
from ..core.tables import Status
from ..geometry.pinhole import rodrigues

LOSSES = ("linear", "huber", "soft_l1", "cauchy", "arctan")
"""SciPy least_squares' losses; ``f_scale`` is their soft threshold in pixels."""

INVALID_RESIDUAL_PX = 1e4
"""The residual (pixels, each coordinate) of an observation whose point shows no reflection at a trial step:
large, so that SciPy rejects the step and shrinks its trust region."""


@dataclass
class Observations:
    """One row per image point. point (K,) int: index into the points; pixels (K, 2) float64 (OpenCV pixels);
    camera (K,) int: index into the cameras or the rig's mirrors (default all 0); pose (K,) int: index into the
    poses (default all 0)."""

    point: ArrayLike
    pixels: ArrayLike
    camera: ArrayLike | None = None
    pose: ArrayLike | None = None

    def __post_init__(self):
        self.pixels = np.asarray(self.pixels, dtype=np.float64)
        if self.pixels.ndim != 2 or self.pixels.shape[1] != 2:
            raise ShapeError("observations.pixels", "(K, 2)", tuple(self.pixels.shape))
        if not np.all(np.isfinite(self.pixels)):
            raise ValueError("observations.pixels must be finite (leave unseen points out rather than NaN)")
        count = len(self.pixels)
        self.point = _indices(self.point, "point", count)
        self.camera = _indices(np.zeros(count, int) if self.camera is None else self.camera, "camera", count)
        self.pose = _indices(np.zeros(count, int) if self.pose is None else self.pose, "pose", count)


def _indices(values, name, count):
    array = np.asarray(values)
    if array.shape != (count,):
        raise ShapeError(f"observations.{name}", f"({count},) like pixels", tuple(array.shape))
    if count and (array.dtype.kind not in "iu" or array.min() < 0):
        raise ValueError(f"observations.{name} must be non-negative integer indices; got dtype {array.dtype}, "
                         f"min {array.min()}")
    return array.astype(np.int64)


@dataclass(frozen=True)
class Fix:
    """What bundle_adjust holds at its initial value: pose indices and point indices."""

    poses: tuple[int, ...] = (0,)
    points: tuple[int, ...] = ()


@dataclass
class BundleResult:
    """points (P, 3), scene frame; poses: list of (R (3, 3), t (3,)), scene -> world; residuals (K, 2), predicted -
    observed pixels (NaN where the point no longer projects: valid (K,) False); rms_px: their root mean square
    over both coordinates and the valid observations; fixed: the gauge held, in words;
    jacobian: the final sparse Jacobian (2K, free parameters), columns: free points (x, y, z each), then free
    poses (rotation increment, radians, and t each); success, message, nfev, njev from SciPy."""

    points: FloatArray
    poses: list[tuple[FloatArray, FloatArray]]
    residuals: FloatArray
    valid: BoolArray
    rms_px: float
    fixed: str
    jacobian: object
    success: bool
    message: str
    nfev: int
    njev: int | None
    free_points: IntArray = field(repr=False, default=None)
    free_poses: IntArray = field(repr=False, default=None)


def skew(v: FloatArray) -> FloatArray:
    """[v]x (..., 3, 3) of vectors v (..., 3): skew(a) @ b = cross(a, b)."""
    zero = np.zeros(v.shape[:-1])
    return np.stack([np.stack([zero, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], zero, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], zero], -1)], -2)


def left_jacobian(w: FloatArray) -> FloatArray:
    """The SO(3) left Jacobians (F, 3, 3) of rotation vectors w (F, 3): exp(w + d) = exp(J_l(w) d) exp(w) to first
    order; J_l = I + (1 - cos a) / a^2 [w]x + (a - sin a) / a^3 [w]x^2 (series near a = 0)."""
    angle = np.linalg.norm(w, axis=-1)[..., None, None]
    small = angle < 1e-6
    safe = np.where(small, 1.0, angle)
    c1 = np.where(small, 0.5 - angle ** 2 / 24, (1 - np.cos(safe)) / safe ** 2)
    c2 = np.where(small, 1 / 6 - angle ** 2 / 120, (safe - np.sin(safe)) / safe ** 3)
    W = skew(w)
    return np.eye(3) + c1 * W + c2 * (W @ W)


def _cameras_of(cameras_or_rig):
    if isinstance(cameras_or_rig, CatadioptricRig):
        return list(cameras_or_rig.mirrors)
    if isinstance(cameras_or_rig, CatadioptricCamera):
        return [cameras_or_rig]
    try:
        cameras = list(cameras_or_rig)
    except TypeError:
        cameras = []
    if not cameras or not all(isinstance(c, CatadioptricCamera) for c in cameras):
        raise ValueError("cameras_or_rig must be a CatadioptricCamera, a CatadioptricRig or a non-empty list of "
                         f"CatadioptricCamera; got {type(cameras_or_rig).__name__}")
    return cameras


def _poses_of(poses0):
    if poses0 is None:
        return np.eye(3)[None], np.zeros((1, 3))
    try:
        pairs = list(poses0)
    except TypeError as exc:
        raise ValueError("poses0 must be a list of (R (3, 3), t (3,)) pairs, scene -> world") from exc
    if not pairs:
        raise ValueError("poses0 must hold at least one (R, t) pair")
    rotations, translations = [], []
    for f, pair in enumerate(pairs):
        if len(pair) != 2:
            raise ValueError(f"poses0[{f}] must be a pair (R (3, 3), t (3,)); got {len(pair)} items")
        rotations.append(as_rotation(pair[0], f"poses0[{f}] R"))
        translations.append(as_finite_vector3(pair[1], f"poses0[{f}] t"))
    return np.stack(rotations), np.stack(translations)


def _fix_of(fix, pose_count, poses_given):
    """The Fix that ``fix`` names; without poses0 the one identity pose is always held."""
    if fix == "first_pose":
        fix = Fix(poses=(0,))
    elif fix == "poses":
        fix = Fix(poses=tuple(range(pose_count)))
    elif not isinstance(fix, Fix):
        raise ValueError(f"fix must be 'first_pose', 'poses' or a quadproj.calibration.bundle.Fix; got {fix!r}")
    return fix if poses_given else Fix(poses=(0,), points=fix.points)


class _Problem:
    """The unknowns' layout, the residuals and the sparse Jacobian of one bundle adjustment."""

    def __init__(self, cameras, observations, points0, rotations0, translations0, fix, device):
        self.cameras, self.obs, self.device = cameras, observations, device
        self.points0, self.rotations0, self.translations0 = points0, rotations0, translations0
        n_points, n_poses = len(points0), len(rotations0)
        self.point_free = np.ones(n_points, bool)
        self.point_free[list(fix.points)] = False
        self.pose_free = np.ones(n_poses, bool)
        self.pose_free[list(fix.poses)] = False
        self.point_column = np.full(n_points, -1)
        self.point_column[self.point_free] = 3 * np.arange(self.point_free.sum())
        self.pose_column = np.full(n_poses, -1)
        self.pose_column[self.pose_free] = 3 * self.point_free.sum() + 6 * np.arange(self.pose_free.sum())
        self.size = 3 * int(self.point_free.sum()) + 6 * int(self.pose_free.sum())
        self._rows, self._columns, self._keep, self._block_columns = self._pattern()
        self._cache = self._reference = None

    def x0(self):
        return np.concatenate([self.points0[self.point_free].ravel(), np.zeros(6 * int(self.pose_free.sum()))])

    def unpack(self, x):
        """points (P, 3), rotation vectors (F, 3) of the increments, R (F, 3, 3), t (F, 3) at x."""
        points = self.points0.copy()
        n = 3 * int(self.point_free.sum())
        points[self.point_free] = x[:n].reshape(-1, 3)
        poses = x[n:].reshape(-1, 6)
        w = np.zeros((len(self.rotations0), 3))
        t = self.translations0.copy()
        w[self.pose_free], t[self.pose_free] = poses[:, :3], poses[:, 3:] + self.translations0[self.pose_free]
        R = np.stack([rodrigues(wf) @ R0 for wf, R0 in zip(w, self.rotations0)])
        return points, w, R, t

    def _pattern(self):
        """Row and column of every Jacobian entry (K, 2, 9): 3 point columns, then 6 pose columns; keep: the
        entries whose column is free; the columns (K, 9) of each observation's block, -1 where fixed."""
        k = len(self.obs.pixels)
        rows = np.broadcast_to((2 * np.arange(k)[:, None] + np.arange(2))[:, :, None], (k, 2, 9))
        point_cols = self.point_column[self.obs.point][:, None] + np.arange(3)
        pose_cols = self.pose_column[self.obs.pose][:, None] + np.arange(6)
        point_cols[self.point_column[self.obs.point] < 0] = -1
        pose_cols[self.pose_column[self.obs.pose] < 0] = -1
        columns = np.broadcast_to(np.concatenate([point_cols, pose_cols], axis=1)[:, None, :], (k, 2, 9))
        keep = columns >= 0
        return rows[keep], columns[keep], keep, columns[:, 0, :]

    def sparsity(self):
        from scipy.sparse import csr_matrix

        return csr_matrix((np.ones(len(self._rows)), (self._rows, self._columns)),
                          shape=(2 * len(self.obs.pixels), self.size))

    def project(self, x, jacobians):
        """Predicted pixels (K, 2), valid (K,), status (K,) and, with ``jacobians``, the blocks (K, 2, 9)."""
        points, w, R, t = self.unpack(x)
        obs = self.obs
        scene = points[obs.point]
        rotated = np.einsum("kij,kj->ki", R[obs.pose], scene)
        world = rotated + t[obs.pose]
        pixels = np.full((len(world), 2), np.nan)
        valid = np.zeros(len(world), bool)
        status = np.zeros(len(world), np.int32)
        d_world = np.zeros((len(world), 2, 3)) if jacobians else None
        for c, camera in enumerate(self.cameras):
            mine = np.flatnonzero(obs.camera == c)
            if not len(mine):
                continue
            result = camera.project(world[mine], jacobians=jacobians, device=self.device)
            pixels[mine], valid[mine], status[mine] = result.pixels, result.valid, result.status
            if jacobians:
                d_world[mine] = result.d_pixels_d_points
        if not jacobians:
            return pixels, valid, status, None
        d_world = np.where(valid[:, None, None], d_world, 0.0)
        d_point = d_world @ R[obs.pose]
        d_rotation = d_world @ (-skew(rotated)) @ left_jacobian(w)[obs.pose]
        blocks = np.concatenate([d_point, d_rotation, d_world], axis=2)
        return pixels, valid, status, blocks

    def residuals(self, x, jacobians=True):
        """Residuals (2K,) at x. An observation whose point shows no reflection at x (a trial step across the
        mirror's rim or the image border) gets its linearisation at the last Jacobian where it was valid (with
        finite differences: its last valid residual), so one observation cannot stall the whole solve."""
        pixels, valid, _, blocks = self.project(x, jacobians)
        r = pixels - self.obs.pixels
        lost = ~valid
        if lost.any():
            if self._reference is None:
                raise ValueError("an observation stopped projecting before any valid evaluation")
            ref_r, ref_blocks, ref_params = self._reference
            step = self._parameters(x)[lost] - ref_params[lost]
            r[lost] = ref_r[lost] + np.einsum("kij,kj->ki", ref_blocks[lost], step)
        if jacobians:
            self._cache = (x.copy(), blocks)
        self._remember(x, r, valid, blocks)
        return r.ravel()

    def _parameters(self, x):
        """The 9 parameters (K, 9) of every observation's Jacobian block at x (0 where fixed)."""
        return np.append(x, 0.0)[self._block_columns]

    def _remember(self, x, r, valid, blocks):
        """Keep, for the valid observations, their residual, Jacobian block and parameters at x."""
        if self._reference is None:
            zeros = np.zeros((len(r), 2, 9))
            self._reference = (r.copy(), zeros, self._parameters(x))
        ref_r, ref_blocks, ref_params = self._reference
        ref_r[valid] = r[valid]
        ref_params[valid] = self._parameters(x)[valid]
        if blocks is not None:
            ref_blocks[valid] = blocks[valid]

    def jacobian(self, x):
        from scipy.sparse import csr_matrix

        if self._cache is None or not np.array_equal(self._cache[0], x):
            self.residuals(x)
        blocks = self._cache[1]
        return csr_matrix((blocks[self._keep], (self._rows, self._columns)),
                          shape=(2 * len(self.obs.pixels), self.size))


def _check_indices(obs, n_points, n_cameras, n_poses, fix):
    """Every index of the observations and of ``fix`` names an existing point, camera or pose."""
    if not len(obs.pixels):
        raise ValueError("observations must hold at least one pixel")
    for name, indices, count, hint in (("point", obs.point, n_points, ""), ("camera", obs.camera, n_cameras, ""),
                                       ("pose", obs.pose, n_poses, " (poses0 None means one pose, the identity)")):
        if indices.max() >= count:
            raise ValueError(f"observations.{name} refers to {name} {indices.max()}; there are {count}{hint}")
    for name, indices, count in (("poses", fix.poses, n_poses), ("points", fix.points, n_points)):
        if any(not 0 <= int(i) < count for i in indices):
            raise ValueError(f"fix.{name} must be indices below {count}; got {list(indices)}")


def _check_problem(problem, points0, fix):
    """Every free point seen twice, every free pose three times, the gauge fixed, something to estimate."""
    obs, n_poses = problem.obs, len(problem.rotations0)
    seen = np.bincount(obs.point, minlength=len(points0))
    lonely = np.flatnonzero(problem.point_free & (seen < 2))
    if len(lonely):
        raise ValueError(f"{len(lonely)} free points have fewer than 2 observations (one ray leaves the depth "
                         f"free), e.g. point {lonely[:5].tolist()}; fix them or drop them")
    unseen = np.flatnonzero(problem.pose_free & (np.bincount(obs.pose, minlength=n_poses) < 3))
    if len(unseen):
        raise ValueError(f"free poses {unseen[:5].tolist()} have fewer than 3 observations")
    if problem.pose_free.all():
        held = points0[list(fix.points)]
        if len(held) < 3 or np.linalg.matrix_rank(held[1:] - held[0], tol=1e-9 * (1 + np.abs(held).max())) < 2:
            raise ValueError("the scene frame is free (the gauge): with every pose free, fix a pose "
                             "(fix='first_pose') or at least 3 non-collinear points (Fix(poses=(), points=...))")
    if problem.size == 0:
        raise ValueError("nothing to estimate: every point and pose is fixed")


def _one_blas_thread():
    """A context that holds BLAS to one thread (threadpoolctl, where installed): lsmr's vector products are
    small, and on a loaded machine OpenBLAS threads only contend (20 times slower on a 2-core VM)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        from contextlib import nullcontext

        return nullcontext()
    return threadpool_limits(1, user_api="blas")


def bundle_adjust(cameras_or_rig: CatadioptricCamera | CatadioptricRig | Sequence[CatadioptricCamera],
                  observations: Observations, points0: ArrayLike,
                  poses0: Sequence[tuple[ArrayLike, ArrayLike]] | None = None, *,
                  fix: Literal["first_pose", "poses"] | Fix = "first_pose",
                  loss: str = "linear", f_scale: float = 1.0,
                  jacobian: Literal["analytic", "finite-difference"] = "analytic",
                  max_nfev: int | None = None, device: Device = "cpu", verbose: int = 0) -> BundleResult:
    """Refine points0 (P, 3) (scene frame) and, when poses0 is given, the poses (list of (R, t), scene -> world)
    to fit the observed pixels through the known cameras (SciPy least_squares, trf, x_scale="jac").

    ``poses0`` None: one identity pose, the points are in the world frame and only they move. ``fix``:
    "first_pose" (default: pose 0 fixes the scene frame, the gauge), "poses" (every pose held, only the points
    move) or a Fix of pose and point indices (with every pose free, 3 non-collinear fixed points fix the gauge).
    ``loss``, ``f_scale`` (pixels): SciPy's robust losses. ``jacobian`` "analytic" (the kernels' Jacobians,
    sparse) or "finite-difference" (SciPy's 2-point differences on the same sparsity: the benchmark's baseline).
    Every observation must project at the start (ValueError otherwise, naming how many do not and why).
    """
    from scipy.optimize import least_squares

    cameras = _cameras_of(cameras_or_rig)
    if not isinstance(observations, Observations):
        raise ValueError(f"observations must be a quadproj.calibration.bundle.Observations; "
                         f"got {type(observations).__name__}")
    points0 = as_points(points0, "points0")
    if not np.all(np.isfinite(points0)):
        raise ValueError("points0 must be finite (an initial estimate of every point)")
    if loss not in LOSSES:
        raise ValueError(f"loss must be one of {LOSSES}; got {loss!r}")
    if jacobian not in ("analytic", "finite-difference"):
        raise ValueError(f"jacobian must be 'analytic' or 'finite-difference'; got {jacobian!r}")
    rotations0, translations0 = _poses_of(poses0)
    fix = _fix_of(fix, len(rotations0), poses0 is not None)
    _check_indices(observations, len(points0), len(cameras), len(rotations0), fix)
    problem = _Problem(cameras, observations, points0, rotations0, translations0, fix, device)
    _check_problem(problem, points0, fix)
    x0 = problem.x0()
    _, valid, status, _ = problem.project(x0, jacobians=False)
    if not valid.all():
        bad = np.flatnonzero(~valid)
        raise ValueError(f"{len(bad)} of {len(valid)} observations do not project at the initial estimate, e.g. "
                         f"observation {bad[0]} (point {observations.point[bad[0]]}): "
                         f"{Status(int(status[bad[0]])).name}; drop them or start closer")
    if jacobian == "analytic":
        options = dict(fun=problem.residuals, jac=problem.jacobian)
    else:
        options = dict(fun=lambda x: problem.residuals(x, jacobians=False), jac="2-point",
                       jac_sparsity=problem.sparsity())
    with _one_blas_thread():
        solution = least_squares(x0=x0, method="trf", x_scale="jac", loss=loss, f_scale=f_scale,
                                 max_nfev=max_nfev, verbose=verbose, **options)
    final_jacobian = problem.jacobian(solution.x) if jacobian == "analytic" else solution.jac
    points, _, R, t = problem.unpack(solution.x)
    pixels, valid, _, _ = problem.project(solution.x, jacobians=False)
    residuals = np.where(valid[:, None], pixels - observations.pixels, np.nan)
    if not valid.any():
        raise ValueError("no observation projects at the solution")
    held = (f"poses {list(fix.poses)}" if poses0 is not None else "the cameras (points in the world frame)")
    if fix.points:
        held += f", points {list(fix.points)}"
    return BundleResult(points=points, poses=[(R[f], t[f]) for f in range(len(R))], residuals=residuals, valid=valid,
                        rms_px=float(np.sqrt(np.nanmean(residuals ** 2))), fixed=f"held fixed: {held}",
                        jacobian=final_jacobian, success=bool(solution.success), message=str(solution.message),
                        nfev=int(solution.nfev), njev=None if solution.njev is None else int(solution.njev),
                        free_points=np.flatnonzero(problem.point_free), free_poses=np.flatnonzero(problem.pose_free))
