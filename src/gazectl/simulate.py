"""Closed-loop gaze control: the sliding-mode law and a simulated head.

The loop (one C++ call, ``gazectl._sim``): at each control tick t_k = k / rate the target gives
Neck_IK; Eye_IK works from the MEASURED neck; the sliding-mode law of Alshakhs et al. (2023, eqs.
28-34, in the C++ core ``include/gazectl/control.hpp``) turns q_des into torques with M(q) and
C(q, qd) qd + G(q) from Pinocchio at the measured state; the torque is held until the next tick
while the plant (Pinocchio's forward dynamics, RK4, sub-stepped) moves. Joint limits are enforced
in the plant as inelastic stops (see ``src/sim/plant.hpp``).

Units: metres, radians, seconds, newton-metres; every point in the model's base frame.

A moving base (``SimConfig.torso``, a :class:`gazectl.torso.TorsoMotion`): iCub's torso pitch,
roll and yaw (iKin's links 0-2) follow a prescribed trajectory the controller does not command.
Then the targets and every recorded point are in the WORLD (iCub's root frame; the base frame of
the head model is the world at zero torso, so a fixed-base run reads the same), and

* the plant (``src/sim/torso.hpp``) is the 8-DOF Pinocchio model (massless torso links in front
  of the head) with the torso's q, v, a prescribed at every RK4 stage; the head's accelerations
  solve M_hh a_h = tau_h - b_h - M_ht a_t: the inertial effects of the moving base;
* each tick the controller measures the torso (angles, velocities, accelerations: what the
  encoders and an IMU give, exact here). With ``compensate`` the target goes into the measured
  base frame, p_base = T_world_base(theta)^-1 p_world with T_world_base = A(theta) A(0)^-1
  (A: root -> neck base through H0 and the torso DH rows), so the eyes and the neck reject the
  motion like a VOR (with ``ControllerConfig.feedforward`` the law also gets the rate of the
  moving q_des). Without it the IK ignores the base motion (the target as if the torso were at
  zero, the model's up);
* ``base_dynamics``: the law's M and b are the head block and b_h + M_ht a_t at the measured
  torso, so the law cancels the base's inertial effects too; off: the fixed-base M, b of the head
  alone (as without a torso). ``compensate=False`` with ``base_dynamics=True`` isolates the IK's
  share; the benchmark's "off" switches both off;
* ``level``: what the "no side tilt" rule levels the eye baseline against. ``"gravity"``
  (default): the world's horizontal (NeckOptions.up = the world vertical in the measured base
  frame): the neck's roll counters the torso's roll and pitch so the camera's horizon stays level,
  which is what a camera stabiliser wants (and what the VOR's counter-roll does, partly, in
  humans). ``"torso"``: the torso's horizontal (NeckOptions.up = 0: the model's up): the head
  keeps the torso's side tilt, the neck roll stays near zero (less neck motion; the image rolls
  with the torso). Both give the same gaze direction error up to the IK's redundancy (the eyes
  point at the target either way); ``SimResult.side_tilt_world`` shows the difference.

Example::

    import numpy as np, gazectl
    from gazectl.simulate import ControllerConfig, SimConfig, simulate

    head = gazectl.icub()
    res = simulate(head, lambda t: np.tile([-1.7, 0.1, 1.55], (len(t), 1)),
                   ControllerConfig.paper(), SimConfig(duration=2.0))
    print(np.degrees(res.gaze_error[-1]), res.wall_time)
"""

from __future__ import annotations

import copy
import math
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np

from . import _core
from .model import JOINT_NAMES, HeadModel, NeckRule, Status
from .torso import TorsoMotion

__all__ = [
    "ControllerConfig",
    "SimConfig",
    "SimResult",
    "simulate",
    "smc_law",
    "SWITCH_FUNCTIONS",
    "DEFAULT_NECK_EPS",
    "DEFAULT_EYE_EPS",
    "MAX_TICKS",
    "LEVELS",
    "StereoSimResult",
    "simulate_stereo",
]

#: What "no side tilt" levels against on a moving base, by name -> code of the C++ loop.
LEVELS: Dict[str, int] = {"torso": 0, "gravity": 1}

#: Boundary-layer half-widths of the default/paper profile [rad/s] (justified in control.hpp).
DEFAULT_NECK_EPS: float = _core.DEFAULT_NECK_EPS
DEFAULT_EYE_EPS: float = _core.DEFAULT_EYE_EPS
#: Switching functions of the reaching term, by name -> code of the C++ core.
SWITCH_FUNCTIONS: Dict[str, int] = {"sign": 0, "sat": 1, "paper": 2}
#: Longest run one call records (rows); ~275 bytes per row.
MAX_TICKS: int = 5_000_000

ArrayLike = Union[np.ndarray, List[float], Tuple[float, ...]]
TargetInput = Union[Callable[[np.ndarray], np.ndarray], np.ndarray]


def _fmt(value: Any) -> str:
    """repr of a value, numpy scalars shown as plain Python numbers."""
    if isinstance(value, np.generic):
        value = value.item()
    return repr(value)


