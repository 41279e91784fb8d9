"""gazectl: algebraic gaze control for humanoid robot heads.

Units: metres, radians, seconds. Poses are in the model's base frame (iCub: the root frame,
x backward, y right, z up).
"""

from . import _moved
from ._version import __version__
from .heads.model import (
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
    paper_head,
    with_changes,
)

from .heads.stereo import STEREO_JOINT_NAMES, StereoHead, icub_stereo
from .control import ControllerConfig, ControlTick, GazeController, Intrinsics
from .heads.pan_tilt import PAN_TILT_JOINTS, PanTiltHead, make_pan_tilt
from .descriptions import GEOMETRIC_TOLERANCE, from_mjcf, from_urdf, load_mjcf, load_model, load_urdf, model_from_dict, to_mjcf, to_urdf

_moved.install()


__all__ = [
    "DEFAULT_NECK_PASSES",
    "FRAME_NAMES",
    "JOINT_NAMES",
    "MAX_NECK_PASSES",
    "UNDEFINED_ERROR",
    "GEOMETRIC_TOLERANCE",
    "BatchResult",
    "GazeResult",
    "HeadModel",
    "NeckRule",
    "Status",
    "from_dh",
    "icub",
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
    "load_model",
    "model_from_dict",
    "to_urdf",
    "to_mjcf",
    "__version__",
]
