"""What both MuJoCo plants (the Python :class:`gazectl.sim.mujoco_plant.MujocoPlant` and the C++
:class:`gazectl.sim.mujoco_cpp.CppMujocoPlant`) refuse before they are built (the same arguments,
the same errors) and the description they are built from (:func:`describe`). The plants themselves
(stepping, sensing, servos, noise) are written once in each language and compared in
``tests/python/test_mujoco_cpp.py``."""

from __future__ import annotations

import math
from typing import Any, Optional, Sequence, Tuple, Union

import numpy as np

from ..descriptions.mjcf_export import ACTUATORS, DEFAULT_TIMESTEP, ServoGains, default_servo_gains, physical_joint_names, to_mjcf
from ..heads.model import HeadModel
from ..heads.stereo import StereoHead
from ..heads.torso import TorsoMotion
from .imperfections import Imperfections

__all__ = ["STRETCH", "check_arguments", "check_dt", "check_step", "describe", "joint_vector"]


def check_arguments(head: Any, actuator: str, imperfections: Any, seed: Any, divergence_speed: Any,
                    torso: Union[bool, TorsoMotion]) -> Imperfections:
    """Raises ValueError / TypeError for a bad plant argument; returns the imperfections (ideal for None)."""
    if actuator not in ACTUATORS:
        raise ValueError(f"actuator must be one of {list(ACTUATORS)}, got {actuator!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    imp = Imperfections() if imperfections is None else imperfections
    if not isinstance(imp, Imperfections):
        raise TypeError(f"imperfections must be an Imperfections, got {type(imp).__name__}")
    if isinstance(divergence_speed, bool) or not isinstance(divergence_speed, (int, float)) \
            or math.isnan(divergence_speed) or divergence_speed <= 1.0:
        raise ValueError(f"divergence_speed must be a number > 1 (times the velocity limits; inf: off), "
                         f"got {divergence_speed!r}")
    if not isinstance(torso, (bool, TorsoMotion)):
        raise TypeError(f"torso must be False (a fixed base), True (iCub's torso, its motion set by set_torso) or a "
                        f"gazectl.heads.torso.TorsoMotion, got {type(torso).__name__}")
    if torso is not False and not isinstance(head, HeadModel):
        raise ValueError("torso: the moving torso is modelled for the one-eye head only (a gazectl.HeadModel), "
                         f"got a {type(head).__name__}")
    return imp


def describe(plant: Any, head: Any, actuator: str, imp: Imperfections, gains: Optional[ServoGains],
             timestep: Optional[float], integrator: str, seed: int, divergence_speed: float,
             torso: bool = False) -> Tuple[Optional[ServoGains], bool]:
    """Set what both plants publish of themselves (head, imperfections, command_mode, joint_names,
    n_joints, gains, mjcf, velocity_limit, divergence_speed) on ``plant``. Servos get
    :func:`default_servo_gains` unless given; with firmware servos (``imp.servo_rate``) the MJCF has
    torque motors and the plant runs the servos' PID itself. Returns (the servo gains or None for
    torque motors, whether firmware servos run)."""
    ts = DEFAULT_TIMESTEP if timestep is None else timestep
    if actuator != "torque" and gains is None:
        gains = default_servo_gains(head, actuator, imp)
    firmware = actuator != "torque" and imp.servo_rate > 0
    plant.head = head
    plant.imperfections = imp
    plant.command_mode = actuator
    plant.joint_names = physical_joint_names(head)
    plant.n_joints = len(plant.joint_names)
    plant.gains = gains if actuator != "torque" else None
    plant.mjcf = to_mjcf(head, "torque" if firmware else actuator, imp, gains=None if firmware else gains,
                         timestep=ts, integrator=integrator, seed=int(seed), torso=torso)
    if isinstance(head, StereoHead):  # the physical joints: the right eye's chain and the left pan
        vl = np.append(head.right.velocity_limit, head.left.velocity_limit[4])
    else:
        vl = head.velocity_limit
    plant.velocity_limit = np.array(vl, dtype=np.float64)
    plant.divergence_speed = float(divergence_speed)
    return plant.gains, firmware


def check_firmware_rate(imp: Imperfections, firmware: bool, timestep: float) -> None:
    """Firmware servos need MuJoCo's step no longer than the servo period."""
    if firmware and 1.0 / imp.servo_rate < timestep * (1 - 1e-9):
        raise ValueError(f"servo_rate {imp.servo_rate:g} Hz is faster than MuJoCo's step ({timestep:g} s): "
                         f"use a timestep <= 1 / servo_rate")


#: The longest step the MuJoCo plants take, in time steps: a stretch of time that is not a whole
#: number of time steps (a jittered period) is stepped in equal steps of at most this many
#: (MujocoPlant's module docstring, "Timing"); check_step judges this longest step.
STRETCH: float = 1.25


def check_step(J: np.ndarray, damping: float, kv: Any, timestep: float, integrator: str,
               joint_names: Sequence[str]) -> None:
    """Refuse an explicit integrator too coarse for the damping the plant has (its viscous damping
    plus the servo's kv; ``kv`` 0 for torque motors), judged with each joint's own inertia J = M_ii at
    the zero pose: RK4 is stable for h * c / J < 2.78, Euler for < 2 (semi-implicit: integrated
    explicitly too). The time step must keep h * c / J below 2 with either (a margin for RK4), and
    the longest step the plant takes (``STRETCH`` time steps, on a jittered period) below the
    integrator's own bound."""
    if integrator in ("implicit", "implicitfast"):
        return  # MuJoCo integrates the damping and kv implicitly
    c = np.broadcast_to(damping + np.asarray(kv, dtype=np.float64), J.shape)
    ratio = timestep * c / J
    bound = min(2.0, (2.78 if integrator == "RK4" else 2.0) / STRETCH)
    i = int(np.argmax(ratio))
    if ratio[i] >= bound:
        raise ValueError(
            f"timestep {timestep:g} s is too long for joint {joint_names[i]}: damping + kv = {c[i]:.3g} "
            f"N m s/rad on an inertia of {J[i]:.3g} kg m^2 needs timestep < {bound * J[i] / c[i]:.3g} s with "
            f"{integrator} (a jittered period is stepped in steps of up to {STRETCH:g} time steps; or "
            f"integrator='implicitfast')")


def check_dt(dt: Any) -> float:
    """The control period as a float; ValueError unless a positive, finite number [s] (every
    MuJoCo plant's ``advance``)."""
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.floating)) or not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive, finite number [s], got {dt!r}")
    return float(dt)


def joint_vector(x: Any, name: str, joint_names: Sequence[str]) -> np.ndarray:
    """``x`` as a finite float64 array, one entry per joint; TypeError / ValueError naming the joint."""
    n = len(joint_names)
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be {n} numbers ({', '.join(joint_names)}), got {x!r}") from None
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},) ({', '.join(joint_names)}), got {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{name}[{i}] ({joint_names[i]}) must be finite, got {a[i]}")
    return a
