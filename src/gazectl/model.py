"""The head model and the gaze IK, over the C++ core.

Units: metres, radians, seconds, kilograms. Frames: every pose is expressed in the model's base
frame (for iCub, the robot's root frame: x backward, y to the robot's right, z up).
"""

from __future__ import annotations

import enum
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core

__all__ = [
    "JOINT_NAMES",
    "Status",
    "NeckRule",
    "GazeResult",
    "BatchResult",
    "HeadModel",
    "icub",
    "paper_head",
    "from_dh",
    "load_model",
]

JOINT_NAMES: Tuple[str, ...] = ("neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_pan")
FRAME_NAMES: Tuple[str, ...] = JOINT_NAMES + ("eye", "head_center")
DEFAULT_NECK_PASSES: int = _core.DEFAULT_NECK_PASSES
MAX_NECK_PASSES: int = _core.MAX_NECK_PASSES
#: The error reported where it is undefined (invalid input, target at the eye centre) [rad].
UNDEFINED_ERROR: float = _core.UNDEFINED_ERROR

ArrayLike = Union[Sequence[float], np.ndarray]


class Status(enum.IntEnum):
    """Outcome of one gaze solve."""

    OK = 0  #: gaze (and face) on target, within limits
    NECK_LIMITED = 1  #: a neck joint was clamped; the eyes compensate, the gaze is still on target
    GAZE_UNREACHABLE = 2  #: the eyes saturate too; the result is the closest gaze within limits
    TARGET_TOO_CLOSE = 3  #: inside the head or inside the neck's r_f radius; posture held
    INVALID_INPUT = 4  #: NaN or inf in the target or the neck angles

    @property
    def label(self) -> str:
        return self.name.lower()


class NeckRule(str, enum.Enum):
    """How the neck's redundancy is resolved."""

    NO_SIDE_TILT = "no_side_tilt"  #: the paper's virtual face: eye baseline horizontal
    FIXED_ROLL = "fixed_roll"  #: neck roll held at a given angle

    @classmethod
    def parse(cls, rule: Union[str, "NeckRule"]) -> "NeckRule":
        if isinstance(rule, NeckRule):
            return rule
        if not isinstance(rule, str):
            raise TypeError(f"rule must be a str or NeckRule, got {type(rule).__name__}")
        try:
            return cls(str(rule))
        except ValueError:
            allowed = ", ".join(repr(r.value) for r in cls)
            raise ValueError(f"rule must be one of {allowed}, got {rule!r}") from None


def _as_array(x: Any, name: str, what: str) -> np.ndarray:
    """x as a float64 array; TypeError (naming `name`) if it is not numbers at all."""
    if x is None or isinstance(x, (str, bytes, Mapping)):
        raise TypeError(f"{name} must be {what}, got {type(x).__name__}")
    try:
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be {what}, got {x!r}") from None


def _check_threads(threads: Any) -> int:
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)):
        raise TypeError(f"threads must be an integer >= 0 (0: every core), got {type(threads).__name__}")
    if threads < 0:
        raise ValueError(f"threads must be an integer >= 0 (0: every core), got {threads!r}")
    return int(threads)


def _batch_inputs(targets: Any, neck: Any, threads: Any, name: str = "targets") -> Tuple[np.ndarray, Optional[np.ndarray]]:
    """Validated batch arguments: targets as a contiguous (N, 3) array [m] (a single (3,) point
    becomes one row), neck None / (3,) / (N, 3) [rad], threads an integer >= 0. TypeError for
    arguments that are not numbers, ValueError for wrong shapes or values."""
    T = np.ascontiguousarray(_as_array(targets, name, "an (N, 3) array of numbers"))
    if T.ndim == 1 and T.shape == (3,):
        T = T.reshape(1, 3)
    if T.ndim != 2 or T.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {T.shape}")
    n = None
    if neck is not None:
        n = np.ascontiguousarray(_as_array(neck, "neck", "numbers [rad] of shape (3,) or (N, 3)"))
        if n.shape not in ((3,), (T.shape[0], 3)):
            raise ValueError(f"neck must have shape (3,) or ({T.shape[0]}, 3), got {n.shape}")
    _check_threads(threads)
    return T, n


