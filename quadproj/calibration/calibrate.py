"""calibrate(): a mirror camera's parameters from checkerboard corners, with the exact (non-central) model.

The steps: check the input; each board's pose from its corners through the initial camera (poses.py); the joint
least-squares solve of the estimated parameters and every board pose (SciPy least_squares, trf, the sparse
analytic Jacobian of problem.py); outliers; the covariance and named standard deviations (uncertainty.py).
"""
from dataclasses import dataclass, field

import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..camera.rig import CatadioptricRig
from ..core.array_types import Device, FloatArray
from ..core.errors import ShapeError
from .board import Checkerboard
from .parameters import ParameterLayout
from .poses import initial_board_pose, initial_rig_board_pose
from .problem import POSE_SIZE, CalibrationProblem
from .rig import RigLayout, RigProblem
from .uncertainty import parameter_covariance

LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")
"""SciPy least_squares' losses; f_scale (px) is where a robust loss starts to flatten."""
MIN_VIEWS = 2
"""Fewer views leave the mirror's pose entangled with the one board's pose."""


@dataclass
class CalibrationResult:
    """What ``calibrate`` found.

    camera: the calibrated CatadioptricCamera, or CatadioptricRig for a rig (world frame = the initial camera's).
    board_poses: (R (3, 3), t (3,)) board -> world per view. rms_px: sqrt(mean |r|^2) over the inlier corners
    (|r|: a corner's residual length, px; for noise of s px per coordinate about s sqrt(2)). residuals: per view
    (rows * columns, 2) predicted - observed px, NaN for corners not seen; for a rig (mirrors, rows * columns, 2).
    outliers: per view (rows * columns,) bool; for a rig (mirrors, rows * columns). names (P,) and
    parameters (P,): the estimated entries as changes from the initial camera (parameters.py); covariance
    (P, P) and std {name: 1-sigma} of those entries; sigma_px: the noise per coordinate the residuals show.
    """

    camera: CatadioptricCamera | CatadioptricRig
    board_poses: list[tuple[FloatArray, FloatArray]]
    rms_px: float
    residuals: list[FloatArray]
    outliers: list[FloatArray]
    names: tuple[str, ...]
    parameters: FloatArray
    covariance: FloatArray
    std: dict[str, float]
    sigma_px: float
    initial_rms_px: float
    layout: ParameterLayout | RigLayout = field(repr=False)
    evaluations: int = 0
    message: str = ""

    def report(self) -> str:
        """A few lines of text: the fit, the outliers and each estimated entry with its 1-sigma."""
        corners = sum(int(np.isfinite(r[..., 0]).sum()) for r in self.residuals)
        outliers = sum(int(o.sum()) for o in self.outliers)
        lines = [f"calibration of {', '.join(self.layout.groups)} from {len(self.residuals)} views, {corners} corners",
                 f"residual RMS {self.rms_px:.4f} px (start {self.initial_rms_px:.3f} px), noise per coordinate "
                 f"{self.sigma_px:.4f} px, {outliers} outliers, {self.evaluations} evaluations: {self.message}",
                 f"{'parameter':<20} {'change':>14} {'1-sigma':>12}"]
        for name, value in zip(self.names, self.parameters):
            std = self.std[name]
            if name.startswith("mirror_") and "tilt_" in name:
                lines.append(f"{name + ' (deg)':<20} {np.degrees(value):>14.6f} {np.degrees(std):>12.6f}")
            else:
                lines.append(f"{name:<20} {value:>14.6g} {std:>12.3g}")
        mirrors = getattr(self.layout, "mirrors", [self.layout])
        for m, layout in enumerate(mirrors):
            b = layout.tilt_basis
            lines.append(f"{f'mirror {m} ' if len(mirrors) > 1 else ''}tilt/shift directions (world): "
                         f"b1 = {b[:, 0].round(4).tolist()}, b2 = {b[:, 1].round(4).tolist()}, "
                         f"axis = {layout.axis.round(4).tolist()}")
        return "\n".join(lines)


