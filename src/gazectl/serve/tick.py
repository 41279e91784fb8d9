"""The server's tick: the C++ tick loop's outputs turned into events, commands and the state
(:mod:`gazectl.serve.core` describes what a tick does).

The controller ticks in C++ on its own thread (:mod:`gazectl.serve.loop`: at the control rate,
the GIL released; as soon as a new joint state has arrived, no sooner than half a period after the
last tick, and at the latest one period after it while the newest state is not stale: a late one
is waited for, not ticked again; the measured period passed to the controller; the robot's silence
detected and the controller deactivated there). This thread (``run_ticks``) takes
each tick's output from the loop's ring, in order: the events (comm-timeout / -restored, the
controller's state, the motions), the command of the newest tick that took a fresh joint state (the
older ones of a batch are stale by then: counted in ``commands_skipped``), the state. Controller
swaps (reconfigure(), the re-latch at comm-restored) are done here between two C++ ticks.
"""

from __future__ import annotations

import math
import time
from typing import Any, Dict, Optional

import numpy as np

from ..control import GazeController
from ..heads.base import Status, angle_between
from .loop import exclusive
from .types import Command, ServeState

__all__ = ["run_ticks"]

#: The frames whose poses the state carries (those the head has).
POSE_FRAMES = ("head_center", "eye", "eye_right", "eye_left", "camera")


def run_ticks(s: Any) -> None:
    loop = s._loop
    while s._running:
        outs = loop.take(256, 0.05)  # the GIL released while it waits
        if not outs:
            continue
        s.overruns, s.outputs_dropped = int(loop.overruns), int(loop.dropped)
        newest = max((i for i, o in enumerate(outs) if o.fresh and o.generation == s._generation), default=-1)
        relatch = False
        for i, o in enumerate(outs):
            relatch = _tick(s, o, i == newest) or relatch
            if o.fresh and o.generation == s._generation and i != newest:
                s.commands_skipped += 1
        _swaps(s, relatch)


def _tick(s: Any, o: Any, send: bool) -> bool:
    """One C++ tick's output; True when the controller is to be latched anew (comm-restored)."""
    relatch = False
    publish_now = False  # the state goes out at once when the robot comes back or the state changes
    s.ticks = int(o.tick)
    if o.comm_timeout and s._comm_ok:
        s._comm_ok = False
        s._emit("comm-timeout", f"no joint state for {o.age:.3f} s (comm_timeout {s.comm_timeout:g} s): "
                f"the head holds where last measured", age=o.age, tick_time=o.time)
    elif o.comm_restored and not s._comm_ok:
        s._comm_ok = True
        publish_now = True
        s._emit("comm-restored", "joint states arrive again")
        relatch = bool(o.relatch)
    if o.generation != s._generation:  # a tick of the controller before a swap
        return relatch
    c = s._ctl
    with s._post_lock:  # the looks this tick applied
        while s._look_posts and s._look_posts[0][0] <= o.commands_applied:
            s._looks_seen = s._look_posts.popleft()[1]
        looks = s._looks_seen
    if o.state != s._prev_state:
        s._prev_state = o.state
        if o.state == "fault":
            motor = c.motor_names[o.reason_motor] if o.reason_motor >= 0 else None
            with s._lock:  # the controller forgets its look at reset(): nothing to give again later
                s._last_look = None
            s._emit("fault", f"controller fault: {o.reason}" + (f" on {motor}" if motor else "")
                    + "; the joints are held (reset(), then activate())", reason=o.reason, motor=motor)
        else:
            s._emit(o.state, "")
    _motion(s, o, looks)
    hold = o.state != "active" or not o.comm_ok
    now = time.perf_counter()
    if (o.fresh and send) or (hold and s.hold_rate > 0 and now - s._last_hold >= 1.0 / s.hold_rate):
        if hold:
            s._last_hold = now
        values = o.q_ref if s.actuator == "position" else (o.qd_cmd if s.actuator == "velocity" else o.tau)
        q_ref = o.q_ref
        cmd = Command(o.stamp, s._clock(), s.actuator, s.joint_names, values, q_ref, o.qd_ref, hold)
        s._last_cmd = cmd
        _deliver(s._on_command, cmd)
        if o.fresh:
            s.added_latency.append(s._loop.now() - o.arrival)
    if s.ticks % s.state_every == 0 or s._state is None or publish_now or o.state != s._state.state:
        st = _state(s, c, o)
        s._state = st
        _deliver(s._on_state, st)
    return relatch


def _swaps(s: Any, relatch: bool) -> None:
    """A pending reconfigure() (not while in fault: left by reset() only, the swap waits), and the
    re-latch after comm-restored: a new controller latched at the new measurement (activate() would
    keep the servo shaping's state: its tracker would play the old posture -> this one out as a
    saccade, a spring back), the last look given again."""
    with s._lock:
        pending, latest, last_look = s._pending_ctl, s._latest, s._last_look
        if pending is not None and s._prev_state != "fault":
            s._pending_ctl = None
        else:
            pending = None
    if latest is None:
        return
    q, qd = latest[0], latest[1]
    if pending is not None:
        _swap(s, pending, q, qd, last_look)
    if relatch:
        c = s._ctl
        prev = s._prev_state
        if _swap(s, GazeController(c.head, c.config, s.rate, safety=c.safety), q, qd, last_look, restore=True):
            s._prev_state = prev
            if last_look is not None:  # the look given again is a motion (motion-onset, wait_motion_done)
                with s._post_lock, s._lock:
                    s._looks_posted += 1
                    s._looks_seen = s._looks_posted