def status_counts(status: np.ndarray) -> Dict[str, int]:
    """Number of results per status label in an array of :class:`Status` codes."""
    return {s.label: int(np.count_nonzero(status == s)) for s in Status}


def _limited_names(mask: int) -> Tuple[str, ...]:
    return tuple(name for i, name in enumerate(JOINT_NAMES) if mask & (1 << i))


@dataclass(frozen=True)
class GazeResult:
    """One gaze solve.

    Attributes:
        q: joint angles [rad], (5,): neck pitch, roll, yaw, eye tilt, eye pan; always within limits.
        status: the outcome (see :class:`Status`).
        limited: names of the joints clamped at a limit.
        gaze_error: angle between the optical axis and the direction eye -> target [rad].
        face_error: angle between the face direction and the direction head centre -> target [rad].
        side_tilt: angle of the eye baseline out of the horizontal [rad].
    """

    q: np.ndarray
    status: Status
    limited: Tuple[str, ...]
    gaze_error: float
    face_error: float
    side_tilt: float

    @property
    def reached(self) -> bool:
        """True when the gaze is on the target (status ok or neck_limited)."""
        return self.status in (Status.OK, Status.NECK_LIMITED)


@dataclass(frozen=True)
class BatchResult:
    """N gaze solves. Arrays have N rows; ``status`` holds :class:`Status` codes, ``limited`` a
    bit mask (bit i: joint i clamped)."""

    q: np.ndarray
    status: np.ndarray
    limited: np.ndarray
    gaze_error: np.ndarray
    face_error: np.ndarray
    side_tilt: np.ndarray

    def __len__(self) -> int:
        return int(self.status.shape[0])

    def __getitem__(self, i: int) -> GazeResult:
        return GazeResult(
            q=self.q[i].copy(),
            status=Status(int(self.status[i])),
            limited=_limited_names(int(self.limited[i])),
            gaze_error=float(self.gaze_error[i]),
            face_error=float(self.face_error[i]),
            side_tilt=float(self.side_tilt[i]),
        )

    def counts(self) -> Dict[str, int]:
        """Number of results per status label."""
        return status_counts(self.status)


def _as_vec(x: Any, n: int, name: str) -> np.ndarray:
    """x as a contiguous (n,) float64 array: TypeError if it is not numbers, ValueError if the shape
    is wrong."""
    a = _as_array(x, name, f"{n} numbers")
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got shape {a.shape}")
    return np.ascontiguousarray(a)


