"""Dense depth from one image of several quadric mirrors by plane sweeping (docs/stereo.md): ``plane_sweep``,
its result and validity rule, synthetic textured scenes with ground truth (``scenes``) and example rigs
(``rigs``)."""
from .sweep import SweepResult, SweepRule, plane_sweep

__all__ = ["SweepResult", "SweepRule", "plane_sweep"]
