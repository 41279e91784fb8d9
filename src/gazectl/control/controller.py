"""The gaze controller: the object a robot's control loop calls every tick, and its configuration.

This is the Python twin of the C++ ``gazectl::BasicGazeController`` (include/gazectl/controller.hpp):
one implementation for every head shape. ``GazeController(gazectl.icub())`` controls one eye (5
joints), ``GazeController(gazectl.icub_stereo())`` both eyes (6 joints: the shared tilt, version
and vergence). A robot loop (ros2_control's read -> update -> write)::

    c = gazectl.GazeController(gazectl.icub_stereo(), ControllerConfig.tuned(), rate=1000.0)
    c.look_at_point([-1.0, 0.2, 0.4])              # any time; ValueError naming the field if bad
    every tick:
        q, qd = robot.read()                        # the MOTOR joints [rad], [rad/s]
        M, b = dynamics(q, qd)                      # e.g. Pinocchio on the robot's URDF
        u = c.update_torques(q, qd, M, b)           # a ControlTick: u.tau [N m] per motor
        robot.write(u.tau)                          # (or c.update(q, qd) and u.q_ref for servos)

Coordinates: measurements, M, the bias and ``tau`` are per MOTOR (one eye: neck pitch, roll, yaw,
eye tilt, eye pan; two eyes: ..., eye tilt, right eye pan, left eye pan); references ``q_des`` are
in the controller's coordinates (two eyes: version and vergence for the pans; ``q_ref`` gives them
per motor). Units: metres, radians, seconds, pixels; points in the world frame (the base frame on
a fixed base). Nothing here imports the simulator.

Conventions of the commands (gaze frame A, angles, cameras, block/bind) are those of the C++
header; see its comment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple, Union
import numpy as np

from .. import _core
from ..heads.base import ArrayLike, GazeResult, Head, Status
from ..heads.model import HeadModel
from ..heads.pan_tilt import PanTiltHead
from ..heads.stereo import StereoHead
from .config import ControllerConfig, Intrinsics, SafetyConfig, LAWS, LEVELS, MAX_DELAY_TICKS, NECK_JOINTS, REFERENCES, _bool, _finite_positive, _matrix, _number, _pose, _vector
from .posting import PostedCommands
from .config import SWITCH_FUNCTIONS, DEFAULT_NECK_EPS, DEFAULT_EYE_EPS  # noqa: F401 (re-exported)

__all__ = ["ControllerConfig", "ControlTick", "ControllerStateError", "GazeController", "Intrinsics", "SafetyConfig", "NECK_JOINTS", "SWITCH_FUNCTIONS", "LEVELS", "LAWS", "REFERENCES", "DEFAULT_NECK_EPS", "DEFAULT_EYE_EPS", "smc_law"]


@dataclass(frozen=True)
class ControlTick:
    """One tick's output.

    Attributes:
        q_des, qd_des, qdd_des: references [rad], [rad/s], [rad/s^2] in the controller's coordinates
            (``GazeController.joint_names``); qd_des, qdd_des are zero without feedforward.
        q_ref, qd_ref: the same per motor (``GazeController.motor_names``) [rad], [rad/s]: what a
            position / velocity servo follows.
        tau: motor torques [N m] (zero from :meth:`GazeController.update`), within each motor's limit.
        tau_control: the same as generalised forces in the controller's coordinates [N m].
        S: the sliding variable [rad/s].
        saturated: names of the motors whose torque was clamped at the effort limit.
        status: the IK's status this tick (``invalid_input`` without a command).
        has_command: False while the head holds its latched posture.
        ik_held: the IK was unusable (a target inside the head); the last valid references are kept.
        measurement_ok: False when the measurement was not finite or not plausible (a speed beyond
            ``implausible_speed`` times the velocity limit, an angle far outside the limits, a jump
            from the last accepted one): the output is then the last valid one (for at most
            ``SafetyConfig.hold_time``, then fault).
        state: ``"inactive"``, ``"active"`` or ``"fault"``.
        reason: why this tick's measurement was rejected, or why in fault (``"none"``,
            ``"non_finite"``, ``"over_speed"``, ``"out_of_limits"``, ``"jump"``, ``"bad_model"``,
            ``"runaway"``, ``"non_finite_output"``).
        reason_motor: the motor ``reason`` is about (a name of ``GazeController.motor_names``), or None.
        period: the period this tick used [s] (the one given, clamped; the nominal one if invalid).
        period_ok: False when the given period was not finite, <= 0 or out of range.
        settled: :meth:`GazeController.motion_settled` after this tick.
        qd_cmd: per motor, a velocity servo's command qd_ref + kp (q_ref - q_measured) [rad/s]
            (``ControllerConfig.servo_neck_kp`` / ``servo_eye_kp``), within the velocity limits.
    """

    q_des: np.ndarray
    qd_des: np.ndarray
    qdd_des: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    tau: np.ndarray
    tau_control: np.ndarray
    S: np.ndarray
    saturated: Tuple[str, ...]
    status: Status
    has_command: bool
    ik_held: bool
    measurement_ok: bool
    state: str = "active"
    reason: str = "none"
    reason_motor: Optional[str] = None
    period: float = math.nan
    period_ok: bool = True
    settled: bool = False
    qd_cmd: Optional[np.ndarray] = None


class ControllerStateError(RuntimeError):
    """A command the controller's state refuses (a look_at_* while inactive or in fault,
    activate() or deactivate() in fault); the message says the state, the fault and what to call."""


def _eye(eye: Any, allowed: Tuple[str, ...] = ("right", "left")) -> str:
    names = " or ".join(repr(e) for e in allowed)
    if not isinstance(eye, str):
        raise TypeError(f"eye must be {names}, got {type(eye).__name__}")
    if eye not in allowed:
        raise ValueError(f"eye must be {names}, got {eye!r}")
    return eye


def _joint(joint: Union[int, str], names: Tuple[str, ...] = NECK_JOINTS) -> int:
    idx = ", ".join(str(i) for i in range(len(names)))
    if isinstance(joint, str):
        if joint not in names:
            raise ValueError(f"joint must be one of {names} or {idx}, got {joint!r}")
        return names.index(joint)
    if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)):
        raise TypeError(f"joint must be one of {names} or {idx}, got {type(joint).__name__}")
    if not 0 <= int(joint) < len(names):
        raise ValueError(f"joint must be one of {names} or {idx}, got {joint!r}")
    return int(joint)


class GazeController:
    """Gaze control of one head (one eye or both), stateful, one object per control loop.

    Args:
        head: a :class:`gazectl.HeadModel` (one eye, 5 joints), a :class:`gazectl.StereoHead`
            (both eyes, 6) or a :class:`gazectl.PanTiltHead` (pan, tilt: 2 joints, one camera named
            ``"camera"``; both joints take the neck gains, block/bind take ``"pan"`` / ``"tilt"``,
            the neck rule does not apply); default :func:`gazectl.icub_stereo`.
        config: the law, feedforward and neck rule (:class:`ControllerConfig`; default the paper's).
        rate: control rate [Hz] (the feedforward's time step is 1 / rate).
        level: on a moving base, what "no side tilt" levels the eye baseline against: ``"gravity"``
            (the world's horizontal) or ``"torso"`` (the base's).
        eyes_on_measured_neck: per tick, solve the eyes from the measured neck (the paper's loop:
            the eyes make up for a neck still on its way) rather than from the neck reference.
        torque_limits: clamp each motor's torque at its effort limit.
        implausible_speed: a measured joint speed above this many times the joint's velocity limit
            is rejected as a measurement fault.
        safety: the hold-over, jump, runaway, fault damping, stop and settle parameters
            (:class:`SafetyConfig`; default its defaults).

    States (the C++ header comment has the details): a new controller is ``"active"`` (its hold
    posture latched at the first valid measurement); :meth:`deactivate` -> ``"inactive"`` (the
    outputs hold where measured, torques = the bias only), :meth:`activate` -> ``"active"`` again
    (latched at the measurement of the next tick), a fault -> ``"fault"`` (held posture; torques
    = bias - D qd), :meth:`reset` -> ``"inactive"``. A refused command raises
    :class:`ControllerStateError`.

    Threads: the C++ tick is noexcept; the commands and ``update`` hold the GIL, so Python threads
    calling them are serialised (the GIL is not released in ``update``).
    """

    def __init__(
        self,
        head: Union[HeadModel, StereoHead, PanTiltHead, None] = None,
        config: Optional[ControllerConfig] = None,
        rate: float = 1000.0,
        *,
        level: str = "gravity",
        eyes_on_measured_neck: bool = True,
        torque_limits: bool = True,
        implausible_speed: float = 10.0,
        safety: Optional[SafetyConfig] = None,
    ) -> None:
        if head is None:
            from ..heads.stereo import icub_stereo

            head = icub_stereo()
        if not isinstance(head, Head):
            raise TypeError(f"head must be a gazectl.HeadModel, gazectl.StereoHead or gazectl.PanTiltHead, "
                            f"got {type(head).__name__}")
        self.pan_tilt = head.shape.name == "pan_tilt"
        self.head = head
        self.config = ControllerConfig.paper() if config is None else config
        if not isinstance(self.config, ControllerConfig):
            raise TypeError(f"config must be a gazectl.ControllerConfig, got {type(config).__name__}")
        self.config.validate(None if self.pan_tilt else head)
        rate = _finite_positive("rate", rate, "[Hz]")
        if not isinstance(level, str):
            raise TypeError(f"level must be a str, got {type(level).__name__}")
        if level not in LEVELS:
            raise ValueError(f"level must be one of {', '.join(map(repr, LEVELS))}, got {level!r}")
        self.level = level
        neck, eye, switch = self.config._law_args()
        cfg = _core.controller_config(neck, eye, switch, bool(self.config.feedforward), self.config._rule_code(),
                                      float(self.config.roll), _core.DEFAULT_NECK_PASSES, LEVELS[level],
                                      _bool("eyes_on_measured_neck", eyes_on_measured_neck),
                                      _bool("torque_limits", torque_limits),
                                      _finite_positive("implausible_speed", implausible_speed, "(times the velocity limit)"),
                                      LAWS[self.config.law], REFERENCES[self.config.reference],
                                      float(self.config.neck_time), float(self.config.eye_time),
                                      self._delay(rate), **self.config._servo_args(),
                                      observer_bandwidth=self._observer(rate))
        self.safety = SafetyConfig() if safety is None else safety
        if not isinstance(self.safety, SafetyConfig):
            raise TypeError(f"safety must be a gazectl.control.SafetyConfig, got {type(safety).__name__}")
        cfg = self.safety._apply(cfg)
        self.stereo = head.shape.name == "stereo"
        cls = _core.StereoGazeController if self.stereo else (
            _core.PanTiltGazeController if self.pan_tilt else _core.MonoGazeController)
        self._c = cls(head._core, cfg, rate)
        self.joint_names: Tuple[str, ...] = head.joint_names
        self.motor_names: Tuple[str, ...] = tuple(head.motor_names) if self.stereo else head.joint_names
        self.eyes: Tuple[str, ...] = ("right", "left") if self.stereo else (
            ("camera",) if self.pan_tilt else (head.eye_side,))
        self._eye_names: Tuple[str, ...] = ("camera",) if self.pan_tilt else ("right", "left")
        self._neck_names: Tuple[str, ...] = ("pan", "tilt") if self.pan_tilt else NECK_JOINTS
        self.n_joints = len(self.joint_names)

    def _delay(self, rate: float) -> float:
        d = float(self.config.delay_compensation)
        if d * rate > MAX_DELAY_TICKS + 0.5:
            raise ValueError(f"delay_compensation = {d:g} s is {d * rate:g} ticks at {rate:g} Hz; allowed: at most "
                             f"{MAX_DELAY_TICKS} ticks ({MAX_DELAY_TICKS / rate:g} s)")
        return d

    def _observer(self, rate: float) -> float:
        w = float(self.config.observer_bandwidth)
        if w > 0.25 * rate:
            raise ValueError(f"observer_bandwidth = {w:g} 1/s is more than rate / 4 = {0.25 * rate:g} 1/s at {rate:g} Hz "
                             f"(the observer's discrete error dynamics); allowed: 0 (off) to {0.25 * rate:g} 1/s, "
                             f"or a higher rate")
        return w

    # ---- commands -------------------------------------------------------------------------------

    def look_at_point(self, point: ArrayLike) -> None:
        """Look at a 3D point [m, world frame] (iCub: lookAtFixationPoint)."""
        self._check("look_at_point", self._c.look_at_point(_vector(point, 3, "point")))

    def look_at_direction(self, direction: ArrayLike) -> None:
        """Look along a direction [world frame, any non-zero length]: the gaze parallel to it (a
        target at infinity: a horizon, a star, a far landmark)."""
        self._check("look_at_direction", self._c.look_at_direction(_vector(direction, 3, "direction")))

    def look_at_angles(self, azimuth: float, elevation: float, vergence: float, relative: bool = False) -> None:
        """Look at gaze angles [rad] (iCub: lookAtAbsAngles / lookAtRelAngles): azimuth (> 0 toward
        the right eye), elevation (> 0 up), vergence in (0, pi) (2 atan(b / distance))."""
        self._check("look_at_angles", self._c.look_at_angles(_number("azimuth", azimuth), _number("elevation", elevation),
                                                             _number("vergence", vergence), _bool("relative", relative)))

    def look_at_pixel(self, eye: str, u: float, v: float, depth: float) -> None:
        """Look at pixel (u, v) [px] of ``eye``'s camera at depth [m] (the camera-frame z), seen from
        the measured posture (iCub: lookAtMonoPixel)."""
        self._check("look_at_pixel", self._c.look_at_pixel(_eye(eye, self._eye_names), _number("u", u), _number("v", v),
                                                           _number("depth", depth)))

    def block_neck(self, joint: Union[int, str], value: float) -> None:
        """Hold a neck joint at ``value`` [rad] (iCub: blockNeckPitch / Roll / Yaw)."""
        self._c.block_neck(_joint(joint, self._neck_names), _number("value", value))

    def bind_neck(self, joint: Union[int, str], lower: float, upper: float) -> None:
        """Keep a neck joint within [lower, upper] [rad] (iCub: bindNeckPitch / Roll / Yaw)."""
        self._c.bind_neck(_joint(joint, self._neck_names), _number("lower", lower), _number("upper", upper))

    def clear_neck(self, joint: Union[int, str]) -> None:
        """Give a neck joint its full range back (iCub: clearNeckPitch / Roll / Yaw)."""
        self._c.clear_neck(_joint(joint, self._neck_names))

    def neck_range(self, joint: Union[int, str]) -> Tuple[float, float]:
        """The current range of a neck joint [rad]."""
        return tuple(self._c.neck_range(_joint(joint, self._neck_names)))

    def set_intrinsics(self, eye: str, intrinsics: Intrinsics) -> None:
        """Set one camera's pinhole intrinsics."""
        if not isinstance(intrinsics, Intrinsics):
            raise TypeError(f"intrinsics must be a gazectl.Intrinsics, got {type(intrinsics).__name__}")
        k = intrinsics
        self._c.set_intrinsics(_eye(eye, self._eye_names), _number("fx", k.fx), _number("fy", k.fy), _number("cx", k.cx),
                               _number("cy", k.cy))

    def intrinsics(self, eye: str) -> Intrinsics:
        return Intrinsics(*self._c.intrinsics(_eye(eye, self._eye_names)))

    @property
    def post(self) -> PostedCommands:
        """The commands for another thread (a middleware callback), e.g. ``c.post.look_at_point(p)``:
        checked on the caller's thread, queued, applied in order at the start of the next tick; one the
        state refuses there is dropped (:attr:`commands_dropped`). See :mod:`gazectl.control.posting`."""
        return PostedCommands(self._c, lambda e: _eye(e, self._eye_names), lambda j: _joint(j, self._neck_names))

    @property
    def commands_applied(self) -> int:
        """Posted commands the ticks have taken (dropped ones included)."""
        return int(self._c.commands_applied)

    @property
    def commands_dropped(self) -> int:
        """Posted commands the ticks dropped (refused by the state, or a relative angle out of range)."""
        return int(self._c.commands_dropped)

    def stop(self) -> None:
        """Forget the command and bring the head to rest: at the next tick it holds where each joint
        stops braking from its MEASURED state (at velocity limit / ``SafetyConfig.stop_time``),
        within the limits, not the last goal."""
        self._c.stop()

    # ---- the state machine ----------------------------------------------------------------------

    def activate(self) -> None:
        """inactive -> active: the next tick latches the hold posture at its measurement and restarts
        the filters. ControllerStateError in fault (call :meth:`reset` first)."""
        self._check("activate", self._c.activate())

    def deactivate(self) -> None:
        """active -> inactive: the command is forgotten; the outputs hold where measured (q_ref the
        measurement, qd_ref 0, tau the bias). ControllerStateError in fault."""
        self._check("deactivate", self._c.deactivate())

    def reset(self) -> None:
        """fault -> inactive (the only way out of fault); nothing in another state."""
        self._c.reset()

    @property
    def state(self) -> str:
        """``"inactive"``, ``"active"`` or ``"fault"``."""
        return self._c.state

    @property
    def fault_reason(self) -> str:
        """Why in fault (``"none"`` otherwise); see :class:`ControlTick`."""
        return self._c.fault_reason

    @property
    def fault_motor(self) -> Optional[str]:
        """The motor the fault is about, or None."""
        return self._motor(self._c.fault_motor)

    def _motor(self, i: int) -> Optional[str]:
        return self.motor_names[i] if 0 <= i < len(self.motor_names) else None

    def _check(self, command: str, status: str) -> None:
        if status == "accepted":
            return
        what = f"{command} refused: the controller is {self.state}"
        if self.state == "fault":
            motor = self.fault_motor
            what += f" ({self.fault_reason}{' on ' + motor if motor else ''}); call reset(), then activate()"
        else:
            what += "; call activate() first"
        raise ControllerStateError(what)

    def set_state(self, q: ArrayLike, qd: Optional[ArrayLike] = None, T_world_base: Optional[ArrayLike] = None) -> None:
        """Set the measured motor joints q [rad] and speeds qd [rad/s] without a tick (for pixel and
        relative commands before the loop runs)."""
        n = self.n_joints
        self._c.set_state(_vector(q, n, "q"), np.zeros(n) if qd is None else _vector(qd, n, "qd"), _pose(T_world_base))

    # ---- the tick -------------------------------------------------------------------------------

    def _tick(self, t: Any) -> ControlTick:
        return ControlTick(
            q_des=t.q_des, qd_des=t.qd_des, qdd_des=t.qdd_des, q_ref=t.q_ref, qd_ref=t.qd_ref, tau=t.tau,
            tau_control=t.tau_control, S=t.S,
            saturated=tuple(n for i, n in enumerate(self.motor_names) if t.saturated & (1 << i)),
            status=Status(t.status), has_command=bool(t.has_command), ik_held=bool(t.ik_held),
            measurement_ok=bool(t.measurement_ok), state=t.state, reason=t.reason, reason_motor=self._motor(t.reason_motor),
            period=float(t.period), period_ok=bool(t.period_ok), settled=bool(t.settled), qd_cmd=t.qd_cmd)

    @staticmethod
    def _period(period: Optional[float]) -> Optional[float]:
        return None if period is None else _number("period", period, "[s]")

    def update(self, q: ArrayLike, qd: ArrayLike, T_world_base: Optional[ArrayLike] = None,
               period: Optional[float] = None) -> ControlTick:
        """One tick for a head driven by references: the measured motor joints q [rad] and speeds
        qd [rad/s] (and the base pose on a moving base) in, the references out. ``period``: the
        measured time since the last tick [s] (None: the nominal 1 / rate); a non-finite or <= 0
        one is taken as nominal, one outside [0.1, max_period] x nominal clamped (``period_ok``
        False). A non-finite or implausible measurement is not an error: the tick holds the last
        valid output and says so (``measurement_ok`` False, ``reason``), for at most
        ``SafetyConfig.hold_time``; then the controller is in fault."""
        n = self.n_joints
        return self._tick(self._c.update(_vector(q, n, "q", finite=False), _vector(qd, n, "qd", finite=False),
                                         _pose(T_world_base), self._period(period)))

    def update_torques(self, q: ArrayLike, qd: ArrayLike, M: ArrayLike, bias: ArrayLike,
                       T_world_base: Optional[ArrayLike] = None, period: Optional[float] = None) -> ControlTick:
        """One torque tick: the measured motor joints q [rad], qd [rad/s], the motors' mass matrix M
        (n, n) [kg m^2] and bias C(q, qd) qd + G(q) [N m] at that state; the references and the
        sliding-mode law's motor torques out (each within its motor's effort limit). ``period`` as
        in :meth:`update`. In fault: tau = bias - D qd (the bias stands for G: pass it at qd = 0 for
        pure gravity compensation), within the effort limits."""
        n = self.n_joints
        return self._tick(self._c.update_torques(_vector(q, n, "q", finite=False), _vector(qd, n, "qd", finite=False),
                                                 _matrix(M, n, "M"), _vector(bias, n, "bias", finite=False),
                                                 _pose(T_world_base), self._period(period)))

    # ---- outputs --------------------------------------------------------------------------------

    def motion_done(self, gaze_tol: float = 1e-3, speed_tol: float = 1e-2) -> bool:
        """True when every eye's gaze error at the measured posture is within ``gaze_tol`` [rad] of
        what the goal achieves and every measured speed is below ``speed_tol`` [rad/s]."""
        return bool(self._c.motion_done(_number("gaze_tol", gaze_tol), _number("speed_tol", speed_tol)))

    def motion_settled(self) -> bool:
        """For a real head (quantised encoders, a differenced velocity): the gaze within
        ``SafetyConfig.settle_gaze_tol`` of the goal's and the low-passed speed within
        ``settle_speed_tol``, both for ``settle_time`` (evaluated by each active tick). Unlike
        :meth:`motion_done`, which checks the raw measured speed at one instant."""
        return bool(self._c.motion_settled())

    def gaze_errors(self, q: Optional[ArrayLike] = None) -> Tuple[float, ...]:
        """Each eye's gaze error [rad] at posture q (controller coordinates; default: measured)."""
        qa = self._c.measured_q() if q is None else _vector(q, self.n_joints, "q")
        return tuple(self._c.gaze_errors(qa))

    def fixation_point(self, q: Optional[ArrayLike] = None) -> Optional[np.ndarray]:
        """The fixation point [m, world] at posture q (default: measured): two eyes, the mid-point of
        the closest points of the optical axes (None if parallel or diverging); one eye, the point on
        its axis at the target's distance (iCub: getFixationPoint)."""
        p, _, valid = self._c.fixation(None if q is None else _vector(q, self.n_joints, "q"))
        return p if valid else None

    def angles(self, q: Optional[ArrayLike] = None) -> Tuple[float, float, float]:
        """(azimuth, elevation, vergence) [rad] of the fixation at posture q (iCub: getAngles)."""
        _, a, _ = self._c.fixation(None if q is None else _vector(q, self.n_joints, "q"))
        return tuple(a)

    def angles_of(self, point: ArrayLike) -> Tuple[float, float, float]:
        """(azimuth, elevation, vergence) [rad] of a point [m, base frame]."""
        return tuple(self._c.angles_of(_vector(point, 3, "point")))

    def point_of(self, azimuth: float, elevation: float, vergence: float) -> np.ndarray:
        """The point [m, base frame] with the given angles [rad] (vergence in (0, pi))."""
        v = _number("vergence", vergence)
        if not 0 < v < math.pi:
            raise ValueError(f"vergence must lie within (0, pi) [rad], got {v}")
        return self._c.point_of(_number("azimuth", azimuth), _number("elevation", elevation), v)

    def pixel_point(self, eye: str, u: float, v: float, depth: float, q: ArrayLike) -> np.ndarray:
        """The point [m, base frame] at pixel (u, v) [px] and depth [m] of a camera at posture q."""
        return self._c.pixel_point(_eye(eye, self._eye_names), _number("u", u), _number("v", v), _number("depth", depth),
                                   _vector(q, self.n_joints, "q"))

    def project(self, eye: str, point: ArrayLike, q: ArrayLike) -> Tuple[float, float, float]:
        """(u [px], v [px], depth [m]) of a point in a camera at posture q (depth <= 0: behind)."""
        return tuple(self._c.project(_eye(eye, self._eye_names), _vector(point, 3, "point"), _vector(q, self.n_joints, "q")))

    def to_motors(self, q: ArrayLike) -> np.ndarray:
        """Controller coordinates -> motor joints (two eyes: pan = version -/+ vergence / 2)."""
        return self._c.to_motors(_vector(q, self.n_joints, "q"))

    def to_control(self, q: ArrayLike) -> np.ndarray:
        """Motor joints -> controller coordinates."""
        return self._c.to_control(_vector(q, self.n_joints, "q"))

    # ---- state ----------------------------------------------------------------------------------

    @property
    def has_target(self) -> bool:
        return bool(self._c.has_target)

    @property
    def target(self) -> np.ndarray:
        """The commanded point [m, world] (for a direction command: the far point it stands for)."""
        return self._c.target()

    @property
    def goal(self) -> GazeResult:
        """The posture the motion ends in (the IK from the neck reference), as the head's result type:
        the gaze errors by FK, the fields the controller does not compute NaN (a pan-tilt branch -1)."""
        q, status, limited = self._c.goal()
        shape = self.head.shape
        values: Dict[str, Any] = {f: (-1 if f in shape.integer_fields else math.nan) for f in shape.fields}
        values.update(zip(shape.gaze_errors, (float(e) for e in self._c.gaze_errors(q))))
        if "fixation" in values:
            values["fixation"] = self._c.fixation(q)[0]
        return GazeResult(shape, q, Status(status), shape.limited_names(limited), **values)

    @property
    def reference(self) -> np.ndarray:
        """The last tick's references q_des [rad]."""
        return self._c.reference()

    @property
    def hold_posture(self) -> np.ndarray:
        """The posture an idle head holds [rad] (latched at activation: the first valid measurement; or where stop() brought it to rest)."""
        return self._c.hold_posture()

    @property
    def measured_q(self) -> np.ndarray:
        """The last valid measurement in controller coordinates [rad]."""
        return self._c.measured_q()

    @property
    def measured_qd(self) -> np.ndarray:
        return self._c.measured_qd()

    @property
    def effort_limits(self) -> np.ndarray:
        """Each motor's effort limit [N m] (+inf without torque limits)."""
        return self._c.effort_limits()

    @property
    def lower(self) -> np.ndarray:
        """Lower limits of the controller's coordinates [rad] (with blocks / binds)."""
        return self._c.lower()

    @property
    def upper(self) -> np.ndarray:
        return self._c.upper()

    @property
    def rejected_measurements(self) -> int:
        """How many ticks had their measurement rejected."""
        return int(self._c.rejected_measurements)

    @property
    def rate(self) -> float:
        """Control rate [Hz]."""
        return float(self._c.rate)

    @property
    def gaze_origin(self) -> np.ndarray:
        """o_A, the cyclopean point at the zero posture [m, base frame]."""
        return self._c.gaze_origin()

    @property
    def gaze_frame(self) -> np.ndarray:
        """R_A (3, 3): columns x_A (right), y_A (down), z_A (ahead) in the base frame."""
        return self._c.gaze_frame()

    @property
    def half_baseline(self) -> float:
        """b [m]: half the distance between the eye centres (one eye: o_A to the eye centre)."""
        return float(self._c.half_baseline)


def smc_law(
    controller: ControllerConfig,
    q: ArrayLike,
    qd: ArrayLike,
    q_des: ArrayLike,
    M: np.ndarray,
    bias: ArrayLike,
    effort_limit: Optional[ArrayLike] = None,
    qd_des: Optional[ArrayLike] = None,
    qdd_des: Optional[ArrayLike] = None,
) -> Tuple[np.ndarray, np.ndarray, int]:
    """The sliding-mode law of the C++ core at one instant (eq. 32 with ``controller``'s gains and
    switching function), for the 5 joints of one eye.

    Returns:
        (tau [N m] (5,), S [rad/s] (5,), saturated bit mask).
    """
    controller.validate()
    neck, eye, sw = controller._law_args()
    lim = np.full(5, np.inf) if effort_limit is None else _vector(effort_limit, 5, "effort_limit", finite=False)
    return _core.smc_law(_vector(q, 5, "q"), _vector(qd, 5, "qd"), _vector(q_des, 5, "q_des"), _matrix(M, 5, "M"),
                         _vector(bias, 5, "bias"), lim, neck, eye, sw,
                         None if qd_des is None else _vector(qd_des, 5, "qd_des"),
                         None if qdd_des is None else _vector(qdd_des, 5, "qdd_des"))