def _finite_positive(name: str, value: Any, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a finite number > 0 {unit}, got {_fmt(value)}")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be a finite number > 0 {unit}, got {_fmt(value)}")
    return v


def _bool(name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {_fmt(value)}")
    return bool(value)


@dataclass
class ControllerConfig:
    """The sliding-mode controller (eqs. 28-34) and the neck rule of the IK.

    Attributes:
        neck_lambda: sliding-surface slope of the neck joints 0-2 [1/s].
        neck_k: reaching gain of the neck [rad/s^2].
        neck_eps: boundary-layer half-width of the neck [rad/s] (``sat``, ``paper``).
        eye_lambda, eye_k, eye_eps: the same for the eye joints 3-4.
        switch: ``"sat"`` (sat(S/eps), continuous, default), ``"sign"`` or ``"paper"`` (eq. 33 as
            printed: S inside |S| <= eps, discontinuous at |S| = eps unless eps = 1).
        feedforward: add qd_des and qdd_des, by backward differences of q_des over the ticks
            (steps of q_des faster than a joint's velocity limit restart the differences).
        rule: how Neck_IK resolves the neck's redundancy: ``"no_side_tilt"`` (the paper) or
            ``"fixed_roll"``.
        roll: the held neck roll for ``"fixed_roll"`` [rad].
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
        (< 0.5 deg) after 52-72 ms, within 0.1 deg from 63-84 ms on while the neck still turns at
        ~50-70 deg/s, ~0.002 deg 30 ms later; peak eye torque < 1% and neck torque < 15% of the
        effort limits. (The paper profile: first within 0.5 deg after ~0.23 s, then up to 2-3.6
        deg off while the neck turns, within 0.5 deg for good only after ~1.1 s.)
        """
        return cls(
            neck_lambda=5.0,
            neck_k=15.0,
            neck_eps=0.1,
            eye_lambda=150.0,
            eye_k=1350.0,
            eye_eps=4.5,
            switch="sat",
            feedforward=True,
        )

    def validate(self, model: Optional[HeadModel] = None) -> None:
        """Raises ValueError naming the field, the value and what is allowed. With a model, also
        checks a ``fixed_roll`` roll against the model's neck roll limits."""
        for name, unit in (
            ("neck_lambda", "[1/s]"),
            ("neck_k", "[rad/s^2]"),
            ("neck_eps", "[rad/s]"),
            ("eye_lambda", "[1/s]"),
            ("eye_k", "[rad/s^2]"),
            ("eye_eps", "[rad/s]"),
        ):
            _finite_positive(name, getattr(self, name), unit)
        if not isinstance(self.switch, str) or self.switch not in SWITCH_FUNCTIONS:
            allowed = ", ".join(repr(s) for s in SWITCH_FUNCTIONS)
            raise ValueError(f"switch must be one of {allowed}, got {self.switch!r}")
        _bool("feedforward", self.feedforward)
        rule = NeckRule.parse(self.rule)
        if isinstance(self.roll, bool) or not isinstance(self.roll, (int, float, np.integer, np.floating)) or not (
            math.isfinite(float(self.roll))
        ):
            raise ValueError(f"roll must be a finite number [rad], got {_fmt(self.roll)}")
        if model is not None and rule is NeckRule.FIXED_ROLL:
            lo, hi = float(model.lower[1]), float(model.upper[1])
            if not lo <= float(self.roll) <= hi:
                raise ValueError(
                    f"roll must lie within the neck roll limits [{lo:.6g}, {hi:.6g}] rad, got {_fmt(self.roll)}"
                )

    # The C++ side's arguments.
    def _law_args(self) -> Tuple[np.ndarray, np.ndarray, int]:
        neck = np.array([self.neck_lambda, self.neck_k, self.neck_eps], dtype=np.float64)
        eye = np.array([self.eye_lambda, self.eye_k, self.eye_eps], dtype=np.float64)
        return neck, eye, SWITCH_FUNCTIONS[self.switch]

    def _rule_code(self) -> int:
        return 0 if NeckRule.parse(self.rule) is NeckRule.NO_SIDE_TILT else 1


def _vec5(name: str, x: Any) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 5 numbers, got {x!r}") from None
    if a.shape != (5,):
        raise ValueError(f"{name} must have shape (5,), got shape {a.shape}")
    return np.ascontiguousarray(a)


@dataclass
class SimConfig:
    """The simulation.

    Attributes:
        duration: simulated time [s] (required); the run has N = round(duration * rate) + 1 ticks.
        rate: control rate [Hz].
        substeps: RK4 steps of the plant per control tick. The default 2 (0.5 ms steps at 1 kHz)
            agrees with a 32-substep run to 6e-13 rad on the paper's step scenario
            (benchmarks/bench_sim.py prints the comparison) and keeps the run above 100x real time.
        q0: initial joint angles [rad], (5,), within the joint limits.
        qd0: initial joint velocities [rad/s], (5,).
        gravity: gravity (-9.81 m/s^2 along the model's up) in the plant and the controller.
        torque_limits: saturate the torques at the model's effort limits.
        torso: a prescribed torso motion (:class:`gazectl.torso.TorsoMotion`), iCub's torso
            kinematics (iKin v2); None (default): a fixed base, exactly the simulator without it.
            With a torso, targets are in the world (iCub's root) frame.
        level: ``"gravity"`` (default) or ``"torso"``: what "no side tilt" levels against on a
            moving base (see the module's docstring).
        compensate: the IK uses the measured base pose (True, default) or ignores the base motion.
        base_dynamics: the law's M, b include the measured base motion (True, default) or are the
            fixed-base terms.
    """

    duration: float
    rate: float = 1000.0
    substeps: int = 2
    q0: np.ndarray = field(default_factory=lambda: np.zeros(5))
    qd0: np.ndarray = field(default_factory=lambda: np.zeros(5))
    gravity: bool = True
    torque_limits: bool = True
    torso: Optional[TorsoMotion] = None
    level: str = "gravity"
    compensate: bool = True
    base_dynamics: bool = True

    def __eq__(self, other: object) -> bool:  # the arrays compared by value
        if not isinstance(other, SimConfig):
            return NotImplemented
        return all(
            np.array_equal(np.asarray(getattr(self, f)), np.asarray(getattr(other, f)))
            for f in ("duration", "rate", "substeps", "q0", "qd0", "gravity", "torque_limits")
        ) and (self.torso == other.torso) and all(
            getattr(self, f) == getattr(other, f) for f in ("level", "compensate", "base_dynamics")
        )

    @property
    def n_ticks(self) -> int:
        """N = round(duration * rate) + 1."""
        return int(round(float(self.duration) * float(self.rate))) + 1

    @property
    def dt(self) -> float:
        """The control period 1 / rate [s]."""
        return 1.0 / float(self.rate)

    def times(self) -> np.ndarray:
        """The tick times t_k = k / rate [s], (N,)."""
        return np.arange(self.n_ticks, dtype=np.float64) / float(self.rate)

    def validate(self, model: Optional[HeadModel] = None) -> None:
        """Raises ValueError naming the field, the value and what is allowed. With a model, also
        checks q0 against its joint limits."""
        _finite_positive("duration", self.duration, "[s]")
        _finite_positive("rate", self.rate, "[Hz]")
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, (int, np.integer)) or self.substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {_fmt(self.substeps)}")
        n = self.n_ticks
        if n > MAX_TICKS:
            raise ValueError(
                f"duration * rate gives {n} ticks, more than MAX_TICKS = {MAX_TICKS}; shorten the run or lower the rate"
            )
        if n < 2:
            raise ValueError(f"duration * rate must give at least one control period, got duration={self.duration!r} s")
        q0 = _vec5("q0", self.q0)
        qd0 = _vec5("qd0", self.qd0)
        for i, name in enumerate(JOINT_NAMES):
            if not math.isfinite(q0[i]):
                raise ValueError(f"q0[{i}] ({name}) must be finite [rad], got {_fmt(q0[i])}")
            if not math.isfinite(qd0[i]):
                raise ValueError(f"qd0[{i}] ({name}) must be finite [rad/s], got {_fmt(qd0[i])}")
            if model is not None and not (model.lower[i] <= q0[i] <= model.upper[i]):
                raise ValueError(
                    f"q0[{i}] ({name}) = {_fmt(q0[i])} rad lies outside the joint limits "
                    f"[{model.lower[i]:.6g}, {model.upper[i]:.6g}] rad"
                )
        _bool("gravity", self.gravity)
        _bool("torque_limits", self.torque_limits)
        if self.torso is not None:
            if not isinstance(self.torso, TorsoMotion):
                raise ValueError(f"torso must be a gazectl.torso.TorsoMotion or None, got {type(self.torso).__name__}")
            self.torso.validate()
        if not isinstance(self.level, str) or self.level not in LEVELS:
            raise ValueError(f"level must be one of {', '.join(repr(k) for k in LEVELS)}, got {self.level!r}")
        _bool("compensate", self.compensate)
        _bool("base_dynamics", self.base_dynamics)

    def torso_times(self) -> np.ndarray:
        """The times the plant needs the torso at: every half RK4 substep, j / (2 substeps rate),
        j = 0 .. 2 substeps (N - 1) [s]."""
        m = 2 * int(self.substeps)
        return np.arange(m * (self.n_ticks - 1) + 1, dtype=np.float64) / (m * float(self.rate))


