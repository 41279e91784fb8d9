"""The MuJoCo plants in C++ (``src/sim/mujoco_plant.hpp``, ``src/sim/mujoco_pan_tilt.hpp``): the
same plants as :class:`gazectl.sim.mujoco_plant.MujocoPlant` — every imperfection, the servo models,
the divergence stop, the moving torso — and
:class:`gazectl.sim.mujoco_pan_tilt.PanTiltMujocoPlant`, stepped by the C++ loop of
:func:`gazectl.sim.simulate` with no Python between the ticks.

:func:`make_mujoco_plant` is what the closed-loop tools use (``gazectl simulate --plant mujoco``,
``gazectl robustness``, the benchmarks): ``engine="auto"`` (the default) gives the C++ plant when it
can serve (built, the installed MuJoCo the one it was compiled against: every head, a fixed base or
the one-eye head on iCub's torso, pan-tilt heads) and the Python plant otherwise; ``"cpp"`` insists
on the C++ one (an error says why it cannot serve), ``"python"`` takes the Python one (plants
written in Python, ``model`` / ``data`` access).

:class:`CppMujocoPlant` takes MujocoPlant's arguments and has its plant interface (``reset``,
``read``, ``write``, ``advance``, ``truth``, ``describe``, ``divergence``, ``time``; on iCub's torso
``set_torso``, ``read_base``, ``truth_base``); :class:`CppPanTiltMujocoPlant` takes
PanTiltMujocoPlant's. Neither has ``model`` / ``data`` (MuJoCo's structures live in C++).

How the two agree: the C++ plant compiles the same MJCF (``to_mjcf``, ``pan_tilt_mjcf``) with the
same libmujoco (the ``mujoco`` wheel's, loaded at run time), and draws its noise from numpy
Generators seeded as the Python plant seeds its own (``SeedSequence(seed).spawn(3)``: measurement,
torque, jitter), consumed in the same order; every per-joint formula is written in the Python
plant's order of operations. The torso's motion (:class:`gazectl.heads.torso.TorsoMotion`) is
evaluated in C++ where MuJoCo's (jittered) steps need it: its sways directly, its recording from the
pieces of the cubic spline SciPy computes for it (:func:`torso_path`), as SciPy evaluates them, held
before t = 0 and after the recording's end. ``tests/python/test_mujoco_cpp.py`` checks the two
plants' trajectories against each other.

Versions: MuJoCo's structures are read through the headers the module was compiled against, so the
library must be of that very version (``gazectl._sim.MUJOCO_HEADER_VERSION``); another one is
refused with both versions and what to do (:func:`cpp_status`), never loaded.
"""

from __future__ import annotations

import glob
import math
import os
import warnings
from typing import Any, Optional, Tuple, Union

import numpy as np

from .. import _sim
from ..descriptions.mjcf_export import DEFAULT_INTEGRATOR, DEFAULT_TIMESTEP, NECK_BANDWIDTH, TORSO_ARMATURE, ServoGains
from ..heads.model import HeadModel
from ..heads.pan_tilt import PanTiltHead
from ..heads.stereo import StereoHead
from ..heads.torso import TorsoMotion, torso_joint_index
from .imperfections import Imperfections
from .mujoco_checks import check_arguments, check_dt, check_firmware_rate, check_step, describe, joint_vector
from .mujoco_pan_tilt import PanTiltMujocoPlant, describe_pan_tilt, pan_tilt_gains, pan_tilt_vector
from .mujoco_plant import MujocoPlant
from .mujoco_torso import BaseState, _check_motion

__all__ = ["CppMujocoPlant", "CppPanTiltMujocoPlant", "cpp_status", "make_mujoco_plant", "ENGINES"]

#: The values of ``engine`` (:func:`make_mujoco_plant`, ``gazectl simulate --engine``).
ENGINES = ("auto", "cpp", "python")
#: Draws fetched from numpy per refill of a noise stream.
_BLOCK = 4096