def calibrate(initial: CatadioptricCamera, board: Checkerboard, observations, *, estimate=("mirror_pose",),
              loss: str = "linear", f_scale: float = 1.0, max_nfev: int = 100, outlier_sigma: float = 4.0,
              jacobian: str = "analytic", tr_solver: str = "exact", x_scale="jac",
              device: Device = None) -> CalibrationResult:
    """Calibrate ``initial`` (the nominal design) from views of ``board``.

    observations: a list of (rows * columns, 2) pixel arrays, one per view, corner index j * columns + i, NaN rows
    for corners not seen. For a CatadioptricRig ``initial``: per view a list of one such array per mirror (all NaN
    where that mirror does not show the board); one board pose per view. estimate: the groups to refine
    ("mirror_pose", "intrinsics", "distortion", "mirror_shape"; parameters.py; for a rig the mirror groups per
    mirror, named mirror_<m>_tilt_1 ..., the pinhole's once: rig.py). loss, f_scale (px): SciPy least_squares' robust loss. outlier_sigma: a corner
    whose residual is longer than this many times the robust noise estimate is an outlier (it stays in the fit
    unless a robust loss lowers its weight; it is left out of the RMS and the covariance). jacobian: "analytic"
    (the kernels' derivatives, sparse) or "2-point" / "3-point" (SciPy's finite differences on the same sparsity).
    tr_solver: "exact" (dense SVD steps: few evaluations while the unknowns number hundreds) or "lsmr" (the
    sparse Jacobian as it is, for thousands of unknowns; finite differences then group columns by its pattern).
    x_scale: least_squares' x_scale ("jac": its scaling by the Jacobian's columns; or one typical step per unknown,
    the estimated entries first, then 6 per view). ValueError for unusable input.
    """
    from scipy.optimize import least_squares

    if not isinstance(initial, (CatadioptricCamera, CatadioptricRig)):
        raise ValueError("initial must be a quadproj.CatadioptricCamera or CatadioptricRig; got "
                         f"{type(initial).__name__}")
    if not isinstance(board, Checkerboard):
        raise ValueError(f"board must be a quadproj.calibration.Checkerboard; got {type(board).__name__}")
    if loss not in LOSSES:
        raise ValueError(f"loss must be one of {LOSSES}; got {loss!r}")
    if jacobian not in ("analytic", "2-point", "3-point"):
        raise ValueError(f"jacobian must be 'analytic', '2-point' or '3-point'; got {jacobian!r}")
    if tr_solver not in ("exact", "lsmr"):
        raise ValueError(f"tr_solver must be 'exact' or 'lsmr'; got {tr_solver!r}")
    estimate = tuple([estimate] if isinstance(estimate, str) else estimate)
    build = _rig_problem if isinstance(initial, CatadioptricRig) else _camera_problem
    problem, z0, seen = build(initial, board, observations, estimate, device)
    if jacobian == "analytic":  # the sparse matrix, or its dense copy for the exact trust-region solver
        jac = problem.jacobian if tr_solver == "lsmr" else (lambda z: problem.jacobian(z).toarray())
        options = dict(jac=jac, tr_solver=tr_solver)
    else:  # SciPy's finite differences: with lsmr on the sparsity pattern (a few evaluations per Jacobian)
        options = dict(jac=jacobian, tr_solver=tr_solver)
        if tr_solver == "lsmr":
            options["jac_sparsity"] = problem.sparsity()
    solution = least_squares(problem.residuals, z0, method="trf", loss=loss, f_scale=f_scale, max_nfev=max_nfev,
                             x_scale=x_scale, **options)
    result = _result(problem, solution, z0, seen, outlier_sigma)
    if isinstance(initial, CatadioptricRig):  # the (view, mirror) rows back to one (mirrors, corners, ...) per view
        M = len(initial.mirrors)
        result.residuals, result.outliers = ([np.stack(flat[v:v + M]) for v in range(0, len(flat), M)]
                                             for flat in (result.residuals, result.outliers))
    return result


