"""MuJoCo as the plant of a pan-tilt head (a :class:`gazectl.PanTiltHead`, e.g. read from a robot
file): the head's two links (placements, axes, masses, COMs, inertias, limits, as the head carries
them from the file) in an MJCF model, driven by position servos, torques or velocity servos, as
:class:`gazectl.sim.mujoco_plant.MujocoPlant` drives the eye heads (ideal sensing: no
imperfections).

Servos at the joint, clamped at the head's effort limits, tuned like
:func:`gazectl.descriptions.mjcf_export.default_servo_gains`: each joint's loop, taken alone with its
inertia J = M_ii at the zero pose, at a repeated real pole -w (``bandwidth``, default 30 rad/s, the
neck's): position ``kp = 3 J w^2, kv = 3 J w, ki = J w^3``; velocity ``kv = 2 J w, ki = J w^2``.

The same plant in C++ (the closed loop without Python between the ticks; the same trajectories):
:class:`gazectl.sim.mujoco_cpp.CppPanTiltMujocoPlant`; :func:`gazectl.sim.mujoco_cpp.make_mujoco_plant`
picks it where it can serve. This one stays for ``model`` / ``data`` access and as the reference the
C++ one is tested against; both take their arguments, checks and gains from here
(:func:`describe_pan_tilt`, :func:`pan_tilt_gains`, :func:`pan_tilt_vector`; the period by
:func:`gazectl.sim.mujoco_checks.check_dt`, as every MuJoCo plant).

Units: metres, radians, seconds, newton-metres.
"""

from __future__ import annotations

import math
from typing import Any, Optional, Tuple

import numpy as np

from ..descriptions.mjcf_export import ACTUATORS, DEFAULT_TIMESTEP, NECK_BANDWIDTH, _import_mujoco, full_mass_matrix
from ..heads.pan_tilt import PanTiltHead
from .mujoco_checks import check_dt

__all__ = ["PanTiltMujocoPlant", "pan_tilt_mjcf", "pan_tilt_gains"]


def _quat(R: np.ndarray) -> np.ndarray:
    """A unit quaternion (w, x, y, z) of a rotation matrix."""
    m = np.asarray(R, dtype=np.float64)
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    x = math.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2.0
    y = math.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2.0
    z = math.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2.0
    x = math.copysign(x, m[2, 1] - m[1, 2])
    y = math.copysign(y, m[0, 2] - m[2, 0])
    z = math.copysign(z, m[1, 0] - m[0, 1])
    q = np.array([w, x, y, z])
    return q / np.linalg.norm(q)


def _f(v: Any) -> str:
    return " ".join(repr(float(x)) for x in np.ravel(v))


def pan_tilt_mjcf(head: PanTiltHead, timestep: float = DEFAULT_TIMESTEP) -> str:
    """The head's two links as MJCF (torque motors at the joints, the effort limits as force range;
    the servo laws are the plant's), gravity along -``head.up``."""
    if not isinstance(head, PanTiltHead):
        raise TypeError(f"head must be a gazectl.PanTiltHead, got {type(head).__name__}")
    g = -9.81 * np.asarray(head.up, dtype=np.float64)
    body, close, motors = [], [], []
    for i in range(2):
        j = head.joint(i)
        T = np.asarray(j["placement"])
        if j["mass"] <= 0:
            raise ValueError(f"joint {j['name']!r}: the link it moves has no mass; the MuJoCo plant needs the "
                             f"file's inertias")
        I = np.asarray(j["inertia"])
        body.append(f'<body name="link{i}" pos="{_f(T[:3, 3])}" quat="{_f(_quat(T[:3, :3]))}">'
                    f'<joint name="{j["name"]}" type="hinge" axis="{_f(j["axis"])}" limited="true" '
                    f'range="{j["lower"]!r} {j["upper"]!r}" armature="{float(j["armature"])!r}"/>'
                    f'<inertial pos="{_f(j["com"])}" mass="{float(j["mass"])!r}" '
                    f'fullinertia="{_f([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])}"/>')
        close.append("</body>")
        e = float(j["effort_limit"])
        motors.append(f'<motor joint="{j["name"]}" gear="1" forcelimited="true" forcerange="{-e!r} {e!r}"/>')
    return (f'<mujoco model="{head.name}"><compiler angle="radian"/>'
            f'<option timestep="{float(timestep)!r}" integrator="RK4" gravity="{_f(g)}"/>'
            f'<worldbody>{"".join(body)}{"".join(close)}</worldbody><actuator>{"".join(motors)}</actuator></mujoco>')