_status: Optional[Tuple[bool, str]] = None
_warned = False


def _library(mujoco: Any) -> str:
    """The path of the MuJoCo library the ``mujoco`` package ships (and has loaded)."""
    where = os.path.dirname(os.path.abspath(mujoco.__file__))
    exact = [os.path.join(where, f"libmujoco.so.{mujoco.__version__}"),
             os.path.join(where, f"libmujoco.{mujoco.__version__}.dylib")]
    found = [p for p in exact if os.path.isfile(p)]
    found += sorted(glob.glob(os.path.join(where, "libmujoco.so*")) + glob.glob(os.path.join(where, "libmujoco*.dylib")))
    if not found:
        raise FileNotFoundError(f"the mujoco package in {where} ships no libmujoco library")
    return found[0]


def torso_path(motion: TorsoMotion) -> Any:
    """``motion`` as the C++ plant evaluates it (``_sim.TorsoPath``): its sways, and the recorded
    part's C2 cubic spline as SciPy built it (its breakpoints and piecewise-polynomial coefficients,
    evaluated in C++ as SciPy's PPoly does), held before t = 0 and after the recording's end."""
    sways = [(torso_joint_index(s.joint), float(s.amplitude), float(s.frequency), float(s.phase), float(s.offset))
             for s in motion.sways]
    if motion.angles is None:
        return _sim.TorsoPath(sways)
    sp = motion._recorded_spline()
    return _sim.TorsoPath(sways, np.ascontiguousarray(sp.x, dtype=np.float64),
                          np.ascontiguousarray(sp.c, dtype=np.float64).ravel(), float(motion.duration))


def cpp_status() -> Tuple[bool, str]:
    """(True, MuJoCo's version) when the C++ plant can run here, else (False, why: not built, MuJoCo
    missing, or a version other than the one compiled against, with what to do). Loads MuJoCo's
    library into the module on the first success; the answer is kept for the process."""
    global _status
    if _status is not None:
        return _status
    header = getattr(_sim, "MUJOCO_HEADER_VERSION", None)
    if header is None:
        _status = (False, "gazectl was built without MuJoCo's headers, so it has no C++ MuJoCo plant (reinstall it "
                          "with the mujoco-core package in its build environment, as pyproject.toml's build requires)")
        return _status
    try:
        import mujoco
    except ImportError:
        _status = (False, "MuJoCo is not installed: pip install gazectl[mujoco]")
        return _status
    if mujoco.__version__ != header:
        _status = (False, f"MuJoCo version mismatch: gazectl's C++ MuJoCo plant was compiled against MuJoCo {header}, "
                          f"but MuJoCo {mujoco.__version__} is installed. Install the matching MuJoCo (pip install "
                          f"mujoco=={header}) or rebuild gazectl against the installed one (pip install "
                          f"--no-build-isolation --force-reinstall --no-deps <gazectl source>, with scikit-build-core, "
                          f"nanobind, cmeel-eigen and pin installed); the Python MuJoCo plant (engine='python') "
                          f"works with any MuJoCo")
        return _status
    try:
        version = _sim.mujoco_load(_library(mujoco))
    except (RuntimeError, OSError) as e:
        _status = (False, str(e))
        return _status
    _status = (True, version)
    return _status


