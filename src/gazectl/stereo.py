"""Both eyes: iCub's shared eye tilt, version and vergence, and the exact stereo gaze IK.

Joint vector (6,): neck pitch, roll, yaw, eye tilt, version, vergence [rad]; each eye's pan is
version -/+ vergence/2 (right/left), a positive vergence converges the eyes. Both optical axes
pass through the target (a 3D fixation point) whenever the status is ok or neck_limited.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from . import _core
from .model import DEFAULT_NECK_PASSES, ArrayLike, HeadModel, NeckRule, Status, _as_vec, _batch_inputs, status_counts

__all__ = ["STEREO_JOINT_NAMES", "StereoHead", "StereoResult", "StereoBatchResult", "icub_stereo"]

STEREO_JOINT_NAMES: Tuple[str, ...] = ("neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_version", "eye_vergence")


@dataclass(frozen=True)
class StereoResult:
    """One stereo solve. Errors in [rad]; ``fixation`` is the mid-point of the closest points of
    the two optical axes [m] and ``fixation_error`` its distance to the target [m]."""

    q: np.ndarray
    status: Status
    limited: Tuple[str, ...]
    gaze_error_right: float
    gaze_error_left: float
    face_error: float
    side_tilt: float
    fixation: np.ndarray
    fixation_error: float


@dataclass(frozen=True)
class StereoBatchResult:
    q: np.ndarray
    status: np.ndarray
    limited: np.ndarray
    gaze_error_right: np.ndarray
    gaze_error_left: np.ndarray
    face_error: np.ndarray
    side_tilt: np.ndarray
    fixation: np.ndarray
    fixation_error: np.ndarray

    def __len__(self) -> int:
        return int(self.status.shape[0])

    def __getitem__(self, i: int) -> StereoResult:
        return StereoResult(
            q=self.q[i].copy(),
            status=Status(int(self.status[i])),
            limited=tuple(n for j, n in enumerate(STEREO_JOINT_NAMES) if int(self.limited[i]) & (1 << j)),
            gaze_error_right=float(self.gaze_error_right[i]),
            gaze_error_left=float(self.gaze_error_left[i]),
            face_error=float(self.face_error[i]),
            side_tilt=float(self.side_tilt[i]),
            fixation=self.fixation[i].copy(),
            fixation_error=float(self.fixation_error[i]),
        )

    def counts(self) -> Dict[str, int]:
        return status_counts(self.status)


class StereoHead:
    """A head with both eyes (one neck, a shared tilt, version and vergence)."""

    def __init__(self, core: "_core.StereoHead") -> None:
        if not isinstance(core, _core.StereoHead):
            raise TypeError(f"StereoHead wraps a core stereo head; build one with icub_stereo(), got {type(core).__name__}")
        if not core.finalized:
            raise ValueError("StereoHead: the core stereo head is not finalised")
        self._core = core

    @property
    def right(self) -> HeadModel:
        """The head seen from the right eye (5 joints, eye pan = version - vergence/2)."""
        return HeadModel(self._core.right)

    @property
    def left(self) -> HeadModel:
        """The head seen from the left eye (5 joints, eye pan = version + vergence/2)."""
        return HeadModel(self._core.left)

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

    def eye_pans(self, q: ArrayLike) -> Tuple[float, float]:
        """(right pan, left pan) [rad] of stereo angles q (6,)."""
        qa = _as_vec(q, 6, "q")
        return float(qa[4] - 0.5 * qa[5]), float(qa[4] + 0.5 * qa[5])

    def fk(self, q: ArrayLike) -> Dict[str, np.ndarray]:
        """Frames (4x4, base frame) at stereo angles q (6,): the neck links, eye_tilt,
        eye_pan_right/left, eye_right, eye_left (optical axis +z) and head_center."""
        qa = _as_vec(q, 6, "q")
        if not np.all(np.isfinite(qa)):
            raise ValueError(f"q must be finite, got {qa}")
        return _core.stereo_fk(self._core, qa)

    def solve_batch(
        self,
        targets: ArrayLike,
        neck: Optional[ArrayLike] = None,
        *,
        rule: Union[str, NeckRule] = NeckRule.NO_SIDE_TILT,
        roll: float = 0.0,
        passes: int = DEFAULT_NECK_PASSES,
        up: Optional[ArrayLike] = None,
        threads: int = 0,
    ) -> StereoBatchResult:
        """The stereo gaze IK for N targets (N, 3) [m, base frame]; neck: None, (3,) or (N, 3);
        threads: worker threads of the reusable pool, 0 every core (batches below 4096 run on one)."""
        return self._solve_batch(targets, neck, rule, roll, passes, up, threads, False)

    def solve_direction_batch(
        self,
        directions: ArrayLike,
        neck: Optional[ArrayLike] = None,
        *,
        rule: Union[str, NeckRule] = NeckRule.NO_SIDE_TILT,
        roll: float = 0.0,
        passes: int = DEFAULT_NECK_PASSES,
        up: Optional[ArrayLike] = None,
        threads: int = 0,
    ) -> StereoBatchResult:
        """:meth:`solve_direction` for N directions (N, 3), base frame."""
        return self._solve_batch(directions, neck, rule, roll, passes, up, threads, True)

    def _solve_batch(
        self, targets: Any, neck: Any, rule: Any, roll: Any, passes: Any, up: Any, threads: Any, direction: bool
    ) -> StereoBatchResult:
        T, n = _batch_inputs(targets, neck, threads, "directions" if direction else "targets")
        right = self.right
        r, roll_f, p = right._rule(rule, roll, passes)
        d = _core.solve_stereo_batch(self._core, T, n, r, roll_f, p, right._up(up), int(threads), direction)
        return StereoBatchResult(**d)

    def solve(self, target: ArrayLike, neck: Optional[ArrayLike] = None, **kwargs: Any) -> StereoResult:
        """The stereo gaze IK for one target [m, base frame]; options as :meth:`HeadModel.solve`."""
        t = _as_vec(target, 3, "target")
        n = None if neck is None else _as_vec(neck, 3, "neck")
        return self.solve_batch(t.reshape(1, 3), n, **kwargs)[0]

    def solve_direction(self, direction: ArrayLike, neck: Optional[ArrayLike] = None, **kwargs: Any) -> StereoResult:
        """Both eyes look along ``direction`` (base frame, any non-zero length): both optical axes
        parallel to it, vergence 0 (its lower limit), the neck as :meth:`HeadModel.solve_direction`.
        The fixation point is at infinity: ``fixation`` and ``fixation_error`` are reported as zero."""
        t = _as_vec(direction, 3, "direction")
        n = None if neck is None else _as_vec(neck, 3, "neck")
        return self.solve_direction_batch(t.reshape(1, 3), n, **kwargs)[0]


def icub_stereo() -> StereoHead:
    """iCub's head with both eyes: version within the eye pan limits, vergence 0..45 deg."""
    return StereoHead(_core.icub_stereo())