def _deliver(callbacks: Any, value: Any) -> None:
    """Every front's callback; a front that raises does not stop the tick (nor the other fronts)."""
    for cb in list(callbacks):
        try:
            cb(value)
        except Exception:  # noqa: BLE001
            pass


def _swap(s: Any, new: Any, q: np.ndarray, qd: np.ndarray, last_look: Any, restore: bool = False) -> bool:
    """The loop handed ``new`` between two C++ ticks; False when a re-latch (``restore``) finds the
    controller no longer inactive (activated meanwhile): nothing swapped."""
    with exclusive(s._loop), s._post_lock:
        old = s._ctl
        if restore and old.state != "inactive":
            return False
        n = 2 if old.pan_tilt else 3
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
        s._generation = int(s._loop.set_controller(new._c))
        # the old mailbox applied above, the look given directly: every look posted so far is in
        s._posts, s._looks_seen = 0, s._looks_posted
        s._look_posts.clear()
        s._prev_state = new.state
    return True


def _gaze_error(o: Any) -> float:
    e = o.gaze_errors
    return max(e) if len(e) else math.nan


def _freeze_look(s: Any, o: Any, looks: int) -> None:
    """A look relative to the posture it was given at (a pixel, relative angles) is kept as the point
    it resolved to: given again later from another posture (after reconfigure() or comm-restored) it
    would be another target."""
    with s._lock:
        if s._last_look is None or s._looks_posted != looks or not o.has_target:
            return
        kind, args = s._last_look
        if kind == "look_at_pixel" or (kind == "look_at_angles" and args[3]):
            s._last_look = ("look_at_point", (o.target,))


def _same_motion(s: Any, c: Any, o: Any) -> bool:
    """A motion still on its way and the new look's target within ``options.pursuit_angle`` of its
    target, seen from the gaze origin (a target streamed at a camera's rate): the same motion, no new
    motion-onset. After motion-done every look is a new motion."""
    m = s._motion
    if m is None or m["done"] or m.get("target") is None or not o.has_target or s.options.pursuit_angle <= 0:
        return False
    target = o.target
    a, b = m["target"] - c.gaze_origin, target - c.gaze_origin
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if not (na > 0 and nb > 0 and np.all(np.isfinite(b))):
        return False
    ang = angle_between(a, b)
    if ang > s.options.pursuit_angle:
        return False
    m["target"] = target
    return True


def _motion(s: Any, o: Any, looks: int) -> None:
    """The motion events from one tick's output ``o`` (the controller's state after it)."""
    opt = s.options
    c = s._ctl
    t = s._clock()
    changed = False
    if looks > s._looks_applied and _same_motion(s, c, o):
        with s._lock:
            s._looks_applied = looks  # a streamed target's small step: the motion (pursuit) goes on
        _freeze_look(s, o, looks)
    if looks > s._looks_applied:
        _freeze_look(s, o, looks)
        e0 = _gaze_error(o)
        m: Dict[str, Any] = {"onset": t, "e0": e0, "done": False, "saccade_done": True, "next": 0, "since": None,
                             "target": o.target if o.has_target else None}
        saccade = opt.saccades and e0 > opt.saccade_activation and t - s._last_saccade >= opt.saccade_inhibition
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
    if m is not None and not m["done"] and o.state == "active" and o.has_target:
        err = _gaze_error(o)
        if m["e0"] > 0 and math.isfinite(err):
            progress = 1.0 - err / m["e0"]
            while m["next"] < len(s._checkpoints) and progress >= s._checkpoints[m["next"]]:
                s._emit("motion-ongoing", "", checkpoint=s._checkpoints[m["next"]])
                m["next"] += 1
        if not m["saccade_done"] and err <= opt.saccade_done_tolerance:
            m["saccade_done"] = True
            s._emit("saccade-done", "", error=err)
            changed = True
        on = err <= opt.gaze_tolerance or o.settled
        if on:
            m["since"] = t if m["since"] is None else m["since"]
            if t - m["since"] >= opt.settle_time:
                m["done"] = m["saccade_done"] = True
                s._emit("motion-done", f"gaze error {math.degrees(err):.3g} deg after {t - m['onset']:.3f} s",
                        error=err, duration=t - m["onset"])
                changed = True
                if not opt.tracking:
                    with exclusive(s._loop):
                        s._ctl.stop()
        else:
            m["since"] = None
    elif m is not None and not m["done"] and (o.state != "active" or not o.has_target):
        m["done"] = m["saccade_done"] = True  # stopped, deactivated or faulted: nothing to wait for
        changed = True
    if changed:
        with s._motion_cv:
            s._motion_cv.notify_all()


def _state(s: Any, c: Any, o: Any) -> ServeState:
    q = o.q
    frames = s.head.fk(c.to_control(q))
    poses = {k: frames[k] for k in POSE_FRAMES if k in frames}
    m = s._motion
    return ServeState(stamp=o.stamp, time=s._clock(), state=o.state, reason=o.reason, status=Status(o.status).label,
                      comm_ok=o.comm_ok, has_target=bool(o.has_target), target=o.target if o.has_target else None,
                      gaze_errors=tuple(o.gaze_errors) if o.has_target else (),
                      fixation_point=o.fixation if o.fixation_valid else None, angles=tuple(o.angles), q=q,
                      q_ref=o.q_ref, qd_ref=o.qd_ref, motion_done=m is None or bool(m["done"]), poses=poses,
                      names=s.joint_names)
