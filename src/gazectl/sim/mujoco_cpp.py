"""The MuJoCo plant in C++ (``src/sim/mujoco_plant.hpp``): the same plant as
:class:`gazectl.sim.mujoco_plant.MujocoPlant` — every imperfection, the servo models, the divergence
stop — stepped by the C++ loop of :func:`gazectl.sim.simulate` with no Python between the ticks.

:func:`make_mujoco_plant` is what the closed-loop tools use (``gazectl simulate --plant mujoco``,
``gazectl robustness``, the benchmarks): ``engine="auto"`` (the default) gives the C++ plant when it
can serve (built, the installed MuJoCo the one it was compiled against, a fixed base) and the Python
plant otherwise; ``"cpp"`` insists on the C++ one (an error says why it cannot serve), ``"python"``
takes the Python one (plants written in Python, the moving torso, ``model`` / ``data`` access).

:class:`CppMujocoPlant` takes MujocoPlant's arguments and has its plant interface (``reset``,
``read``, ``write``, ``advance``, ``truth``, ``describe``, ``divergence``, ``time``); it has no
``model`` / ``data`` (MuJoCo's structures live in C++) and no moving torso (``torso=True`` is
refused: use MujocoPlant).

How the two agree: the C++ plant compiles the same MJCF (``to_mjcf``) with the same libmujoco (the
``mujoco`` wheel's, loaded at run time), and draws its noise from numpy Generators seeded as the
Python plant seeds its own (``SeedSequence(seed).spawn(3)``: measurement, torque, jitter), consumed
in the same order; every per-joint formula is written in the Python plant's order of operations.
``tests/python/test_mujoco_cpp.py`` checks the two plants' trajectories against each other.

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
from ..descriptions.mjcf_export import DEFAULT_INTEGRATOR, ServoGains
from ..heads.model import HeadModel
from ..heads.stereo import StereoHead
from ..heads.torso import TorsoMotion
from .imperfections import Imperfections
from .mujoco_checks import check_arguments, check_firmware_rate, check_step, describe, joint_vector
from .mujoco_plant import MujocoPlant

__all__ = ["CppMujocoPlant", "cpp_status", "make_mujoco_plant", "ENGINES"]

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

    Args: those of :class:`gazectl.sim.mujoco_plant.MujocoPlant` (``torso`` must be False).

    Attributes:
        head, imperfections, command_mode, joint_names, n_joints, gains, mjcf, timestep,
        effort_limit, velocity_limit, divergence_speed: as MujocoPlant's.
        divergence: None, or why the simulation stopped.

    Raises:
        RuntimeError: the C++ plant cannot serve here (:func:`cpp_status` says why).
        ValueError, TypeError: a bad argument (the same as MujocoPlant's).
    """

    moving_base = False
    torso = None

    def __init__(self, head: Union[HeadModel, StereoHead], actuator: str = "torque",
                 imperfections: Optional[Imperfections] = None, timestep: Optional[float] = None, seed: int = 0, *,
                 gains: Optional[ServoGains] = None, integrator: str = DEFAULT_INTEGRATOR,
                 divergence_speed: float = math.inf, torso: Union[bool, TorsoMotion] = False) -> None:
        ok, why = cpp_status()
        if not ok:
            raise RuntimeError(why)
        imp = check_arguments(head, actuator, imperfections, seed, divergence_speed, torso)
        if torso is not False:
            raise ValueError("torso: the C++ MuJoCo plant has a fixed base; the moving torso is the Python plant's "
                             "(MujocoPlant(head, ..., torso=True), or make_mujoco_plant(..., engine='python'))")
        if not isinstance(head, (HeadModel, StereoHead)):
            raise TypeError(f"head must be a gazectl.HeadModel or gazectl.StereoHead, got {type(head).__name__}")
        gains, firmware = describe(self, head, actuator, imp, gains, timestep, integrator, seed, divergence_speed)
        kp, kv, ki = ((np.asarray(g, dtype=np.float64) for g in (gains.kp, gains.kv, gains.ki)) if gains is not None
                      else (np.zeros(self.n_joints),) * 3)
        if gains is not None and len(kp) != self.n_joints:
            raise ValueError(f"gains must have {self.n_joints} entries per gain (one per joint), got {len(kp)}")
        # the streams the Python plant draws from, seeded alike: measurement, torque, jitter
        rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(int(seed)).spawn(3)]
        runtime = {k: getattr(imp, k) for k in ("gear", "encoder_counts", "delay", "delay_ticks", "q_noise", "qd_noise",
                                                 "torque_noise", "jitter", "velocity_sensor", "servo_rate", "motor_speed")}
        cls = _sim.MujocoPlant5 if self.n_joints == 5 else _sim.MujocoPlant6
        self._c = cls(self.mjcf, actuator, runtime, kp, kv, ki, self.velocity_limit, self.divergence_speed,
                      list(self.joint_names), *(r.standard_normal for r in rngs), block=_BLOCK)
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
        """At rest (or moving at ``qd0``) at ``q0`` [rad], clock 0, servos holding q0 (MujocoPlant.reset)."""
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
        if isinstance(dt, bool) or not isinstance(dt, (int, float, np.floating)) or not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a positive, finite number [s], got {dt!r}")
        self._c.advance(float(dt))

    def set_torso(self, motion: Optional[TorsoMotion]) -> None:
        """None only: the C++ plant has a fixed base (the moving torso is MujocoPlant's)."""
        if motion is not None:
            raise ValueError("torso: the C++ MuJoCo plant has a fixed base; use MujocoPlant(head, ..., torso=True)")

    def describe(self) -> dict:
        """What the loop records of this plant (as MujocoPlant's, with ``implementation``)."""
        return {"engine": "mujoco", "implementation": "c++", "actuator": self.command_mode,
                "imperfections": self.imperfections.describe(), "timestep_s": self.timestep,
                "divergence": self.divergence}

    def __repr__(self) -> str:
        return (f"CppMujocoPlant({self.head.name!r}, {self.command_mode}, {self.imperfections.describe()}, "
                f"timestep={self.timestep:g} s)")


