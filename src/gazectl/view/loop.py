"""The live loop behind ``gazectl view``: the one loop (:func:`gazectl.sim.simulate`) run in short
chunks, paced to the wall clock, with a target and a profile that may change between chunks.

Each chunk is one call ``simulate(controller, target, config=SimConfig(duration=chunk, q0=q,
qd0=qd), plant=plant)`` with the same :class:`gazectl.GazeController` (``simulate`` leaves it in
its end state, so its state carries on) and the previous chunk's last TRUE state as ``q0`` /
``qd0``. The loop records the true state at the chunk's last tick without advancing the plant
past it, so consecutive chunks join exactly: chunk k + 1 starts where chunk k ends. The
controller is updated twice at that shared instant (the first of the two commands is never
applied): with the paper profile the chunked run equals one long run bit for bit; the tuned
profile's feedforward differences see the repeated tick, which moves the posture by up to
~1.5e-5 rad mid-motion with 20 ms chunks (tests/python/test_view.py). No integrator or loop of
its own.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np

from ..control import ControllerConfig, GazeController
from ..heads.model import HeadModel
from ..heads.pan_tilt import PanTiltHead
from ..heads.stereo import StereoHead

Head = Union[HeadModel, StereoHead, PanTiltHead]

#: The controller profiles the viewer switches between (its plants take torques: "servo" is that
#: profile's shaped references driven by the tuned law, "observed" the same on an observer's state).
PROFILES = ("paper", "tuned", "servo", "observed")
#: What the page's "mode" and "reference" choose (:class:`gazectl.ControllerConfig` ``law`` and
#: ``reference``), and the gains it edits ([1/s] for the lambdas, [rad/s^2] for the k's).
LAWS = ("smc", "ctpd")
REFERENCES = ("direct", "closed_loop", "minjerk")
GAINS = ("neck_lambda", "neck_k", "eye_lambda", "eye_k")
#: Plants the viewer can run: Pinocchio's rigid-body plant or MuJoCo.
PLANTS = ("pinocchio", "mujoco")


def profile_config(name: str) -> ControllerConfig:
    """The :class:`ControllerConfig` of a profile name (:data:`PROFILES`)."""
    if not isinstance(name, str):
        raise TypeError(f"profile must be a str, got {type(name).__name__}")
    if name == "paper":
        return ControllerConfig.paper()
    if name == "tuned":
        return ControllerConfig.tuned()
    if name == "servo":
        return ControllerConfig.servo()
    if name == "observed":
        return ControllerConfig.observed()
    raise ValueError(f"profile must be one of {', '.join(map(repr, PROFILES))}, got {name!r}")


def point3(value: Any, what: str = "target") -> np.ndarray:
    """A finite point (3,) [m]; TypeError for non-numbers, ValueError for a wrong shape or NaN/inf."""
    try:
        p = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must be three numbers x, y, z [m], got {value!r}") from None
    if p.shape != (3,):
        raise ValueError(f"{what} must be three numbers x, y, z [m], got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{what} must be finite [m], got {p.tolist()}")
    return p


def face(head: Head, q: Optional[np.ndarray] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The face at joint angles ``q`` (default 0) [m, base frame]: (its point, the unit forward
    direction, the unit up direction). A head with a neck: the ``head_center`` frame (z forward,
    y down); a pan-tilt head: the camera and its optical axis, up the head's vertical."""
    q = np.zeros(len(head.shape.joints)) if q is None else np.asarray(q, dtype=np.float64)
    frames = head.fk(q)
    if isinstance(head, PanTiltHead):
        T = frames["camera"]
        fwd = T[:3, :3] @ np.asarray(head.optical_axis, dtype=np.float64)
        up = np.asarray(head.up, dtype=np.float64)
        up = up - float(up @ fwd) * fwd
        if np.linalg.norm(up) < 1e-9:
            up = T[:3, 1]
        return T[:3, 3].copy(), fwd / np.linalg.norm(fwd), up / np.linalg.norm(up)
    T = frames["head_center"]
    return T[:3, 3].copy(), T[:3, 2].copy(), -T[:3, 1]


def default_target(head: Head, distance: float = 1.0) -> np.ndarray:
    """A point ``distance`` [m] straight ahead of the face at the zero posture [m, base frame]."""
    o, fwd, _ = face(head)
    return o + distance * fwd


def controller_config(profile: str, overrides: Optional[Dict[str, Any]] = None) -> ControllerConfig:
    """A profile's :class:`ControllerConfig` with the page's changes (``law``, ``reference`` and
    the :data:`GAINS`); ValueError naming a bad one (the config's own check)."""
    cfg = profile_config(profile)
    if overrides:
        unknown = sorted(set(overrides) - set(GAINS) - {"law", "reference"})
        if unknown:
            raise ValueError(f"unknown controller settings {unknown}; the viewer changes law, reference and {list(GAINS)}")
        cfg = dataclasses.replace(cfg, **overrides)
        if cfg.law not in LAWS or cfg.reference not in REFERENCES:
            raise ValueError(f"law must be one of {LAWS} and reference one of {REFERENCES}, got {cfg.law!r}, {cfg.reference!r}")
        cfg.validate()
    return cfg