def _camera_problem(initial: CatadioptricCamera, board: Checkerboard, observations, estimate, device):
    """(CalibrationProblem, z0, seen masks per view) of one camera."""
    layout = ParameterLayout(initial, estimate)
    observations = check_observations(observations, board)
    seen = [np.isfinite(o[:, 0]) for o in observations]
    corners = board.corners
    poses = [initial_board_pose(initial, corners[s], o[s], view=v, device=device)
             for v, (o, s) in enumerate(zip(observations, seen))]
    problem = CalibrationProblem(layout, [corners[s] for s in seen], [o[s] for o, s in zip(observations, seen)],
                                 [R for R, _ in poses], lost_px=_diagonal(initial.camera), device=device)
    return problem, problem.start([t for _, t in poses]), seen


def _rig_problem(initial: CatadioptricRig, board: Checkerboard, observations, estimate, device):
    """(RigProblem, z0, seen masks per (view, mirror), view-major) of a rig."""
    layout = RigLayout(initial, estimate)
    observations = check_rig_observations(observations, board, len(initial.mirrors))
    seen = [[np.isfinite(o[:, 0]) for o in view] for view in observations]
    corners = board.corners
    poses = [initial_rig_board_pose(initial, [corners[s] for s in masks], [o[s] for o, s in zip(view, masks)],
                                    view=v, device=device)
             for v, (view, masks) in enumerate(zip(observations, seen))]
    problem = RigProblem(layout, [np.concatenate([corners[s] for s in masks]) for masks in seen],
                         [np.concatenate([o[s] for o, s in zip(view, masks)]) for view, masks in zip(observations, seen)],
                         [R for R, _ in poses], lost_px=_diagonal(initial.camera), device=device,
                         mirror_of_row=np.concatenate([np.repeat(np.arange(len(masks)), [s.sum() for s in masks])
                                                       for masks in seen]))
    return problem, problem.start([t for _, t in poses]), [s for masks in seen for s in masks]


def _diagonal(pinhole) -> float:
    """The image diagonal (px): the residual of a corner that loses its reflection."""
    return float(np.hypot(pinhole.width, pinhole.height))


def check_observations(observations, board: Checkerboard) -> list[FloatArray]:
    """The observations as float64 arrays (rows * columns, 2), checked: ShapeError for a wrong shape, ValueError
    for fewer than MIN_VIEWS views, a row with one NaN coordinate, a view with fewer than 4 corners or all of
    them on one line."""
    if isinstance(observations, np.ndarray) and observations.ndim == 2:
        raise ValueError("observations must be a list of (rows * columns, 2) arrays, one per view; got one array")
    try:
        observations = [np.asarray(o, dtype=np.float64) for o in observations]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"observations must be a list of (rows * columns, 2) arrays of numbers: {exc}") from None
    _check_view_count(observations)
    for v, pixels in enumerate(observations):
        _check_pixels(pixels, board, f"observations[{v}]")
        _check_spread(board.corners[np.isfinite(pixels[:, 0]), :2], v)
    return observations


def check_rig_observations(observations, board: Checkerboard, mirrors: int) -> list[list[FloatArray]]:
    """The observations of a rig of ``mirrors`` mirrors: per view one (rows * columns, 2) array per mirror (a
    whole-NaN one where that mirror does not show the board), as float64 arrays, checked like
    check_observations; a view's spread counts the corners any mirror shows; every mirror must show some."""
    if isinstance(observations, np.ndarray) and observations.ndim < 4:
        raise ValueError("observations of a rig must be a list, per view, of one (rows * columns, 2) array per "
                         f"mirror; got one array of shape {observations.shape}")
    views = []
    for v, view in enumerate(observations):
        try:
            view = [np.asarray(o, dtype=np.float64) for o in view]
        except (TypeError, ValueError) as exc:
            raise ValueError(f"observations[{v}] must be a list of {mirrors} (rows * columns, 2) arrays of numbers, "
                             f"one per mirror: {exc}") from None
        if len(view) != mirrors:
            raise ValueError(f"observations[{v}] has {len(view)} arrays; the rig has {mirrors} mirrors: give one "
                             "(rows * columns, 2) array per mirror (all NaN where a mirror does not show the board)")
        for m, pixels in enumerate(view):
            _check_pixels(pixels, board, f"observations[{v}][{m}]")
        _check_spread(board.corners[np.any([np.isfinite(p[:, 0]) for p in view], axis=0), :2], v)
        views.append(view)
    _check_view_count(views)
    unseen = [m for m in range(mirrors) if not any(np.isfinite(view[m]).any() for view in views)]
    if unseen:
        raise ValueError(f"mirrors {unseen} show the board in no view: their parameters cannot be calibrated")
    return views