class CppMujocoPlant:
    """The head simulated by MuJoCo through the C++ plant, behind the plant interface.

    Args: those of :class:`gazectl.sim.mujoco_plant.MujocoPlant` (``torso``: False, a fixed base;
    True or a :class:`gazectl.heads.torso.TorsoMotion`: the one-eye head on iCub's torso).

    Attributes:
        head, imperfections, command_mode, joint_names, n_joints, gains, mjcf, timestep,
        effort_limit, velocity_limit, divergence_speed: as MujocoPlant's.
        divergence: None, or why the simulation stopped.

    Raises:
        RuntimeError: the C++ plant cannot serve here (:func:`cpp_status` says why).
        ValueError, TypeError: a bad argument (the same as MujocoPlant's).
    """

    def __init__(self, head: Union[HeadModel, StereoHead], actuator: str = "torque",
                 imperfections: Optional[Imperfections] = None, timestep: Optional[float] = None, seed: int = 0, *,
                 gains: Optional[ServoGains] = None, integrator: str = DEFAULT_INTEGRATOR,
                 divergence_speed: float = math.inf, torso: Union[bool, TorsoMotion] = False) -> None:
        ok, why = cpp_status()
        if not ok:
            raise RuntimeError(why)
        imp = check_arguments(head, actuator, imperfections, seed, divergence_speed, torso)
        if not isinstance(head, (HeadModel, StereoHead)):
            raise TypeError(f"head must be a gazectl.HeadModel or gazectl.StereoHead, got {type(head).__name__}")
        moving = torso is not False
        self._motion: Optional[TorsoMotion] = _check_motion(torso) if isinstance(torso, TorsoMotion) else None
        gains, firmware = describe(self, head, actuator, imp, gains, timestep, integrator, seed, divergence_speed,
                                   torso=moving)
        kp, kv, ki = ((np.asarray(g, dtype=np.float64) for g in (gains.kp, gains.kv, gains.ki)) if gains is not None
                      else (np.zeros(self.n_joints),) * 3)
        if gains is not None and len(kp) != self.n_joints:
            raise ValueError(f"gains must have {self.n_joints} entries per gain (one per joint), got {len(kp)}")
        # the streams the Python plant draws from, seeded alike: measurement, torque, jitter
        rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(int(seed)).spawn(3)]
        runtime = {k: getattr(imp, k) for k in ("gear", "encoder_counts", "delay", "delay_ticks", "q_noise", "qd_noise",
                                                 "torque_noise", "jitter", "velocity_sensor", "servo_rate", "motor_speed")}
        if moving:  # the head on iCub's torso: its motion evaluated in C++ at every MuJoCo step
            cls, extra = _sim.MujocoPlant5Torso, dict(torso_armature=TORSO_ARMATURE, torso=None if self._motion is None
                                                      else torso_path(self._motion))
        else:
            cls, extra = (_sim.MujocoPlant5 if self.n_joints == 5 else _sim.MujocoPlant6), {}
        self._c = cls(self.mjcf, actuator, runtime, kp, kv, ki, self.velocity_limit, self.divergence_speed,
                      list(self.joint_names), *(r.standard_normal for r in rngs), block=_BLOCK, **extra)
        self.timestep: float = float(self._c.timestep)
        check_firmware_rate(imp, firmware, self.timestep)
        self.effort_limit: np.ndarray = self._c.effort_limit
        check_step(self._c.mass_diagonal(), imp.damping, kv if actuator != "torque" else 0.0, self.timestep,
                   integrator, self.joint_names)

    # ---- the plant interface -----------------------------------------------------------------
    @property
    def time(self) -> float:
        """The plant's clock [s]: the sum of the real (jittered) control periods so far."""
        return float(self._c.time)

    @property
    def divergence(self) -> Optional[str]:
        return self._c.divergence

    def reset(self, q0: Any, qd0: Any = None) -> None:
        """At rest (or moving at ``qd0``) at ``q0`` [rad], clock 0, servos holding q0, the torso at
        its t = 0 state (MujocoPlant.reset)."""
        q = joint_vector(q0, "q0", self.joint_names)
        qd = np.zeros(self.n_joints) if qd0 is None else joint_vector(qd0, "qd0", self.joint_names)
        self._c.reset(q, qd)

    def read(self) -> Tuple[np.ndarray, np.ndarray]:
        """The measured (q [rad], qd [rad/s]): quantised, delayed, noisy; NaN once diverged."""
        return self._c.read()

    def truth(self) -> Tuple[np.ndarray, np.ndarray]:
        """The true (q [rad], qd [rad/s]); NaN once diverged."""
        return self._c.truth()

    def write(self, u: Any, qd_ref: Any = None) -> None:
        """The command, held until the next write (MujocoPlant.write): torques [N m]; q_ref [rad]
        (+ qd_ref [rad/s]); or the velocity reference (``qd_ref`` if given, else ``u``) [rad/s]."""
        if self.command_mode == "torque":
            if qd_ref is not None:
                raise ValueError("qd_ref applies to the position and velocity servos, not to torque mode")
            self._c.write_torque(joint_vector(u, "u", self.joint_names))
        elif self.command_mode == "position":
            q_ref = joint_vector(u, "q_ref", self.joint_names)
            self._c.write_position(q_ref, None if qd_ref is None else joint_vector(qd_ref, "qd_ref", self.joint_names))
        else:
            self._c.write_velocity(joint_vector(u if qd_ref is None else qd_ref, "qd_ref", self.joint_names))

    def advance(self, dt: float) -> None:
        """MuJoCo steps the control period ``dt`` [s] (jittered), the command held; then the sample."""
        self._c.advance(check_dt(dt))

    # ---- moving base (MujocoPlant's) ---------------------------------------------------------
    @property
    def moving_base(self) -> bool:
        """True: the plant was built on iCub's torso (``torso=True``)."""
        return hasattr(self._c, "set_torso")

    @property
    def torso(self) -> Optional[TorsoMotion]:
        """The prescribed torso motion (None: a fixed base, or the torso held at zero)."""
        return self._motion

    def set_torso(self, motion: Optional[TorsoMotion]) -> None:
        """Prescribe the torso's motion from t = 0 (None: held at zero); set it before :meth:`reset`
        (MujocoPlant.set_torso). Raises ValueError on a plant built without the torso, TypeError /
        ValueError on a bad motion."""
        if not self.moving_base:
            if motion is None:
                return
            raise ValueError("torso: this CppMujocoPlant has a fixed base; build it on iCub's torso with "
                             "CppMujocoPlant(head, ..., torso=True) (one-eye heads)")
        m = _check_motion(motion)
        if m is None:
            self._c.clear_torso()
        else:
            self._c.set_torso(torso_path(m))
        self._motion = m

    def read_base(self) -> BaseState:
        """The torso state the controller measures (theta, theta_dot, theta_ddot of pitch, roll, yaw):
        sampled with the joints, as old as :meth:`read`'s, exact; zeros on a fixed base, NaN once
        diverged (MujocoPlant.read_base)."""
        if not self.moving_base:
            return np.zeros(3), np.zeros(3), np.zeros(3)
        return self._c.read_base()

    def truth_base(self) -> BaseState:
        """The true torso state now (see :meth:`read_base`)."""
        if not self.moving_base:
            return np.zeros(3), np.zeros(3), np.zeros(3)
        return self._c.truth_base()

    def describe(self) -> dict:
        """What the loop records of this plant (as MujocoPlant's, with ``implementation``)."""
        out = {"engine": "mujoco", "implementation": "c++", "actuator": self.command_mode,
               "imperfections": self.imperfections.describe(), "timestep_s": self.timestep,
               "divergence": self.divergence}
        if self.moving_base:
            out["torso"] = None if self._motion is None else self._motion.to_dict()
        return out

    def __repr__(self) -> str:
        return (f"CppMujocoPlant({self.head.name!r}, {self.command_mode}, {self.imperfections.describe()}, "
                f"timestep={self.timestep:g} s)")


