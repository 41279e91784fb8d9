"""Pan-tilt heads: two joints (pan, then tilt) carrying a camera anywhere on the head, and their
exact, bounded-time look-at (the C++ core's ``solve_pan_tilt``).

Units: metres, radians. Every pose is in the head's base frame. Joint vector (2,): pan, tilt.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np

from . import _core
from .model import ArrayLike, Status, _as_vec, status_counts

__all__ = [
    "PAN_TILT_JOINTS",
    "PanTiltConditions",
    "PanTiltResult",
    "PanTiltBatchResult",
    "PanTiltBranches",
    "PanTiltHead",
    "make_pan_tilt",
]

#: The roles of the two joints, in the order of every joint vector.
PAN_TILT_JOINTS: Tuple[str, str] = ("pan", "tilt")


def _limited_names(mask: int) -> Tuple[str, ...]:
    return tuple(name for i, name in enumerate(PAN_TILT_JOINTS) if mask & (1 << i))


@dataclass(frozen=True)
class PanTiltResult:
    """One look-at.

    Attributes:
        q: pan, tilt [rad], (2,); always within limits.
        status: ``OK`` (optical axis through the target), ``GAZE_UNREACHABLE`` (closest gaze within
            limits), ``TARGET_TOO_CLOSE`` (no line of the camera passes through the target; posture
            held) or ``INVALID_INPUT``.
        limited: the joints at a limit (gaze_unreachable).
        gaze_error: angle between the optical axis and the direction camera -> target, by FK [rad].
        distance: the target's distance along the optical axis [m] (0 for a direction).
        branch: 0 or 1, which of the two exact solutions; -1 when none was returned.
    """

    q: np.ndarray
    status: Status
    limited: Tuple[str, ...]
    gaze_error: float
    distance: float
    branch: int

    @property
    def reached(self) -> bool:
        """True when the optical axis passes through the target."""
        return self.status == Status.OK


@dataclass(frozen=True)
class PanTiltBatchResult:
    """N look-ats; arrays of N rows (``status``: :class:`Status` codes, ``limited``: bit mask)."""

    q: np.ndarray
    status: np.ndarray
    limited: np.ndarray
    gaze_error: np.ndarray
    distance: np.ndarray
    branch: np.ndarray

    def __len__(self) -> int:
        return int(self.status.shape[0])

    def __getitem__(self, i: int) -> PanTiltResult:
        return PanTiltResult(
            q=self.q[i].copy(),
            status=Status(int(self.status[i])),
            limited=_limited_names(int(self.limited[i])),
            gaze_error=float(self.gaze_error[i]),
            distance=float(self.distance[i]),
            branch=int(self.branch[i]),
        )

    def counts(self) -> Dict[str, int]:
        """Number of results per status label."""
        return status_counts(self.status)


@dataclass(frozen=True)
class PanTiltBranches:
    """Both exact solutions of a look-at, limits ignored: ``q`` (2, 2) rows per branch [rad],
    ``valid`` per branch, ``distance`` along the optical axis [m]."""

    q: np.ndarray
    valid: Tuple[bool, bool]
    distance: Tuple[float, float]


@dataclass(frozen=True)
class PanTiltConditions:
    """The geometry the closed form relies on, measured on the model.

    Attributes:
        optical_skew: angle of the optical axis out of the plane normal to the tilt axis [rad]; the
            look-at is exact when it is 0 and reports its residual otherwise.
        axes_angle: angle between the pan and tilt axes [rad] (pi/2: perpendicular; any non-zero
            angle is handled).
        axes_distance: distance between the pan and tilt axis lines [m] (handled; 0 if they meet).
        line_offset: distance from the tilt axis to the optical line [m]: targets closer than this
            to the tilt axis cannot be looked at.
    """

    optical_skew: float
    axes_angle: float
    axes_distance: float
    line_offset: float


def _measured(measured: Optional[ArrayLike], n: Optional[int] = None) -> Optional[np.ndarray]:
    if measured is None:
        return None
    try:
        m = np.ascontiguousarray(np.asarray(measured, dtype=np.float64))
    except (TypeError, ValueError):
        raise ValueError(f"measured must be pan, tilt angles [rad], got {measured!r}") from None
    allowed = ((2,),) if n is None else ((2,), (n, 2))
    if m.shape not in allowed:
        raise ValueError(f"measured must have shape {' or '.join(str(a) for a in allowed)}, got {m.shape}")
    return m


def _targets(targets: ArrayLike, what: str) -> np.ndarray:
    try:
        T = np.ascontiguousarray(np.asarray(targets, dtype=np.float64))
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be an (N, 3) array of numbers") from None
    if T.shape == (3,):
        T = T.reshape(1, 3)
    if T.ndim != 2 or T.shape[1] != 3:
        raise ValueError(f"{what} must have shape (N, 3), got {T.shape}")
    return T


def _threads(threads: Any) -> int:
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 0:
        raise ValueError(f"threads must be an integer >= 0 (0: every core), got {threads!r}")
    return int(threads)


class PanTiltHead:
    """A two-joint pan-tilt head with a camera. Build one with :func:`make_pan_tilt` or
    :func:`gazectl.from_urdf`."""

    def __init__(self, core: "_core.PanTiltHead") -> None:
        self._core = core

    # ---- description -------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._core.name

    @property
    def provenance(self) -> str:
        """Where the numbers come from (the source file, the frames chosen)."""
        return self._core.provenance

    @property
    def joint_names(self) -> Tuple[str, str]:
        """The two joints' names (as in the source file): pan, tilt."""
        return tuple(self._core.joint_names)  # type: ignore[return-value]

    @property
    def lower(self) -> np.ndarray:
        """Lower position limits [rad], (2,)."""
        return self._core.lower()

    @property
    def upper(self) -> np.ndarray:
        """Upper position limits [rad], (2,)."""
        return self._core.upper()

    @property
    def velocity_limit(self) -> np.ndarray:
        """[rad/s], (2,)."""
        return self._core.velocity_limit()

    @property
    def effort_limit(self) -> np.ndarray:
        """[N m], (2,)."""
        return self._core.effort_limit()

    @property
    def T_tilt_camera(self) -> np.ndarray:
        """Tilt link -> camera frame, 4x4."""
        return self._core.T_tilt_camera()

    @property
    def optical_axis(self) -> np.ndarray:
        """The optical axis in the camera frame, unit (3,)."""
        return self._core.optical_axis()

    @property
    def max_optical_skew(self) -> float:
        """The largest optical skew this model was accepted with [rad]."""
        return self._core.max_optical_skew

    @property
    def head_center(self) -> np.ndarray:
        """The head centre: the pan axis's point nearest the tilt axis, base frame [m] (fixed)."""
        return self._core.head_center()

    @property
    def head_radius(self) -> float:
        """Targets closer than this to :attr:`head_center` are inside the head [m]."""
        return self._core.head_radius

    @property
    def up(self) -> np.ndarray:
        """The vertical (opposite to gravity), base frame, unit (3,)."""
        return self._core.up()

    @property
    def conditions(self) -> PanTiltConditions:
        """The geometric conditions of the closed form, measured on this model."""
        return PanTiltConditions(**self._core.conditions())

    def joint(self, i: Any) -> Dict[str, Any]:
        """Joint ``i`` (0 / ``"pan"``, 1 / ``"tilt"``): placement (4x4, parent link -> joint frame at
        q = 0), unit axis (joint frame), limits [rad], velocity [rad/s] and effort [N m] limits, and
        its child link's mass [kg], COM [m] and inertia about the COM [kg m^2], link frame."""
        if isinstance(i, str):
            if i not in PAN_TILT_JOINTS:
                raise ValueError(f"joint must be 0, 1, 'pan' or 'tilt', got {i!r}")
            i = PAN_TILT_JOINTS.index(i)
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= int(i) <= 1:
            raise ValueError(f"joint must be 0, 1, 'pan' or 'tilt', got {i!r}")
        c, k = self._core, int(i)
        return {
            "role": PAN_TILT_JOINTS[k],
            "name": self.joint_names[k],
            "placement": c.placement(k),
            "axis": c.axis(k),
            "lower": float(c.lower()[k]),
            "upper": float(c.upper()[k]),
            "velocity_limit": float(c.velocity_limit()[k]),
            "effort_limit": float(c.effort_limit()[k]),
            "mass": c.link_mass(k),
            "com": c.link_com(k),
            "inertia": c.link_inertia(k),
        }

    def __repr__(self) -> str:
        lim = ", ".join(
            f"{n} [{np.degrees(lo):.0f}, {np.degrees(hi):.0f}] deg" for n, lo, hi in zip(self.joint_names, self.lower, self.upper)
        )
        return f"PanTiltHead({self.name!r}, {lim})"

    # ---- kinematics --------------------------------------------------------------------------
    def fk(self, q: ArrayLike) -> Dict[str, np.ndarray]:
        """Frames at q = (pan, tilt) [rad] as 4x4 T_base_frame: ``pan``, ``tilt`` (link frames) and
        ``camera``."""
        qa = _as_vec(q, 2, "q")
        if not np.all(np.isfinite(qa)):
            raise ValueError(f"q must be finite, got {qa}")
        return _core.pan_tilt_fk(self._core, qa)

    def gaze_ray(self, q: ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
        """The optical axis at q: (camera origin [m], unit direction), base frame."""
        T = self.fk(q)["camera"]
        return T[:3, 3].copy(), T[:3, :3] @ self.optical_axis

    # ---- look-at -----------------------------------------------------------------------------
    def _batch(self, targets: ArrayLike, measured: Optional[ArrayLike], direction: bool, threads: int,
               what: str) -> PanTiltBatchResult:
        T = _targets(targets, what)
        m = _measured(measured, T.shape[0])
        Q, S, L, G, D, B = _core.pan_tilt_solve_batch(self._core, T, m, direction, _threads(threads))
        return PanTiltBatchResult(Q, S, L, G, D, B)

    def solve(self, target: ArrayLike, measured: Optional[ArrayLike] = None) -> PanTiltResult:
        """Put the optical axis through ``target`` [m, base frame], (3,).

        Args:
            measured: the current (pan, tilt) [rad]; of the two exact solutions the one within
                limits nearest to it is returned (default: nearest the zero posture).
        """
        return self._batch(_as_vec(target, 3, "target"), _measured(measured), False, 0, "target")[0]

    def solve_batch(self, targets: ArrayLike, measured: Optional[ArrayLike] = None, *, threads: int = 0) -> PanTiltBatchResult:
        """:meth:`solve` for (N, 3) targets, looped in C++; measured: None, (2,) or (N, 2)."""
        return self._batch(targets, measured, False, threads, "targets")

    def solve_direction(self, direction: ArrayLike, measured: Optional[ArrayLike] = None) -> PanTiltResult:
        """Point the optical axis along ``direction`` (base frame, any non-zero length): a target at
        infinity."""
        return self._batch(_as_vec(direction, 3, "direction"), _measured(measured), True, 0, "direction")[0]

    def solve_direction_batch(self, directions: ArrayLike, measured: Optional[ArrayLike] = None, *,
                              threads: int = 0) -> PanTiltBatchResult:
        """:meth:`solve_direction` for (N, 3) directions."""
        return self._batch(directions, measured, True, threads, "directions")

    def branches(self, target: ArrayLike, *, direction: bool = False) -> PanTiltBranches:
        """Both exact solutions for a point (or a direction), limits ignored."""
        Q, valid, dist = _core.pan_tilt_branches(self._core, _as_vec(target, 3, "target"), bool(direction))
        return PanTiltBranches(Q, tuple(valid), tuple(dist))  # type: ignore[arg-type]

    def to_urdf(self, name: Optional[str] = None) -> str:
        """This head as URDF text (base link, pan and tilt links, the camera frame)."""
        from .urdf import pan_tilt_to_urdf

        return pan_tilt_to_urdf(self, name)


def _stack(parts: Any, shape: Tuple[int, ...], name: str) -> np.ndarray:
    try:
        a = np.asarray(parts, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers of shape {shape}") from None
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    return np.ascontiguousarray(a)


def _radius(r: Any) -> float:
    if isinstance(r, bool) or not isinstance(r, (int, float, np.floating)) or not (float(r) >= 0.0) or not np.isfinite(r):
        raise ValueError(f"head_radius must be a finite number >= 0 [m], got {r!r}")
    return float(r)


def make_pan_tilt(
    placements: ArrayLike,
    axes: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    T_tilt_camera: ArrayLike,
    *,
    optical_axis: ArrayLike = (0.0, 0.0, 1.0),
    velocity_limit: ArrayLike = (1.0, 1.0),
    effort_limit: ArrayLike = (1.0, 1.0),
    masses: ArrayLike = (0.0, 0.0),
    coms: Optional[ArrayLike] = None,
    inertias: Optional[ArrayLike] = None,
    joint_names: Tuple[str, str] = PAN_TILT_JOINTS,
    max_optical_skew: float = 1e-9,
    head_radius: Optional[float] = None,
    name: str = "pan_tilt",
    provenance: str = "",
    up: ArrayLike = (0.0, 0.0, 1.0),
) -> PanTiltHead:
    """A pan-tilt head from its parts, validated by the core.

    Args:
        placements: (2, 4, 4) base -> pan joint frame, pan link -> tilt joint frame (at q = 0).
        axes: (2, 3) unit joint axes, each in its joint frame.
        lower, upper: (2,) position limits [rad].
        T_tilt_camera: 4x4 tilt link -> camera frame.
        optical_axis: the optical axis in the camera frame, unit (3,) (ROS optical frames: +z).
        velocity_limit: (2,) [rad/s]; effort_limit: (2,) [N m]; masses (2,) [kg]; coms (2, 3) [m]
            and inertias (2, 3, 3) [kg m^2] of the pan and tilt links, link frames.
        max_optical_skew: the largest angle of the optical axis out of the plane normal to the tilt
            axis accepted [rad]; above 1e-12 the look-at is approximate and reports its residual.
        head_radius: targets closer than this to the head centre (the pan axis's point nearest the
            tilt axis) are inside the head: target_too_close [m]. Default: the camera's distance
            from the head centre at the zero posture.
        up: the vertical (opposite to gravity) in the base frame, unit (3,): the dynamics' gravity
            and the controller's level frame.
    Raises:
        ValueError naming the field (shape, non-finite, inverted limits, parallel axes, an optical
        axis too far out of the tilt plane).
    """
    if not (isinstance(joint_names, (tuple, list)) and len(joint_names) == 2 and all(isinstance(n, str) for n in joint_names)):
        raise ValueError(f"joint_names must be two strings (pan, tilt), got {joint_names!r}")
    limits = np.stack(
        [_stack(lower, (2,), "lower"), _stack(upper, (2,), "upper"), _stack(velocity_limit, (2,), "velocity_limit"),
         _stack(effort_limit, (2,), "effort_limit")],
        axis=1,
    )
    try:
        skew = float(max_optical_skew)
    except (TypeError, ValueError):
        raise ValueError(f"max_optical_skew must be a number [rad], got {max_optical_skew!r}") from None
    core = _core.make_pan_tilt(
        str(name), str(joint_names[0]), str(joint_names[1]),
        _stack(placements, (2, 4, 4), "placements"),
        _stack(axes, (2, 3), "axes"),
        np.ascontiguousarray(limits),
        _stack(masses, (2,), "masses"),
        _stack(np.zeros((2, 3)) if coms is None else coms, (2, 3), "coms"),
        _stack(np.zeros((2, 3, 3)) if inertias is None else inertias, (2, 3, 3), "inertias"),
        _stack(T_tilt_camera, (4, 4), "T_tilt_camera"),
        _stack(optical_axis, (3,), "optical_axis"),
        skew,
        -1.0 if head_radius is None else _radius(head_radius),
        str(provenance),
        _stack(up, (3,), "up"),
    )
    return PanTiltHead(core)
