"""The joint least-squares problem of a calibration: residuals and their sparse analytic Jacobian.

Unknowns z = (x, then per view a rotation vector w_v and a translation t_v): x packs the camera (parameters.py),
board v sits at R_v = exp([w_v]x) R_v0, t_v (board -> world: X = R_v X_board + t_v). Residuals: predicted minus
observed pixel, (u, v) of each seen corner, views in order. A corner whose prediction has no reflection gets a
constant residual of ``lost_px`` in u and v and a zero Jacobian row, so no step that loses a corner looks good.
"""
from dataclasses import dataclass

import numpy as np

from ..camera.catadioptric import CatadioptricCamera, CatadioptricProjection
from ..core.array_types import BoolArray, Device, FloatArray
from ..geometry.pinhole import PinholeCamera
from .parameters import ParameterLayout
from .rotations import exp_rotation, left_jacobian, skew

POSE_SIZE = 6
"""Entries per board pose in z: rotation vector (radians), translation (length)."""


def project_unbounded(camera: CatadioptricCamera, points: FloatArray, *, device: Device = None,
                      jacobians: bool = False) -> CatadioptricProjection:
    """``camera.project`` without the image-bounds cut: a corner seen at the border may be predicted just
    outside while the solver moves. The same pinhole on a canvas one image wider on every side, shifted back."""
    pin = camera.camera
    K = pin.K.copy()
    K[0, 2] += pin.width
    K[1, 2] += pin.height
    wide = CatadioptricCamera(camera.mirror, PinholeCamera(K, 3 * pin.width, 3 * pin.height, pin.dist, pin.R, pin.t),
                              camera.mirror_R, camera.mirror_t)
    projection = wide.project(points, device=device, jacobians=jacobians)
    projection.pixels -= [pin.width, pin.height]
    return projection