class CppPanTiltMujocoPlant:
    """A pan-tilt head simulated by MuJoCo through the C++ plant (``src/sim/mujoco_pan_tilt.hpp``):
    the same plant as :class:`gazectl.sim.mujoco_pan_tilt.PanTiltMujocoPlant` (ideal sensing, the
    servo law before every MuJoCo step, the integral once per period, the same gains), behind the
    plant interface; no ``model`` / ``data``.

    Args: those of PanTiltMujocoPlant.

    Attributes:
        head, command_mode, joint_names, n_joints, mjcf, timestep, effort_limit, velocity_limit,
        kp, kv, ki, divergence_speed: as PanTiltMujocoPlant's.
        divergence: None, or why the run stopped.

    Raises:
        RuntimeError: the C++ plant cannot serve here (:func:`cpp_status` says why).
        ValueError, TypeError: a bad argument (the same as PanTiltMujocoPlant's).
    """

    moving_base = False
    torso = None

    def __init__(self, head: PanTiltHead, actuator: str = "position", *, bandwidth: float = NECK_BANDWIDTH,
                 timestep: float = DEFAULT_TIMESTEP, divergence_speed: float = 10.0) -> None:
        ok, why = cpp_status()
        if not ok:
            raise RuntimeError(why)
        describe_pan_tilt(self, head, actuator, bandwidth, timestep, divergence_speed)
        self._c = _sim.PanTiltMujocoPlant(self.mjcf, actuator, self.effort_limit, self.velocity_limit,
                                          self.divergence_speed, list(self.joint_names))
        self.timestep = float(self._c.timestep)
        # the gains from M_ii at the zero pose clipped into the limits (where the plant stands now)
        self.kp, self.kv, self.ki = pan_tilt_gains(self._c.mass_diagonal(), actuator, bandwidth)
        self._c.set_gains(self.kp, self.kv, self.ki)

    @property
    def time(self) -> float:
        """The plant's clock [s]."""
        return float(self._c.time)

    @property
    def divergence(self) -> Optional[str]:
        return self._c.divergence

    def reset(self, q0: Any, qd0: Any = None) -> None:
        """Clock 0, ``q0`` [rad] clipped into the limits, moving at ``qd0`` (PanTiltMujocoPlant.reset)."""
        q = pan_tilt_vector(q0, "q0", self.joint_names)
        qd = np.zeros(2) if qd0 is None else pan_tilt_vector(qd0, "qd0", self.joint_names)
        self._c.reset(q, qd)

    def read(self) -> Tuple[np.ndarray, np.ndarray]:
        """(q [rad], qd [rad/s]): the true state (ideal sensing); NaN once diverged."""
        return self._c.truth()

    truth = read

    def write(self, u: Any, qd_ref: Any = None) -> None:
        """torque: ``u`` [N m]; position: ``u`` = q_ref [rad], ``qd_ref`` [rad/s] (default 0);
        velocity: the reference ``qd_ref`` if given, else ``u`` [rad/s]."""
        names = self.joint_names
        if self.command_mode == "torque":
            self._c.write_torque(pan_tilt_vector(u, "u", names))
        elif self.command_mode == "position":
            self._c.write_position(pan_tilt_vector(u, "q_ref", names),
                                   np.zeros(2) if qd_ref is None else pan_tilt_vector(qd_ref, "qd_ref", names))
        else:
            self._c.write_velocity(pan_tilt_vector(u if qd_ref is None else qd_ref, "qd_ref", names))

    def advance(self, dt: float) -> None:
        """MuJoCo steps over the control period ``dt`` [s] (PanTiltMujocoPlant.advance)."""
        self._c.advance(check_dt(dt))

    def describe(self) -> dict:
        """What the loop records of this plant (as PanTiltMujocoPlant's, with ``implementation``)."""
        return {"engine": "mujoco", "implementation": "c++", "actuator": self.command_mode, "head": self.head.name,
                "timestep_s": self.timestep, "kp": self.kp.tolist(), "kv": self.kv.tolist(), "ki": self.ki.tolist(),
                "divergence": self.divergence}

    def __repr__(self) -> str:
        return f"CppPanTiltMujocoPlant({self.head.name!r}, {self.command_mode}, timestep={self.timestep:g} s)"


