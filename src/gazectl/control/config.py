"""The controller's configuration: the sliding-mode law and its gains, the feedforward, the neck rule,
the reference generator and the profiles (:meth:`ControllerConfig.paper`, :meth:`ControllerConfig.tuned`),
the cameras' intrinsics, and the checks every controller argument goes through."""

from __future__ import annotations

import math
import dataclasses
from dataclasses import asdict, dataclass
from typing import Any, Dict, Optional, Tuple, Union
import numpy as np

from .. import _core
from ..heads.base import NeckRule, as_vector
from ..heads.model import HeadModel
from ..heads.stereo import StereoHead

__all__ = ["ControllerConfig", "Intrinsics", "NECK_JOINTS", "SWITCH_FUNCTIONS", "LEVELS", "LAWS", "REFERENCES", "DEFAULT_NECK_EPS", "DEFAULT_EYE_EPS"]


NECK_JOINTS: Tuple[str, ...] = ("neck_pitch", "neck_roll", "neck_yaw")


#: Switching functions of the reaching term, by name -> code of the C++ core.
SWITCH_FUNCTIONS: Dict[str, int] = {"sign": 0, "sat": 1, "paper": 2}


#: Torque laws of update_torques, by name -> code of the C++ core (``gazectl::TorqueLaw``).
LAWS: Dict[str, int] = {"smc": 0, "ctpd": 1}


#: Reference generators, by name -> code of the C++ core (``gazectl::ReferenceMode``).
REFERENCES: Dict[str, int] = {"direct": 0, "closed_loop": 1, "minjerk": 2}


#: The longest measurement delay the controller compensates [control ticks].
MAX_DELAY_TICKS: int = 128


#: What "no side tilt" levels against on a moving base, by name -> code of the C++ core.
LEVELS: Dict[str, int] = {"torso": 0, "gravity": 1}


#: Boundary-layer half-widths of the default/paper profile [rad/s] (justified in control.hpp).
DEFAULT_NECK_EPS: float = _core.DEFAULT_NECK_EPS


DEFAULT_EYE_EPS: float = _core.DEFAULT_EYE_EPS


def _fmt(value: Any) -> str:
    if isinstance(value, np.generic):
        value = value.item()
    return repr(value)


def _number(name: str, x: Any, unit: str = "") -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number {unit}, got {type(x).__name__} {_fmt(x)}".replace("  ", " "))
    return float(x)


def _finite_positive(name: str, value: Any, unit: str) -> float:
    v = _number(name, value, unit)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be a finite number > 0 {unit}, got {_fmt(value)}")
    return v


