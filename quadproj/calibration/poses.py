"""Initial board poses without the truth: each view's corners back-projected through the nominal camera to rays,
and the board's pose fitted to those rays (a generalised, non-central PnP).

1. A central approximation: the point c closest to all rays, the rays as bearings from c, and the planar
   homography from the board to those bearings (DLT, Hartley-normalised), which gives R, t.
2. A least-squares refinement of the point-to-ray distances |(I - d d^T)(R X + t - o)| over (R, t).
"""
import numpy as np

from ..camera.catadioptric import CatadioptricCamera
from ..core.array_types import Device, FloatArray
from .rotations import exp_rotation, skew


def initial_board_pose(camera: CatadioptricCamera, board_points: FloatArray, pixels: FloatArray, *,
                       view: int = 0, device: Device = None) -> tuple[FloatArray, FloatArray]:
    """(R, t) board -> world of one view: ``board_points`` (n, 3) with z = 0 seen at ``pixels`` (n, 2)."""
    rays = camera.backproject(pixels, device=device)
    if rays.valid.sum() < 4:
        raise ValueError(f"observations[{view}]: only {int(rays.valid.sum())} of its {len(pixels)} corners "
                         "back-project onto the initial camera's mirror; at least 4 are needed for its pose")
    ok = rays.valid
    return fit_pose_to_rays(board_points[ok], rays.origins[ok], rays.directions[ok])


def initial_rig_board_pose(rig, board_points: list[FloatArray], pixels: list[FloatArray], *, view: int = 0,
                           device: Device = None) -> tuple[FloatArray, FloatArray]:
    """(R, t) board -> world of one view of a CatadioptricRig: ``board_points[m]`` (n_m, 3) seen at ``pixels[m]``
    (n_m, 2) in mirror m. The central estimate from the mirror with the most rays, refined on every mirror's rays."""
    rays = [camera.backproject(p, device=device) if len(p) else None for camera, p in zip(rig.mirrors, pixels)]
    counts = [0 if r is None else int(r.valid.sum()) for r in rays]
    best = int(np.argmax(counts))
    if counts[best] < 4:
        raise ValueError(f"observations[{view}]: no mirror has 4 corners that back-project onto the initial rig's "
                         f"mirrors (per mirror: {counts}); at least 4 in one mirror are needed for the board's pose")
    used = [(X[r.valid], r.origins[r.valid], r.directions[r.valid]) for X, r in zip(board_points, rays)
            if r is not None]
    X, origins, directions = (np.concatenate(parts) for parts in zip(*used))
    ok = rays[best].valid
    R, t = central_pose(board_points[best][ok], rays[best].origins[ok], rays[best].directions[ok])
    return refine_pose(X, origins, directions, R, t)


def fit_pose_to_rays(board_points: FloatArray, origins: FloatArray,
                     directions: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(R, t) placing planar ``board_points`` (n, 3), z = 0, on the rays origins + s directions (n, 3 each, world,
    unit directions), n >= 4: the central homography estimate, refined on the point-to-ray distances."""
    R, t = central_pose(board_points, origins, directions)
    return refine_pose(board_points, origins, directions, R, t)


def central_pose(board_points, origins, directions):
    """(R, t) from the homography between the board and the rays taken as bearings from one point c."""
    c = closest_point(origins, directions)
    xy = board_points[:, :2]
    mean, spread = xy.mean(axis=0), np.sqrt(((xy - xy.mean(axis=0)) ** 2).sum(axis=1).mean() / 2)
    T = np.array([[1 / spread, 0, -mean[0] / spread], [0, 1 / spread, -mean[1] / spread], [0, 0, 1]])
    X = np.column_stack([xy, np.ones(len(xy))]) @ T.T
    # [d]x H X = 0, linear in H's rows: two independent equations per corner
    equations = np.einsum("nij,nk->nijk", np.stack([skew(d) for d in directions]), X).reshape(-1, 9)
    _, _, Vt = np.linalg.svd(equations)
    H = Vt[-1].reshape(3, 3) @ T
    scale = 2.0 / (np.linalg.norm(H[:, 0]) + np.linalg.norm(H[:, 1]))
    in_front = np.einsum("ni,ni->n", directions, np.column_stack([xy, np.ones(len(xy))]) @ H.T)
    if np.sum(in_front) < 0:
        scale = -scale
    H = scale * H
    U, _, Vt2 = np.linalg.svd(H[:, :2], full_matrices=False)
    r12 = U @ Vt2
    R = np.column_stack([r12, np.cross(r12[:, 0], r12[:, 1])])
    return R, H[:, 2] + c


def closest_point(origins, directions):
    """(3,) the point nearest (least squares) to all rays; the mean origin where the rays are all parallel."""
    projectors = np.eye(3) - np.einsum("ni,nj->nij", directions, directions)
    A, b = projectors.sum(axis=0), np.einsum("nij,nj->i", projectors, origins)
    if np.linalg.cond(A) > 1e12:
        return origins.mean(axis=0)
    return np.linalg.solve(A, b)


def refine_pose(board_points, origins, directions, R0, t0):
    """(R, t) minimising the point-to-ray distances from the start R0, t0 (SciPy least_squares)."""
    from scipy.optimize import least_squares

    projectors = np.eye(3) - np.einsum("ni,nj->nij", directions, directions)

    def distances(z):
        world = board_points @ (exp_rotation(z[:3]) @ R0).T + z[3:]
        return np.einsum("nij,nj->ni", projectors, world - origins).ravel()

    solution = least_squares(distances, np.concatenate([np.zeros(3), t0]), method="lm")
    return exp_rotation(solution.x[:3]) @ R0, solution.x[3:]
