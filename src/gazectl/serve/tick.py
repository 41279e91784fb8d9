"""The server's tick thread (:mod:`gazectl.serve.core` describes what a tick does).

A tick runs as soon as a new joint state has arrived (no sooner than half a period after the last
one), and at the latest one period after the last tick: the control rate is a floor, and a state
waits for the tick at most the time the tick itself takes. The controller gets the measured period.
"""

from __future__ import annotations

import math
import time
from typing import Any, Dict, Optional

import numpy as np

from ..control import GazeController
from ..heads.base import angle_between
from .types import Command, ServeState

__all__ = ["run_ticks"]

#: The frames whose poses the state carries (those the head has).
POSE_FRAMES = ("head_center", "eye", "eye_right", "eye_left", "camera")


def run_ticks(s: Any) -> None:
    period = 1.0 / s.rate
    last_tick: Optional[float] = None
    auto_inactive = False
    while s._running:
        with s._cv:
            while s._running:
                now = time.perf_counter()
                due = math.inf if last_tick is None else last_tick + period
                fresh = s._seq != s._consumed and (last_tick is None or now >= last_tick + 0.5 * period)
                if fresh or now >= due:
                    break
                s._cv.wait(min(due - now, 0.5 * period) if due < math.inf else 0.05)
        if not s._running:
            break
        now = time.perf_counter()
        if last_tick is not None and now - last_tick > 1.5 * period:
            s.overruns += 1
        dt = None if last_tick is None else now - last_tick
        last_tick = now
        auto_inactive = _tick(s, dt, now, auto_inactive)


def _tick(s: Any, dt: Optional[float], now: float, auto_inactive: bool) -> bool:
    with s._lock:
        latest, seq = s._latest, s._seq
        pending, s._pending_ctl = s._pending_ctl, None
        last_look = s._last_look
        R = s._base_R.copy() if s.options.stabilization else None
    if latest is None:
        return auto_inactive
    q, qd, stamp, arrival, _ = latest
    publish_now = False  # the state goes out at once when the robot comes back or the state changes
    fresh = seq != s._consumed
    s._consumed = seq
    if pending is not None and s._ctl.state == "fault":  # a fault is left by reset() only: the swap waits
        with s._lock:
            s._pending_ctl = s._pending_ctl or pending
    elif pending is not None:
        _swap(s, pending, q, qd, last_look)
    c = s._ctl
    # the robot's silence, and its return
    if not fresh and s._comm_ok and now - arrival > s.comm_timeout:
        s._comm_ok = False
        s._emit("comm-timeout", f"no joint state for {now - arrival:.3f} s (comm_timeout {s.comm_timeout:g} s): "
                f"the head holds where last measured", age=now - arrival)
        if c.state == "active":
            c.deactivate()
            auto_inactive = True
    elif fresh and not s._comm_ok:
        s._comm_ok = True
        publish_now = True
        s._emit("comm-restored", "joint states arrive again")
        if auto_inactive and c.state == "inactive":
            # a new controller latched at this measurement: activate() keeps the servo shaping's
            # state (its tracker would play the old posture -> this one out as a saccade: a spring back)
            prev = s._prev_state
            _swap(s, GazeController(c.head, c.config, s.rate, safety=c.safety), q, qd, last_look, restore=True)
            s._prev_state = prev
            c = s._ctl
            if last_look is not None:  # the look given again is a motion (motion-onset, wait_motion_done)
                with s._post_lock, s._lock:
                    s._looks_posted += 1
        auto_inactive = False
    T = None
    if R is not None:
        T = np.eye(4)
        T[:3, :3] = R
    with s._post_lock:
        looks = s._looks_posted
    if s._dyn is not None:
        tick = c.update_torques(q, qd, s._dyn.mass_matrix(q), s._dyn.bias(q, qd), T, dt)
    else:
        tick = c.update(q, qd, T, dt)
    s.ticks += 1
    if tick.state != s._prev_state:
        s._prev_state = tick.state
        if tick.state == "fault":
            with s._lock:  # the controller forgets its look at reset(): nothing to give again later
                s._last_look = None
            s._emit("fault", f"controller fault: {tick.reason}" + (f" on {tick.reason_motor}" if tick.reason_motor else "")
                    + "; the joints are held (reset(), then activate())", reason=tick.reason, motor=tick.reason_motor)
        else:
            s._emit(tick.state, "")
    _motion(s, c, looks)
    hold = tick.state != "active" or not s._comm_ok
    if fresh or (hold and s.hold_rate > 0 and now - s._last_hold >= 1.0 / s.hold_rate):
        if hold:
            s._last_hold = now
        values = tick.q_ref if s.actuator == "position" else (
            tick.qd_cmd if s.actuator == "velocity" else tick.tau)
        if values is None:  # a velocity servo without a qd_cmd (not a servo profile): the reference rate
            values = tick.qd_ref
        cmd = Command(stamp, s._clock(), s.actuator, s.joint_names, np.array(values), tick.q_ref, tick.qd_ref, hold)
        s._last_cmd = cmd
        _deliver(s._on_command, cmd)
        if fresh:
            s.added_latency.append(time.perf_counter() - arrival)
    if s.ticks % s.state_every == 0 or s._state is None or publish_now or tick.state != s._state.state:
        st = _state(s, c, tick, q, stamp)
        s._state = st
        _deliver(s._on_state, st)
    return auto_inactive


def _deliver(callbacks: Any, value: Any) -> None:
    """Every front's callback; a front that raises does not stop the tick (nor the other fronts)."""
    for cb in list(callbacks):
        try:
            cb(value)
        except Exception:  # noqa: BLE001
            pass


