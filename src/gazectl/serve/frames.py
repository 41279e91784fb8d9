"""Frames for the server: targets given in any frame of the head (or of the robot's description)
brought into the controller's base frame, and the head's and eyes' poses at a measured posture.

Without a description, the frames are the head model's own (:meth:`gazectl.HeadModel.fk`: the base,
each neck and eye link, ``eye`` / ``eye_right`` / ``eye_left``, ``head_center``), under the head's
names and, for a head read from a file, the file's link names of the camera frames. With a URDF
description (the ``robot_description`` string a ROS stack publishes), every link of the file is a
frame: its pose comes from Pinocchio's forward kinematics of the file itself at the robot's joint
states (every joint the robot reports; the others at zero), relative to the head's base link.
There is no tf2 here: the head chain's own transforms are the tree.

Units: metres, radians.
"""

from __future__ import annotations

import math
from typing import Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

__all__ = ["FrameError", "HeadFrames", "DescriptionFrames"]


class FrameError(ValueError):
    """A frame the server does not know (the message lists the known ones)."""


def _known(names: Sequence[str], limit: int = 12) -> str:
    names = sorted(set(names))
    more = f", ... ({len(names) - limit} more)" if len(names) > limit else ""
    return ", ".join(repr(n) for n in names[:limit]) + more


class HeadFrames:
    """The head model's frames (module docstring).

    Args:
        head: the controlled head (HeadModel, StereoHead, PanTiltHead).
        base_frame: the base frame's name (the file's base link, or ``"base"``).
        aliases: more names for the head's frames (e.g. the file's camera link -> ``eye_right``).
    """

    def __init__(self, head, base_frame: str = "base", aliases: Optional[Mapping[str, str]] = None) -> None:
        self.head = head
        self.base_frame = base_frame
        self.aliases: Dict[str, str] = dict(aliases or {})

    def names(self, q_control: np.ndarray) -> Tuple[str, ...]:
        return tuple(dict.fromkeys((self.base_frame, "base") + tuple(self.head.fk(q_control)) + tuple(self.aliases)))

    def pose(self, frame: str, q_control: np.ndarray, joints: Optional[Mapping[str, float]] = None) -> np.ndarray:
        """T_base_frame (4x4) at the controller's coordinates ``q_control``."""
        if frame in ("", "base", self.base_frame):
            return np.eye(4)
        frames = self.head.fk(q_control)
        key = self.aliases.get(frame, frame)
        if key not in frames:
            raise FrameError(f"unknown frame {frame!r}; known frames: {_known(self.names(q_control))}")
        return frames[key]


class DescriptionFrames(HeadFrames):
    """Every link of a URDF description, by Pinocchio's FK of the file at the robot's joint states;
    the head model's own frames (``eye_right``, ``head_center``, ...) as in :class:`HeadFrames`."""

    def __init__(self, head, urdf_text: str, base_frame: str, aliases: Optional[Mapping[str, str]] = None) -> None:
        super().__init__(head, base_frame, aliases)
        import pinocchio as pin

        try:
            self._model = pin.buildModelFromXML(urdf_text)
        except Exception as e:  # noqa: BLE001 (Pinocchio raises several types)
            raise ValueError(f"robot_description: Pinocchio cannot read it as URDF: {e}") from None
        self._pin = pin
        self._data = self._model.createData()
        self._links = {f.name: i for i, f in enumerate(self._model.frames) if f.type == pin.FrameType.BODY}
        if base_frame not in self._links:
            raise FrameError(f"the head's base link {base_frame!r} is not a link of the description; "
                             f"links: {_known(self._links)}")
        self._joint_index = {self._model.names[j]: (self._model.joints[j].idx_q, self._model.joints[j].nq)
                             for j in range(1, self._model.njoints)}

    def names(self, q_control: np.ndarray) -> Tuple[str, ...]:
        return tuple(self._links) + super().names(q_control)

    def pose(self, frame: str, q_control: np.ndarray, joints: Optional[Mapping[str, float]] = None) -> np.ndarray:
        if frame not in self._links or frame == self.base_frame:
            return super().pose(frame, q_control, joints)
        pin = self._pin
        q = pin.neutral(self._model)
        for name, value in (joints or {}).items():
            where = self._joint_index.get(name)
            if where is None or not math.isfinite(value):
                continue
            i, nq = where
            if nq == 1:
                q[i] = value
            elif nq == 2:  # a continuous joint: (cos, sin)
                q[i], q[i + 1] = math.cos(value), math.sin(value)
        pin.framesForwardKinematics(self._model, self._data, q)
        T_w_base = self._data.oMf[self._links[self.base_frame]]
        return (T_w_base.inverse() * self._data.oMf[self._links[frame]]).homogeneous
