"""gazectl: algebraic gaze control for humanoid robot heads.

Units: metres, radians, seconds. Poses are in the model's base frame (iCub: the root frame,
x backward, y right, z up).
"""

from .model import (
    DEFAULT_NECK_PASSES,
    FRAME_NAMES,
    JOINT_NAMES,
    MAX_NECK_PASSES,
    UNDEFINED_ERROR,
    BatchResult,
    GazeResult,
    HeadModel,
    NeckRule,
    Status,
    from_dh,
    icub,
    load_model,
    model_from_dict,
    paper_head,
    with_changes,
)

from .stereo import STEREO_JOINT_NAMES, StereoHead, icub_stereo
from .control import ControllerConfig, ControlTick, GazeController, Intrinsics
from .pan_tilt import PAN_TILT_JOINTS, PanTiltHead, make_pan_tilt
from .urdf import from_mjcf, from_urdf, load_mjcf, load_urdf

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_NECK_PASSES",
    "FRAME_NAMES",
    "JOINT_NAMES",
    "MAX_NECK_PASSES",
    "UNDEFINED_ERROR",
    "BatchResult",
    "GazeResult",
    "HeadModel",
    "NeckRule",
    "Status",
    "from_dh",
    "icub",
    "load_model",
    "model_from_dict",
    "paper_head",
    "with_changes",
    "STEREO_JOINT_NAMES",
    "StereoHead",
    "icub_stereo",
    "ControllerConfig",
    "ControlTick",
    "GazeController",
    "Intrinsics",
    "PAN_TILT_JOINTS",
    "PanTiltHead",
    "make_pan_tilt",
    "from_urdf",
    "from_mjcf",
    "load_urdf",
    "load_mjcf",
    "__version__",
]