def make_plant(head: Head, kind: str) -> Any:
    """The plant for ``kind``: None (simulate's default Pinocchio plant) or a torque-driven
    :class:`gazectl.sim.mujoco_plant.MujocoPlant`."""
    if kind == "pinocchio":
        return None
    if kind == "mujoco":
        if isinstance(head, PanTiltHead):
            from ..sim.mujoco_pan_tilt import PanTiltMujocoPlant

            return PanTiltMujocoPlant(head, actuator="torque")
        from ..sim.mujoco_plant import MujocoPlant

        return MujocoPlant(head, actuator="torque")
    raise ValueError(f"plant must be one of {', '.join(map(repr, PLANTS))}, got {kind!r}")


@dataclass
class LiveState:
    """The loop after a chunk.

    Attributes:
        t: simulated time [s].
        q, qd: the true joint angles [rad] and speeds [rad/s] in the controller's coordinates.
        target: the commanded target [m, base frame].
        gaze_errors: each eye's gaze error [rad] at ``t`` (NaN before a command).
        fixation: both eyes: the fixation point [m] (NaN with parallel axes); one eye: None.
        profile: the controller's profile name.
        chunks: chunks run so far.
        compute_rtf: simulated seconds per second of computing, over the last chunk.
        lag: how far the simulation is behind the wall clock [s] (0 when it keeps up).
        error_history: (t [s], worst eye's gaze error [rad]) over the recent chunks.
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    target: np.ndarray
    gaze_errors: np.ndarray
    fixation: Optional[np.ndarray]
    profile: str
    chunks: int = 0
    compute_rtf: float = math.nan
    lag: float = 0.0
    error_history: List[np.ndarray] = field(default_factory=list)


class LiveLoop:
    """The controller against the plant in real time, chunk by chunk.

    Args:
        head: the head (one eye or both).
        profile: ``"paper"`` or ``"tuned"``.
        plant: ``"pinocchio"`` or ``"mujoco"``, or a plant object as :func:`gazectl.sim.simulate` takes.
        rate: control rate [Hz].
        chunk: simulated time per ``simulate`` call [s] (default 40 ms).
        target: the first target [m, base frame]; default 1 m ahead of the face.
        history: seconds of gaze error kept for the plot [s].
        on_chunk: called from the loop's thread after every chunk with the :class:`LiveState` and
            the chunk's :class:`gazectl.sim.SimResult`.
    """

    def __init__(self, head: Head, profile: str = "tuned", plant: Any = "pinocchio", *, rate: float = 1000.0,
                 chunk: float = 0.04, target: Any = None, history: float = 10.0,
                 on_chunk: Optional[Callable[[LiveState, Any], None]] = None) -> None:
        if not isinstance(head, (HeadModel, StereoHead, PanTiltHead)):
            raise TypeError(f"head must be a gazectl.HeadModel, StereoHead or PanTiltHead, got {type(head).__name__}")
        if not (isinstance(chunk, (int, float)) and math.isfinite(chunk) and 0 < chunk <= 1.0):
            raise ValueError(f"chunk must be a duration in (0, 1] s, got {chunk!r}")
        if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
            raise ValueError(f"rate must be a positive number [Hz], got {rate!r}")
        if round(chunk * rate) < 1:
            raise ValueError(f"chunk ({chunk} s) must hold at least one control period (1 / rate = {1 / rate} s)")
        self.head = head
        self.rate = float(rate)
        self.chunk = float(chunk)
        self.plant = make_plant(head, plant) if isinstance(plant, str) else plant
        self.plant_kind = plant if isinstance(plant, str) else type(plant).__name__
        self.on_chunk = on_chunk
        self.history = float(history)
        n = len(head.shape.joints)
        self._lock = threading.Lock()
        self._target = default_target(head) if target is None else point3(target)
        self._profile = profile
        self._overrides: Dict[str, Any] = {}
        self.controller = GazeController(head, profile_config(profile), self.rate)
        self._pending: Optional[Tuple[str, Dict[str, Any]]] = None
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.error: Optional[BaseException] = None
        self.max_lag = 0.25
        self.dropped = 0.0
        self._hist_t: List[float] = []
        self._hist_e: List[float] = []
        self._state = LiveState(t=0.0, q=np.zeros(n), qd=np.zeros(n), target=self._target.copy(),
                                gaze_errors=np.full(len(self.controller.eyes), np.nan), fixation=None,
                                profile=profile)

    # ---- inputs (any thread) ------------------------------------------------------------------

    def set_target(self, point: Any) -> None:
        """The new target [m, base frame], taken at the next chunk."""
        p = point3(point)
        with self._lock:
            self._target = p

    @property
    def target(self) -> np.ndarray:
        with self._lock:
            return self._target.copy()

    def set_profile(self, name: str) -> None:
        """Switch the controller's profile at the next chunk (a new controller from the current
        state; the page's law, reference and gain changes are dropped)."""
        self.set_controller(name)

    def set_controller(self, profile: Optional[str] = None, **overrides: Any) -> None:
        """A new controller at the next chunk, from the current state: ``profile`` (default: the
        current one) with ``overrides`` (``law``, ``reference``, the :data:`GAINS`). Raises
        ValueError (naming it) for a setting the controller refuses, before anything changes."""
        with self._lock:
            name = self._profile if profile is None else profile
            controller_config(name, overrides)  # validates
            self._pending = (name, dict(overrides))

    @property
    def config(self) -> ControllerConfig:
        """The controller's configuration now."""
        return self.controller.config

    @property
    def state(self) -> LiveState:
        with self._lock:
            return self._state

    # ---- the loop (one thread) -----------------------------------------------------------------

    def step(self) -> LiveState:
        """Runs one chunk of the one loop and returns the new state."""
        from ..sim import SimConfig, simulate

        with self._lock:
            target = self._target.copy()
            pending, self._pending = self._pending, None
            s = self._state
        if pending is not None and pending != (self._profile, self._overrides):
            self.controller = GazeController(self.head, controller_config(*pending), self.rate)
            self._profile, self._overrides = pending
        lo, hi = np.asarray(self.controller.lower), np.asarray(self.controller.upper)
        q0 = np.clip(s.q, lo, hi)  # a soft-contact plant (MuJoCo) may sit a hair past a stop
        t0 = time.perf_counter()
        res = simulate(self.controller, target, config=SimConfig(duration=self.chunk, rate=self.rate, q0=q0, qd0=s.qd),
                       plant=self.plant)
        dt_wall = time.perf_counter() - t0
        if not (np.all(np.isfinite(res.q[-1])) and np.all(np.isfinite(res.qd[-1]))):
            raise RuntimeError(f"the plant diverged at t = {s.t + self.chunk:.3f} s: events {res.events[-3:]}")
        worst = np.nanmax(res.gaze_errors, axis=1) if np.any(np.isfinite(res.gaze_errors)) else res.gaze_errors[:, 0]
        t_new = s.t + float(res.t[-1])
        self._hist_t.extend((s.t + res.t[::10]).tolist())
        self._hist_e.extend(worst[::10].tolist())
        keep = next((i for i, t in enumerate(self._hist_t) if t >= t_new - self.history), 0)
        del self._hist_t[:keep], self._hist_e[:keep]
        new = LiveState(t=t_new, q=res.q[-1].copy(), qd=res.qd[-1].copy(), target=target,
                        gaze_errors=res.gaze_errors[-1].copy(),
                        fixation=None if res.fixation is None else res.fixation[-1].copy(), profile=self._profile,
                        chunks=s.chunks + 1, compute_rtf=self.chunk / dt_wall if dt_wall > 0 else math.inf,
                        lag=s.lag, error_history=[np.array(self._hist_t), np.array(self._hist_e)])
        with self._lock:
            self._state = new
        if self.on_chunk is not None:
            self.on_chunk(new, res)
        return new

    def run(self, duration: Optional[float] = None, paced: bool = True) -> None:
        """Runs chunks until :meth:`stop` (or ``duration`` simulated seconds), each chunk started
        when the wall clock reaches its simulated start time (``paced``), else back to back. If the
        computer cannot keep up, the loop runs late rather than skipping ticks (``state.lag``), by
        ``max_lag`` [s] at most: a longer stall moves the schedule on (``dropped`` [s] in total),
        so the head does not race through a backlog afterwards."""
        start = time.perf_counter()
        t_start = self.state.t
        try:
            while not self._stop.is_set():
                s = self.step()
                if duration is not None and s.t - t_start >= duration - 1e-9:
                    break
                if paced:
                    ahead = (s.t - t_start) - (time.perf_counter() - start)
                    with self._lock:
                        self._state.lag = max(0.0, -ahead)
                    if ahead > 0:
                        self._stop.wait(ahead)
                    elif -ahead > self.max_lag:  # a stall: drop the backlog rather than race to catch up
                        start -= self.max_lag + ahead
                        self.dropped += -ahead - self.max_lag
        except BaseException as e:  # noqa: BLE001 - kept for the caller (the thread cannot raise to it)
            self.error = e
            raise

    def start(self, duration: Optional[float] = None, paced: bool = True) -> None:
        """:meth:`run` in a background (daemon) thread."""
        if self._thread is not None and self._thread.is_alive():
            raise RuntimeError("the live loop is already running")
        self._stop.clear()
        self._thread = threading.Thread(target=self.run, args=(duration, paced), name="gazectl-view-loop", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        """Stops the background thread (after its current chunk)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()