def make_mujoco_plant(head: Any, actuator: str = "torque", imperfections: Optional[Imperfections] = None,
                      timestep: Optional[float] = None, seed: int = 0, *, engine: str = "auto",
                      **kwargs: Any) -> Union[CppMujocoPlant, MujocoPlant]:
    """The MuJoCo plant of ``head``: the C++ one (``engine="cpp"``, or ``"auto"`` where it can serve:
    built, the matching MuJoCo installed, no moving torso, a one- or two-eye head) or the Python one
    (``"python"``, or ``"auto"`` elsewhere). The other arguments are MujocoPlant's. With ``"auto"``
    a MuJoCo version mismatch warns once (RuntimeWarning) that the slower Python plant serves.

    Raises:
        ValueError: an unknown engine, or a bad plant argument; RuntimeError: ``"cpp"`` where the C++
        plant cannot serve (the reason).
    """
    global _warned
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {list(ENGINES)}, got {engine!r}")
    if engine == "cpp":
        return CppMujocoPlant(head, actuator, imperfections, timestep, seed, **kwargs)
    if engine == "auto" and kwargs.get("torso", False) is False and isinstance(head, (HeadModel, StereoHead)):
        ok, why = cpp_status()
        if ok:
            return CppMujocoPlant(head, actuator, imperfections, timestep, seed, **kwargs)
        if why.startswith("MuJoCo version mismatch") and not _warned:
            _warned = True
            warnings.warn(f"{why}; the Python MuJoCo plant serves (slower)", RuntimeWarning, stacklevel=2)
    return MujocoPlant(head, actuator, imperfections, timestep, seed, **kwargs)