_ARRAY_FIELDS = (
    "t",
    "target",
    "q",
    "qd",
    "q_des",
    "tau",
    "S",
    "gaze_point",
    "gaze_error",
    "face_error",
    "ik_status",
    "tau_saturated",
    "at_limit",
)


def _run_dict(run: Any, torso: Optional[Dict[str, Any]]) -> Dict[str, Any]:
    """The JSON-able header of a one-eye or stereo run: what ran, its timing, events and summary."""
    cfg = asdict(run.config)
    cfg["q0"] = [float(x) for x in np.asarray(run.config.q0, dtype=float)]
    cfg["qd0"] = [float(x) for x in np.asarray(run.config.qd0, dtype=float)]
    cfg["torso"] = torso
    return {
        "model_name": run.model_name,
        "controller": asdict(run.controller),
        "config": cfg,
        "wall_time_s": float(run.wall_time),
        "real_time_factor": float(run.real_time_factor),
        "timing_s": {k: float(v) for k, v in run.timing.items()},
        "events": [dict(e) for e in run.events],
        "summary": run.summary(),
    }


@dataclass(eq=False)
class SimResult:
    """A recorded run: one row per control tick (N rows), the state at t_k and what the controller
    commanded from it (tau_k is held over [t_k, t_k+1)).

    Attributes:
        t: tick times [s], (N,).
        target: the target used [m], (N, 3) (a non-finite input shows as the held target).
        q, qd: measured joint angles [rad] and velocities [rad/s], (N, 5).
        q_des: the desired joints from the IK [rad], (N, 5).
        tau: joint torques [N m], (N, 5).
        S: sliding variable [rad/s], (N, 5).
        gaze_point: eye origin + |target - eye| * gaze direction [m], (N, 3).
        gaze_error: angle between the gaze and the direction eye -> target [rad], (N,).
        face_error: angle between the face and the direction head centre -> target [rad], (N,).
        ik_status: :class:`gazectl.Status` code of the tick's IK, uint8 (N,).
        tau_saturated: bit i set: tau_i was clamped at its effort limit, uint8 (N,).
        at_limit: bit i set: joint i on a position limit, uint8 (N,).
        events: dicts ``tick``, ``t`` [s], ``kind``, ``message``: ``nan_target`` /
            ``target_restored`` / ``target_held_at_end`` (non-finite targets held), ``ik_hold`` /
            ``ik_resumed`` (IK too close or invalid, q_des held), ``diverged`` (rows after are NaN).
        model_name, controller, config: what ran.
        wall_time: wall-clock time of the whole call [s].
        timing: seconds inside C++ (steady_clock): ``ik``, ``dynamics`` (M and bias for the law),
            ``integration`` (the plant's RK4), ``other`` (law, feedforward, FK, recording, setup),
            ``total``.
        torso: the torso angles (pitch, roll, yaw) [rad], (N, 3), on a moving base; None on a
            fixed one. On a moving base target, gaze_point, gaze_error and face_error are in the
            world (the camera's view of the world target).
        side_tilt_world: the eye baseline's angle out of the world's horizontal [rad], (N,), on a
            moving base (the image's roll); None on a fixed one.
    """

    t: np.ndarray
    target: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_des: np.ndarray
    tau: np.ndarray
    S: np.ndarray
    gaze_point: np.ndarray
    gaze_error: np.ndarray
    face_error: np.ndarray
    ik_status: np.ndarray
    tau_saturated: np.ndarray
    at_limit: np.ndarray
    events: List[Dict[str, Any]]
    model_name: str
    controller: ControllerConfig
    config: SimConfig
    wall_time: float
    timing: Dict[str, float]
    torso: Optional[np.ndarray] = None
    side_tilt_world: Optional[np.ndarray] = None

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        sim = float(self.t[-1] - self.t[0]) if len(self) > 1 else 0.0
        return sim / self.wall_time if self.wall_time > 0 else math.inf

    def columns(self) -> List[str]:
        """CSV column names, units in the names."""
        cols = ["t_s", "target_x_m", "target_y_m", "target_z_m"]
        for base, unit in (("q", "rad"), ("qd", "rad_s"), ("q_des", "rad"), ("tau", "Nm"), ("S", "rad_s")):
            cols += [f"{base}{i}_{unit}" for i in range(5)]
        cols += ["gaze_point_x_m", "gaze_point_y_m", "gaze_point_z_m", "gaze_error_rad", "face_error_rad"]
        cols += ["ik_status", "tau_saturated_mask", "at_limit_mask"]
        return cols

    def to_csv(self, path: Union[str, Path]) -> Path:
        """Writes one row per tick with named columns (see :meth:`columns`); returns the path.
        Joint i is ``gazectl.JOINT_NAMES[i]``; masks: bit i = joint i."""
        p = Path(path)
        floats = np.column_stack(
            [self.t, self.target, self.q, self.qd, self.q_des, self.tau, self.S, self.gaze_point,
             self.gaze_error, self.face_error]
        )
        ints = np.column_stack([self.ik_status, self.tau_saturated, self.at_limit]).astype(np.float64)
        # %.17g round-trips every double exactly.
        fmt = ["%.17g"] * floats.shape[1] + ["%d"] * ints.shape[1]
        np.savetxt(p, np.column_stack([floats, ints]), fmt=fmt, delimiter=",", header=",".join(self.columns()),
                   comments="")
        return p

    def summary(self) -> Dict[str, Any]:
        """A few numbers of the run (final and worst errors, torque peaks, counts)."""
        status_counts = {s.label: int(np.count_nonzero(self.ik_status == s)) for s in Status}
        return {
            "ticks": len(self),
            "final_gaze_error_rad": float(self.gaze_error[-1]),
            "final_face_error_rad": float(self.face_error[-1]),
            "max_gaze_error_rad": float(np.nanmax(self.gaze_error)),
            "max_abs_tau_Nm": [float(x) for x in np.nanmax(np.abs(self.tau), axis=0)],
            "max_abs_qd_rad_s": [float(x) for x in np.nanmax(np.abs(self.qd), axis=0)],
            "tau_saturated_ticks": int(np.count_nonzero(self.tau_saturated)),
            "at_limit_ticks": int(np.count_nonzero(self.at_limit)),
            "ik_status_counts": status_counts,
            "finite": bool(np.all(np.isfinite(self.q)) and np.all(np.isfinite(self.tau))),
        }

    def to_dict(self, include_arrays: bool = False) -> Dict[str, Any]:
        """A JSON-able dict: what ran, timing, events, :meth:`summary`; with ``include_arrays``
        also every recorded array as nested lists."""
        d = _run_dict(self, None if self.config.torso is None else self.config.torso.to_dict())
        if include_arrays:
            d["arrays"] = {k: getattr(self, k).tolist() for k in _ARRAY_FIELDS}
        return d


