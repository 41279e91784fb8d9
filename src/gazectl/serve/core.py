"""The transport-independent core of ``gazectl serve``: one controller, its tick on its own C++
thread at the control rate (:mod:`gazectl.serve.loop`: the GIL released, so a stalled Python
thread stalls neither the rate nor the fail-safe below), the robot's joint states in, references (or torques) out, the state and the
events published, every command checked on the caller's thread before it reaches the tick.

The fronts (ROS 2, Zenoh, in-process) are thin: they turn messages into calls of
:class:`GazeServer` and its outputs (``on_command``, ``on_state``, ``on_event`` callbacks) into
messages.

The tick (one C++ thread, ``rate`` Hz, the measured period passed to the controller each tick;
steps 4 and 5 on a Python thread from the tick's outputs, :mod:`gazectl.serve.tick`):

1. takes the newest joint state (``joint_state``: names mapped to the head's motors, checked: a
   malformed one is refused with a reason and never reaches the tick);
2. applies the commands posted since the last tick (the controller's real-time-safe mailbox);
3. calls the C++ controller (``update`` for position / velocity servos, ``update_torques`` with the
   head's motor dynamics for torque motors);
4. publishes a command when the tick consumed a new joint state (or, while the robot is silent,
   with ``hold_rate`` the hold at that rate), and the state every ``state_every`` ticks;
5. turns what changed into events (below).

Faults on the network: no joint state for ``comm_timeout`` seconds is ``comm-timeout``: the
controller is deactivated (by the C++ tick itself) (its outputs hold where last measured: q_ref that angle, qd_ref 0, torques
the gravity's) and the hold is published. A fresh state afterwards is ``comm-restored``: the
controller is activated at that measurement (no stale posture) and the last look command, if any,
is given again. A joint state older than the last one (a restarted robot's clock) is taken as new.

Events (IGazeControl's names; each an :class:`Event` with the wall time): ``motion-onset`` (the tick
took a look command; a look within ``pursuit_angle`` of a motion still on its way continues it:
a streamed target is one motion, not one per message), ``motion-ongoing`` (the motion's progress, 1 - error / initial error, crossed
a registered checkpoint), ``motion-done`` (the gaze within ``gaze_tolerance`` of the target and the
head settled, for ``settle_time``), ``saccade-onset`` / ``saccade-done`` (saccade mode on, a look
whose initial gaze error exceeds ``saccade_activation`` and not within ``saccade_inhibition`` of the
last saccade; done when the gaze error first falls below ``saccade_done_tolerance``: the eyes are on
the target, the neck may still turn), ``stabilization-on`` / ``-off``, ``comm-timeout``,
``comm-restored``, ``fault`` / ``active`` / ``inactive`` (the controller's state), ``rejected`` (an
input refused, with the reason), ``closing``.

Units: metres, radians, seconds; times are wall-clock seconds (``time.time()``, the clock ROS
stamps use); periods come from a monotonic clock.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from collections import deque
from dataclasses import dataclass
from typing import Any, Callable, Deque, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..control import ControllerConfig, GazeController, SafetyConfig
from ..control.config import _finite_positive, _number
from .frames import FrameError, HeadFrames
from .loop import exclusive, tick_loop
from .stereo_servo import StereoPixelServo
from .tick import run_ticks
from .types import Command, Event, InputRejected, ServeError, ServeState

__all__ = ["ServeError", "InputRejected", "Event", "Command", "ServeState", "GazeServer", "ACTUATORS", "EVENTS"]

ACTUATORS = ("position", "velocity", "torque")
#: Every event kind the server emits (module docstring).
EVENTS = ("motion-onset", "motion-ongoing", "motion-done", "saccade-onset", "saccade-done", "stabilization-on",
          "stabilization-off", "comm-timeout", "comm-restored", "fault", "active", "inactive", "rejected", "closing")


@dataclass
class _Options:
    """The server-side modes (IGazeControl's), stored with a context."""

    tracking: bool = True
    stabilization: bool = False
    vor_gain: float = 1.0
    saccades: bool = True
    saccade_activation: float = math.radians(10.0)
    saccade_inhibition: float = 0.3
    saccade_done_tolerance: float = math.radians(1.0)
    gaze_tolerance: float = math.radians(0.1)
    settle_time: float = 0.05
    neck_tolerance: float = 0.0
    pursuit_angle: float = math.radians(1.0)


def _flag(name: str, v: Any) -> bool:
    if not isinstance(v, (bool, np.bool_)):
        raise TypeError(f"{name} must be a bool, got {type(v).__name__}")
    return bool(v)


class GazeServer:
    """One head's controller served to a robot (module docstring).

    Args:
        head: the head (a HeadModel, StereoHead or PanTiltHead).
        config: the controller's profile (default :meth:`ControllerConfig.servo` for servos,
            ``tuned`` for torque motors).
        actuator: ``"position"``, ``"velocity"`` or ``"torque"``.
        rate: the control rate [Hz] (the C++ tick thread's).
        joint_names: the robot's name of each motor, in the head's motor order (default the head's
            names).
        comm_timeout: no joint state for this long is ``comm-timeout`` [s].
        hold_rate: how often the hold is published while the robot is silent [Hz]; 0 (the default):
            never. A robot restarted elsewhere would take a hold of its old posture as its first
            command, before its first joint state reached the server (measured in the restart drill:
            it drove back toward the old posture); silent, the robot's driver holds its last command.
        state_every: publish the state every this many ticks.
        safety: the controller's :class:`SafetyConfig`.
        frames: how targets in other frames are resolved (default the head's own frames).
        clock: the wall clock (``time.time``).
    """

    def __init__(self, head: Any, config: Optional[ControllerConfig] = None, *, actuator: str = "position",
                 rate: float = 1000.0, joint_names: Optional[Sequence[str]] = None, comm_timeout: float = 0.1,
                 hold_rate: float = 0.0, state_every: int = 20, safety: Optional[SafetyConfig] = None,
                 frames: Optional[HeadFrames] = None, clock: Callable[[], float] = time.time) -> None:
        if actuator not in ACTUATORS:
            raise ValueError(f"actuator must be one of {', '.join(ACTUATORS)}, got {actuator!r}")
        self.actuator = actuator
        self.rate = _finite_positive("rate", rate, "[Hz]")
        self.comm_timeout = _finite_positive("comm_timeout", comm_timeout, "[s]")
        self.hold_rate = _number("hold_rate", hold_rate, "[Hz]")
        if not (math.isfinite(self.hold_rate) and self.hold_rate >= 0):
            raise ValueError(f"hold_rate must be a finite number >= 0 [Hz] (0: no hold while the robot is silent), "
                             f"got {hold_rate!r}")
        if isinstance(state_every, bool) or not isinstance(state_every, int) or state_every < 1:
            raise ValueError(f"state_every must be an integer >= 1, got {state_every!r}")
        self.state_every = state_every
        if config is None:
            config = ControllerConfig.tuned() if actuator == "torque" else ControllerConfig.servo()
        self._safety = safety
        self._clock = clock
        self.head = head
        self._ctl = GazeController(head, config, rate, safety=safety)
        self.config = config
        motors = self._ctl.motor_names
        names = tuple(motors if joint_names is None else joint_names)
        if len(names) != len(motors) or not all(isinstance(n, str) and n for n in names) or len(set(names)) != len(names):
            raise ValueError(f"joint_names must be {len(motors)} distinct non-empty names (one per motor: "
                             f"{', '.join(motors)}), got {list(names)!r}")
        self.joint_names = names
        self.motor_names = motors
        self.frames = frames if frames is not None else HeadFrames(head)
        # the C++ tick (torque mode: M and the bias from the head's motor dynamics, computed there)
        self._loop = tick_loop(self._ctl, rate, self.comm_timeout, actuator == "torque")
        self._generation = 0  # the loop's controller's (set_controller counts)
        self.options = _Options()
        self._checkpoints: List[float] = []
        # guarded by _lock: the newest joint state, the pending controller swap, the look to repeat
        self._lock = threading.Lock()
        self._post_lock = threading.Lock()
        self._latest: Optional[Tuple[np.ndarray, Optional[np.ndarray], float, float, Dict[str, float]]] = None
        self._pending_ctl: Optional[GazeController] = None
        self._last_look: Optional[Tuple[str, tuple]] = None
        self._looks_posted = 0
        # guarded by _post_lock: the commands posted to the controller's mailbox, and for each look
        # (its post's number, the looks posted then): an output shows the looks its tick applied
        self._posts = 0
        self._look_posts: Deque[Tuple[int, int]] = deque()
        self._looks_seen = 0
        self._base_R = np.eye(3)
        self._blocked_vergence: Optional[float] = None
        self._stereo_servo = StereoPixelServo()  # look_at_stereo_pixels' PID between the calls of a stream
        #: (stamp, measured motor angles) of the last joint states, for the poses at a past time
        self._history: Deque[Tuple[float, np.ndarray]] = deque(maxlen=4096)
        self._neck_held = False
        self._gyro: Optional[Tuple[np.ndarray, float]] = None
        # the tick thread's own (run_ticks: the C++ tick's outputs)
        self._comm_ok = True
        self._last_hold = -math.inf
        self._tick_count = 0
        self._prev_state = "active"
        self._motion: Optional[Dict[str, Any]] = None
        self._last_saccade = -math.inf
        self._looks_applied = 0
        self._state: Optional[ServeState] = None
        self._last_cmd: Optional[Command] = None
        self._contexts: Dict[int, Tuple[ControllerConfig, _Options, Dict[int, Tuple[float, float]]]] = {}
        self._next_context = 0
        self.rejected = 0
        #: per command from a fresh joint state: its arrival to the command's publication [s] (the last 100,000)
        self.added_latency: Deque[float] = deque(maxlen=100_000)
        self.ticks = 0
        #: C++ ticks later than 1.5 periods; outputs lost by the full ring (this side stalled 1 s);
        #: commands not sent because a newer tick's came with them (this side behind the tick)
        self.overruns = 0
        self.outputs_dropped = 0
        self.commands_skipped = 0
        self._on_command: List[Callable[[Command], None]] = []
        self._on_state: List[Callable[[ServeState], None]] = []
        self._on_event: List[Callable[[Event], None]] = []
        self._events: Deque[Event] = deque(maxlen=1000)
        self._thread: Optional[threading.Thread] = None
        self._running = False
        self._motion_cv = threading.Condition()

    # ---- callbacks, lifecycle -------------------------------------------------------------------

    def on_command(self, cb: Callable[[Command], None]) -> None:
        self._on_command.append(cb)

    def on_state(self, cb: Callable[[ServeState], None]) -> None:
        self._on_state.append(cb)

    def on_event(self, cb: Callable[[Event], None]) -> None:
        self._on_event.append(cb)

    def start(self) -> "GazeServer":
        if self._thread is not None:
            raise ServeError("the server is already started")
        self._running = True
        self._loop.start()
        self._thread = threading.Thread(target=self._run, name="gazectl-tick-out", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop the tick threads (after they published ``closing``)."""
        if self._thread is None:
            return
        self._emit("closing", "the server is closing")
        self._loop.stop()
        self._running = False
        self._thread.join(timeout=2.0)
        self._thread = None

    def __enter__(self) -> "GazeServer":
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @property
    def events(self) -> Tuple[Event, ...]:
        """The last 1,000 events."""
        return tuple(self._events)

    # ---- inputs -----------------------------------------------------------------------------------

    def _reject(self, reason: str, message: str) -> InputRejected:
        self.rejected += 1
        self._emit("rejected", message, reason=reason)
        return InputRejected(reason, message)

    def joint_state(self, names: Sequence[str], position: Sequence[float], velocity: Optional[Sequence[float]] = None,
                    stamp: Optional[float] = None) -> None:
        """The robot's joint state (any thread): ``names`` must contain every motor's name
        (``joint_names``; more joints are kept for the frames), ``position`` [rad] finite, ``velocity``
        [rad/s] (empty or None: differenced from the positions by the stamps). Raises
        :class:`InputRejected` with the reason; the tick never sees a refused state."""
        names = list(names)
        pos = np.asarray(position, dtype=np.float64).ravel()
        if len(pos) != len(names):
            raise self._reject("shape", f"joint state: {len(names)} names but {len(pos)} positions")
        vel = None if velocity is None or len(velocity) == 0 else np.asarray(velocity, dtype=np.float64).ravel()
        if vel is not None and len(vel) != len(names):
            raise self._reject("shape", f"joint state: {len(names)} names but {len(vel)} velocities")
        index = {n: i for i, n in enumerate(names)}
        missing = [n for n in self.joint_names if n not in index]
        if missing:
            raise self._reject("joint_names", f"joint state lacks the head's joints {missing}; it has {names}; the "
                               f"server expects {list(self.joint_names)} (set joint_names to the robot's names)")
        sel = [index[n] for n in self.joint_names]
        q = pos[sel]
        qd = None if vel is None else vel[sel]
        if not np.all(np.isfinite(q)) or (qd is not None and not np.all(np.isfinite(qd))):
            bad = [self.joint_names[i] for i in range(len(q)) if not math.isfinite(q[i]) or (qd is not None and not math.isfinite(qd[i]))]
            raise self._reject("non_finite", f"joint state: non-finite position or velocity of {bad}")
        now = self._clock()
        t = now if stamp is None else float(stamp)
        if not math.isfinite(t):
            raise self._reject("non_finite", f"joint state: non-finite stamp {stamp!r}")
        everything = {n: float(pos[i]) for i, n in enumerate(names) if math.isfinite(pos[i])}
        with self._lock:
            if qd is None:
                prev = self._latest
                dt = t - prev[2] if prev is not None else 0.0
                qd = (q - prev[0]) / dt if prev is not None and 0.0 < dt < self.comm_timeout else np.zeros_like(q)
            self._latest = (q, qd, t, time.perf_counter(), everything)
            self._history.append((t, q))
            self._loop.push_state(q, qd, t)  # (one writer at a time: under the lock)

    def gyro(self, omega: Sequence[float]) -> None:
        """The head base's angular rate [rad/s] in the base frame (an IMU's gyro), integrated into the
        base's orientation the controller stabilizes against while stabilization is on (VOR/OCR gain
        ``options.vor_gain``)."""
        w = np.asarray(omega, dtype=np.float64).ravel()
        if w.shape != (3,) or not np.all(np.isfinite(w)):
            raise self._reject("non_finite" if w.shape == (3,) else "shape", f"gyro must be 3 finite numbers [rad/s], got {omega!r}")
        now = time.perf_counter()
        with self._lock:
            if self._gyro is not None:
                dt = min(now - self._gyro[1], self.comm_timeout)
                th = self.options.vor_gain * dt * self._gyro[0]
                a = float(np.linalg.norm(th))
                if a > 0.0:
                    k = th / a
                    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
                    self._base_R = self._base_R @ (np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * K @ K)
            self._gyro = (w, now)
            if self.options.stabilization:
                self._loop.set_base(self._base_T())

    # ---- commands (any thread) -----------------------------------------------------------------

    def _measured(self) -> Tuple[np.ndarray, Dict[str, float]]:
        with self._lock:
            latest = self._latest
        if latest is None:
            raise self._reject("no_state", "no joint state has arrived yet: a target in a moving frame needs the robot's posture")
        return self._ctl.to_control(latest[0]), latest[4]

    def resolve(self, point: Sequence[float], frame: str = "") -> np.ndarray:
        """A point [m] given in ``frame`` (empty: the base) in the base frame, at the measured posture."""
        p = np.asarray(point, dtype=np.float64).ravel()
        if p.shape != (3,):
            raise self._reject("shape", f"a point must be 3 numbers [m], got {point!r}")
        if not np.all(np.isfinite(p)):
            raise self._reject("non_finite", f"the target {p.tolist()} is not finite")
        if frame in ("", "base", self.frames.base_frame):
            return p
        q, joints = self._measured()
        try:
            T = self.frames.pose(frame, q, joints)
        except FrameError as e:
            raise self._reject("unknown_frame", str(e)) from None
        return T[:3, :3] @ p + T[:3, 3]

    def _post(self, kind: str, args: tuple, look: bool) -> None:
        if self._closed():
            raise ServeError("the server is closed")
        with self._post_lock:
            state = self._loop.state  # the controller's after the last tick
            if look and state != "active":
                raise self._reject("inactive", f"a look command while the controller is {state}; "
                                   + ("reset(), then activate()" if state == "fault" else "activate() first"))
            try:
                getattr(self._ctl.post, kind)(*args)
            except (TypeError, ValueError) as e:
                raise self._reject("value", f"{kind}: {e}") from None
            except BufferError as e:  # 64 commands wait for a tick that has not come (a stalled machine)
                raise self._reject("busy", f"{kind}: {e}") from None
            self._posts += 1
            if look:
                with self._lock:
                    self._last_look = (kind, args)
                    self._looks_posted += 1
                self._look_posts.append((self._posts, self._looks_posted))

    def _closed(self) -> bool:
        return self._thread is None and not self._running and self.ticks > 0

    def look_at_point(self, point: Sequence[float], frame: str = "") -> np.ndarray:
        """Look at a point [m] in ``frame`` (iCub: lookAtFixationPoint); returns it in the base frame."""
        p = self.resolve(point, frame)
        self._post("look_at_point", (p,), True)
        return p

    def look_at_direction(self, direction: Sequence[float]) -> None:
        self._post("look_at_direction", (direction,), True)

    def look_at_angles(self, azimuth: float, elevation: float, vergence: float, relative: bool = False) -> None:
        self._post("look_at_angles", (azimuth, elevation, vergence, relative), True)

    def look_at_pixel(self, eye: str, u: float, v: float, depth: float) -> None:
        self._post("look_at_pixel", (eye, u, v, depth), True)

    def stop(self) -> None:
        with self._lock:
            self._last_look = None
        self._post("stop", (), False)

    def block_neck(self, joint: Any, value: float) -> None:
        self._post("block_neck", (joint, value), False)

    def bind_neck(self, joint: Any, lower: float, upper: float) -> None:
        self._post("bind_neck", (joint, lower, upper), False)

    def clear_neck(self, joint: Any) -> None:
        self._post("clear_neck", (joint,), False)

    def activate(self) -> None:
        self._post("activate", (), False)

    def deactivate(self) -> None:
        with self._lock:
            self._last_look = None
        self._post("deactivate", (), False)

    def reset(self) -> None:
        self._post("reset", (), False)

    # ---- modes, settings, contexts ---------------------------------------------------------------

    def set_options(self, **changes: Any) -> None:
        """Change the server's modes: ``tracking``, ``stabilization``, ``vor_gain``, ``saccades``,
        ``saccade_activation`` [rad], ``saccade_inhibition`` [s], ``saccade_done_tolerance`` [rad],
        ``gaze_tolerance`` [rad], ``settle_time`` [s], ``neck_tolerance`` [rad], ``pursuit_angle`` [rad]."""
        known = {f.name for f in dataclasses.fields(_Options)}
        new = dataclasses.replace(self.options)
        for k, v in changes.items():
            if k not in known:
                raise ValueError(f"unknown option {k!r}; options: {', '.join(sorted(known))}")
            if k in ("tracking", "stabilization", "saccades"):
                setattr(new, k, _flag(k, v))
            else:
                x = _number(k, v)
                if x < 0 or (k == "vor_gain" and x > 2):
                    raise ValueError(f"{k} must be >= 0{' and <= 2' if k == 'vor_gain' else ''}, got {x}")
                setattr(new, k, x)
        was = self.options.stabilization
        with self._lock:
            if new.stabilization and not was:
                self._base_R, self._gyro = np.eye(3), None
            self.options = new
            if new.stabilization != was:
                self._loop.set_base(self._base_T() if new.stabilization else None)
        if new.stabilization != was:
            self._emit("stabilization-on" if new.stabilization else "stabilization-off", "")

    def register_checkpoint(self, fraction: float) -> None:
        """A ``motion-ongoing`` event when a motion's progress crosses ``fraction`` in (0, 1)."""
        f = _number("fraction", fraction)
        if not 0.0 < f < 1.0:
            raise ValueError(f"a checkpoint must lie within (0, 1), got {f}")
        self._checkpoints = sorted(set(self._checkpoints) | {f})

    def reconfigure(self, **changes: Any) -> None:
        """New controller settings (the fields of :class:`ControllerConfig`: gains, ``neck_time`` /
        ``eye_time``, ``reference``, ...) at run time. Checked here (ValueError / TypeError naming the
        field); the tick swaps controllers at its next measurement (the new one latched there, the
        neck bindings and the current look carried over)."""
        try:
            config = dataclasses.replace(self.config, **changes)
        except TypeError as e:
            raise ValueError(f"reconfigure: {e}; fields: {', '.join(f.name for f in dataclasses.fields(ControllerConfig))}") from None
        new = GazeController(self.head, config, self.rate, safety=self._safety)
        with self._lock:
            self._pending_ctl = new
            self.config = config

    def store_context(self) -> int:
        """Save the settings, the modes and the neck ranges; returns the context's id."""
        n = 3 if not self._ctl.pan_tilt else 2
        with exclusive(self._loop):
            ranges = {j: self._ctl.neck_range(j) for j in range(n)}
        with self._lock:
            cid = self._next_context
            self._next_context += 1
            self._contexts[cid] = (self.config, dataclasses.replace(self.options), ranges)
        return cid

    def restore_context(self, cid: int) -> None:
        with self._lock:
            ctx = self._contexts.get(cid)
        if ctx is None:
            raise KeyError(f"no context {cid!r}; stored: {sorted(self._contexts)}")
        config, options, ranges = ctx
        if config != self.config:
            self.reconfigure(**{f.name: getattr(config, f.name) for f in dataclasses.fields(ControllerConfig)})
        self.set_options(**dataclasses.asdict(options))
        for j, (lo, hi) in ranges.items():
            self.bind_neck(j, lo, hi)

    def delete_context(self, cid: int) -> None:
        with self._lock:
            if self._contexts.pop(cid, None) is None:
                raise KeyError(f"no context {cid!r}; stored: {sorted(self._contexts)}")

    # ---- outputs ----------------------------------------------------------------------------------

    def posture_at(self, t: float) -> Tuple[float, np.ndarray]:
        """The measured motor angles at time ``t`` [s, the joint states' clock] (a camera's capture
        time): linear between the two joint states around it; the oldest / newest kept one outside
        them. Returns (the stamp used, q). InputRejected before any joint state."""
        t = _number("time", t, "[s]")
        with self._lock:
            h = list(self._history)
        if not h:
            raise InputRejected("no_state", "no joint state has arrived yet")
        if t <= h[0][0]:
            return h[0]
        if t >= h[-1][0]:
            return h[-1]
        lo, hi = 0, len(h) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if h[mid][0] <= t:
                lo = mid
            else:
                hi = mid
        (t0, q0), (t1, q1) = h[lo], h[hi]
        w = (t - t0) / (t1 - t0) if t1 > t0 else 0.0
        return t, q0 + w * (q1 - q0)

    def stats(self) -> Dict[str, Any]:
        """Ticks, overruns, rejected inputs, commands dropped by the controller, and the added latency
        (a joint state's arrival to its command's publication) p50 / p99 / max [ms]."""
        x = np.asarray(self.added_latency) * 1e3
        lat = {} if len(x) == 0 else {"n": int(len(x)), "p50_ms": float(np.percentile(x, 50)),
                                      "p99_ms": float(np.percentile(x, 99)), "max_ms": float(x.max())}
        kinds: Dict[str, int] = {}
        for e in list(self._events):
            kinds[e.kind] = kinds.get(e.kind, 0) + 1
        with exclusive(self._loop):
            dropped = self._ctl.commands_dropped
        return {"ticks": self.ticks, "overruns": self.overruns, "rejected": self.rejected, "events": kinds,
                "commands_dropped": dropped, "outputs_dropped": self.outputs_dropped,
                "commands_skipped": self.commands_skipped, "added_latency": lat}

    def _base_T(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self._base_R
        return T

    @property
    def controller(self) -> GazeController:
        """The controller (read its state; command it through the server). The C++ tick thread
        updates it meanwhile: a read of several values is not one tick's (``state`` is)."""
        return self._ctl

    @property
    def state(self) -> Optional[ServeState]:
        return self._state

    @property
    def last_command(self) -> Optional[Command]:
        return self._last_cmd

    def wait_motion_done(self, timeout: float = 10.0) -> bool:
        """Block until the motion is done (``motion-done``) or ``timeout`` [s]; True if done."""
        return self._wait("done", timeout)

    def wait_saccade_done(self, timeout: float = 10.0) -> bool:
        return self._wait("saccade_done", timeout)

    def _wait(self, key: str, timeout: float) -> bool:
        end = time.perf_counter() + _number("timeout", timeout)
        with self._motion_cv:
            while True:
                with self._lock:  # the tick sets the motion and its count under this lock
                    pending = self._looks_posted > self._looks_applied
                    m = self._motion
                if not pending and (m is None or m.get(key, True)):
                    return True
                left = end - time.perf_counter()
                if left <= 0:
                    return False
                self._motion_cv.wait(min(left, 0.05))

    def _emit(self, kind: str, message: str, **data: Any) -> None:
        e = Event(kind, self._clock(), message, data)
        self._events.append(e)
        for cb in list(self._on_event):
            try:
                cb(e)
            except Exception:  # noqa: BLE001 (a front's failure must not stop the tick)
                pass

    # ---- the tick ----------------------------------------------------------------------------------

    def _run(self) -> None:
        run_ticks(self)