def _check_view_count(observations: list) -> None:
    if len(observations) < MIN_VIEWS:
        raise ValueError(f"calibration needs at least {MIN_VIEWS} views of the board; got {len(observations)}")


def _check_pixels(pixels: FloatArray, board: Checkerboard, label: str) -> None:
    """ShapeError unless (rows * columns, 2); ValueError for a row with one NaN coordinate or an infinity."""
    if pixels.shape != (board.count, 2):
        raise ShapeError(label, f"({board.count}, 2) (rows * columns of the board)", pixels.shape)
    finite = np.isfinite(pixels)
    if np.any(finite[:, 0] != finite[:, 1]):
        raise ValueError(f"{label}: a corner must have both coordinates or none (NaN, NaN); rows "
                         f"{np.flatnonzero(finite[:, 0] != finite[:, 1])[:5].tolist()} have one")
    if np.any(np.isinf(pixels)):
        raise ValueError(f"{label} must hold finite pixels or NaN rows; it has infinities")


def _check_spread(board_xy: FloatArray, view: int) -> None:
    if len(board_xy) < 4:
        raise ValueError(f"observations[{view}] sees {len(board_xy)} corners; a view needs at least 4 "
                         "(all NaN: leave the view out)")
    spread = np.linalg.svd(board_xy - board_xy.mean(axis=0), compute_uv=False)
    if not spread[1] > 1e-6 * spread[0]:
        raise ValueError(f"observations[{view}]: its seen corners lie on one line of the board; a pose needs "
                         "corners spread over the board's plane")


def _result(problem: CalibrationProblem, solution, z0: FloatArray, seen: list, outlier_sigma: float):
    """The CalibrationResult at the solution: residuals and outliers per view, covariance from the inliers."""
    z, layout, P = solution.x, problem.layout, problem.layout.size
    projection = problem.predict(z)
    residual = projection.pixels - np.concatenate(problem.observed)
    length = np.linalg.norm(residual, axis=1)
    robust_sigma = 1.4826 * np.nanmedian(np.abs(residual))
    outlier = ~projection.valid | (length > outlier_sigma * max(robust_sigma, 1e-12))
    inlier_rows = np.repeat(~outlier, 2)
    jacobian = problem.jacobian(z).toarray()[inlier_rows]
    covariance, sigma = parameter_covariance(jacobian, residual.ravel()[inlier_rows], problem.names,
                                             problem.typical_steps())
    start = problem.predict(z0)
    start_length = np.linalg.norm(start.pixels - np.concatenate(problem.observed), axis=1)[start.valid]
    return CalibrationResult(
        camera=layout.camera(z[:P]), board_poses=problem.board_poses(z), rms_px=_rms(length[~outlier]),
        residuals=_per_view(residual, seen, np.nan), outliers=_per_view(outlier, seen, False), names=layout.names,
        parameters=z[:P].copy(), covariance=covariance[:P, :P],
        std=dict(zip(layout.names, np.sqrt(np.diag(covariance)[:P]))), sigma_px=sigma,
        initial_rms_px=_rms(start_length), layout=layout, evaluations=int(solution.nfev),
        message=str(solution.message))


def _rms(lengths: FloatArray) -> float:
    return float(np.sqrt(np.mean(lengths ** 2)))


def _per_view(values: FloatArray, seen: list, fill) -> list:
    """Rows of the seen corners (all views in order) back to one (rows * columns, ...) array per view."""
    out, row = [], 0
    for mask in seen:
        full = np.full((len(mask),) + values.shape[1:], fill, dtype=values.dtype)
        full[mask] = values[row:row + mask.sum()]
        out.append(full)
        row += mask.sum()
    return out
