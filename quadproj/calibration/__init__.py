"""Calibration with the exact model: a mirror camera's parameters from checkerboard corners (docs/calibration.md).

Checkerboard (board.py), calibrate and CalibrationResult (calibrate.py), the packing of what is estimated
(parameters.py), initial board poses from rays (poses.py), the uncertainty (uncertainty.py); bundle adjustment of
points and poses (bundle.py), synthetic checkerboard images (synthetic.py), corner detection (detect.py, OpenCV;
through the nominal model's virtual views where the direct detector fails or errs: board_search.py,
detect_boards.py), the report folder of `quadproj calibrate` (report.py).
Needs SciPy.
"""
from .board import Checkerboard
from .bundle import BundleResult, Fix, Observations, bundle_adjust
from .calibrate import CalibrationResult, calibrate
from .detect_boards import Detections, detect_boards
from .parameters import GROUPS, ParameterLayout
from .uncertainty import ProjectionUncertainty, projection_uncertainty, save_uncertainty_picture

__all__ = ["Checkerboard", "CalibrationResult", "calibrate", "GROUPS", "ParameterLayout", "ProjectionUncertainty",
           "projection_uncertainty", "save_uncertainty_picture", "bundle_adjust", "BundleResult", "Fix", "Observations",
           "detect_boards", "Detections"]
