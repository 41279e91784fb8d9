"""A simulated robot for ``gazectl serve`` to talk to: ``gazectl sim-robot``, the MuJoCo plant
(position, velocity or torque motors, with a real head's flaws: the robustness report's
``realistic`` preset by default) stepped in real time in its own process, publishing its measured
joint states and taking commands over the same transport a real robot would use.

Every ``1 / rate`` seconds of wall time it writes the newest command to the plant, advances the
plant by the measured wall period (MuJoCo's own steps inside; the plant's firmware servo loop at its
``servo_rate``, on the board's own clock), reads its encoders and publishes the joint state (stamped with the wall time). It
also publishes the ground truth (the true joint angles, not quantised, delayed nor noisy) under a
separate name, for tests and benchmarks to judge the gaze by, and records each command's latency:
the time from the state a command was computed from (its ``stamp``) to the command's arrival.

A command names the joints (Zenoh) or comes in the robot's joint order (ROS 2's forward command
controller); a command whose names or length do not match is dropped and counted.

The plant is :func:`gazectl.sim.mujoco_cpp.make_mujoco_plant`'s (``engine="auto"``): the C++ plant
where it is built and MuJoCo's library matches (the same trajectories as the Python plant, draw for
draw, at a fraction of the CPU a real-time 1 kHz robot costs), else the Python plant.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from ..sim.imperfections import Imperfections
from ..sim.mujoco_cpp import make_mujoco_plant

__all__ = ["SimRobot"]


def _realistic() -> str:
    from ..experiments.robustness import REALISTIC  # the report owns the preset's definition

    return REALISTIC


class SimRobot:
    """The MuJoCo plant as a robot (module docstring).

    Args:
        head: the head (one eye or stereo).
        actuator: ``"position"``, ``"velocity"`` or ``"torque"``.
        flaws: ``"realistic"``, ``"ideal"`` or an imperfection text (``"delay=5ms,encoder=4096"``).
        rate: the joint-state rate [Hz].
        seed: the plant's noise seed.
        q0: the initial posture (default zero).
        joint_names: the names it publishes (default the head's motor names).
    """

    def __init__(self, head: Any, actuator: str = "position", flaws: str = "realistic", rate: float = 250.0,
                 seed: int = 0, q0: Optional[Sequence[float]] = None, joint_names: Optional[Sequence[str]] = None) -> None:
        text = _realistic() if flaws == "realistic" else ("" if flaws == "ideal" else flaws)
        self.flaws = text
        self.plant = make_mujoco_plant(head, actuator, Imperfections.parse(text) if text else None, seed=seed)
        n = self.plant.n_joints
        motors = head.motor_names if head.shape.name == "stereo" else head.joint_names
        self.joint_names = tuple(motors if joint_names is None else joint_names)
        if len(self.joint_names) != n:
            raise ValueError(f"joint_names must be {n} names, got {list(self.joint_names)}")
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"rate must be a positive number [Hz], got {rate!r}")
        self.rate = float(rate)
        self.actuator = actuator
        self.plant.reset(np.zeros(n) if q0 is None else np.asarray(q0, dtype=np.float64))
        self._cmd: Optional[np.ndarray] = None
        self._qd_ref: Optional[np.ndarray] = None
        self._lock = threading.Lock()
        self.latencies: List[float] = []
        self.commands = 0
        self.dropped = 0
        self.steps = 0
        self.late = 0
        self._running = False
        self._thread: Optional[threading.Thread] = None
        self.publish_state = lambda names, q, qd, stamp: None
        self.publish_truth = lambda names, q, stamp: None

    def command(self, values: Sequence[float], names: Optional[Sequence[str]] = None, stamp: Optional[float] = None,
                qd_ref: Optional[Sequence[float]] = None) -> bool:
        """A command from the controller (any thread); False (and counted) if it does not fit."""
        now = time.time()
        try:
            v = np.asarray(values, dtype=np.float64).ravel()
            if names is not None and list(names) != list(self.joint_names):
                index = {n: i for i, n in enumerate(names)}
                v = v[[index[n] for n in self.joint_names]]
            if v.shape != (len(self.joint_names),) or not np.all(np.isfinite(v)):
                raise ValueError
            qr = None if qd_ref is None else np.asarray(qd_ref, dtype=np.float64).ravel()
            if qr is not None and (qr.shape != v.shape or not np.all(np.isfinite(qr))):
                qr = None
        except (KeyError, ValueError, TypeError, IndexError):
            self.dropped += 1
            return False
        with self._lock:
            self._cmd, self._qd_ref = v, qr
            self.commands += 1
            if stamp is not None and math.isfinite(stamp) and stamp > 0:
                self.latencies.append(now - float(stamp))
        return True

    def start(self) -> "SimRobot":
        self._running = True
        self._thread = threading.Thread(target=self._run, name="sim-robot", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._running = False
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    def _run(self) -> None:
        period = 1.0 / self.rate
        last = time.perf_counter()
        nxt = last
        while self._running:
            nxt += period
            wait = nxt - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
            elif wait < -5 * period:
                nxt = time.perf_counter()  # far behind (a stalled machine): no burst to catch up
                self.late += 1
            now = time.perf_counter()
            dt = min(max(now - last, 0.2 * period), 5 * period)
            last = now
            self.step(dt)

    def step(self, dt: float) -> None:
        """One period: the newest command written, the plant advanced by dt [s], the state published."""
        with self._lock:
            cmd, qd_ref = self._cmd, self._qd_ref
        p = self.plant
        if cmd is not None:
            if self.actuator == "position":
                p.write(cmd, qd_ref)
            else:
                p.write(cmd)
        p.advance(float(dt))
        self.steps += 1
        stamp = time.time()
        q, qd = p.read()
        self.publish_state(self.joint_names, q, qd, stamp)
        self.publish_truth(self.joint_names, p.truth()[0], stamp)

    def latency_stats(self) -> Dict[str, Any]:
        with self._lock:
            x = np.asarray(self.latencies)
        if len(x) == 0:
            return {"n": 0}
        return {"n": int(len(x)), "p50_ms": float(np.percentile(x, 50) * 1e3), "p99_ms": float(np.percentile(x, 99) * 1e3),
                "max_ms": float(x.max() * 1e3)}
