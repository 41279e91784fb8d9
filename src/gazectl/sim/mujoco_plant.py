"""MuJoCo as the plant: a head gazectl did not build, with a real head's imperfections.

:class:`MujocoPlant` is the plant a control loop drives, tick by tick::

    q_meas, qd_meas = plant.read()        # what the encoders say (quantised, delayed, noisy)
    plant.write(u)                        # torques [N m], or q_ref [rad] (+ qd_ref), or qd_ref
    plant.advance(dt)                     # MuJoCo steps dt [s] with its own time step, u held

Joints are the head's physical joints: :data:`gazectl.JOINT_NAMES` for one eye,
:data:`gazectl.descriptions.mjcf_export.STEREO_PHYSICAL_JOINTS` for both (each eye's pan, not version/vergence).

Timing. ``advance(dt)`` draws the real period ``dt + jitter * N(0, 1)`` (clipped to [0, 2 dt]) and
steps MuJoCo by it exactly (with firmware servos, each stretch between the board's ticks and the
period's end alike). Stepping: a whole number of time steps as such; otherwise (a dt that is not
a multiple of the time step, or a jittered period) n equal steps of the stretch / n, n the whole
time steps that fit (at least one) or one more if those would be longer than ``STRETCH`` (1.25)
time steps, so a 1 ms period jittered to 1.05 ms is one step of 1.05 ms. (Earlier versions took
the whole steps, then one short step for the remainder: ~1.5 MuJoCo steps per jittered tick.) No rounding: the plant's clock is the sum of the real periods (to ~1e-9 of a step).

Measurement. After each advance the encoders take a sample: ``q`` rounded to the nearest count
(``2 pi / encoder_counts``) plus white noise (``q_noise``); ``qd``, as a real driver computes it,
the backward difference of the quantised angle over the nominal control period (so one count at
1 kHz with 4096 counts is 1.53 rad/s), or, with ``velocity_sensor=1`` or an ideal encoder, the
true rate; plus white noise (``qd_noise``). ``read()`` returns the sample ``delay_ticks`` samples
old, or the newest sample at least ``delay`` seconds old; before enough samples exist, the
oldest (the reset state's). The noise comes from numpy Generators seeded by ``seed`` (one stream
each for the measurement, the torque noise and the jitter).

Servos (position and velocity modes), at the joint, with the head's effort limits as force range,
gains from :func:`default_servo_gains` unless given:

* position: ``tau = kp (q_ref - q) + kv (qd_ref - qd) + ki * integral(q_ref - q)``;
* velocity: ``tau = kv (qd_ref - qd) + ki * integral(qd_ref - qd)``.

The proportional and damping terms act inside MuJoCo's step (an affine actuator); the integral
is updated once per ``advance``, at the control rate, like a servo board's loop, and clamped so
that it alone never asks for more than the effort limit (anti-windup).

``torque_noise`` is a disturbance of every motor: in torque mode added to the command at each
write, on servos (changed in issue 20: it used to spare them) applied at the joints, drawn per
control period (per servo period for firmware servos).

Firmware servos (``servo_rate`` > 0, e.g. 1000 Hz): the same PID laws computed by the servo board
at that rate from its own encoder (quantised with ``encoder_counts``, the velocity differenced over
one servo period unless ``velocity_sensor``), not delayed, the torque clamped at the effort limit
(the current limit) and held over the servo period on torque motors; the integral is updated per
servo period. The board keeps its own clock: its ticks fall at whole servo periods from the
reset, whatever the host's periods, and each uses the reference written last before it. A host
period that is jittered, or not a whole number of servo periods, moves only when a new reference
is taken up, never the board's period. (In earlier versions the board's loop restarted at each
host period, so a jittered period made a short servo period with a velocity differenced over a
fraction of the period it is divided by: with 100 us of jitter at 1 kHz, each joint of a held iCub
head wandered ~0.06 deg instead of ~0.03 deg.) With ``motor_speed`` (any actuator) the torque in
the direction of motion is limited to ``effort (1 - |qd| / (motor_speed * velocity_limit))`` (a
DC motor's torque-speed line).

Divergence. MuJoCo does not return NaN when its state blows up: when ``qpos``, ``qvel`` or
``qacc`` holds a NaN or a magnitude beyond ``mjMAXVAL`` (1e10) it counts a warning
(``mjWARN_BADQPOS`` / ``BADQVEL`` / ``BADQACC`` in ``data.warning``), resets the data to ``qpos0``
(time 0) and goes on stepping, so a loop would silently continue from the reset posture. Long
before that a head leaves its physical range: an unstable loop with bounded torques (huge gains
with a delay) spins a joint far beyond its motor's speed. After every ``advance`` the plant checks
MuJoCo's warnings and, if ``divergence_speed`` is finite (closed-loop runs use
:data:`DIVERGENCE_SPEED` = 10), each joint's speed against that many times its velocity limit; on either it stops (``divergence`` says why, ``advance`` no longer steps) and ``truth()``
and ``read()`` return NaN, so the loop ends the run with its ``diverged`` event and keeps every
row before it.

Moving base (``torso=True``, one-eye heads): the head sits on iCub's torso, whose motion
(``set_torso``: a :class:`gazectl.heads.torso.TorsoMotion`, as ``SimConfig.torso``) is prescribed
and acts on the head's dynamics; ``read_base()`` gives the torso state the controller measures,
sampled and delayed with the joints, ``truth_base()`` the true one (see
:mod:`gazectl.sim.mujoco_torso` for how and why).

The same plant in C++ (the closed loop without Python between the ticks; the same trajectories):
:class:`gazectl.sim.mujoco_cpp.CppMujocoPlant`; :func:`gazectl.sim.mujoco_cpp.make_mujoco_plant`
picks it where it can serve (the moving torso included). This one stays for what only a Python plant
has (``model`` / ``data``) and as the reference the C++ one is tested against.

Needs the ``mujoco`` extra: ``pip install gazectl[mujoco]``.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any, Deque, Optional, Tuple, Union

import numpy as np

from ..descriptions.mjcf_export import (DEFAULT_INTEGRATOR, EYE_BANDWIDTH, NECK_BANDWIDTH, ServoGains, _import_mujoco,
                    default_servo_gains, full_mass_matrix)
from ..heads.model import HeadModel
from ..heads.stereo import StereoHead
from ..heads.torso import TorsoMotion
from .imperfections import Imperfections
from .mujoco_checks import STRETCH, check_arguments, check_dt, check_firmware_rate, check_step, describe, joint_vector
from .mujoco_torso import N_TORSO, BaseState, TorsoDrive

#: In closed loop, a joint faster than this many times its velocity limit ends the run as
#: diverged (the controller's own bound for a plausible measurement is the same factor).
DIVERGENCE_SPEED: float = 10.0

__all__ = ["MujocoPlant", "DIVERGENCE_SPEED", "Imperfections", "default_servo_gains", "full_mass_matrix", "NECK_BANDWIDTH", "EYE_BANDWIDTH"]

Head = Union[HeadModel, StereoHead]


class MujocoPlant:
    """The head simulated by MuJoCo, behind the plant interface (read, write, advance).

    Args:
        head: a one-eye :class:`gazectl.HeadModel` (5 joints) or a :class:`gazectl.StereoHead`
            (6 physical joints).
        actuator: ``"torque"``, ``"position"`` or ``"velocity"`` (see :meth:`write`).
        imperfections: the plant's departures from the model; None: the ideal plant.
        timestep: MuJoCo's step [s] (default :data:`gazectl.descriptions.mjcf_export.DEFAULT_TIMESTEP`).
        seed: seeds the noise, the jitter and the COM-offset directions.
        gains: servo gains (position/velocity); default :func:`default_servo_gains`.
        integrator: MuJoCo's integrator (default RK4).
        divergence_speed: a joint faster than this many times its velocity limit ends the
            simulation as diverged (see the module docstring). Default ``math.inf``: only
            MuJoCo's own bad-state warnings do (open-loop use may spin a light eye far beyond its
            motor's speed); closed-loop runs (``gazectl simulate --plant mujoco``, the robustness
            report) use :data:`DIVERGENCE_SPEED`.
        torso: False: a fixed base; True or a :class:`gazectl.heads.torso.TorsoMotion`: the head
            on iCub's torso (one-eye heads), its motion prescribed (True: held at zero until
            :meth:`set_torso`; ``simulate`` sets ``SimConfig.torso``).

    Attributes:
        model, data: MuJoCo's MjModel and MjData (read them; the plant owns the stepping).
        mjcf: the MJCF text the model was built from.
        velocity_limit: each joint's velocity limit [rad/s] (the head model's).
        divergence: None, or why the simulation stopped (a MuJoCo warning, or the joint, its speed
            and its bound).
    """

    def __init__(self, head: Head, actuator: str = "torque", imperfections: Optional[Imperfections] = None,
                 timestep: Optional[float] = None, seed: int = 0, *, gains: Optional[ServoGains] = None,
                 integrator: str = DEFAULT_INTEGRATOR, divergence_speed: float = math.inf,
                 torso: Union[bool, TorsoMotion] = False) -> None:
        mujoco = _import_mujoco()
        self._mj = mujoco
        imp = check_arguments(head, actuator, imperfections, seed, divergence_speed, torso)
        moving = torso is not False
        gains, self._firmware = describe(self, head, actuator, imp, gains, timestep, integrator, seed, divergence_speed,
                                         torso=moving)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        self.data = mujoco.MjData(self.model)
        nt = N_TORSO if moving else 0
        self._nt = nt
        # views into MjData's buffers (fixed for its lifetime): cheaper than the attribute each tick;
        # on a moving base the head's joints follow the torso's in qpos / qvel
        self._qpos, self._qvel, self._ctrl = self.data.qpos[nt:], self.data.qvel[nt:], self.data.ctrl
        self._qfrc = self.data.qfrc_applied[nt:]
        self._torso: Optional[TorsoDrive] = TorsoDrive(self.data) if moving else None
        if isinstance(torso, TorsoMotion):
            self._torso.set_motion(torso)  # type: ignore[union-attr]
        self.timestep: float = float(self.model.opt.timestep)
        self._lower = self.model.jnt_range[nt:, 0].copy()
        self._upper = self.model.jnt_range[nt:, 1].copy()
        self.effort_limit: np.ndarray = np.abs(self.model.actuator_forcerange[:, 1]) * self.model.actuator_gear[:, 0]
        self._speed_bound = self.divergence_speed * self.velocity_limit
        self._speed_min2 = float(np.min(self._speed_bound)) ** 2
        self._check_speed = math.isfinite(self._speed_min2)
        self.divergence: Optional[str] = None
        self._warnings = self.data.warning
        w = mujoco.mjtWarning
        self._bad_state = tuple(self._warnings[int(x)] for x in (w.mjWARN_BADQPOS, w.mjWARN_BADQVEL, w.mjWARN_BADQACC))
        self._nan = np.full(self.n_joints, np.nan)
        # per-tick constants (fewer attribute lookups in write / advance / _sample)
        self._torque_noise = float(imp.torque_noise)
        self._inv_gear = 1.0 / float(imp.gear)
        self._quantum = float(imp.quantum)
        self._jitter = float(imp.jitter)
        self._opt = self.model.opt
        self._step = mujoco.mj_step
        self._exact_sensing = not (imp.encoder_counts or imp.q_noise or imp.qd_noise or imp.delay or imp.delay_ticks)
        self._differenced = imp.differenced_velocity
        self._q_prev_sample: Optional[np.ndarray] = None
        self._servo_period = 1.0 / imp.servo_rate if self._firmware else 0.0
        check_firmware_rate(imp, self._firmware, self.timestep)
        self._w0 = imp.motor_speed * self.velocity_limit if imp.motor_speed else None
        ss = np.random.SeedSequence(int(seed)).spawn(3)
        self._rng_meas, self._rng_torque, self._rng_jitter = (np.random.default_rng(s) for s in ss)
        if gains is not None:
            self._kp, self._kv, self._ki = (np.asarray(g, dtype=np.float64) for g in (gains.kp, gains.kv, gains.ki))
            if actuator == "position" and np.any(self._kp <= 0):
                raise ValueError("position servos need kp > 0 on every joint")
            if actuator == "velocity" and np.any(self._kv <= 0):
                raise ValueError("velocity servos need kv > 0 on every joint")
            # anti-windup: the integral term alone never asks for more than the effort limit
            with np.errstate(divide="ignore"):
                self._i_max = np.where(self._ki > 0, self.effort_limit / self._ki, np.inf)
        self._fifo: Deque[Tuple[float, np.ndarray, np.ndarray, Optional[BaseState]]] = deque()
        self.reset(np.clip(0.0, self._lower, self._upper))
        self._check_step(integrator)

    def _check_step(self, integrator: str) -> None:
        """Refuse an explicit integrator too coarse for the plant's damping (mujoco_checks.check_step)."""
        J = np.diag(full_mass_matrix(self.model, self.data))[self._nt:]
        check_step(J, self.imperfections.damping, self._kv if self.command_mode != "torque" else 0.0, self.timestep,
                   integrator, self.joint_names)

    # ---- state -------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """The plant's clock [s]: the sum of the real (jittered) control periods so far."""
        return float(self.data.time)

    def _vec(self, x: Any, name: str) -> np.ndarray:
        if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (self.n_joints,):
            s = float(np.dot(x, x))  # NaN/inf propagate; a cheap test for the loop's hot path
            if s < math.inf:
                return x
        return joint_vector(x, name, self.joint_names)

    def reset(self, q0: Any, qd0: Any = None) -> None:
        """Put the plant at rest (or moving at ``qd0``) at ``q0`` [rad], clock 0, commands zeroed
        (servos: holding q0), measurement buffer refilled with the new state."""
        q = self._vec(q0, "q0")
        qd = np.zeros(self.n_joints) if qd0 is None else self._vec(qd0, "qd0")
        out = np.flatnonzero((q < self._lower - 1e-12) | (q > self._upper + 1e-12))
        if out.size:
            i = int(out[0])
            raise ValueError(f"q0[{i}] ({self.joint_names[i]}) = {q[i]:.6g} rad is outside its limits "
                             f"[{self._lower[i]:.6g}, {self._upper[i]:.6g}] rad")
        mj, d = self._mj, self.data
        mj.mj_resetData(self.model, d)
        self._qpos[:] = q
        self._qvel[:] = qd
        d.ctrl[:] = 0.0
        if self._torso is not None:
            self._torso.pin(0.0, self.timestep)
        mj.mj_forward(self.model, d)
        self._t_goal = 0.0
        self._q_ref = q.copy()
        self._qd_ref = np.zeros(self.n_joints)
        self._x_ref = q.copy()  # the velocity servo's integrated reference
        self._integral = np.zeros(self.n_joints)
        self._fw_q_prev: Optional[np.ndarray] = None
        self._fw_ticks = 0  # the firmware board's ticks since reset (its clock)
        self.divergence = None
        self._fifo.clear()
        self._q_prev_sample = None
        self._sample()

    def truth(self) -> Tuple[np.ndarray, np.ndarray]:
        """The true (q [rad], qd [rad/s]), physical joints; NaN once the simulation diverged."""
        if self.divergence is not None:
            return self._nan.copy(), self._nan.copy()
        return self._qpos.copy(), self._qvel.copy()

    # ---- moving base -------------------------------------------------------------------------
    @property
    def moving_base(self) -> bool:
        """True: the plant was built on iCub's torso (``torso=True``)."""
        return self._torso is not None

    @property
    def torso(self) -> Optional[TorsoMotion]:
        """The prescribed torso motion (None: a fixed base, or the torso held at zero)."""
        return None if self._torso is None else self._torso.motion

    def set_torso(self, motion: Optional[TorsoMotion]) -> None:
        """Prescribe the torso's motion, a function of the plant's clock from t = 0 (None: held at
        zero); set it before :meth:`reset` (``simulate`` does), which puts the torso at its t = 0
        state. Raises ValueError on a plant built without the torso, TypeError / ValueError on a
        bad motion."""
        if self._torso is None:
            if motion is None:
                return
            raise ValueError("torso: this MujocoPlant has a fixed base; build it on iCub's torso with "
                             "MujocoPlant(head, ..., torso=True) (one-eye heads)")
        self._torso.set_motion(motion)

    def read_base(self) -> BaseState:
        """The torso state the controller measures, (theta [rad], theta_dot [rad/s], theta_ddot
        [rad/s^2]) of pitch, roll, yaw: sampled with the joints and as old as :meth:`read`'s
        (exact: no quantisation or noise); zeros on a fixed base, NaN once diverged."""
        if self.divergence is not None:
            return self._nan[:3].copy(), self._nan[:3].copy(), self._nan[:3].copy()
        base = self._fifo[0][3]
        if base is None:
            return np.zeros(3), np.zeros(3), np.zeros(3)
        return base[0].copy(), base[1].copy(), base[2].copy()

    def truth_base(self) -> BaseState:
        """The true torso state now (see :meth:`read_base`)."""
        if self._torso is None:
            return np.zeros(3), np.zeros(3), np.zeros(3)
        return self._torso.state(float(self.data.time))

    def _steps(self, n: int) -> None:
        """n MuJoCo steps; on a moving base the torso pinned before each (mujoco_torso)."""
        if self._torso is None:
            self._step(self.model, self.data, n)
            return
        d, ts, pin, step, m = self.data, self.timestep, self._torso.pin, self._step, self.model
        for _ in range(n):
            pin(float(d.time), ts)
            step(m, d)

    def _step_to(self, end: float) -> None:
        """Step MuJoCo from its clock to ``end`` [s] (module docstring, "Timing"): a whole number
        of time steps as such; otherwise n steps of (end - now) / n, n the whole steps that fit (at
        least 1), or one more if those would be longer than STRETCH time steps."""
        ts = self.timestep
        span = end - float(self.data.time)
        if not span > 1e-9 * ts:
            return
        n = max(1, int(span / ts + 1e-9))
        if abs(span - n * ts) <= 1e-9 * ts:  # whole steps
            self._steps(n)
            return
        if span > n * STRETCH * ts:
            n += 1
        h = span / n
        opt = self._opt  # cached: model.opt builds a new wrapper on every access
        opt.timestep = h
        if self._torso is None:
            self._step(self.model, self.data, n)
        else:
            d, pin, step, m = self.data, self._torso.pin, self._step, self.model
            for _ in range(n):
                pin(float(d.time), h)
                step(m, d)
        opt.timestep = ts

    # ---- measurement -------------------------------------------------------------------------
    def _sample(self, dt: float = 0.0) -> None:
        q = self._qpos.copy()
        qd = self._qvel.copy()
        base = None if self._torso is None else self._torso.state(float(self.data.time))
        if self._exact_sensing:  # no quantisation, noise or delay: the newest sample is the reading
            self._fifo.clear()
            self._fifo.append((0.0, q, qd, base))
            return
        imp = self.imperfections
        if imp.encoder_counts:
            step = self._quantum
            q = (q / step).round() * step
        if self._differenced:  # the driver's backward difference over its nominal period
            prev = self._q_prev_sample
            self._q_prev_sample = q.copy()
            qd = np.zeros(self.n_joints) if prev is None or dt <= 0 else (q - prev) / dt
        if imp.q_noise:
            q += imp.q_noise * self._rng_meas.standard_normal(self.n_joints)
        if imp.qd_noise:
            qd += imp.qd_noise * self._rng_meas.standard_normal(self.n_joints)
        self._fifo.append((float(self.data.time), q, qd, base))
        if imp.delay_ticks:
            while len(self._fifo) > imp.delay_ticks + 1:
                self._fifo.popleft()
        elif imp.delay:
            # keep the newest sample at least `delay` old, and everything after it
            cutoff = self._fifo[-1][0] - imp.delay + 1e-12
            while len(self._fifo) > 1 and self._fifo[1][0] <= cutoff:
                self._fifo.popleft()
        else:
            while len(self._fifo) > 1:
                self._fifo.popleft()

    def read(self) -> Tuple[np.ndarray, np.ndarray]:
        """The measured (q [rad], qd [rad/s]) a controller sees: quantised, delayed, noisy; NaN once
        the simulation diverged."""
        if self.divergence is not None:
            return self._nan.copy(), self._nan.copy()
        q, qd = self._fifo[0][1:3]
        return q.copy(), qd.copy()

    # ---- command -----------------------------------------------------------------------------
    def write(self, u: Any, qd_ref: Any = None) -> None:
        """Set the command, held until the next write.

        * torque mode: ``u`` = joint torques [N m] (the effort at the joint; the motor gets
          ``u / gear``; torque noise added; clamped to the effort limits by the actuator);
          ``qd_ref`` must be None.
        * position mode: ``u`` = q_ref [rad]; ``qd_ref`` [rad/s] (default 0) feeds the damping term.
        * velocity mode: the velocity reference [rad/s] is ``qd_ref`` if given, else ``u`` (the
          closed loop writes the controller's ``qd_cmd``: qd_ref + kp (q_ref - q)).
        """
        mode = self.command_mode
        if mode == "torque":
            if qd_ref is not None:
                raise ValueError("qd_ref applies to the position and velocity servos, not to torque mode")
            tau = self._vec(u, "u")
            if self._torque_noise:
                tau = tau + self._torque_noise * self._rng_torque.standard_normal(self.n_joints)
            if self._w0 is not None:
                tau = self._speed_line(np.clip(tau, -self.effort_limit, self.effort_limit))
            if self._inv_gear == 1.0:
                self._ctrl[:] = tau
            else:
                np.multiply(tau, self._inv_gear, out=self._ctrl)
            return
        if mode == "position":
            self._q_ref = self._vec(u, "q_ref").copy()
            self._qd_ref = np.zeros(self.n_joints) if qd_ref is None else self._vec(qd_ref, "qd_ref").copy()
        else:
            self._qd_ref = self._vec(u if qd_ref is None else qd_ref, "qd_ref").copy()

    def advance(self, dt: float) -> None:
        """Step MuJoCo by the control period ``dt`` [s] (jittered; see the module docstring), the
        command held, then take the encoders' sample."""
        if not (type(dt) is float and 0.0 < dt < math.inf):  # the loop's case, tested once
            check_dt(dt)
        if self.divergence is not None:
            return  # stopped: the state stays NaN
        if self._firmware:
            self._advance_firmware(float(dt))
            return
        real = float(dt)
        if self._jitter:
            real = min(max(real + self._jitter * self._rng_jitter.standard_normal(), 0.0), 2.0 * real)
        d = self.data
        if self.command_mode == "position":
            self._integral += (self._q_ref - self._qpos) * real
            np.clip(self._integral, -self._i_max, self._i_max, out=self._integral)
            self._ctrl[:] = self._q_ref + (self._kv * self._qd_ref + self._ki * self._integral) / self._kp
        elif self.command_mode == "velocity":
            self._x_ref += self._qd_ref * real
            np.clip(self._x_ref, self._qpos - self._i_max, self._qpos + self._i_max, out=self._x_ref)
            self._ctrl[:] = self._qd_ref + self._ki * (self._x_ref - self._qpos) / self._kv
        if self.command_mode != "torque" and self._torque_noise:  # the servo motor's torque ripple, per period
            self._qfrc[:] = self._torque_noise * self._rng_torque.standard_normal(self.n_joints)
        self._t_goal += real
        bad = self._bad_state
        self._step_to(self._t_goal)
        if bad[0].number or bad[1].number or bad[2].number:  # MuJoCo reset its data: a bad state
            self._diverged()
            return
        self._end_of_period(float(dt))

    def _speed_line(self, tau: np.ndarray) -> np.ndarray:
        """The motor's torque-speed line: in the direction of motion at most effort (1 - |w| / w0)."""
        if self._w0 is None:
            return tau
        frac = self._qvel / self._w0
        e = self.effort_limit
        return np.clip(tau, -e * np.clip(1.0 + frac, 0.0, 1.0), e * np.clip(1.0 - frac, 0.0, 1.0))

    def _end_of_period(self, dt: float) -> None:
        """A period's end: a joint beyond its speed bound is a divergence, else the encoders' sample."""
        if self._check_speed:
            qv = self._qvel
            # |qd|^2 within the smallest bound squared: every joint within its own (NaN fails too)
            if not float(np.dot(qv, qv)) <= self._speed_min2 and not np.all(np.abs(qv) <= self._speed_bound):
                self._diverged()
                return
        self._sample(dt)

    def _advance_firmware(self, dt: float) -> None:
        """``advance`` with firmware servos: a discrete PID at each tick of the board's own clock
        (module docstring)."""
        real = dt
        if self._jitter:
            real = min(max(real + self._jitter * self._rng_jitter.standard_normal(), 0.0), 2.0 * real)
        d, ts, bad = self.data, self.timestep, self._bad_state
        self._t_goal += real
        imp = self.imperfections
        period = self._servo_period
        while self._t_goal - d.time > 1e-9 * ts:
            tick = self._fw_ticks * period  # the board's next tick (its clock: k periods from reset)
            if d.time >= tick - 1e-9 * ts:  # due: the PID on the reference written last
                self._fw_ticks += 1
                tick = self._fw_ticks * period
                q = self._qpos.copy()
                if imp.encoder_counts:
                    q = (q / self._quantum).round() * self._quantum
                if self._differenced:
                    qd = np.zeros(self.n_joints) if self._fw_q_prev is None else (q - self._fw_q_prev) / period
                    self._fw_q_prev = q
                else:
                    qd = self._qvel.copy()
                if self.command_mode == "position":
                    self._integral += (self._q_ref - q) * period
                    np.clip(self._integral, -self._i_max, self._i_max, out=self._integral)
                    tau = self._kp * (self._q_ref - q) + self._kv * (self._qd_ref - qd) + self._ki * self._integral
                else:
                    self._x_ref += self._qd_ref * period
                    np.clip(self._x_ref, q - self._i_max, q + self._i_max, out=self._x_ref)
                    tau = self._kv * (self._qd_ref - qd) + self._ki * (self._x_ref - q)
                tau = self._speed_line(np.clip(tau, -self.effort_limit, self.effort_limit))
                if self._torque_noise:  # the motor's torque ripple, drawn per servo period
                    tau = tau + self._torque_noise * self._rng_torque.standard_normal(self.n_joints)
                np.multiply(tau, self._inv_gear, out=self._ctrl)
            self._step_to(min(tick, self._t_goal))  # the torque held to the next tick or the period's end
            if bad[0].number or bad[1].number or bad[2].number:
                self._diverged()
                return
        self._end_of_period(dt)

    def _diverged(self) -> None:
        """Stop: say why (MuJoCo's bad-state warnings, else the fastest joint beyond its bound)."""
        counts = self._warnings.number
        bad = [(name, int(counts[int(getattr(self._mj.mjtWarning, name))]))
               for name in ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")]
        bad = [f"{name} x{k}" for name, k in bad if k]
        t = self._t_goal
        if bad:
            self.divergence = (f"MuJoCo reported a bad state ({', '.join(bad)}: a NaN or a value beyond 1e10) and "
                               f"reset its data to qpos0 within the period ending at t = {t:.6g} s")
        else:
            ratio = np.abs(self._qvel) / self._speed_bound
            ratio[np.isnan(ratio)] = np.inf
            i = int(np.argmax(ratio))
            self.divergence = (f"joint {self.joint_names[i]} moves at {abs(float(self._qvel[i])):.4g} rad/s at t = {t:.6g} s, "
                               f"beyond {self.divergence_speed:g} x its velocity limit ({self.velocity_limit[i]:.4g} "
                               f"rad/s): the loop is unstable")

    def describe(self) -> dict:
        """What the loop records of this plant (``SimResult.plant``): actuator, imperfections, time
        step, and why it diverged (None if it did not)."""
        out = {"engine": "mujoco", "actuator": self.command_mode, "imperfections": self.imperfections.describe(),
               "timestep_s": self.timestep, "divergence": self.divergence}
        if self._torso is not None:
            m = self._torso.motion
            out["torso"] = None if m is None else m.to_dict()
        return out

    def __repr__(self) -> str:
        return (f"MujocoPlant({self.head.name!r}, "
                f"{self.command_mode}, {self.imperfections.describe()}, timestep={self.timestep:g} s)")
