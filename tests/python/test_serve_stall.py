"""gazectl serve's tick is a C++ thread (issue 23): the Python side stalled, the control rate and
the fail-safe go on.

* The GIL held for 0.6 s by one C call (``usleep`` through ``ctypes.PyDLL``, which keeps the GIL):
  no Python thread runs, the robot's (Python) feeder included, so the robot falls silent at the
  stall's start. The C++ tick goes on at the rate meanwhile and sees the silence within
  comm_timeout of the last joint state, inside the stall (deactivating the controller there: the
  comm-timeout's tick time, by the loop's own steady clock).
* A front's callback that blocks the output thread for 0.5 s (a slow publisher): the ticks go on
  with the robot's states meanwhile, no output lost, the commands resume after.
* A joint state 25 ms late while the eye pans at 6 rad/s (a robot, or this process's thread that
  delivers its states, stalled in a saccade): no fault. The last state ticked again at the rate
  would have been the head's posture at each tick for the controller, the late one then a 0.15 rad
  jump after one period (the check allows 10.5 rad/s x 1 ms + 0.1 rad), rejected until hold_time:
  a fault. The loop waits for it once the last state is stale (jump_margin / the fastest motor's
  velocity limit, 9.5 ms on iCub) and ticks it with the measured period.
"""

from __future__ import annotations

import ctypes
import threading
import time

import numpy as np

import gazectl
from gazectl.serve import GazeServer

from serve_helpers import wait_for, wait_ticks


class _Feeder:
    """Joint states at ~1 kHz from a Python thread; ``times`` the loop clock's time of each."""

    def __init__(self, srv: GazeServer) -> None:
        self.srv, self.on, self.done, self.times = srv, True, False, []
        self.th = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        q = np.zeros(len(self.srv.joint_names))
        while not self.done:
            if self.on:
                self.srv.joint_state(self.srv.joint_names, q, q, time.time())
                self.times.append(self.srv._loop.now())
            time.sleep(0.001)

    def __enter__(self) -> "_Feeder":
        self.th.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.done = True
        self.th.join()


def test_gil_held_the_tick_goes_on_and_deactivates_on_silence():
    comm_timeout, stall = 0.1, 0.6
    srv = GazeServer(gazectl.icub(), rate=1000.0, comm_timeout=comm_timeout)
    libc = ctypes.PyDLL(None)  # its calls keep the GIL
    with srv, _Feeder(srv) as feeder:
        assert wait_for(lambda: srv.ticks > 200 and srv.state is not None, 2.0)
        assert srv.controller.state == "active"
        n_ev = len(srv.events)
        n0, t0 = srv._loop.ticks, srv._loop.now()
        libc.usleep(int(stall * 1e6))  # every Python thread waits, the feeder too: the robot is silent
        n1, t1 = srv._loop.ticks, srv._loop.now()
        # the feeder's last state before the stall (none during it; it may have resumed by now)
        last = max(t for t in feeder.times if t < t0 + 0.5 * stall)
        assert last < t0 + 0.005 and not any(t0 + 0.005 < t < t1 - 0.005 for t in feeder.times)
        assert wait_for(lambda: any(e.kind == "comm-timeout" for e in srv.events[n_ev:]), 1.0)
        ev = next(e for e in srv.events[n_ev:] if e.kind == "comm-timeout")
        # the C++ tick ticked at the rate while the GIL was held (a Python tick: no tick at all), but
        # for the wait between the last state's going stale and the silence (test_a_late_state...) ...
        assert n1 - n0 >= 0.8 * (t1 - t0 - comm_timeout) * srv.rate, (n1 - n0, t1 - t0)
        # ... and saw the silence within comm_timeout (+ a loaded machine's scheduling) of the last
        # state, during the stall: the controller deactivated there, not when Python came back
        assert comm_timeout <= ev.data["age"] <= comm_timeout + 0.02, ev.data
        assert t0 < ev.data["tick_time"] < t1, (t0, ev.data["tick_time"], t1)
        assert comm_timeout - 0.005 <= ev.data["tick_time"] - last <= comm_timeout + 0.02, ev.data["tick_time"] - last
        # (the feeder back, the controller is latched anew at comm-restored: active again by now)
        kinds = [e.kind for e in srv.events[n_ev:]]
        assert kinds.index("comm-timeout") < kinds.index("inactive"), kinds


def test_a_blocking_front_callback_does_not_stop_the_ticks():
    srv = GazeServer(gazectl.icub(), rate=1000.0, comm_timeout=0.1)
    cmds = []
    block = threading.Event()

    def front(c):
        cmds.append(time.perf_counter())
        if block.is_set():
            block.clear()
            time.sleep(0.5)  # a publisher that hangs (the GIL released)

    srv.on_command(front)
    with srv, _Feeder(srv):
        assert wait_for(lambda: len(cmds) > 100, 2.0)
        n0, t0 = srv._loop.ticks, srv._loop.now()
        block.set()
        assert wait_for(lambda: not block.is_set(), 1.0)
        time.sleep(0.45)  # inside the callback's 0.5 s
        n1, t1 = srv._loop.ticks, srv._loop.now()
        assert n1 - n0 >= 0.8 * (t1 - t0) * srv.rate, (n1 - n0, t1 - t0)
        n = len(cmds)
        assert wait_for(lambda: len(cmds) > n + 50, 2.0)  # the commands resume
        assert srv.controller.state == "active" and srv._comm_ok
        assert srv.stats()["outputs_dropped"] == 0
        # the outputs of the stall came in one batch: only the newest tick's command was sent
        assert srv.stats()["commands_skipped"] > 0.5 * 0.45 * srv.rate


def test_a_late_state_in_a_fast_motion_is_no_jump():
    srv = GazeServer(gazectl.icub(), rate=1000.0, comm_timeout=0.5)  # (a comm-timeout is not what this tests: a stalled test thread must not make one)
    pan, v, gap = srv.joint_names.index("eye_pan"), 6.0, 0.025  # rad/s (the limit 10.5), s
    n = len(srv.joint_names)

    def state(x: float, xd: float) -> None:
        q, qd = np.zeros(n), np.zeros(n)
        q[pan], qd[pan] = x, xd
        srv.joint_state(srv.joint_names, q, qd, time.time())

    def ramp(t0: float, x0: float, until: float) -> None:  # the eye at v, its angle by the clock
        while time.perf_counter() < until:
            state(x0 + v * (time.perf_counter() - t0), v)
            time.sleep(0.001)

    with srv:
        end = time.perf_counter() + 0.3
        while time.perf_counter() < end:  # at rest first: the controller active, holding
            state(-0.8, 0.0)
            time.sleep(0.001)
        assert srv.controller.state == "active" and srv._comm_ok
        t0 = time.perf_counter()
        ramp(t0, -0.8, t0 + 0.04)
        g0 = time.perf_counter()
        time.sleep(gap)  # no state: the eye moves on
        late = time.perf_counter() - g0
        ramp(t0, -0.8, time.perf_counter() + 0.04)
        x = -0.8 + v * (time.perf_counter() - t0)
        end = time.perf_counter() + 0.05
        while time.perf_counter() < end:
            state(x, 0.0)
            time.sleep(0.001)
        wait_ticks(srv, 5, refresh=lambda: state(x, 0.0))  # (the robot at rest: its state goes on)
        kinds = [e.kind for e in srv.events]
        # (a gap beyond 34 ms, the loaded machine's, would be a jump by the margin too)
        assert "fault" not in kinds and srv.controller.state == "active", (kinds, late, srv.events[-3:])
        assert "comm-timeout" not in kinds, kinds
