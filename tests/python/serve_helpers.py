"""Shared pieces of the ``gazectl.serve`` tests: a simple robot (a first-order position servo in a
thread, stamped with the wall clock), polling, and the ground-truth gaze error by the head's FK."""

from __future__ import annotations

import math
import threading
import time
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np


def wait_for(pred: Callable[[], bool], timeout: float = 1.0, step: float = 0.002) -> bool:
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        if pred():
            return True
        time.sleep(step)
    return bool(pred())


def wait_ticks(srv, n: int = 3, timeout: float = 1.0, refresh: Optional[Callable[[], None]] = None) -> None:
    """Until the tick thread has run ``n`` more ticks. The loop ticks only while its newest joint
    state is younger than its stale_after (~10 ms for the iCub head; tick_loop.hpp): a test that
    reported one posture, rather than running a robot, passes ``refresh`` (report it again), which
    is called every 1 ms while waiting."""
    t0 = srv.ticks

    def ticked() -> bool:
        if refresh is not None:
            refresh()
        return srv.ticks >= t0 + n
    assert wait_for(ticked, timeout, 0.001 if refresh is not None else 0.002), "the tick thread does not run"


def ray_angle(o: np.ndarray, d: np.ndarray, p: np.ndarray) -> float:
    """The angle [rad] between the ray (o, d) and the direction from o to p."""
    v = np.asarray(p, dtype=np.float64) - o
    return float(math.atan2(np.linalg.norm(np.cross(d, v)), float(np.dot(d, v))))


def gaze_error(head, q_control: np.ndarray, p: np.ndarray) -> float:
    """Ground truth: the eye's optical axis (the head's own FK) to the target [rad]; both eyes' worst."""
    f = head.fk(q_control)
    eyes = [k for k in ("eye_right", "eye_left") if k in f] or ["eye"]
    return max(ray_angle(f[e][:3, 3], f[e][:3, 2], p) for e in eyes)


def rot(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def targets_around(head, rng: np.random.Generator, n: int, lo_deg: float, hi_deg: float,
                   r: Tuple[float, float] = (0.8, 1.6)) -> List[np.ndarray]:
    """n reachable targets, each a shift of lo..hi deg from the zero posture's gaze (random
    direction, the vertical part halved: the eyes tilt less than they pan), r [m] from the eye."""
    frames = head.fk(np.zeros(len(head.joint_names)))
    f = frames["eye"] if "eye" in frames else frames["head_center"]
    o, z, x = f[:3, 3], f[:3, 2], f[:3, 0]
    y = np.cross(z, x)
    out = []
    for _ in range(n):
        amp, ang = math.radians(rng.uniform(lo_deg, hi_deg)), rng.uniform(0, 2 * math.pi)
        e = math.cos(ang) * x + 0.5 * math.sin(ang) * y
        d = math.cos(amp) * z + math.sin(amp) * e / np.linalg.norm(e)
        out.append(o + rng.uniform(*r) * d)
    return out


def shift_target(head, q_control: np.ndarray, rng: np.random.Generator, lo_deg: float, hi_deg: float,
                 r: Tuple[float, float] = (0.8, 1.6)) -> np.ndarray:
    """A target lo..hi deg from the eye's current gaze (at q_control), r [m] from the eye, in a random
    direction (the vertical part halved), turned back toward the zero posture's gaze once the gaze is
    more than 12 deg from it (so a sequence stays reachable)."""
    f = head.fk(q_control)
    e0 = head.fk(np.zeros(len(q_control)))
    name = "eye" if "eye" in f else "eye_right"
    o, z, x = f[name][:3, 3], f[name][:3, 2], f[name][:3, 0]
    y = np.cross(z, x)
    z0 = e0[name][:3, 2]
    ang = rng.uniform(0, 2 * math.pi)
    e = math.cos(ang) * x + 0.5 * math.sin(ang) * y
    if math.acos(min(1.0, float(z @ z0))) > math.radians(12):
        back = z0 - (z0 @ z) * z
        e = back / np.linalg.norm(back) + 0.3 * e
    e = e - (e @ z) * z
    amp = math.radians(rng.uniform(lo_deg, hi_deg))
    d = math.cos(amp) * z + math.sin(amp) * e / np.linalg.norm(e)
    return o + rng.uniform(*r) * d


class ServoRobot:
    """A robot in a thread at ~1 kHz: each joint follows the last command's q_ref through a first-order
    lag ``tau`` [s] (hold commands included), publishing (names, q, qd, wall stamp) to the server.

    ``feeding`` False: silent (the plant still runs, toward the last reference obeyed; the commands
    that come meanwhile are recorded, not obeyed, as by a robot restarting). ``hook(q, qd) -> (q, qd)``: what is reported
    (a fault injected). ``gyro``: a base rate [rad/s] fed to ``srv.gyro`` each period while not None;
    ``R`` the base orientation it integrates (the truth the gaze in the world is judged by)."""

    def __init__(self, srv, q0: Sequence[float], tau: float = 0.008, names: Optional[Sequence[str]] = None,
                 period: float = 0.001) -> None:
        self.srv = srv
        self.q = np.array(q0, dtype=np.float64)
        self.ref = self.q.copy()
        self.tau = tau
        self.period = period
        self.names = list(srv.joint_names if names is None else names)
        self.lock = threading.Lock()
        self.feeding = True
        self.hook = None
        self.gyro: Optional[np.ndarray] = None
        self.R = np.eye(3)
        self.commands: List[Tuple[float, object]] = []  # (perf_counter, Command)
        self.sent: List[Tuple[float, np.ndarray]] = []  # (stamp, q) of each state published
        self.log: List[Tuple[float, np.ndarray, np.ndarray]] = []  # (perf_counter, q, R)
        self._running = False
        srv.on_command(self._command)

    def _command(self, c) -> None:
        with self.lock:
            self.commands.append((time.perf_counter(), c))
            if self.feeding:  # silent (stopped or restarting): commands are recorded, not obeyed
                self.ref = np.array(c.q_ref, dtype=np.float64)

    def set_posture(self, q: Sequence[float]) -> None:
        """Teleport (a restarted robot)."""
        with self.lock:
            self.q = np.array(q, dtype=np.float64)
            self.ref = self.q.copy()

    def start(self) -> "ServoRobot":
        self._running = True
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._running = False
        self._thread.join(2.0)

    def __enter__(self) -> "ServoRobot":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _run(self) -> None:
        last = time.perf_counter()
        while self._running:
            time.sleep(self.period)
            now = time.perf_counter()
            dt = min(now - last, 0.01)
            last = now
            with self.lock:
                a = 1.0 - math.exp(-dt / self.tau)
                qd = (self.ref - self.q) * a / dt
                self.q = self.q + (self.ref - self.q) * a
                q = self.q.copy()
                if self.gyro is not None:
                    self.R = self.R @ rot(self.gyro, float(np.linalg.norm(self.gyro)) * dt) if np.any(self.gyro) else self.R
                R = self.R.copy()
            self.log.append((now, q, R))
            if self.gyro is not None:
                self.srv.gyro(self.gyro)
            if self.feeding:
                if self.hook is not None:
                    q, qd = self.hook(q, qd)
                stamp = time.time()
                self.sent.append((stamp, np.array(q)))
                try:
                    self.srv.joint_state(self.names, q, qd, stamp)
                except ValueError:
                    pass