def describe_pan_tilt(plant: Any, head: PanTiltHead, actuator: str, bandwidth: float, timestep: float,
                      divergence_speed: float) -> None:
    """Check the arguments both pan-tilt plants take (ValueError / TypeError naming the bad one) and
    set what they publish of themselves: head, command_mode, joint_names, n_joints, mjcf,
    effort_limit, velocity_limit, divergence_speed."""
    if actuator not in ACTUATORS:
        raise ValueError(f"actuator must be one of {list(ACTUATORS)}, got {actuator!r}")
    if isinstance(bandwidth, bool) or not isinstance(bandwidth, (int, float)) or not (math.isfinite(bandwidth)
                                                                                        and bandwidth > 0):
        raise ValueError(f"bandwidth must be a positive number [rad/s], got {bandwidth!r}")
    if isinstance(divergence_speed, bool) or not isinstance(divergence_speed, (int, float)) \
            or math.isnan(divergence_speed) or divergence_speed <= 1.0:
        raise ValueError(f"divergence_speed must be a number > 1 (times the velocity limits; inf: off), "
                         f"got {divergence_speed!r}")
    plant.head = head
    plant.command_mode = actuator
    plant.mjcf = pan_tilt_mjcf(head, timestep)  # TypeError for another head, ValueError for a massless link
    plant.joint_names = tuple(head.joint_names)
    plant.n_joints = 2
    plant.effort_limit = np.array([head.joint(i)["effort_limit"] for i in range(2)], dtype=np.float64)
    plant.velocity_limit = np.array([head.joint(i)["velocity_limit"] for i in range(2)], dtype=np.float64)
    plant.divergence_speed = float(divergence_speed)


def pan_tilt_gains(J: np.ndarray, actuator: str, bandwidth: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(kp, kv, ki) per joint for inertias J = M_ii at the zero pose (the module docstring)."""
    w = float(bandwidth)
    if actuator == "position":
        return 3 * J * w**2, 3 * J * w, J * w**3
    if actuator == "velocity":
        return np.zeros(2), 2 * J * w, J * w**2
    return np.zeros(2), np.zeros(2), np.zeros(2)


def pan_tilt_vector(x: Any, name: str, joint_names: Tuple[str, ...]) -> np.ndarray:
    """``x`` as two float64 numbers (a copy); TypeError / ValueError naming ``x`` and the joints."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be 2 numbers ({', '.join(joint_names)}), got {x!r}") from None
    if a.size != 2:
        raise ValueError(f"{name} must have 2 entries ({', '.join(joint_names)}), got shape {a.shape}")
    return a.reshape(2).copy()