@dataclass
class CalibrationProblem:
    """Residuals and Jacobian of one calibration. ``board_points[v]`` (n_v, 3): the corners view v sees, board
    frame; ``observed[v]`` (n_v, 2): their pixels; ``reference_rotations[v]`` (3, 3): R_v0."""

    layout: ParameterLayout
    board_points: list[FloatArray]
    observed: list[FloatArray]
    reference_rotations: list[FloatArray]
    lost_px: float
    device: Device = None

    @property
    def view_count(self) -> int:
        return len(self.board_points)

    @property
    def size(self) -> int:
        """The number of unknowns in z."""
        return self.layout.size + POSE_SIZE * self.view_count

    @property
    def residual_count(self) -> int:
        return 2 * sum(len(p) for p in self.board_points)

    @property
    def names(self) -> list[str]:
        """The name of each unknown in z: the layout's, then board<v>_wx, _wy, _wz, _tx, _ty, _tz."""
        return list(self.layout.names) + [f"board{v}_{n}" for v in range(self.view_count)
                                          for n in ("wx", "wy", "wz", "tx", "ty", "tz")]

    def typical_steps(self) -> FloatArray:
        """(size,) a typical change of each unknown: the layout's, then 1 mrad and 1e-3 mirror sizes per pose."""
        pose = [1e-3] * 3 + [1e-3 * self.layout.length_scale] * 3
        return np.concatenate([self.layout.typical_steps()] + [pose] * self.view_count)

    def start(self, translations: list[FloatArray]) -> FloatArray:
        """z at the initial camera and the boards at R_v0, ``translations[v]``."""
        poses = [np.concatenate([np.zeros(3), t]) for t in translations]
        return np.concatenate([np.zeros(self.layout.size)] + poses)

    def board_poses(self, z: FloatArray) -> list[tuple[FloatArray, FloatArray]]:
        """(R_v, t_v) board -> world for each view."""
        poses = z[self.layout.size:].reshape(-1, POSE_SIZE)
        return [(exp_rotation(p[:3]) @ R0, p[3:].copy()) for p, R0 in zip(poses, self.reference_rotations)]

    def world_points(self, z: FloatArray) -> FloatArray:
        """(M, 3): every seen corner in the world, views in order."""
        return np.concatenate([X @ R.T + t for X, (R, t) in zip(self.board_points, self.board_poses(z))])

    def predict(self, z: FloatArray, jacobians: bool = False) -> CatadioptricProjection:
        """The projection of every seen corner through the camera of z."""
        return project_unbounded(self.layout.camera(z[:self.layout.size]), self.world_points(z), device=self.device,
                                 jacobians=jacobians)

    def residuals(self, z: FloatArray) -> FloatArray:
        """(2M,) predicted - observed pixels; ``lost_px`` where the prediction has no reflection."""
        projection = self.predict(z)
        return self._residuals_of(projection)

    def _residuals_of(self, projection: CatadioptricProjection) -> FloatArray:
        difference = projection.pixels - np.concatenate(self.observed)
        difference[~projection.valid] = self.lost_px
        return difference.ravel()

    def jacobian(self, z: FloatArray):
        """The sparse (2M, size) d residuals / d z (scipy.sparse.csr_matrix): the camera columns of every row,
        and each row's own board pose."""
        from scipy.sparse import csr_matrix

        d_camera, d_points, valid = self.derivatives(z)  # (M, 2, P), (M, 2, 3), (M,)
        d_pose = np.concatenate([self._pose_block(X, R, w, d_points[rows])
                                 for X, (R, _), w, rows in zip(self.board_points, self.board_poses(z),
                                                               z[self.layout.size:].reshape(-1, POSE_SIZE)[:, :3],
                                                               self._view_rows())])  # (M, 2, 6)
        lost = ~valid
        d_camera[lost], d_pose[lost] = 0.0, 0.0
        P, M = self.layout.size, len(d_camera)
        view_of_row = np.repeat(np.arange(self.view_count), [len(p) for p in self.board_points])
        rows = np.repeat(np.arange(2 * M), P + POSE_SIZE)
        pose_columns = P + POSE_SIZE * view_of_row[:, None] + np.arange(POSE_SIZE)  # (M, 6)
        columns = np.concatenate([np.broadcast_to(np.arange(P), (M, 2, P)),
                                  np.broadcast_to(pose_columns[:, None, :], (M, 2, POSE_SIZE))], axis=2)
        values = np.concatenate([d_camera, d_pose], axis=2)
        return csr_matrix((values.ravel(), (rows, columns.ravel())), shape=(2 * M, self.size))

    def derivatives(self, z: FloatArray) -> tuple[FloatArray, FloatArray, BoolArray]:
        """d pixels / d x (M, 2, P), d pixels / d world points (M, 2, 3) and valid (M,) of every seen corner."""
        projection = self.predict(z, jacobians=True)
        d_camera = self.layout.chain(projection.d_pixels_d_params, z[:self.layout.size])
        return d_camera, projection.d_pixels_d_points, projection.valid

    def sparsity(self):
        """The pattern of ``jacobian`` (scipy.sparse), for least_squares' finite differences (jac_sparsity)."""
        from scipy.sparse import lil_matrix

        pattern = lil_matrix((self.residual_count, self.size), dtype=np.int8)
        pattern[:, :self.layout.size] = 1
        for view, rows in enumerate(self._view_rows()):
            start = self.layout.size + POSE_SIZE * view
            pattern[2 * rows.start:2 * rows.stop, start:start + POSE_SIZE] = 1
        return pattern.tocsr()

    def _view_rows(self) -> list[slice]:
        ends = np.cumsum([0] + [len(p) for p in self.board_points])
        return [slice(a, b) for a, b in zip(ends[:-1], ends[1:])]

    @staticmethod
    def _pose_block(board_points, R, w, d_pixels_d_points):
        """(n, 2, 6): d pixel / d (w, t) of one view: X = exp([w]x) R0 X_b + t, so dX = -[R X_b]x J_l(w) dw + dt."""
        rotated = board_points @ R.T
        d_rotation = -np.stack([skew(p) for p in rotated]) @ left_jacobian(w)  # (n, 3, 3)
        return np.concatenate([d_pixels_d_points @ d_rotation, d_pixels_d_points], axis=2)