class HeadModel:
    """A five-joint head (neck pitch, roll, yaw, eye tilt, eye pan): kinematics, limits, inertia.

    Build one with :func:`icub`, :func:`paper_head`, :func:`from_dh` or :func:`load_model`.
    """

    def __init__(self, core: "_core.HeadModel") -> None:
        if not isinstance(core, _core.HeadModel):
            raise TypeError(
                f"HeadModel wraps a core model; build one with icub(), paper_head(), from_dh() or load_model(), "
                f"got {type(core).__name__}"
            )
        if not core.finalized:
            raise ValueError("HeadModel: the core model is not finalised (its IK geometry is not derived)")
        self._core = core

    # ---- description -------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._core.name

    @property
    def eye_side(self) -> str:
        return self._core.eye_side

    @property
    def provenance(self) -> str:
        """Where the model's numbers come from (and which are estimates)."""
        return self._core.provenance

    @property
    def joint_names(self) -> Tuple[str, ...]:
        return JOINT_NAMES

    @property
    def lower(self) -> np.ndarray:
        """Lower position limits [rad], (5,)."""
        return self._core.lower()

    @property
    def upper(self) -> np.ndarray:
        """Upper position limits [rad], (5,)."""
        return self._core.upper()

    @property
    def velocity_limit(self) -> np.ndarray:
        """Velocity limits [rad/s], (5,)."""
        return self._core.velocity_limit()

    @property
    def effort_limit(self) -> np.ndarray:
        """Effort (torque) limits [N m], (5,)."""
        return self._core.effort_limit()

    @property
    def up(self) -> np.ndarray:
        """The vertical (opposite to gravity) in the base frame, unit (3,)."""
        return self._core.up()

    @property
    def head_radius(self) -> float:
        """Targets closer than this to the face's point on the yaw axis are inside the head [m]."""
        return self._core.head_radius

    @property
    def r_f(self) -> float:
        """Distance from the neck roll/yaw intersection to the face line (the paper's r_f) [m]."""
        return self._core.r_f

    def joint(self, i: Union[int, str]) -> Dict[str, Any]:
        """One joint's description: placement (4x4, parent link -> joint frame at q = 0), axis
        (unit, joint frame), limits [rad], velocity [rad/s] and effort [N m] limits, and its child
        link's mass [kg], COM [m] and inertia about the COM [kg m^2] in the link frame."""
        if isinstance(i, str):
            if i not in JOINT_NAMES:
                raise ValueError(f"joint must be 0..4 or one of {list(JOINT_NAMES)}, got {i!r}")
            idx = JOINT_NAMES.index(i)
        elif isinstance(i, (int, np.integer)) and not isinstance(i, bool):
            idx = int(i)
        else:
            raise TypeError(f"joint must be an int 0..4 or a joint name, got {type(i).__name__}")
        if not 0 <= idx < 5:
            raise ValueError(f"joint index must be 0..4 or one of {list(JOINT_NAMES)}, got {i!r}")
        c = self._core
        return {
            "name": JOINT_NAMES[idx],
            "placement": c.placement(idx),
            "axis": c.axis(idx),
            "lower": float(c.lower()[idx]),
            "upper": float(c.upper()[idx]),
            "velocity_limit": float(c.velocity_limit()[idx]),
            "effort_limit": float(c.effort_limit()[idx]),
            "mass": c.link_mass(idx),
            "com": c.link_com(idx),
            "inertia": c.link_inertia(idx),
            "inertia_estimated": c.link_estimated(idx),
        }

    @property
    def head_sphere_center(self) -> np.ndarray:
        """Centre of the head sphere (radius :attr:`head_radius`): P, where the face line crosses
        the neck-yaw axis, in the neck-yaw link frame [m], (3,)."""
        T = self.T_yaw_head_center
        a = np.asarray(self._core.axis(2), dtype=np.float64)  # the yaw axis, through the link origin
        c, f = T[:3, 3], T[:3, 2]
        # closest point of the line {s a} to the line {c + t f} (they intersect: finalize checks it)
        s, _t = np.linalg.lstsq(np.column_stack([a, -f]), c, rcond=None)[0]
        return s * a

    @property
    def T_pan_eye(self) -> np.ndarray:
        """Eye-pan link -> eye (camera) frame, 4x4; optical axis +z."""
        return self._core.T_pan_eye()

    @property
    def T_yaw_head_center(self) -> np.ndarray:
        """Neck-yaw link -> head-centre (face) frame, 4x4; z forward, x toward the eye."""
        return self._core.T_yaw_head_center()

    def __repr__(self) -> str:
        lim = ", ".join(
            f"{n} [{math.degrees(lo):.0f}, {math.degrees(hi):.0f}] deg"
            for n, lo, hi in zip(JOINT_NAMES, self.lower, self.upper)
        )
        return f"HeadModel({self.name!r}, eye={self.eye_side!r}, {lim})"

    # ---- kinematics --------------------------------------------------------------------------
    def _q(self, q: ArrayLike) -> np.ndarray:
        qa = _as_vec(q, 5, "q")
        if not np.all(np.isfinite(qa)):
            raise ValueError(f"q must be finite, got {qa}")
        return qa

    def fk(self, q: ArrayLike) -> Dict[str, np.ndarray]:
        """Forward kinematics: every frame as a 4x4 array T_base_frame.

        Args:
            q: joint angles [rad], (5,).
        Returns:
            dict with the link frames ``neck_pitch`` .. ``eye_pan``, ``eye`` (camera, optical axis
            +z) and ``head_center`` (face, z forward).
        """
        return _core.fk(self._core, self._q(q))

    def fk_batch(self, q: ArrayLike, frame: str = "eye") -> np.ndarray:
        """One frame's pose at many postures: ``fk(q[i])[frame]`` for each row, looped in C++.

        Args:
            q: joint angles [rad], (N, 5), finite.
            frame: a key of :meth:`fk` (``"eye"``, ``"head_center"``, a link name).
        Returns:
            T_base_frame, (N, 4, 4).
        """
        if not isinstance(frame, str):
            raise TypeError(f"frame must be a str, got {type(frame).__name__}")
        qa = np.ascontiguousarray(np.asarray(q, dtype=np.float64))
        if qa.ndim != 2 or qa.shape[1] != 5:
            raise ValueError(f"q must have shape (N, 5), got {qa.shape}")
        return _core.fk_batch(self._core, qa, frame)

    def gaze_ray(self, q: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
        """The gaze ray at q: (origin [m], unit direction), base frame."""
        T = self.fk(q)["eye"]
        return T[:3, 3].copy(), T[:3, 2].copy()

    def face_ray(self, q: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
        """The face ray at q: (head-centre origin [m], unit face direction), base frame."""
        T = self.fk(q)["head_center"]
        return T[:3, 3].copy(), T[:3, 2].copy()

    # ---- gaze IK -----------------------------------------------------------------------------
    @staticmethod
    def _up(up: Optional[ArrayLike]) -> Optional[np.ndarray]:
        if up is None:
            return None
        u = _as_vec(up, 3, "up")
        if not np.all(np.isfinite(u)) or np.linalg.norm(u) < 1e-12:
            raise ValueError(f"up must be a finite, non-zero vector (base frame), got {u}")
        return u / np.linalg.norm(u)

    def _rule(self, rule: Union[str, NeckRule], roll: float, passes: int) -> Tuple[int, float, int]:
        r = NeckRule.parse(rule)
        if isinstance(roll, bool) or not isinstance(roll, (int, float, np.integer, np.floating)):
            raise TypeError(f"roll must be a number [rad], got {type(roll).__name__}")
        roll = float(roll)
        if r is NeckRule.FIXED_ROLL:
            lo, hi = float(self.lower[1]), float(self.upper[1])
            if not (math.isfinite(roll) and lo <= roll <= hi):
                raise ValueError(
                    f"roll must lie within the neck roll limits [{lo:.6g}, {hi:.6g}] rad, got {roll!r}"
                )
        if isinstance(passes, bool) or not isinstance(passes, (int, np.integer)):
            raise TypeError(f"passes must be an integer in [1, {MAX_NECK_PASSES}], got {passes!r}")
        if not 1 <= int(passes) <= MAX_NECK_PASSES:
            raise ValueError(f"passes must be in [1, {MAX_NECK_PASSES}], got {passes}")
        return (0 if r is NeckRule.NO_SIDE_TILT else 1), roll, int(passes)

    def solve(
        self,
        target: ArrayLike,
        neck: Optional[ArrayLike] = None,
        *,
        rule: Union[str, NeckRule] = NeckRule.NO_SIDE_TILT,
        roll: float = 0.0,
        passes: int = DEFAULT_NECK_PASSES,
        up: Optional[ArrayLike] = None,
    ) -> GazeResult:
        """The algebraic gaze IK for one target.

        Args:
            target: the point to look at [m], base frame, (3,).
            neck: measured neck angles [rad], (3,). If given, Eye_IK works from them (the control
                loop's feedback); ``q[:3]`` is always the Neck_IK result.
            rule: ``"no_side_tilt"`` (the paper's virtual face) or ``"fixed_roll"``.
            roll: the held neck roll [rad] for ``"fixed_roll"``.
            passes: at most this many closed-form passes of Neck_IK (no_side_tilt only).
            up: the vertical the eye baseline is levelled against, base frame (default the
                model's up, i.e. level with the torso; pass the measured gravity direction,
                negated, to level with respect to gravity on a tilted base).
        Returns:
            a :class:`GazeResult`. NaN or inf in ``target`` or ``neck`` gives
            ``Status.INVALID_INPUT`` (never NaN angles).
        """
        return self._solve(target, neck, rule, roll, passes, up, False)

    def solve_direction(
        self,
        direction: ArrayLike,
        neck: Optional[ArrayLike] = None,
        *,
        rule: Union[str, NeckRule] = NeckRule.NO_SIDE_TILT,
        roll: float = 0.0,
        passes: int = DEFAULT_NECK_PASSES,
        up: Optional[ArrayLike] = None,
    ) -> GazeResult:
        """Look along a direction (a target at infinity: a horizon, a star, a far landmark).

        The optical axis parallel to ``direction`` and, under the neck rule, the face too (no side
        tilt: turned and nodded onto it; fixed roll: pitch and yaw). Closed form. Limits and statuses
        as for :meth:`solve`, never ``TARGET_TOO_CLOSE``; ``gaze_error`` / ``face_error`` are the
        angles to the direction [rad].

        Args:
            direction: (3,) in the base frame, any non-zero length (zero or NaN gives
                ``Status.INVALID_INPUT``).
            neck, rule, roll, passes, up: as :meth:`solve`.
        """
        return self._solve(direction, neck, rule, roll, passes, up, True)

    def _solve(self, target: Any, neck: Any, rule: Any, roll: Any, passes: Any, up: Any, direction: bool) -> GazeResult:
        t = _as_vec(target, 3, "direction" if direction else "target")
        n = None if neck is None else _as_vec(neck, 3, "neck")
        r, roll_f, p = self._rule(rule, roll, passes)
        q, status, limited, ge, fe, st = _core.solve(self._core, t, n, r, roll_f, p, self._up(up), direction)
        return GazeResult(q, Status(status), _limited_names(limited), ge, fe, st)

    def solve_batch(
        self,
        targets: ArrayLike,
        neck: Optional[ArrayLike] = None,
        *,
        rule: Union[str, NeckRule] = NeckRule.NO_SIDE_TILT,
        roll: float = 0.0,
        passes: int = DEFAULT_NECK_PASSES,
        threads: int = 0,
        up: Optional[ArrayLike] = None,
    ) -> BatchResult:
        """The gaze IK for N targets, looped in C++ on a reusable thread pool.

        Args:
            targets: (N, 3) points [m], base frame.
            neck: None, one measured neck (3,) for all, or one per target (N, 3) [rad].
            threads: worker threads; 0 uses every core (batches below 4096 run on one).
        """
        return self._solve_batch(targets, neck, rule, roll, passes, threads, up, False)

    def solve_direction_batch(
        self,
        directions: ArrayLike,
        neck: Optional[ArrayLike] = None,
        *,
        rule: Union[str, NeckRule] = NeckRule.NO_SIDE_TILT,
        roll: float = 0.0,
        passes: int = DEFAULT_NECK_PASSES,
        threads: int = 0,
        up: Optional[ArrayLike] = None,
    ) -> BatchResult:
        """:meth:`solve_direction` for N directions (N, 3), base frame; options as :meth:`solve_batch`."""
        return self._solve_batch(directions, neck, rule, roll, passes, threads, up, True)

    def _solve_batch(
        self, targets: Any, neck: Any, rule: Any, roll: Any, passes: Any, threads: Any, up: Any, direction: bool
    ) -> BatchResult:
        T, n = _batch_inputs(targets, neck, threads, "directions" if direction else "targets")
        r, roll_f, p = self._rule(rule, roll, passes)
        Q, S, L, G, F, ST = _core.solve_batch(self._core, T, n, r, roll_f, p, int(threads), self._up(up), direction)
        return BatchResult(Q, S, L, G, F, ST)

    def neck_ik(
        self,
        target: ArrayLike,
        *,
        rule: Union[str, NeckRule] = NeckRule.NO_SIDE_TILT,
        roll: float = 0.0,
        passes: int = DEFAULT_NECK_PASSES,
        up: Optional[ArrayLike] = None,
    ) -> Tuple[np.ndarray, Status, Tuple[str, ...]]:
        """Neck_IK alone: (neck angles [rad] (3,), status, clamped joints)."""
        r, roll_f, p = self._rule(rule, roll, passes)
        q, status, limited = _core.neck_ik(self._core, _as_vec(target, 3, "target"), r, roll_f, p, self._up(up))
        return q, Status(status), _limited_names(limited)

    def to_mjcf(self, actuator: str = "torque", **options: Any) -> str:
        """The head as a MuJoCo MJCF document (:func:`gazectl.mjcf.to_mjcf`: bodies, inertias, hinge
        joints and ranges, visual geoms, the eye camera, actuators); ``from_mjcf`` reads it back."""
        from .mjcf import to_mjcf

        return to_mjcf(self, actuator, **options)

    def to_urdf(self, name: Optional[str] = None) -> str:
        """This head as URDF text (joints neck_pitch .. eye_pan, the camera frame
        ``eye_optical_frame`` with +z the optical axis, the face frame ``head_center``); loading it
        with :func:`gazectl.from_urdf` gives back the same kinematics."""
        from .urdf import head_to_urdf

        return head_to_urdf(self, name)

    def eye_ik(self, target: ArrayLike, neck: ArrayLike) -> Tuple[np.ndarray, Status, Tuple[str, ...], float]:
        """Eye_IK alone from given neck angles: (eye angles [rad] (2,), status, clamped joints,
        gaze error [rad])."""
        q, status, limited, ge = _core.eye_ik(self._core, _as_vec(target, 3, "target"), _as_vec(neck, 3, "neck"))
        return q, Status(status), _limited_names(limited), ge


def _eye(eye: str) -> str:
    if not isinstance(eye, str):
        raise TypeError(f"eye must be 'right' or 'left' (a str), got {type(eye).__name__}")
    if eye not in ("right", "left"):
        raise ValueError(f"eye must be 'right' or 'left', got {eye!r}")
    return eye


def icub(eye: str = "right") -> HeadModel:
    """The built-in iCub v2 head (iKin DH and limits; icub-models inertias; estimated eye inertia).

    Args:
        eye: ``"right"`` (default) or ``"left"``.
    """
    return HeadModel(_core.icub(_eye(eye)))


def paper_head(eye: str = "right") -> HeadModel:
    """iCub's geometry with the limits of Alshakhs et al. 2023, Table 2 (tilt = pitch, swing =
    roll, pan = yaw)."""
    return HeadModel(_core.paper_head(_eye(eye)))


def from_dh(
    rows: ArrayLike,
    *,
    H0: Optional[ArrayLike] = None,
    fixed_rows: Optional[ArrayLike] = None,
    fixed_angles: Optional[ArrayLike] = None,
    velocity_limit: Optional[ArrayLike] = None,
    effort_limit: Optional[ArrayLike] = None,
    name: str = "dh",
) -> HeadModel:
    """A head from an iKin-style DH table, ``H_i = Rz(theta_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.

    Args:
        rows: (5, 6): a [m], d [m], alpha [rad], offset [rad], lower [rad], upper [rad] for neck
            pitch, roll, yaw, eye tilt, eye pan.
        H0: root -> first DH frame, 4x4 (default identity).
        fixed_rows: (k, 4) links before the neck (e.g. a torso), a, d, alpha, offset.
        fixed_angles: (k,) angles of the fixed rows [rad] (default zeros).
        velocity_limit: (5,) [rad/s] (default 1 rad/s each, a placeholder).
        effort_limit: (5,) [N m] (default 1 N m each, a placeholder).
    Raises:
        ValueError naming the malformed field (shape, non-finite value, inverted limits, or a
        geometry the algebraic IK cannot handle).
    """
    if not isinstance(name, str):
        raise TypeError(f"name must be a str, got {type(name).__name__}")
    R = _as_array(rows, "rows", "a (5, 6) array of numbers")
    if R.shape != (5, 6):
        raise ValueError(f"rows must have shape (5, 6) (a, d, alpha, offset, lower, upper), got {R.shape}")
    H = np.eye(4) if H0 is None else _as_array(H0, "H0", "a 4x4 array of numbers")
    if H.shape != (4, 4):
        raise ValueError(f"H0 must have shape (4, 4), got {H.shape}")
    F = np.zeros((0, 4)) if fixed_rows is None else _as_array(fixed_rows, "fixed_rows", "a (k, 4) array of numbers")
    if F.size % 4 != 0:
        raise ValueError(f"fixed_rows must have shape (k, 4): a, d, alpha, offset; got {F.shape}")
    F = F.reshape(-1, 4)
    A = np.zeros(F.shape[0]) if fixed_angles is None else _as_array(fixed_angles, "fixed_angles", "numbers [rad]").reshape(-1)
    core = _core.from_dh(
        np.ascontiguousarray(H), np.ascontiguousarray(F), np.ascontiguousarray(A), np.ascontiguousarray(R), name
    )
    vel = np.ones(5) if velocity_limit is None else _as_vec(velocity_limit, 5, "velocity_limit")
    eff = np.ones(5) if effort_limit is None else _as_vec(effort_limit, 5, "effort_limit")
    return _rebuild(HeadModel(core), velocity_limit=vel, effort_limit=eff)


def _rebuild(model: HeadModel, **changes: Any) -> HeadModel:
    """A copy of `model` with some parts changed, validated again by the core."""
    j = [model.joint(i) for i in range(5)]
    parts: Dict[str, Any] = dict(
        name=model.name,
        eye_side=model.eye_side,
        placements=np.stack([x["placement"] for x in j]),
        axes=np.stack([x["axis"] for x in j]),
        lower=np.array([x["lower"] for x in j]),
        upper=np.array([x["upper"] for x in j]),
        velocity_limit=np.array([x["velocity_limit"] for x in j]),
        effort_limit=np.array([x["effort_limit"] for x in j]),
        masses=np.array([x["mass"] for x in j]),
        coms=np.stack([x["com"] for x in j]),
        inertias=np.stack([x["inertia"] for x in j]),
        estimated=np.array([x["inertia_estimated"] for x in j], dtype=bool),
        T_pan_eye=model.T_pan_eye,
        T_yaw_head_center=model.T_yaw_head_center,
        up=model.up,
        head_radius=model.head_radius,
        provenance=model.provenance,
    )
    unknown = set(changes) - set(parts)
    if unknown:
        raise ValueError(f"unknown model fields {sorted(unknown)}; allowed: {sorted(parts)}")
    parts.update(changes)
    limits = np.stack(
        [
            _as_vec(parts["lower"], 5, "lower"),
            _as_vec(parts["upper"], 5, "upper"),
            _as_vec(parts["velocity_limit"], 5, "velocity_limit"),
            _as_vec(parts["effort_limit"], 5, "effort_limit"),
        ],
        axis=1,
    )
    c = lambda a: np.ascontiguousarray(np.asarray(a, dtype=np.float64))  # noqa: E731
    core = _core.make_model(
        str(parts["name"]),
        str(parts["eye_side"]),
        c(parts["placements"]).reshape(5, 4, 4),
        c(parts["axes"]).reshape(5, 3),
        np.ascontiguousarray(limits),
        c(parts["masses"]).reshape(5),
        c(parts["coms"]).reshape(5, 3),
        c(parts["inertias"]).reshape(5, 3, 3),
        np.ascontiguousarray(np.asarray(parts["estimated"], dtype=bool).reshape(5)),
        c(parts["T_pan_eye"]).reshape(4, 4),
        c(parts["T_yaw_head_center"]).reshape(4, 4),
        c(parts["up"]).reshape(3),
        float(parts["head_radius"]),
        str(parts["provenance"]),
    )
    return HeadModel(core)


def with_changes(model: HeadModel, **changes: Any) -> HeadModel:
    """A validated copy of ``model`` with named parts replaced, e.g. ``lower=...``, ``upper=...``,
    ``effort_limit=...``, ``head_radius=...``."""
    return _rebuild(model, **changes)


_DH_ROW_KEYS = ("a", "d", "alpha", "offset", "lower", "upper")


def load_model(path: Union[str, Path]) -> HeadModel:
    """Load a head from a JSON or TOML DH description.

    The file holds ``name`` (optional), ``angle_unit`` (``"rad"`` default or ``"deg"``, applied to
    alpha, offset, limits and fixed angles), ``H0`` (4x4, optional), ``fixed_rows`` (optional list
    of {a, d, alpha, offset}), ``fixed_angles`` (optional), ``rows``: five {a, d, alpha, offset,
    lower, upper} for neck pitch, roll, yaw, eye tilt, eye pan, and optionally ``velocity_limit``
    [rad/s or deg/s] and ``effort_limit`` [N m] lists of five.
    """
    p = Path(path)
    return model_from_dict(read_table_file(p, "model file"), source=str(p))


def read_table_file(path: Union[str, Path], what: str) -> Any:
    """The contents of a TOML (by its .toml suffix) or JSON file; ValueError naming `what` and the
    file if it cannot be read or parsed."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as e:
        raise ValueError(f"cannot read {what} {str(p)!r}: {e}") from None
    kind = "toml" if p.suffix.lower() == ".toml" else "json"
    try:
        if kind == "toml":
            try:
                import tomllib  # type: ignore[import-not-found]
            except ModuleNotFoundError:  # Python < 3.11
                import tomli as tomllib  # type: ignore[no-redef]
            return tomllib.loads(text)
        return json.loads(text)
    except Exception as e:  # noqa: BLE001 - any parse error becomes a ValueError naming the file
        raise ValueError(f"{what} {str(p)!r} is not valid {kind}: {e}") from None


def model_from_dict(data: Mapping[str, Any], source: str = "model") -> HeadModel:
    """A head from a dict in the format of :func:`load_model`."""
    if not isinstance(data, Mapping):
        raise ValueError(f"{source}: the model must be a table/object")
    allowed = {"name", "angle_unit", "H0", "fixed_rows", "fixed_angles", "rows", "velocity_limit", "effort_limit"}
    unknown = set(data) - allowed
    if unknown:
        raise ValueError(f"{source}: unknown keys {sorted(unknown)}; allowed: {sorted(allowed)}")
    unit = data.get("angle_unit", "rad")
    if unit not in ("rad", "deg"):
        raise ValueError(f"{source}: angle_unit must be 'rad' or 'deg', got {unit!r}")
    k = math.pi / 180.0 if unit == "deg" else 1.0
    rows = data.get("rows")
    if not isinstance(rows, list) or len(rows) != 5:
        raise ValueError(f"{source}: rows must be a list of 5 DH rows (neck pitch, roll, yaw, eye tilt, eye pan)")
    R = np.zeros((5, 6))
    for i, row in enumerate(rows):
        if not isinstance(row, Mapping):
            raise ValueError(f"{source}: rows[{i}] must be a table with keys {list(_DH_ROW_KEYS)}")
        missing = [key for key in _DH_ROW_KEYS if key not in row]
        extra = sorted(set(row) - set(_DH_ROW_KEYS))
        if missing or extra:
            raise ValueError(f"{source}: rows[{i}] ({JOINT_NAMES[i]}): missing {missing}, unknown {extra}; "
                             f"needs exactly {list(_DH_ROW_KEYS)}")
        for j, key in enumerate(_DH_ROW_KEYS):
            v = row[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{source}: rows[{i}] ({JOINT_NAMES[i]}).{key} must be a finite number, got {v!r}")
            R[i, j] = float(v) * (k if key in ("alpha", "offset", "lower", "upper") else 1.0)
        if not R[i, 4] < R[i, 5]:
            raise ValueError(f"{source}: rows[{i}] ({JOINT_NAMES[i]}): lower limit must be below upper limit, "
                             f"got [{row['lower']}, {row['upper']}] {unit}")
    fixed = data.get("fixed_rows", [])
    F = np.zeros((len(fixed), 4))
    for i, row in enumerate(fixed):
        for j, key in enumerate(("a", "d", "alpha", "offset")):
            if not isinstance(row, Mapping) or key not in row:
                raise ValueError(f"{source}: fixed_rows[{i}] needs keys a, d, alpha, offset")
            F[i, j] = float(row[key]) * (k if key in ("alpha", "offset") else 1.0)
    A = np.asarray(data.get("fixed_angles", [0.0] * len(fixed)), dtype=np.float64) * k
    vel = data.get("velocity_limit")
    return from_dh(
        R,
        H0=data.get("H0"),
        fixed_rows=F,
        fixed_angles=A,
        velocity_limit=None if vel is None else np.asarray(vel, dtype=np.float64) * k,
        effort_limit=data.get("effort_limit"),
        name=str(data.get("name", "dh")),
    )
