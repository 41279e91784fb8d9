"""The simulation's configuration (what the loop runs; the controller's own settings live in
:mod:`gazectl.control`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional, Union

import numpy as np

from ..control.config import LEVELS, _bool, _finite_positive, _fmt
from ..heads.model import HeadModel
from ..heads.pan_tilt import PanTiltHead
from ..heads.stereo import StereoHead
from ..heads.torso import TorsoMotion

#: Longest run one call records (rows).
MAX_TICKS: int = 5_000_000


#: The Pinocchio plant's integrators: name -> rows of a torso track per substep (RK4: its half steps;
#: rk5: its quarters; auto: as RK4, its 5th-order steps spanning two substeps).
INTEGRATORS = {"rk4": 2, "rk5": 4, "auto": 2}

#: ... and the order the C++ plant takes for each (sim/rigid_plant.hpp, PlantOptions::order).
ORDERS = {"rk4": 4, "rk5": 5, "auto": 0}


@dataclass
class SimConfig:
    """The simulation.

    Attributes:
        duration: simulated time [s] (required); the run has N = round(duration * rate) + 1 ticks.
        rate: control rate [Hz].
        integrator: the Pinocchio plant's step: ``"rk4"`` (classic Runge-Kutta), ``"rk5"``
            (Butcher's six-stage 5th-order step: six evaluations where two RK4 steps take eight) or
            ``"auto"`` (an even ``substeps``): ``substeps / 2`` 5th-order steps in a period where no
            joint stop acts, and the period again on ``substeps`` RK4 substeps where one does (a
            joint on a limit at its start, or reaching one during it): the stops keep RK4's timing,
            the free motion gets the 5th-order step (benchmarks/bench_loop.py measures the three).
        substeps: integrator steps of the Pinocchio plant per control tick (``auto``: RK4 substeps, its
            5th-order steps spanning two). Two RK4 substeps (0.5 ms at 1 kHz) agree with a 32-substep
            run to 6e-13 rad on the paper's step scenario (benchmarks/bench_sim.py prints the
            comparison); the default ``auto`` with 2 is as close to RK4 at 64 substeps as two RK4
            substeps, or closer (benchmarks/bench_loop.py).
        q0: initial joint angles [rad] in the controller's coordinates ((5,) one eye, (6,) two eyes:
            version and vergence, (2,) a pan-tilt head; the default zeros fits all), within the limits.
        qd0: initial joint velocities [rad/s], the same shape.
        gravity: gravity (-9.81 m/s^2 along the model's up) in the plant and the controller's model.
        torque_limits: saturate each motor's torque at its effort limit (a controller made here).
        torso: a prescribed torso motion (:class:`gazectl.heads.torso.TorsoMotion`), iCub's torso
            kinematics (iKin v2); None: a fixed base. With a torso, targets are in the world frame.
        level: ``"gravity"`` (default) or ``"torso"``: what "no side tilt" levels against on a
            moving base (a controller made here).
        compensate: the controller gets the measured base pose (True) or ignores the base motion.
        base_dynamics: the law's M, b include the measured base motion (True) or are the
            fixed-base terms.
    """

    duration: float
    rate: float = 1000.0
    substeps: int = 2
    integrator: str = "auto"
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
            for f in ("duration", "rate", "substeps", "integrator", "q0", "qd0", "gravity", "torque_limits")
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

    def initial(self, n: int) -> "tuple[np.ndarray, np.ndarray]":
        """q0, qd0 as (n,) arrays (zeros(5) stands for zeros(n))."""
        out = []
        for name in ("q0", "qd0"):
            x = getattr(self, name)
            try:
                a = np.asarray(x, dtype=np.float64)
            except (TypeError, ValueError):
                raise TypeError(f"{name} must be {n} numbers, got {type(x).__name__}") from None
            if a.shape == (5,) and n != 5 and not np.any(a):
                a = np.zeros(n)
            if a.shape != (n,):
                raise ValueError(f"{name} must have shape ({n},), got shape {a.shape}")
            out.append(np.ascontiguousarray(a))
        return out[0], out[1]

    def validate(self, model: Union[HeadModel, StereoHead, PanTiltHead, None] = None) -> None:
        """Raises TypeError / ValueError naming the field, the value and what is allowed. With a
        model, also checks q0 against its limits."""
        _finite_positive("duration", self.duration, "[s]")
        _finite_positive("rate", self.rate, "[Hz]")
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, (int, np.integer)):
            raise TypeError(f"substeps must be an integer >= 1, got {type(self.substeps).__name__}")
        if self.substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {_fmt(self.substeps)}")
        if not isinstance(self.integrator, str):
            raise TypeError(f"integrator must be a str, got {type(self.integrator).__name__}")
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {', '.join(repr(k) for k in INTEGRATORS)}, got {self.integrator!r}")
        if self.integrator == "auto" and self.substeps % 2:
            raise ValueError(f"integrator 'auto' needs an even number of substeps (two RK4 substeps per 5th-order "
                             f"step), got substeps={_fmt(self.substeps)}")
        n = self.n_ticks
        if n > MAX_TICKS:
            raise ValueError(f"duration * rate gives {n} ticks, more than MAX_TICKS = {MAX_TICKS}; "
                             f"shorten the run or lower the rate")
        if n < 2:
            raise ValueError(f"duration * rate must give at least one control period, got duration={self.duration!r} s")
        nj = 5 if model is None else len(model.shape.joints)
        q0, qd0 = self.initial(nj)
        if model is not None:
            names = model.joint_names
        else:
            names = tuple(f"joint {i}" for i in range(nj))
        for i, name in enumerate(names):
            if not math.isfinite(q0[i]):
                raise ValueError(f"q0[{i}] ({name}) must be finite [rad], got {_fmt(q0[i])}")
            if not math.isfinite(qd0[i]):
                raise ValueError(f"qd0[{i}] ({name}) must be finite [rad/s], got {_fmt(qd0[i])}")
            if model is not None and not (model.lower[i] <= q0[i] <= model.upper[i]):
                raise ValueError(f"q0[{i}] ({name}) = {_fmt(q0[i])} rad lies outside the joint limits "
                                 f"[{model.lower[i]:.6g}, {model.upper[i]:.6g}] rad")
        _bool("gravity", self.gravity)
        _bool("torque_limits", self.torque_limits)
        if self.torso is not None:
            if not isinstance(self.torso, TorsoMotion):
                raise TypeError(f"torso must be a gazectl.heads.torso.TorsoMotion or None, got {type(self.torso).__name__}")
            self.torso.validate()
        if not isinstance(self.level, str):
            raise TypeError(f"level must be a str, got {type(self.level).__name__}")
        if self.level not in LEVELS:
            raise ValueError(f"level must be one of {', '.join(repr(k) for k in LEVELS)}, got {self.level!r}")
        _bool("compensate", self.compensate)
        _bool("base_dynamics", self.base_dynamics)

    def torso_times(self) -> np.ndarray:
        """The times the plant needs the torso at: every half RK4 substep (every quarter of an rk5
        step), j / (m rate), m = 2 substeps (4 substeps), j = 0 .. m (N - 1) [s]."""
        m = INTEGRATORS[self.integrator] * int(self.substeps)
        return np.arange(m * (self.n_ticks - 1) + 1, dtype=np.float64) / (m * float(self.rate))

    def to_dict(self, torso: Any = None) -> dict:
        return {
            "duration": float(self.duration), "rate": float(self.rate), "substeps": int(self.substeps),
            "integrator": self.integrator,
            "q0": [float(x) for x in np.asarray(self.q0, dtype=float)],
            "qd0": [float(x) for x in np.asarray(self.qd0, dtype=float)],
            "gravity": bool(self.gravity), "torque_limits": bool(self.torque_limits),
            "torso": None if self.torso is None else self.torso.to_dict(), "level": self.level,
            "compensate": bool(self.compensate), "base_dynamics": bool(self.base_dynamics),
        }
