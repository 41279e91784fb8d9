"""The server's values: what a tick sends (:class:`Command`), the state it publishes
(:class:`ServeState`), an :class:`Event`, and the errors (:class:`InputRejected`, :class:`ServeError`).
Units: metres, radians, seconds."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Tuple

import numpy as np

__all__ = ["ServeError", "InputRejected", "Event", "Command", "ServeState"]


class ServeError(RuntimeError):
    """The server cannot do what was asked (not started, closed, no joint state yet)."""


class InputRejected(ValueError):
    """An input refused before it reached the tick; ``reason`` is a short code (``non_finite``,
    ``joint_names``, ``unknown_frame``, ``inactive``, ``shape``, ``pointing``, ``value``, ``busy``: the
    controller's mailbox is full)."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


@dataclass(frozen=True)
class Event:
    kind: str
    time: float
    message: str = ""
    data: Dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> Dict[str, Any]:
        return {"kind": self.kind, "time": self.time, "message": self.message, "data": self.data}


@dataclass(frozen=True)
class Command:
    """What the robot's motors get this tick, per motor in ``names`` (the robot's joint names).

    Attributes:
        stamp: the time of the joint state the tick used [s].
        time: when the tick ran [s].
        actuator: ``"position"`` (``values`` = q_ref [rad]), ``"velocity"`` (qd_cmd [rad/s]) or
            ``"torque"`` (tau [N m]).
        q_ref, qd_ref: the references per motor (also for torque motors).
        hold: the controller is not active (inactive, fault, or the robot silent).
    """

    stamp: float
    time: float
    actuator: str
    names: Tuple[str, ...]
    values: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    hold: bool


@dataclass(frozen=True)
class ServeState:
    """The controller's state at a tick, the poses at the measured posture of ``stamp``."""

    stamp: float
    time: float
    state: str
    reason: str
    status: str
    comm_ok: bool
    has_target: bool
    target: Optional[np.ndarray]
    gaze_errors: Tuple[float, ...]
    fixation_point: Optional[np.ndarray]
    angles: Tuple[float, float, float]
    q: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    motion_done: bool
    poses: Dict[str, np.ndarray]
    names: Tuple[str, ...]

    def to_dict(self) -> Dict[str, Any]:
        def a(x: Any) -> Any:
            return None if x is None else np.asarray(x).tolist()

        return {"stamp": self.stamp, "time": self.time, "state": self.state, "reason": self.reason, "status": self.status,
                "comm_ok": self.comm_ok, "has_target": self.has_target, "target": a(self.target),
                "gaze_errors": list(self.gaze_errors), "fixation_point": a(self.fixation_point), "angles": list(self.angles),
                "names": list(self.names), "q": a(self.q), "q_ref": a(self.q_ref), "qd_ref": a(self.qd_ref),
                "motion_done": self.motion_done, "poses": {k: a(v) for k, v in self.poses.items()}}
