"""quadproj: exact forward projection through rotationally symmetric quadric mirrors, in NVIDIA Warp kernels.

    >>> import quadproj
    >>> mirror = quadproj.Mirror.sphere(1.0)
    >>> result = quadproj.forward_project([[3.0, 0.5, 0.2]], cop=[0.0, 0.0, 4.0], mirror=mirror, device="cpu")
    >>> bool(result.valid[0])
    True
"""
from .camera_file import CameraFileError, load_camera, save_camera
from .catadioptric import PARAMETER_NAMES, CatadioptricCamera, CatadioptricProjection, Rays
from .forward import MAX_SOLUTIONS, ForwardProjection, forward_project
from .mirror import Mirror
from .pinhole import PinholeCamera
from .rig import CatadioptricRig, RigProjection, RigRays
from .status import Status

__version__ = "0.1.0"
__all__ = ["Mirror", "forward_project", "ForwardProjection", "Status", "MAX_SOLUTIONS", "PinholeCamera",
           "CatadioptricCamera", "CatadioptricProjection", "Rays", "PARAMETER_NAMES", "CatadioptricRig",
           "RigProjection", "RigRays", "load_camera", "save_camera", "CameraFileError", "__version__"]
