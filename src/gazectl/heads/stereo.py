"""Both eyes: iCub's shared eye tilt, version and vergence, and the exact stereo gaze IK.

Joint vector (6,): neck pitch, roll, yaw, eye tilt, version, vergence [rad]; each eye's pan is
version -/+ vergence/2 (right/left), a positive vergence converges the eyes. Both optical axes
pass through the target (a 3D fixation point) whenever the status is ok or neck_limited.
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np

from .. import _core
from .base import ArrayLike, BatchResult, GazeResult, Head, Shape, as_vector
from .model import HeadModel

__all__ = ["STEREO_JOINT_NAMES", "STEREO_MOTOR_NAMES", "STEREO", "StereoHead", "StereoResult", "StereoBatchResult",
           "icub_stereo"]

STEREO_JOINT_NAMES: Tuple[str, ...] = ("neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_version", "eye_vergence")
#: The motors of a stereo head: each eye's own pan instead of version and vergence.
STEREO_MOTOR_NAMES: Tuple[str, ...] = ("neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_pan_right", "eye_pan_left")
STEREO = Shape("stereo", STEREO_JOINT_NAMES, STEREO_MOTOR_NAMES, ("eye_right", "eye_left"),
               ("gaze_error_right", "gaze_error_left"),
               ("gaze_error_right", "gaze_error_left", "face_error", "side_tilt", "fixation", "fixation_error"))

#: One stereo solve and N of them: the one result type of every head (fields: ``STEREO.fields``).
StereoResult = GazeResult
StereoBatchResult = BatchResult


class StereoHead(Head):
    """A head with both eyes (one neck, a shared tilt, version and vergence).

    Its ``joint_names`` are the control coordinates (version and vergence for the pans); its
    ``motor_names`` the 6 motors', the robot file's for a head read from one (a controller's ticks,
    commands and a run's motor columns are named by them; gazectl's roles, ``shape.motors``, are their
    aliases).
    """

    def __init__(self, core: "_core.StereoHead", motor_names: Optional[Sequence[str]] = None) -> None:
        if not isinstance(core, _core.StereoHead):
            raise TypeError(f"StereoHead wraps a core stereo head; build one with icub_stereo(), got {type(core).__name__}")
        if not core.finalized:
            raise ValueError("StereoHead: the core stereo head is not finalised")
        self._core = core
        self._motors: Optional[Tuple[str, ...]] = None
        if motor_names is not None:
            names = tuple(motor_names)
            roles = STEREO.motors
            if len(names) != 6 or not all(isinstance(n, str) and n for n in names) or len(set(names)) != 6:
                raise ValueError(f"motor_names must be 6 different non-empty names ({', '.join(roles)}), got "
                                 f"{motor_names!r}")
            clash = [n for n in names if n in roles and names.index(n) != roles.index(n)]
            if clash:
                raise ValueError(f"motor_names {clash} are gazectl's roles of other motors ({list(roles)})")
            self._motors = None if names == tuple(roles) else names

    @property
    def motor_names(self) -> Tuple[str, ...]:
        """The 6 motors' names: the robot file's for a head read from one, else gazectl's roles."""
        return self._motors or tuple(STEREO.motors)

    shape = STEREO

    @property
    def name(self) -> str:
        return self._core.right.name

    @property
    def provenance(self) -> str:
        return self._core.right.provenance

    @property
    def up(self) -> np.ndarray:
        return self._core.right.up()

    @property
    def head_radius(self) -> float:
        return self._core.right.head_radius

    @property
    def right(self) -> HeadModel:
        """The head seen from the right eye (5 joints, eye pan = version - vergence/2)."""
        m = self.motor_names
        return HeadModel(self._core.right, joint_names=None if self._motors is None else m[:5])

    @property
    def left(self) -> HeadModel:
        """The head seen from the left eye (5 joints, eye pan = version + vergence/2)."""
        m = self.motor_names
        return HeadModel(self._core.left, joint_names=None if self._motors is None else m[:4] + m[5:])

    @property
    def lower(self) -> np.ndarray:
        """Lower limits of the 6 stereo joints [rad]."""
        r = self.right.lower
        return np.array([r[0], r[1], r[2], r[3], self._core.version_lower, self._core.vergence_lower])

    @property
    def upper(self) -> np.ndarray:
        """Upper limits of the 6 stereo joints [rad]."""
        r = self.right.upper
        return np.array([r[0], r[1], r[2], r[3], self._core.version_upper, self._core.vergence_upper])

    @property
    def velocity_limit(self) -> np.ndarray:
        """Velocity limits of the 6 MOTORS (..., eye_tilt, right pan, left pan) [rad/s]."""
        r, left = self.right.velocity_limit, self.left.velocity_limit
        return np.array([*r, left[4]])

    @property
    def effort_limit(self) -> np.ndarray:
        """Effort limits of the 6 MOTORS (..., eye_tilt, right pan, left pan) [N m]."""
        r, left = self.right.effort_limit, self.left.effort_limit
        return np.array([*r, left[4]])

    @property
    def armature(self) -> np.ndarray:
        """Rotor inertias of the 6 MOTORS at their joints (..., eye_tilt, right pan, left pan) [kg m^2]."""
        r, left = self.right.armature, self.left.armature
        return np.array([*r, left[4]])

    def __repr__(self) -> str:
        return f"StereoHead({self.name!r}, {self._limits_repr()})"

    def eye_pans(self, q: ArrayLike) -> Tuple[float, float]:
        """(right pan, left pan) [rad] of stereo angles q (6,)."""
        qa = as_vector(q, 6, "q")
        return float(qa[4] - 0.5 * qa[5]), float(qa[4] + 0.5 * qa[5])

    def fk(self, q: ArrayLike) -> Dict[str, np.ndarray]:
        """Frames (4x4, base frame) at stereo angles q (6,): the neck links, eye_tilt,
        eye_pan_right/left, eye_right, eye_left (optical axis +z) and head_center."""
        return _core.stereo_fk(self._core, self._q(q))

    def _options(self, **options: Any) -> Tuple[int, float, int, Any]:
        """The solve options of :meth:`gazectl.HeadModel.solve` (``rule``, ``roll``, ``passes``, ``up``).
        A direction's fixation point is at infinity: ``fixation`` and ``fixation_error`` are then
        reported as zero, the vergence 0 (its lower limit)."""
        return self.right._options(**options)

    def _solve_rows(self, T: np.ndarray, neck: Optional[np.ndarray], direction: bool, threads: int,
                    options: Any) -> BatchResult:
        r, roll, p, up = options
        return BatchResult(STEREO, _core.solve_stereo_batch(self._core, T, neck, r, roll, p, up, threads, direction))


def icub_stereo() -> StereoHead:
    """iCub's head with both eyes: version within the eye pan limits, vergence 0..45 deg."""
    return StereoHead(_core.icub_stereo())