#: make_mujoco_plant's keyword arguments a pan-tilt plant takes.
_PAN_TILT_KWARGS = ("bandwidth", "divergence_speed")


def _pan_tilt_arguments(imperfections: Any, timestep: Optional[float], seed: Any, kwargs: dict) -> dict:
    """make_mujoco_plant's arguments for a pan-tilt plant (which is ideal: no imperfections, no
    noise); ValueError / TypeError naming one it cannot take."""
    if imperfections is not None:
        if not isinstance(imperfections, Imperfections):
            raise TypeError(f"imperfections must be an Imperfections, got {type(imperfections).__name__}")
        if not imperfections.ideal:
            raise ValueError(f"imperfections: the pan-tilt MuJoCo plant is ideal (no imperfections), got "
                             f"{imperfections.describe()}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    other = sorted(set(kwargs) - set(_PAN_TILT_KWARGS))
    if other:
        raise TypeError(f"the pan-tilt MuJoCo plant takes {', '.join(_PAN_TILT_KWARGS)} of the keyword arguments, "
                        f"got {', '.join(other)}")
    return dict(kwargs, timestep=DEFAULT_TIMESTEP if timestep is None else timestep)


def make_mujoco_plant(head: Any, actuator: str = "torque", imperfections: Optional[Imperfections] = None,
                      timestep: Optional[float] = None, seed: int = 0, *, engine: str = "auto",
                      **kwargs: Any) -> Any:
    """The MuJoCo plant of ``head``: the C++ one (``engine="cpp"``, or ``"auto"`` where it can serve:
    built and the matching MuJoCo installed) or the Python one (``"python"``, or ``"auto"``
    elsewhere). With ``"auto"`` a MuJoCo version mismatch warns once (RuntimeWarning) that the
    slower Python plant serves.

    * a one- or two-eye head (:class:`gazectl.HeadModel`, :class:`gazectl.StereoHead`):
      :class:`CppMujocoPlant` or :class:`gazectl.sim.mujoco_plant.MujocoPlant`, with MujocoPlant's
      arguments (a fixed base, or the one-eye head on iCub's torso with ``torso=True`` or a
      :class:`gazectl.heads.torso.TorsoMotion`);
    * a pan-tilt head (:class:`gazectl.PanTiltHead`): :class:`CppPanTiltMujocoPlant` or
      :class:`gazectl.sim.mujoco_pan_tilt.PanTiltMujocoPlant`, an ideal plant: ``imperfections``
      None (or ideal), ``seed`` unused, ``timestep`` (default the MJCF export's), and of the other
      keyword arguments ``bandwidth`` and ``divergence_speed`` only.

    Raises:
        ValueError: an unknown engine, or a bad plant argument; TypeError: a bad head, or a keyword
        argument the plant does not take; RuntimeError: ``"cpp"`` where the C++ plant cannot serve
        (the reason).
    """
    global _warned
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {list(ENGINES)}, got {engine!r}")
    pan_tilt = isinstance(head, PanTiltHead)
    if pan_tilt:
        kwargs = _pan_tilt_arguments(imperfections, timestep, seed, kwargs)
        cpp_cls: Any = CppPanTiltMujocoPlant
        args: tuple = (head, actuator)
    else:
        cpp_cls, args = CppMujocoPlant, (head, actuator, imperfections, timestep, seed)
    if engine == "cpp":
        return cpp_cls(*args, **kwargs)
    if engine == "auto" and (pan_tilt or isinstance(head, (HeadModel, StereoHead))):
        ok, why = cpp_status()
        if ok:
            return cpp_cls(*args, **kwargs)
        if why.startswith("MuJoCo version mismatch") and not _warned:
            _warned = True
            warnings.warn(f"{why}; the Python MuJoCo plant serves (slower)", RuntimeWarning, stacklevel=2)
    return (PanTiltMujocoPlant if pan_tilt else MujocoPlant)(*args, **kwargs)