class PanTiltMujocoPlant:
    """A pan-tilt head simulated by MuJoCo behind the plant interface (``read``, ``write``,
    ``advance``, ``truth``; ``command_mode`` ``"position"``, ``"velocity"`` or ``"torque"``).

    Attributes:
        model, data: MuJoCo's MjModel and MjData.
        effort_limit, velocity_limit: the head's [N m], [rad/s].
        kp, kv, ki: the servo gains per joint.
        divergence: None, or why the run stopped (a joint beyond ``divergence_speed`` x its velocity
            limit, or MuJoCo's bad-state warning).
    """

    def __init__(self, head: PanTiltHead, actuator: str = "position", *, bandwidth: float = NECK_BANDWIDTH,
                 timestep: float = DEFAULT_TIMESTEP, divergence_speed: float = 10.0) -> None:
        mujoco = _import_mujoco()
        self._mj = mujoco
        describe_pan_tilt(self, head, actuator, bandwidth, timestep, divergence_speed)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        self.data = mujoco.MjData(self.model)
        self.timestep = float(self.model.opt.timestep)
        self._lower, self._upper = self.model.jnt_range[:, 0].copy(), self.model.jnt_range[:, 1].copy()
        self.data.qpos[:] = np.clip(0.0, self._lower, self._upper)
        mujoco.mj_forward(self.model, self.data)
        self.kp, self.kv, self.ki = pan_tilt_gains(np.diag(full_mass_matrix(self.model, self.data)), actuator, bandwidth)
        self.divergence: Optional[str] = None
        self.reset(np.zeros(2))

    @property
    def time(self) -> float:
        """The plant's clock [s]."""
        return float(self.data.time)

    def reset(self, q0: Any, qd0: Any = None) -> None:
        """Clock 0, ``q0`` [rad] clipped into the limits, moving at ``qd0`` (default 0), the servos
        holding the clipped q0 (MuJoCo's data not reset otherwise: its warning counters stay)."""
        q = pan_tilt_vector(q0, "q0", self.joint_names)
        qd = np.zeros(2) if qd0 is None else pan_tilt_vector(qd0, "qd0", self.joint_names)
        self.data.time = 0.0
        self.data.qpos[:] = np.clip(q, self._lower, self._upper)
        self.data.qvel[:] = qd
        self.data.ctrl[:] = 0.0
        self._mj.mj_forward(self.model, self.data)
        self._q_ref = self.data.qpos.copy()
        self._qd_ref = np.zeros(2)
        self._tau = np.zeros(2)
        self._integral = np.zeros(2)
        self.divergence = None

    def read(self) -> Tuple[np.ndarray, np.ndarray]:
        if self.divergence is not None:
            return np.full(2, np.nan), np.full(2, np.nan)
        return self.data.qpos.copy(), self.data.qvel.copy()

    truth = read

    def write(self, u: Any, qd_ref: Any = None) -> None:
        """torque: ``u`` [N m]; position: ``u`` = q_ref [rad], ``qd_ref`` [rad/s] (default 0);
        velocity: the reference ``qd_ref`` if given, else ``u`` [rad/s]."""
        names = self.joint_names
        if self.command_mode == "torque":
            self._tau = pan_tilt_vector(u, "u", names)
        elif self.command_mode == "position":
            self._q_ref = pan_tilt_vector(u, "q_ref", names)
            self._qd_ref = np.zeros(2) if qd_ref is None else pan_tilt_vector(qd_ref, "qd_ref", names)
        else:
            self._qd_ref = pan_tilt_vector(u if qd_ref is None else qd_ref, "qd_ref", names)

    def advance(self, dt: float) -> None:
        """MuJoCo steps over the control period ``dt`` [s] (whole steps of at most the timestep),
        the servo law computed at each step (the integral once per period), clamped at the effort
        limits."""
        dt = check_dt(dt)
        if self.divergence is not None:
            return
        d, m = self.data, self.model
        n = max(1, int(math.ceil(float(dt) / self.timestep - 1e-9)))
        m.opt.timestep = float(dt) / n
        with np.errstate(divide="ignore", invalid="ignore"):
            i_max = np.where(self.ki > 0, self.effort_limit / np.where(self.ki > 0, self.ki, 1.0), np.inf)
        if self.command_mode == "position":
            self._integral = np.clip(self._integral + (self._q_ref - d.qpos) * dt, -i_max, i_max)
        elif self.command_mode == "velocity":
            self._integral = np.clip(self._integral + (self._qd_ref - d.qvel) * dt, -i_max, i_max)
        for _ in range(n):
            if self.command_mode == "position":
                tau = self.kp * (self._q_ref - d.qpos) + self.kv * (self._qd_ref - d.qvel) + self.ki * self._integral
            elif self.command_mode == "velocity":
                tau = self.kv * (self._qd_ref - d.qvel) + self.ki * self._integral
            else:
                tau = self._tau
            d.ctrl[:] = np.clip(tau, -self.effort_limit, self.effort_limit)
            self._mj.mj_step(m, d)
        bad = any(d.warning[int(k)].number for k in (self._mj.mjtWarning.mjWARN_BADQPOS,
                                                     self._mj.mjtWarning.mjWARN_BADQVEL))
        fast = np.abs(d.qvel) > self.divergence_speed * self.velocity_limit
        if bad or not np.all(np.isfinite(d.qpos)):
            self.divergence = "MuJoCo's state blew up (bad qpos / qvel warning)"
        elif np.any(fast):
            i = int(np.flatnonzero(fast)[0])
            self.divergence = (f"{self.joint_names[i]} at {abs(d.qvel[i]):.3g} rad/s, beyond {self.divergence_speed:g} x "
                               f"its velocity limit {self.velocity_limit[i]:.3g} rad/s")

    def describe(self) -> dict:
        return {"engine": "mujoco", "actuator": self.command_mode, "head": self.head.name, "timestep_s": self.timestep,
                "kp": self.kp.tolist(), "kv": self.kv.tolist(), "ki": self.ki.tolist(), "divergence": self.divergence}