def _bool(name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {type(value).__name__} {_fmt(value)}")
    return bool(value)


def _vector(x: Any, n: int, name: str, finite: bool = True) -> np.ndarray:
    """x as (n,) numbers (:func:`gazectl.heads.base.as_vector`), finite unless ``finite`` is False."""
    return as_vector(x, n, name, finite)


def _matrix(x: Any, n: int, name: str) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a ({n}, {n}) array of numbers, got {type(x).__name__}") from None
    if a.shape != (n, n):
        raise ValueError(f"{name} must have shape ({n}, {n}), got shape {a.shape}")
    return np.ascontiguousarray(a)


def _pose(T: Any) -> Optional[np.ndarray]:
    if T is None:
        return None
    a = _matrix(T, 4, "T_world_base")
    if not np.all(np.isfinite(a)):
        raise ValueError("T_world_base must be finite")
    return a


@dataclass
class ControllerConfig:
    """The sliding-mode controller (eqs. 28-34), its feedforward and the neck rule of the IK.

    Attributes:
        neck_lambda: sliding-surface slope of the neck joints 0-2 [1/s].
        neck_k: reaching gain of the neck [rad/s^2].
        neck_eps: boundary-layer half-width of the neck [rad/s] (``sat``, ``paper``).
        eye_lambda, eye_k, eye_eps: the same for the eye joints.
        switch: ``"sat"`` (sat(S/eps), continuous, default), ``"sign"`` or ``"paper"`` (eq. 33 as
            printed: S inside |S| <= eps, discontinuous at |S| = eps unless eps = 1).
        feedforward: add qd_des and qdd_des, by backward differences of q_des over the ticks
            (steps of q_des faster than a joint's velocity limit restart the differences).
        rule: how Neck_IK resolves the neck's redundancy: ``"no_side_tilt"`` (the paper) or
            ``"fixed_roll"``.
        roll: the held neck roll for ``"fixed_roll"`` [rad].
        law: the torque law of ``update_torques``: ``"smc"`` (the paper's sliding mode) or
            ``"ctpd"``, a computed-torque PD with the same linear poles: tau = M (qdd_ff + kd e' +
            kp e) + b, kp = lambda k / eps, kd = lambda + k / eps (poles at -lambda and -k/eps, those
            of the sliding-mode law inside its boundary layer; far from the goal the PD's
            acceleration grows with the error where the sliding mode's saturates at k).
        reference: how the references follow the IK's goal: ``"direct"`` (the goal itself, a step
            for a new target: the paper's torque loop), ``"closed_loop"`` (the paper's closed-loop
            dynamics on the nominal model, integrated at the control rate: a smooth reference for a
            position / velocity servo, what the torque loop would do) or ``"minjerk"`` (iCub's
            baseline: a minimum-jerk profile per joint toward the moving goal). The generators'
            velocity and acceleration are fed forward. The eyes' goal is solved on the measured
            neck every tick, so they counter-rotate while the neck moves.
        neck_time, eye_time: the minimum-jerk movement times [s] (iCub: 0.75 and 0.25).
        delay_compensation: the measurement delay to compensate [s] (0: none; whole control ticks,
            at most 128): ``update_torques`` predicts the delayed measurement forward to now with the
            caller's M, bias and the torques it sent since.
        observer_bandwidth: a state observer for ``update_torques`` [1/s] (0: off; at most rate / 4):
            the law, the IK and the delay's prediction start from an extended-state observer's
            estimate (angle, rate and a lumped acceleration disturbance, triple pole at this
            bandwidth) run on the measured angles alone, driven by the torques sent, instead of
            from the measured state: a differenced encoder's velocity (one count per period, 1.5
            rad/s for 4096 counts at 1 kHz) never reaches the law's damping. The measurement checks
            still judge the measurement. See :meth:`observed`.
        servo_limits: keep the references a servo gets within reach (``include/gazectl/servo.hpp``):
            q_des within the position limits less ``servo_margin`` [rad], |qd_des| within the
            velocity limit, |qdd_des| within ``servo_accel_limit`` x the velocity limit [1/s].
        servo_filter: the feedforward qd_des, qdd_des from a critically damped second-order
            low-pass differentiator of q_des (double pole ``servo_bandwidth`` [rad/s]) instead of
            raw differences; jumps of q_des faster than the velocity limit (a new target) give no
            feedforward. One encoder count h gives at most bandwidth^2 h of acceleration (34 rad/s^2
            for 4096 counts at 150 rad/s, against 1.5e3 raw at 1 kHz; +-1 count of random dither at
            most 3 bandwidth^2 h). Implies the clamps.
        servo_neck_kp, servo_eye_kp: the velocity command's position gains [1/s]: ``qd_cmd = qd_ref
            + kp (q_ref - q)`` (the tick's ``qd_cmd``, what a velocity servo is given). Defaults 10
            and 40 1/s: below the velocity servos' own bandwidths (30 and 100 rad/s by default);
            :meth:`servo` uses 40 and 80 1/s (on the realistic preset's firmware velocity servos,
            32 seeds: the 25 deg shift in 159 ms against 210 ms at 10 and 40, no final error lost).
        servo_track: a new target's jump of the goal is played out by a tracker instead of handed to
            the servo as a step: an offset takes the jump and returns to 0 critically damped (double
            pole ``servo_neck_bandwidth`` / ``servo_eye_bandwidth`` [rad/s]) within the velocity and
            acceleration limits; the goal's own motion (the eyes' counter-rotation) passes unlagged.
        servo_lead: a known measurement delay [s]: the eyes' q_des led by ``servo_lead`` x qd_des,
            the goal solved for the target as it was ``servo_lead`` ago (as old as the measured head
            it is solved on, so the lead brings target, neck and base to now alike). At most 255
            ticks.
        servo_smooth: with ``servo_filter``, q_des itself comes from the differentiator (x + 2 x' / w:
            the goal through w (w + 2 s) / (s + w)^2 at w = ``servo_bandwidth``, unit gain, no lag on a
            ramp) instead of the raw goal, so most of the measured neck's encoder counts and noise do
            not reach the servos through the eyes' goal. Default off (see the README's measurements).
        servo_encoder: a count of the neck's encoders [rad] (0: off; at most 0.01): the eyes' goal is
            solved on each neck joint's reference of ``servo_lead`` ago clamped into the measured
            count (the measurement +- half a count) instead of on the measured neck, so the eyes do not
            chase the neck encoders' flips where its servo holds it (iCub: 2 pi / 4096).
    """

    neck_lambda: float = 3.5
    neck_k: float = 15.0
    neck_eps: float = DEFAULT_NECK_EPS
    eye_lambda: float = 7.0
    eye_k: float = 30.0
    eye_eps: float = DEFAULT_EYE_EPS
    switch: str = "sat"
    feedforward: bool = False
    rule: str = "no_side_tilt"
    roll: float = 0.0
    law: str = "smc"
    reference: str = "direct"
    neck_time: float = 0.75
    eye_time: float = 0.25
    delay_compensation: float = 0.0
    servo_limits: bool = False
    servo_filter: bool = False
    servo_margin: float = 0.0087
    servo_bandwidth: float = 150.0
    servo_accel_limit: float = 60.0
    servo_neck_kp: float = 10.0
    servo_eye_kp: float = 40.0
    servo_track: bool = False
    servo_neck_bandwidth: float = 25.0
    servo_eye_bandwidth: float = 150.0
    servo_lead: float = 0.0
    servo_smooth: bool = False
    observer_bandwidth: float = 0.0
    servo_encoder: float = 0.0

    @classmethod
    def paper(cls) -> "ControllerConfig":
        """The paper's law and gains (Sec. III: neck lambda 3.5, k 15; eyes 7, 30), no feedforward.

        The switching function is the boundary layer sat(S/eps) with gazectl's eps: the paper gives
        no eps, and eq. 33 as printed (S inside the layer, not S/eps) is the boundary layer only
        for eps = 1; we read it as the standard sat(S/eps) (Slotine & Li) it describes. Eq. 33
        literally is available as ``switch="paper"``.
        """
        return cls()

    @classmethod
    def tuned(cls) -> "ControllerConfig":
        """A faster profile within the iCub model's effort limits, feedforward on.

        Eyes: lambda = 150 1/s, k = 1350 rad/s^2. While S is outside the layer, sw = +-1 and
        qdd = k - lambda qd, so the eye speed tends to k / lambda = 9 rad/s (516 deg/s): a
        velocity-bounded saccade below the model's 600 deg/s (human 20-30 deg saccades peak at
        400-500 deg/s), ending in a 1/lambda = 7 ms exponential approach. eps = 4.5 rad/s keeps
        the layer's pole k/eps at 300 1/s like the paper profile's (k T / eps = 0.3 at 1 kHz).
        Neck: lambda = 5, k = 15, eps = 0.1 (k / lambda = 3 rad/s, below its 3.5 rad/s limit).
        Feedforward: the eyes' q_des moves with the measured neck, and qd_des, qdd_des let them
        counter-rotate without the lag qd_des / lambda of the paper's constant-desired law (a VOR).
        Measured on iCub (tests/python/test_simulate.py): 20-30 deg gaze shifts on target
        (< 0.5 deg) after 52-72 ms and within 0.1 deg from then on while the neck still turns.
        """
        return cls(neck_lambda=5.0, neck_k=15.0, neck_eps=0.1, eye_lambda=150.0, eye_k=1350.0, eye_eps=4.5,
                   switch="sat", feedforward=True)

    @classmethod
    def minimum_jerk(cls, neck_time: float = 0.75, eye_time: float = 0.25) -> "ControllerConfig":
        """iCub's production baseline for a head on position / velocity servos: minimum-jerk
        references (iKinGazeCtrl's default times: neck 0.75 s, eyes 0.25 s), the eyes' goal on the
        measured neck every tick (so they counter-rotate while the neck moves)."""
        return cls(reference="minjerk", neck_time=neck_time, eye_time=eye_time, servo_limits=True)

    @classmethod
    def servo(cls) -> "ControllerConfig":
        """The tuned profile's references for a position / velocity servo: the IK's goal each
        tick (``reference="direct"``: the servo plays out a new target itself), within the
        limits, with the feedforward from the low-pass differentiator (``servo_filter``) and the
        velocity command ``qd_cmd`` for velocity servos (kp 40 1/s neck, 80 1/s eyes; see the
        attributes). Needs a control rate
        of at least 300 Hz (the bandwidths are at most half the rate) or lower bandwidths."""
        return dataclasses.replace(cls.tuned(), reference="direct", servo_limits=True, servo_filter=True,
                                   servo_track=True, servo_neck_kp=40.0, servo_eye_kp=80.0)

    @classmethod
    def observed(cls, delay: float = 0.0, observer_bandwidth: float = 100.0) -> "ControllerConfig":
        """A torque mode for a real head's flaws: :meth:`servo`'s references (the IK's goal on a
        rate- and acceleration-limited tracker, filtered feedforward, within the limits) driven by
        the tuned sliding mode, on the state of an observer (``observer_bandwidth``, 100 1/s) run
        on the measured angles and predicted over the known measurement ``delay`` [s]
        (``delay_compensation``). On the MuJoCo plant's realistic preset it beats the servo modes
        and iCub's min-jerk baseline (README, "Robustness on MuJoCo")."""
        return dataclasses.replace(cls.servo(), observer_bandwidth=float(observer_bandwidth),
                                   delay_compensation=float(delay))

    def validate(self, model: Optional[Union[HeadModel, StereoHead]] = None) -> None:
        """Raises TypeError (a wrong type) or ValueError (a wrong value) naming the field, the value
        and what is allowed. With a model, also checks a ``fixed_roll`` roll against its limits."""
        for name, unit in (("neck_lambda", "[1/s]"), ("neck_k", "[rad/s^2]"), ("neck_eps", "[rad/s]"),
                           ("eye_lambda", "[1/s]"), ("eye_k", "[rad/s^2]"), ("eye_eps", "[rad/s]")):
            _finite_positive(name, getattr(self, name), unit)
        if not isinstance(self.switch, str):
            raise TypeError(f"switch must be a str, got {type(self.switch).__name__}")
        if self.switch not in SWITCH_FUNCTIONS:
            allowed = ", ".join(repr(s) for s in SWITCH_FUNCTIONS)
            raise ValueError(f"switch must be one of {allowed}, got {self.switch!r}")
        _bool("feedforward", self.feedforward)
        for name, allowed in (("law", LAWS), ("reference", REFERENCES)):
            v = getattr(self, name)
            if not isinstance(v, str):
                raise TypeError(f"{name} must be a str, got {type(v).__name__}")
            if v not in allowed:
                raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}, got {v!r}")
        _finite_positive("neck_time", self.neck_time, "[s]")
        _finite_positive("eye_time", self.eye_time, "[s]")
        d = _number("delay_compensation", self.delay_compensation, "[s]")
        if not (math.isfinite(d) and d >= 0.0):
            raise ValueError(f"delay_compensation must be a finite number >= 0 [s], got {_fmt(self.delay_compensation)}")
        _bool("servo_limits", self.servo_limits)
        _bool("servo_filter", self.servo_filter)
        m = _number("servo_margin", self.servo_margin, "[rad]")
        if not (math.isfinite(m) and 0.0 <= m <= 0.1):
            raise ValueError(f"servo_margin must be a number in [0, 0.1] rad, got {_fmt(self.servo_margin)}")
        _finite_positive("servo_bandwidth", self.servo_bandwidth, "[rad/s]")
        _finite_positive("servo_accel_limit", self.servo_accel_limit, "[1/s]")
        _bool("servo_track", self.servo_track)
        _bool("servo_smooth", self.servo_smooth)
        _finite_positive("servo_neck_bandwidth", self.servo_neck_bandwidth, "[rad/s]")
        _finite_positive("servo_eye_bandwidth", self.servo_eye_bandwidth, "[rad/s]")
        w = _number("observer_bandwidth", self.observer_bandwidth, "[1/s]")
        if not (math.isfinite(w) and w >= 0.0):
            raise ValueError(f"observer_bandwidth must be a finite number >= 0 [1/s] (0: off), got "
                             f"{_fmt(self.observer_bandwidth)}")
        ce = _number("servo_encoder", self.servo_encoder, "[rad]")
        if not (math.isfinite(ce) and 0.0 <= ce <= 0.01):
            raise ValueError(f"servo_encoder must be a number in [0, 0.01] rad (a neck encoder's count; 0: off), "
                             f"got {_fmt(self.servo_encoder)}")
        ld = _number("servo_lead", self.servo_lead, "[s]")
        if not (math.isfinite(ld) and 0.0 <= ld <= 0.1):
            raise ValueError(f"servo_lead must be a number in [0, 0.1] s, got {_fmt(self.servo_lead)}")
        for name in ("servo_neck_kp", "servo_eye_kp"):
            k = _number(name, getattr(self, name), "[1/s]")
            if not (math.isfinite(k) and k >= 0.0):
                raise ValueError(f"{name} must be a finite number >= 0 [1/s], got {_fmt(getattr(self, name))}")
        rule = NeckRule.parse(self.rule)
        roll = _number("roll", self.roll, "[rad]")
        if not math.isfinite(roll):
            raise ValueError(f"roll must be a finite number [rad], got {_fmt(self.roll)}")
        if model is not None and rule is NeckRule.FIXED_ROLL:
            lo, hi = float(model.lower[1]), float(model.upper[1])
            if not lo <= roll <= hi:
                raise ValueError(f"roll must lie within the neck roll limits [{lo:.6g}, {hi:.6g}] rad, got {_fmt(self.roll)}")

    def _law_args(self) -> Tuple[np.ndarray, np.ndarray, int]:
        neck = np.array([self.neck_lambda, self.neck_k, self.neck_eps], dtype=np.float64)
        eye = np.array([self.eye_lambda, self.eye_k, self.eye_eps], dtype=np.float64)
        return neck, eye, SWITCH_FUNCTIONS[self.switch]

    def _servo_args(self) -> Dict[str, Any]:
        return dict(servo_limits=bool(self.servo_limits), servo_filter=bool(self.servo_filter),
                    servo_margin=float(self.servo_margin), servo_bandwidth=float(self.servo_bandwidth),
                    servo_accel_limit=float(self.servo_accel_limit), servo_neck_kp=float(self.servo_neck_kp),
                    servo_eye_kp=float(self.servo_eye_kp), servo_track=bool(self.servo_track),
                    servo_neck_bandwidth=float(self.servo_neck_bandwidth),
                    servo_eye_bandwidth=float(self.servo_eye_bandwidth), servo_lead=float(self.servo_lead),
                    servo_smooth=bool(self.servo_smooth), servo_encoder=float(self.servo_encoder))

    def _rule_code(self) -> int:
        return 0 if NeckRule.parse(self.rule) is NeckRule.NO_SIDE_TILT else 1

    def to_dict(self) -> Dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of one camera [px]. The default is iCub's 320 x 240 cameras
    (fx = fy = 257 px, principal point at the image centre): a default, not a calibration."""

    fx: float = 257.0
    fy: float = 257.0
    cx: float = 160.0
    cy: float = 120.0


@dataclass(frozen=True)
class SafetyConfig:
    """The checks, faults and settle rule of a real head (the C++ ``ControllerConfig`` fields of the
    same names; the C++ header comment explains them). Defaults: the C++ ones.

    Attributes:
        hold_time: rejected measurements are held over at most this long, then fault [s].
        jump_margin: a measured angle further than velocity limit x elapsed + this from the last
            accepted one is a jump [rad] (``math.inf``: no jump check, for tests that teleport).
        runaway_speed, runaway_time: a measured speed above runaway_speed x the velocity limit for
            runaway_time [s] is a runaway (a plant fault).
        fault_damping: in fault, D = fault_damping x effort limit / velocity limit per motor ...
        fault_bandwidth: ... at most M_ii x min(1 / dt, fault_bandwidth) [1/s]: the damper stays stable
            behind a measurement delay below pi / (2 x fault_bandwidth) (15 ms at the default 100 1/s).
        stop_time: :meth:`GazeController.stop` brakes from the velocity limit to rest in this time [s].
        max_period: a measured period is clamped to [0.1, max_period] x the nominal 1 / rate.
        settle_gaze_tol [rad], settle_speed_tol [rad/s], settle_time [s], speed_filter_time [s]:
            :meth:`GazeController.motion_settled`.
    """

    hold_time: float = 0.005
    jump_margin: float = 0.1
    runaway_speed: float = 3.0
    runaway_time: float = 0.005
    fault_damping: float = 1.0
    fault_bandwidth: float = 100.0
    stop_time: float = 0.1
    max_period: float = 10.0
    settle_gaze_tol: float = 5e-3
    settle_speed_tol: float = 0.1
    settle_time: float = 0.05
    speed_filter_time: float = 0.05

    def _apply(self, cfg: Any) -> Any:
        """The C++ configuration ``cfg`` with these fields (numbers checked here, ranges by the C++ constructor)."""
        return _core.with_safety(cfg, **{k: _number(k, v) for k, v in asdict(self).items()})