def _targets(target: TargetInput, config: SimConfig) -> np.ndarray:
    n = config.n_ticks
    if callable(target):
        try:
            out = target(config.times())
        except Exception as e:  # noqa: BLE001 - the user's function failed: say so, with the cause
            raise ValueError(f"target function failed on the (N,) = ({n},) tick times: {e!r}") from e
        what = "target function"
    else:
        out = target
        what = "target array"
    try:
        a = np.array(out, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must give numbers [m], got {type(out).__name__}") from None
    if a.shape == (3,):
        a = np.tile(a, (n, 1))
    if a.shape != (n, 3):
        raise ValueError(
            f"{what} must give shape (N, 3) with N = round(duration * rate) + 1 = {n} (or one (3,) point), "
            f"got shape {a.shape}"
        )
    return np.ascontiguousarray(a)


def _warn_sampling(c: ControllerConfig, rate: float) -> None:
    """Warns when the gains are too fast for the control rate (the sampled loop rings or goes
    unstable): lambda above 2 pi rate / 5 (a rule of thumb for sampled sliding mode), or the
    boundary layer's gain (k / eps for sat, k for eq. 33) beyond 2 rate (the discrete bound)."""
    for part in ("neck", "eye"):
        lam, k, eps = (getattr(c, f"{part}_{x}") for x in ("lambda", "k", "eps"))
        if lam > 2 * math.pi * rate / 5:
            warnings.warn(f"{part}_lambda = {lam:g} 1/s exceeds 2 pi rate / 5 = {2 * math.pi * rate / 5:g} at "
                          f"{rate:g} Hz: the sampled loop will ring or diverge", RuntimeWarning, stacklevel=3)
        # Inside the layer S' = -g S: g = k / eps for sat(S/eps), g = k for eq. 33 (S itself there).
        g = k / eps if c.switch == "sat" else (k if c.switch == "paper" else 0.0)
        if g > 2 * rate:
            warnings.warn(f"{part}: the boundary layer's gain {g:g} 1/s exceeds 2 rate = {2 * rate:g} at {rate:g} Hz: "
                          f"it is unstable when sampled (it chatters like sign)", RuntimeWarning, stacklevel=3)


def simulate(
    model: HeadModel,
    target: TargetInput,
    controller: Optional[ControllerConfig] = None,
    config: Optional[SimConfig] = None,
) -> SimResult:
    """Runs the closed loop.

    Args:
        model: the head.
        target: an (N, 3) array of targets at the ticks t_k [m, base frame] (N = round(duration *
            rate) + 1), one (3,) point for a fixed target, or a vectorised function mapping the
            tick times (N,) [s] to (N, 3) targets. Non-finite rows are allowed: the last valid
            target is held and an event recorded; before the first finite one the posture q0
            is held (status ``invalid_input``).
        controller: the law; default :class:`ControllerConfig` (the paper's gains).
        config: the simulation. May be omitted for an (N, 3) target array: then duration =
            (N - 1) / 1000 s at the default rate.
    Returns:
        a :class:`SimResult`.
    Raises:
        ValueError: any invalid argument, before anything runs.
    """
    t_wall = time.perf_counter()
    from . import _sim  # the simulator module (Pinocchio inside)

    if not isinstance(model, HeadModel):
        raise ValueError(f"model must be a gazectl.HeadModel, got {type(model).__name__}")
    if controller is None:
        controller = ControllerConfig()
    if not isinstance(controller, ControllerConfig):
        raise ValueError(f"controller must be a ControllerConfig, got {type(controller).__name__}")
    if config is None:
        a = None if callable(target) else np.asarray(target)
        if a is None or a.ndim != 2 or a.shape[0] < 2:
            raise ValueError("config (a SimConfig with a duration) is required unless target is an (N, 3) array, N >= 2")
        config = SimConfig(duration=(a.shape[0] - 1) / 1000.0)
    if not isinstance(config, SimConfig):
        raise ValueError(f"config must be a SimConfig, got {type(config).__name__}")
    controller.validate(model)
    config.validate(model)
    _warn_sampling(controller, float(config.rate))
    targets = _targets(target, config)
    neck, eye, sw = controller._law_args()
    args = (
        model._core,
        targets,
        _vec5("q0", config.q0),
        _vec5("qd0", config.qd0),
        float(config.rate),
        int(config.substeps),
        bool(config.gravity),
        bool(config.torque_limits),
        bool(controller.feedforward),
        neck,
        eye,
        sw,
        controller._rule_code(),
        float(controller.roll),
    )
    if config.torso is None:
        rec, events, timing = _sim.run(*args)
    else:
        tq, tv, ta = config.torso.evaluate(config.torso_times())
        config.torso.check_limits(tq)
        rec, events, timing = _sim.run_torso(
            *args,
            np.ascontiguousarray(tq),
            np.ascontiguousarray(tv),
            np.ascontiguousarray(ta),
            bool(config.compensate),
            bool(config.base_dynamics),
            LEVELS[config.level],
        )
    return SimResult(
        **{k: rec[k] for k in _ARRAY_FIELDS},
        torso=rec.get("torso"),
        side_tilt_world=rec.get("side_tilt_world"),
        events=list(events),
        model_name=model.name,
        controller=copy.deepcopy(controller),  # what ran, whatever the caller changes later
        config=copy.deepcopy(config),
        wall_time=time.perf_counter() - t_wall,
        timing=dict(timing),
    )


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
    switching function).

    Args:
        q, qd, q_des: joint angles [rad], velocities [rad/s], desired angles [rad], (5,).
        M: the joint-space mass matrix [kg m^2], (5, 5).
        bias: C(q, qd) qd + G(q) [N m], (5,).
        effort_limit: torque bounds [N m], (5,); None: no limit.
        qd_des, qdd_des: feedforward [rad/s], [rad/s^2], (5,); None: zero.
    Returns:
        (tau [N m] (5,), S [rad/s] (5,), saturated bit mask).
    """
    controller.validate()
    neck, eye, sw = controller._law_args()
    Mm = np.ascontiguousarray(np.asarray(M, dtype=np.float64))
    if Mm.shape != (5, 5):
        raise ValueError(f"M must have shape (5, 5), got shape {Mm.shape}")
    lim = np.full(5, np.inf) if effort_limit is None else _vec5("effort_limit", effort_limit)
    return _core.smc_law(
        _vec5("q", q),
        _vec5("qd", qd),
        _vec5("q_des", q_des),
        Mm,
        _vec5("bias", bias),
        lim,
        neck,
        eye,
        sw,
        None if qd_des is None else _vec5("qd_des", qd_des),
        None if qdd_des is None else _vec5("qdd_des", qdd_des),
    )


# ---- both eyes: the 6-joint stereo head ---------------------------------------------------------

_STEREO_ARRAY_FIELDS = (
    "t",
    "target",
    "q",
    "qd",
    "q_des",
    "tau",
    "S",
    "gaze_error_right",
    "gaze_error_left",
    "fixation",
    "fixation_error",
    "ik_status",
    "motion_done",
    "tau_saturated",
    "at_limit",
)


@dataclass(eq=False)
class StereoSimResult:
    """A recorded stereo run (:func:`simulate_stereo`): one row per control tick (N rows).

    Joints (6): ``gazectl.STEREO_JOINT_NAMES`` (neck pitch, roll, yaw, eye tilt, version,
    vergence). ``tau`` are generalised forces in these coordinates [N m] (version: the sum of the
    two pan torques, vergence: half their difference, see ``src/sim/stereo_plant.hpp``).

    Attributes:
        t [s] (N,); target [m] (N, 3) (NaN before the first finite target); q [rad], qd [rad/s],
        q_des [rad] (the controller's references), tau [N m], S [rad/s] (N, 6);
        gaze_error_right, gaze_error_left [rad] (N,) (NaN without a command);
        fixation [m] (N, 3): the measured fixation point (NaN with parallel or diverging axes);
        fixation_error [m] (N,): its distance to the target;
        ik_status: the controller's IK status per tick (:class:`gazectl.Status` codes);
        motion_done: the controller's motion_done() per tick (0/1); tau_saturated, at_limit: bit
        masks over the 6 joints; events; timing [s] (``controller``: commands, IK and law;
        ``dynamics``: M, b; ``integration``; ``other``; ``total``); wall_time [s];
        half_baseline [m] and gaze_origin [m] (the controller's b and o_A); lower, upper (6,) the
        stereo joint limits [rad]; effort_limit (6,) [N m].
    """

    t: np.ndarray
    target: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_des: np.ndarray
    tau: np.ndarray
    S: np.ndarray
    gaze_error_right: np.ndarray
    gaze_error_left: np.ndarray
    fixation: np.ndarray
    fixation_error: np.ndarray
    ik_status: np.ndarray
    motion_done: np.ndarray
    tau_saturated: np.ndarray
    at_limit: np.ndarray
    events: List[Dict[str, Any]]
    model_name: str
    controller: ControllerConfig
    config: SimConfig
    wall_time: float
    timing: Dict[str, float]
    half_baseline: float
    gaze_origin: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    effort_limit: np.ndarray

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def vergence(self) -> np.ndarray:
        """The measured vergence joint [rad] (N,)."""
        return self.q[:, 5]

    @property
    def target_vergence(self) -> np.ndarray:
        """The target's geometric vergence 2 atan(b / d) [rad] (N,), d its distance from the
        cyclopean point o_A (the controller's distance-equivalent vergence)."""
        d = np.linalg.norm(self.target - self.gaze_origin, axis=1)
        return 2.0 * np.arctan2(self.half_baseline, d)

    @property
    def real_time_factor(self) -> float:
        sim = float(self.t[-1] - self.t[0]) if len(self) > 1 else 0.0
        return sim / self.wall_time if self.wall_time > 0 else math.inf

    def columns(self) -> List[str]:
        from .stereo import STEREO_JOINT_NAMES

        cols = ["t_s", "target_x_m", "target_y_m", "target_z_m"]
        for base, unit in (("q", "rad"), ("qd", "rad_s"), ("q_des", "rad"), ("tau", "Nm"), ("S", "rad_s")):
            cols += [f"{base}_{n}_{unit}" for n in STEREO_JOINT_NAMES]
        cols += ["gaze_error_right_rad", "gaze_error_left_rad", "fixation_x_m", "fixation_y_m", "fixation_z_m",
                 "fixation_error_m", "target_vergence_rad"]
        cols += ["ik_status", "motion_done", "tau_saturated_mask", "at_limit_mask"]
        return cols

    def to_csv(self, path: Union[str, Path]) -> Path:
        """One row per tick, named columns (:meth:`columns`); masks: bit i = stereo joint i."""
        p = Path(path)
        floats = np.column_stack(
            [self.t, self.target, self.q, self.qd, self.q_des, self.tau, self.S, self.gaze_error_right,
             self.gaze_error_left, self.fixation, self.fixation_error, self.target_vergence]
        )
        ints = np.column_stack([self.ik_status, self.motion_done, self.tau_saturated, self.at_limit]).astype(np.float64)
        fmt = ["%.17g"] * floats.shape[1] + ["%d"] * ints.shape[1]
        np.savetxt(p, np.column_stack([floats, ints]), fmt=fmt, delimiter=",", header=",".join(self.columns()),
                   comments="")
        return p

    def summary(self) -> Dict[str, Any]:
        def last(a: np.ndarray) -> Optional[float]:
            v = float(a[-1])
            return v if math.isfinite(v) else None

        return {
            "ticks": len(self),
            "final_gaze_error_right_rad": last(self.gaze_error_right),
            "final_gaze_error_left_rad": last(self.gaze_error_left),
            "final_fixation_error_m": last(self.fixation_error),
            "max_vergence_rad": float(np.nanmax(self.vergence)),
            "max_abs_tau_Nm": [float(x) for x in np.nanmax(np.abs(self.tau), axis=0)],
            "max_abs_qd_rad_s": [float(x) for x in np.nanmax(np.abs(self.qd), axis=0)],
            "tau_saturated_ticks": int(np.count_nonzero(self.tau_saturated)),
            "at_limit_ticks": int(np.count_nonzero(self.at_limit)),
            "ik_status_counts": {s.label: int(np.count_nonzero(self.ik_status == s)) for s in Status},
            "finite": bool(np.all(np.isfinite(self.q)) and np.all(np.isfinite(self.tau))),
        }

    def to_dict(self, include_arrays: bool = False) -> Dict[str, Any]:
        """A JSON-able dict (what ran, timing, events, :meth:`summary`; optionally the arrays, NaN
        as None)."""
        d = _run_dict(self, None)
        if include_arrays:
            def clean(a: np.ndarray) -> Any:
                a = np.asarray(a)
                if a.dtype.kind == "f":
                    return np.where(np.isfinite(a), a, None).tolist()
                return a.tolist()

            d["arrays"] = {k: clean(getattr(self, k)) for k in _STEREO_ARRAY_FIELDS}
        return d


def _stereo_vec(name: str, x: Any) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 6 numbers, got {x!r}") from None
    if a.shape == (5,) and not np.any(a):  # SimConfig's default zeros(5): zero for the stereo head too
        a = np.zeros(6)
    if a.shape != (6,):
        raise ValueError(f"{name} must have shape (6,) for the stereo head (neck pitch, roll, yaw, eye tilt, "
                         f"version, vergence), got shape {a.shape}")
    return np.ascontiguousarray(a)


def simulate_stereo(
    stereo: Any,
    target: TargetInput,
    controller: Any = None,
    config: Optional[SimConfig] = None,
) -> StereoSimResult:
    """Runs the closed loop of the 6-joint stereo head (both eyes; ``src/sim/stereo_loop.hpp``).

    The controller is a :class:`gazectl.GazeController` (the object a robot's loop drives): the
    one given, or one made from a :class:`ControllerConfig` (default: the paper's) at
    ``config.rate``. Each tick the run commands ``look_at_point(target_k)`` when the target
    changed, and takes the controller's torques (``update_stereo_torques``) from the measured state
    and the plant's M, b (Pinocchio, the stereo tree in the stereo coordinates). A given controller
    keeps its settings (blocked / bound neck joints, gains, feedforward) and is left in its end
    state.

    Args:
        stereo: the head (:class:`gazectl.StereoHead`); None with a GazeController: its head.
        target: (N, 3) targets [m, base frame] at the ticks, one (3,) point, or a function of the
            tick times (N,) -> (N, 3). Non-finite rows keep the last command.
        controller: a ControllerConfig, a GazeController, or None.
        config: a :class:`SimConfig` (``q0``, ``qd0``: (6,) stereo joints; the default zeros(5) is
            taken as zeros(6)). No moving torso (``torso`` must be None). With a GazeController,
            ``config.rate`` must equal its rate.
    Raises:
        ValueError: any invalid argument, before anything runs.
    """
    t_wall = time.perf_counter()
    from . import _sim
    from .controller import GazeController
    from .stereo import StereoHead

    if isinstance(controller, GazeController):
        ctl = controller
        if stereo is None:
            stereo = ctl.stereo
        elif stereo is not ctl.stereo:
            raise ValueError("stereo must be the GazeController's head (controller.stereo) or None")
        law = ctl.law
    else:
        if controller is None:
            controller = ControllerConfig()
        if not isinstance(controller, ControllerConfig):
            raise ValueError(f"controller must be a ControllerConfig or a gazectl.GazeController, "
                             f"got {type(controller).__name__}")
        ctl = None
        law = controller
    if not isinstance(stereo, StereoHead):
        raise ValueError(f"stereo must be a gazectl.StereoHead, got {type(stereo).__name__}")
    if config is None:
        a = None if callable(target) else np.asarray(target)
        if a is None or a.ndim != 2 or a.shape[0] < 2:
            raise ValueError("config (a SimConfig with a duration) is required unless target is an (N, 3) array, N >= 2")
        config = SimConfig(duration=(a.shape[0] - 1) / (ctl.rate if ctl else 1000.0),
                           rate=ctl.rate if ctl else 1000.0)
    if not isinstance(config, SimConfig):
        raise ValueError(f"config must be a SimConfig, got {type(config).__name__}")
    law.validate()
    _finite_positive("duration", config.duration, "[s]")
    rate = _finite_positive("rate", config.rate, "[Hz]")
    if isinstance(config.substeps, bool) or not isinstance(config.substeps, (int, np.integer)) or config.substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {_fmt(config.substeps)}")
    n = config.n_ticks
    if n > MAX_TICKS:
        raise ValueError(f"duration * rate gives {n} ticks, more than MAX_TICKS = {MAX_TICKS}")
    if n < 2:
        raise ValueError(f"duration * rate must give at least one control period, got duration={config.duration!r} s")
    _bool("gravity", config.gravity)
    _bool("torque_limits", config.torque_limits)
    if config.torso is not None:
        raise ValueError("torso: the stereo simulation has a fixed base (torso must be None)")
    q0 = _stereo_vec("q0", config.q0)
    qd0 = _stereo_vec("qd0", config.qd0)
    lo, hi = stereo.lower, stereo.upper
    from .stereo import STEREO_JOINT_NAMES

    for i, name in enumerate(STEREO_JOINT_NAMES):
        if not math.isfinite(q0[i]):
            raise ValueError(f"q0[{i}] ({name}) must be finite [rad], got {_fmt(q0[i])}")
        if not math.isfinite(qd0[i]):
            raise ValueError(f"qd0[{i}] ({name}) must be finite [rad/s], got {_fmt(qd0[i])}")
        if not lo[i] <= q0[i] <= hi[i]:
            raise ValueError(f"q0[{i}] ({name}) = {_fmt(q0[i])} rad lies outside the limits [{lo[i]:.6g}, {hi[i]:.6g}] rad")
    if ctl is None:
        _warn_sampling(law, rate)
        ctl = GazeController(stereo=stereo, rate=rate, law=law)
    elif abs(ctl.rate - rate) > 1e-9 * rate:
        raise ValueError(f"config.rate ({rate:g} Hz) must equal the GazeController's rate ({ctl.rate:g} Hz)")
    targets = _targets(target, config)
    rec, events, timing = _sim.run_stereo(ctl._c, targets, q0, qd0, int(config.substeps), bool(config.gravity),
                                          bool(config.torque_limits))
    eff = ctl._c.stereo_effort_limits()
    return StereoSimResult(
        **{k: rec[k] for k in _STEREO_ARRAY_FIELDS},
        events=list(events),
        model_name=stereo.right.name,
        controller=copy.deepcopy(law),
        config=copy.deepcopy(config),
        wall_time=time.perf_counter() - t_wall,
        timing=dict(timing),
        half_baseline=float(ctl.half_baseline),
        gaze_origin=np.asarray(ctl.gaze_origin, dtype=np.float64).copy(),
        lower=np.asarray(lo, dtype=np.float64),
        upper=np.asarray(hi, dtype=np.float64),
        effort_limit=np.asarray(eff, dtype=np.float64) if config.torque_limits else np.full(6, np.inf),
    )