def _swap(s: Any, new: Any, q: np.ndarray, qd: np.ndarray, last_look: Any, restore: bool = False) -> None:
    old = s._ctl
    n = 2 if old.pan_tilt else 3
    with s._post_lock:
        # the commands posted to the old controller since its last tick (a block_neck right after
        # reconfigure()) are in its mailbox: one tick of it (at its own last measurement) applies them
        # before they are carried over
        old.update(old.to_motors(old.measured_q), old.to_motors(old.measured_qd))
        for j in range(n):
            lo, hi = old.neck_range(j)
            new.bind_neck(j, lo, hi)
        new.set_state(q, qd)
        # latched at this posture by one tick at rest: a new controller whose first measurement is
        # refused (a speed spike) would otherwise hold its zero posture, not where the head is
        new.update(q, np.zeros_like(qd))
        if old.state != "active" and not (restore and old.state == "inactive"):
            new.deactivate() if old.state == "inactive" else None
        elif last_look is not None:
            getattr(new, last_look[0])(*last_look[1])
        s._ctl = new
    s._prev_state = new.state


def _gaze_error(c: Any) -> float:
    e = c.gaze_errors()
    return max(e) if len(e) else math.nan


def _freeze_look(s: Any, c: Any, looks: int) -> None:
    """A look relative to the posture it was given at (a pixel, relative angles) is kept as the point
    it resolved to: given again later from another posture (after reconfigure() or comm-restored) it
    would be another target."""
    with s._lock:
        if s._last_look is None or s._looks_posted != looks or not c.has_target:
            return
        kind, args = s._last_look
        if kind == "look_at_pixel" or (kind == "look_at_angles" and args[3]):
            s._last_look = ("look_at_point", (c.target.copy(),))


def _same_motion(s: Any, c: Any) -> bool:
    """A motion still on its way and the new look's target within ``options.pursuit_angle`` of its
    target, seen from the gaze origin (a target streamed at a camera's rate): the same motion, no new
    motion-onset. After motion-done every look is a new motion."""
    m = s._motion
    if m is None or m["done"] or m.get("target") is None or not c.has_target or s.options.pursuit_angle <= 0:
        return False
    a, b = m["target"] - c.gaze_origin, c.target - c.gaze_origin
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if not (na > 0 and nb > 0 and np.all(np.isfinite(b))):
        return False
    ang = angle_between(a, b)
    if ang > s.options.pursuit_angle:
        return False
    m["target"] = c.target.copy()
    return True


def _motion(s: Any, c: Any, looks: int) -> None:
    o = s.options
    t = s._clock()
    changed = False
    if looks > s._looks_applied and _same_motion(s, c):
        with s._lock:
            s._looks_applied = looks  # a streamed target's small step: the motion (pursuit) goes on
        _freeze_look(s, c, looks)
    if looks > s._looks_applied:
        _freeze_look(s, c, looks)
        e0 = _gaze_error(c)
        m: Dict[str, Any] = {"onset": t, "e0": e0, "done": False, "saccade_done": True, "next": 0, "since": None,
                             "target": c.target.copy() if c.has_target else None}
        saccade = o.saccades and e0 > o.saccade_activation and t - s._last_saccade >= o.saccade_inhibition
        if saccade:
            m["saccade_done"] = False
            s._last_saccade = t
        with s._lock:  # the motion and its count together: a waiter never sees the count with the old motion
            s._motion = m
            s._looks_applied = looks
        s._emit("motion-onset", f"a motion starts, gaze error {math.degrees(e0):.3g} deg", error=e0)
        if saccade:
            s._emit("saccade-onset", "", error=e0)
        changed = True
    m = s._motion
    if m is not None and not m["done"] and c.state == "active" and c.has_target:
        err = _gaze_error(c)
        if m["e0"] > 0 and math.isfinite(err):
            progress = 1.0 - err / m["e0"]
            while m["next"] < len(s._checkpoints) and progress >= s._checkpoints[m["next"]]:
                s._emit("motion-ongoing", "", checkpoint=s._checkpoints[m["next"]])
                m["next"] += 1
        if not m["saccade_done"] and err <= o.saccade_done_tolerance:
            m["saccade_done"] = True
            s._emit("saccade-done", "", error=err)
            changed = True
        on = err <= o.gaze_tolerance or c.motion_settled()
        if on:
            m["since"] = t if m["since"] is None else m["since"]
            if t - m["since"] >= o.settle_time:
                m["done"] = m["saccade_done"] = True
                s._emit("motion-done", f"gaze error {math.degrees(err):.3g} deg after {t - m['onset']:.3f} s",
                        error=err, duration=t - m["onset"])
                changed = True
                if not o.tracking:
                    c.stop()
        else:
            m["since"] = None
    elif m is not None and not m["done"] and (c.state != "active" or not c.has_target):
        m["done"] = m["saccade_done"] = True  # stopped, deactivated or faulted: nothing to wait for
        changed = True
    if changed:
        with s._motion_cv:
            s._motion_cv.notify_all()


def _state(s: Any, c: Any, tick: Any, q: np.ndarray, stamp: float) -> ServeState:
    qc = c.to_control(q)
    frames = s.head.fk(qc)
    poses = {k: frames[k] for k in POSE_FRAMES if k in frames}
    fix = c.fixation_point()
    m = s._motion
    return ServeState(stamp=stamp, time=s._clock(), state=tick.state, reason=tick.reason, status=tick.status.label,
                      comm_ok=s._comm_ok, has_target=bool(c.has_target), target=c.target if c.has_target else None,
                      gaze_errors=tuple(c.gaze_errors()) if c.has_target else (), fixation_point=fix,
                      angles=tuple(c.angles()), q=q.copy(), q_ref=tick.q_ref, qd_ref=tick.qd_ref,
                      motion_done=m is None or bool(m["done"]), poses=poses, names=s.joint_names)
