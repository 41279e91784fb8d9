"""gazectl.serve's core in-process (no middleware): the joint-state checks, commands in frames, the
closed loop with a robot (MuJoCo in real time, or a first-order servo thread), its events, the
comm-timeout and recovery, a fault and its reset, reconfigure and contexts, and the gyro's
stabilization. Seeded random cases; the gaze judged by the head's own FK (ground truth)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import gazectl
from gazectl.control import ControllerConfig, SafetyConfig
from gazectl.serve import GazeServer, InputRejected

from conftest import scaled
from serve_helpers import ServoRobot, gaze_error, ray_angle, shift_target, targets_around, wait_for, wait_ticks

TELEPORT = SafetyConfig(jump_margin=math.inf)  # tests that jump between random postures


def _random_q(head, rng, frac=0.5):
    lo, hi = np.asarray(head.lower), np.asarray(head.upper)
    mid = 0.5 * (lo + hi)
    return mid + frac * rng.uniform(-0.5, 0.5, len(lo)) * (hi - lo)


def _kinds(srv, since=0):
    return [e.kind for e in srv.events[since:]]


# ---- 1. joint-state input checks --------------------------------------------------------------

def _idle_ticks(srv, quiet: float = 0.03, timeout: float = 2.0) -> int:
    """The C++ loop's own tick count (not the consumer's copy, which may lag) once the tick thread
    has stopped ticking (its one joint state older than the loop's stale_after: it waits for the
    next one, tick_loop.hpp): unchanged over ``quiet`` s."""
    end = time.perf_counter() + timeout
    n = srv._loop.ticks
    while time.perf_counter() < end:
        time.sleep(quiet)
        if srv._loop.ticks == n:
            return n
        n = srv._loop.ticks
    raise AssertionError(f"the tick thread still ticks {timeout} s after the last joint state")


def test_joint_state_rejections_never_reach_the_tick(cases_scale):
    """Refused joint states (missing joints, wrong shapes, NaN / inf positions, velocities, stamps)
    raise InputRejected with their reason and never reach the controller. They are sent while the
    tick thread waits for a fresh state (the good one is stale by then: tick_loop.hpp), so one that
    got through would wake it: a tick, and the controller's measured posture changed."""
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=10.0)
    names = list(srv.joint_names)
    rng = np.random.default_rng(1)
    q_good = _random_q(head, rng)
    srv.start()
    try:
        srv.joint_state(names, q_good, np.zeros(5), time.time())
        assert wait_for(lambda: np.allclose(srv.controller.measured_q, q_good, atol=0, rtol=0))
        idle = _idle_ticks(srv)
        kinds = ("missing", "long_pos", "short_vel", "nan_pos", "inf_pos", "nan_vel", "inf_vel", "nan_stamp",
                 "inf_stamp")
        expect = {"missing": "joint_names", "long_pos": "shape", "short_vel": "shape", "nan_pos": "non_finite",
                  "inf_pos": "non_finite", "nan_vel": "non_finite", "inf_vel": "non_finite", "nan_stamp": "non_finite",
                  "inf_stamp": "non_finite"}
        n = scaled(40, cases_scale)
        seen = set()
        for i in range(n):
            kind = kinds[i % len(kinds)] if i < len(kinds) else kinds[rng.integers(len(kinds))]
            seen.add(kind)
            perm = list(rng.permutation(5))
            nm = [names[j] for j in perm]
            q = _random_q(head, rng)[perm]
            qd = rng.normal(0, 0.1, 5)
            stamp = time.time()
            j = int(rng.integers(5))
            if kind == "missing":
                del nm[j]
                q, qd = np.delete(q, j), np.delete(qd, j)
            elif kind == "long_pos":
                q = np.append(q, 0.1)
            elif kind == "short_vel":
                qd = qd[:-1]
            elif kind in ("nan_pos", "inf_pos"):
                q[j] = math.nan if kind == "nan_pos" else -math.inf
            elif kind in ("nan_vel", "inf_vel"):
                qd[j] = math.nan if kind == "nan_vel" else math.inf
            else:
                stamp = math.nan if kind == "nan_stamp" else math.inf
            before, events_before = srv.rejected, len(srv.events)
            with pytest.raises(InputRejected) as ei:
                srv.joint_state(nm, q, qd, stamp)
            assert ei.value.reason == expect[kind], (kind, ei.value.reason, str(ei.value))
            assert srv.rejected == before + 1
            rej = [e for e in srv.events[events_before:] if e.kind == "rejected"]
            assert len(rej) == 1 and rej[0].data["reason"] == expect[kind]
            if kind == "missing":
                assert names[perm[j]] in str(ei.value)
        assert seen == set(kinds)
        # nothing refused reached the tick: it did not wake, and the controller has the good measurement
        time.sleep(0.03)
        assert srv._loop.ticks == idle, f"{srv._loop.ticks - idle} ticks after refused joint states only"
        np.testing.assert_array_equal(srv.controller.measured_q, q_good)
        # and a fresh good state does wake it
        srv.joint_state(names, q_good, np.zeros(5), time.time())
        assert wait_for(lambda: srv._loop.ticks > idle), "a fresh joint state did not wake the tick thread"
        np.testing.assert_array_equal(srv.controller.measured_q, q_good)
        assert srv.controller.state == "active" and srv.controller.rejected_measurements == 0
    finally:
        srv.close()


def test_joint_state_any_order_and_extra_joints(cases_scale):
    """Names in a random order among extra joints map to the head's motors (the controller's measured
    q and qd, after a tick); without velocities they are differenced from the stamps."""
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=10.0, safety=TELEPORT)
    names = list(srv.joint_names)
    rng = np.random.default_rng(2)
    srv.start()
    try:
        for i in range(scaled(12, cases_scale)):
            q = _random_q(head, rng)
            qd = rng.normal(0, 0.3, 5)
            extra = [f"torso_{k}" for k in range(int(rng.integers(0, 4)))]
            allnames = names + extra
            perm = rng.permutation(len(allnames))
            pos = np.concatenate([q, rng.normal(0, 1, len(extra))])[perm]
            vel = np.concatenate([qd, rng.normal(0, 1, len(extra))])[perm]
            srv.joint_state([allnames[k] for k in perm], pos, vel, time.time())
            assert wait_for(lambda: np.array_equal(srv.controller.measured_q, q)), (srv.controller.measured_q, q)
            assert wait_for(lambda: np.allclose(srv.controller.measured_qd, qd, rtol=0, atol=1e-12))
            # without velocities: (q2 - q1) / (t2 - t1)
            dq = rng.normal(0, 0.01, 5)
            t1 = time.time()
            perm2 = rng.permutation(5)
            srv.joint_state([names[k] for k in perm2], q[perm2], [], t1)
            t2 = t1 + 0.01
            srv.joint_state([names[k] for k in perm2], (q + dq)[perm2], None, t2)
            want = ((q + dq) - q) / (t2 - t1)  # the stamps' own float difference
            assert wait_for(lambda: np.allclose(srv.controller.measured_qd, want, rtol=1e-9, atol=1e-9)), \
                (srv.controller.measured_qd, want)
        assert srv.rejected == 0
    finally:
        srv.close()


# ---- 2. commands in frames ------------------------------------------------------------------

def _camera_point(c, eye, p_base, q):
    """p_base in the camera frame, by the C++ controller's projection (x right, y down, z ahead)."""
    u, v, z = c.project(eye, p_base, q)
    k = c.intrinsics(eye)
    return np.array([(u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z])


@pytest.mark.parametrize("stereo", [False, True])
def test_look_in_frames_resolves_like_the_heads_fk(stereo, cases_scale):
    head = gazectl.icub_stereo() if stereo else gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=10.0, safety=TELEPORT)
    c = srv.controller
    rng = np.random.default_rng(3 + stereo)
    eyes = ("eye_right", "eye_left") if stereo else ("eye",)
    frames = eyes + ("head_center", "neck_yaw", "neck_roll", "eye_tilt", "base", "")
    srv.start()
    try:
        for i in range(scaled(30, cases_scale)):
            qc = _random_q(head, rng)  # controller coordinates (stereo: version, vergence)
            qm = c.to_motors(qc)
            srv.joint_state(srv.joint_names, qm, np.zeros(len(qm)), time.time())
            frame = frames[i % len(frames)]
            p_local = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.4, 1.5)])
            got = srv.look_at_point(p_local, frame)
            if frame in ("", "base"):
                np.testing.assert_array_equal(got, p_local)
            else:
                T = head.fk(qc)[frame]
                np.testing.assert_allclose(got, T[:3, :3] @ p_local + T[:3, 3], rtol=0, atol=1e-12)
            if frame in eyes:  # independently: the C++ projection sees it where it was given
                eye = "right" if frame in ("eye_right", "eye") and (stereo or head.eye_side == "right") else "left"
                np.testing.assert_allclose(_camera_point(c, eye, got, qc), p_local, rtol=0, atol=1e-9)
            # and the tick's controller has that point as its target
            assert wait_for(lambda: c.has_target and np.allclose(c.target, got, rtol=0, atol=1e-12)), (c.target, got)
        assert srv.rejected == 0
    finally:
        srv.close()


def test_unknown_frame_non_finite_target_and_no_state():
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=10.0)
    with pytest.raises(InputRejected) as ei:
        srv.look_at_point([0.0, 0.0, 1.0], "eye")  # a moving frame before any joint state
    assert ei.value.reason == "no_state"
    srv.joint_state(srv.joint_names, np.zeros(5), np.zeros(5), time.time())
    rng = np.random.default_rng(5)
    for i in range(10):
        bad = "".join(rng.choice(list("abcxyz_"), 8))
        before = srv.rejected
        with pytest.raises(InputRejected) as ei:
            srv.look_at_point(rng.normal(size=3), bad)
        assert ei.value.reason == "unknown_frame" and srv.rejected == before + 1
        msg = str(ei.value)
        assert repr(bad) in msg and all(repr(k) in msg for k in ("eye", "head_center", "neck_yaw", "base"))
    for bad in ([math.nan, 0, 1], [0, math.inf, 1], [0, 0, -math.inf]):
        for frame in ("", "eye"):
            with pytest.raises(InputRejected) as ei:
                srv.look_at_point(bad, frame)
            assert ei.value.reason == "non_finite"
    with pytest.raises(InputRejected) as ei:
        srv.look_at_point([1.0, 2.0])
    assert ei.value.reason == "shape"
    assert [e.data["reason"] for e in srv.events if e.kind == "rejected"] == (
        ["no_state"] + ["unknown_frame"] * 10 + ["non_finite"] * 6 + ["shape"])
    assert not srv.controller.has_target and srv.controller.commands_applied == 0


def test_look_while_inactive_is_rejected():
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=10.0)
    rng = np.random.default_rng(6)
    p = targets_around(head, rng, 1, 5, 15)[0]
    with srv, ServoRobot(srv, np.zeros(5)):
        wait_ticks(srv, 5)
        srv.deactivate()
        assert wait_for(lambda: srv.controller.state == "inactive")
        for fn in (lambda: srv.look_at_point(p), lambda: srv.look_at_angles(0.1, 0.0, 0.1),
                   lambda: srv.look_at_direction([0.0, 1.0, 0.0]), lambda: srv.look_at_pixel("right", 100, 100, 1.0)):
            before = srv.rejected
            with pytest.raises(InputRejected) as ei:
                fn()
            assert ei.value.reason == "inactive" and "activate()" in str(ei.value)
            assert srv.rejected == before + 1
        assert not srv.controller.has_target
        srv.activate()
        assert wait_for(lambda: srv.controller.state == "active")
        srv.look_at_point(p)
        assert srv.wait_motion_done(2.0)
        assert gaze_error(head, srv.controller.measured_q, p) < 2e-3
        assert "inactive" in _kinds(srv) and "active" in _kinds(srv)


# ---- 3. the closed loop with a robot --------------------------------------------------------

def _sim_loop(flaws, seed=0, **server_kw):
    from gazectl.serve.sim_robot import SimRobot

    head = gazectl.icub()
    srv = GazeServer(head, actuator="position", rate=1000.0, **server_kw)
    rob = SimRobot(gazectl.icub(rotors=True), "position", flaws, rate=1000.0, seed=seed)
    truth = {}
    rob.publish_state = lambda n, q, qd, st: srv.joint_state(n, q, qd, st)
    rob.publish_truth = lambda n, q, st: truth.__setitem__("q", np.array(q))
    srv.on_command(lambda c: rob.command(c.values, c.names, c.stamp, c.qd_ref))
    return head, srv, rob, truth


def _check_motion_events(events, saccade, checkpoints):
    """One look's events (from its motion-onset on): onset first, done last, the saccade's pair in
    between iff expected, the checkpoints crossed in increasing order."""
    kinds = [e.kind for e in events]
    assert kinds[0] == "motion-onset" and kinds.count("motion-onset") == 1, kinds
    assert kinds.count("motion-done") == 1, kinds
    done = kinds.index("motion-done")
    if saccade:
        assert kinds.count("saccade-onset") == 1 and kinds.count("saccade-done") == 1, kinds
        assert 0 < kinds.index("saccade-onset") < kinds.index("saccade-done") <= done, kinds
    else:
        assert "saccade-onset" not in kinds and "saccade-done" not in kinds, kinds
    cps = [e.data["checkpoint"] for e in events[:done] if e.kind == "motion-ongoing"]
    assert cps == sorted(cps) and len(set(cps)) == len(cps), cps
    assert set(cps) <= set(checkpoints)
    assert [e.time for e in events] == sorted(e.time for e in events)
    return cps


@pytest.mark.parametrize("saccades", [True, False])
def test_closed_loop_ideal_plant_reaches_targets_with_events(saccades):
    head, srv, rob, truth = _sim_loop("ideal")
    srv.set_options(saccades=saccades, saccade_inhibition=0.0)
    checkpoints = (0.25, 0.5, 0.9)
    for f in checkpoints:
        srv.register_checkpoint(f)
    rng = np.random.default_rng(7 + saccades)
    srv.start()
    rob.start()
    try:
        assert wait_for(lambda: "q" in truth and srv.ticks > 10)
        for i in range(4):  # alternate large (> the activation angle) and small shifts from the current gaze
            p = shift_target(head, truth["q"], rng, *((16, 24) if i % 2 == 0 else (2, 5)))
            shift = gaze_error(head, truth["q"], p)
            n0 = len(srv.events)
            t0 = time.perf_counter()
            srv.look_at_point(p)
            assert srv.wait_motion_done(1.5), "no motion-done within 1.5 s"
            took = time.perf_counter() - t0
            assert took < 1.0, took
            # ground truth: the true joints' FK on the target (the servo's last micro-radians settle)
            assert wait_for(lambda: gaze_error(head, truth["q"], p) <= 1e-3, 0.5), gaze_error(head, truth["q"], p)
            ev = [e for e in srv.events[n0:] if e.kind != "rejected"]
            big = saccades and shift > srv.options.saccade_activation
            assert abs(shift - srv.options.saccade_activation) > math.radians(3)  # no borderline case
            cps = _check_motion_events(ev, big, checkpoints)
            assert 0.5 in cps  # the motion did progress through the middle checkpoint
        assert srv.rejected == 0 and rob.dropped == 0
    finally:
        rob.stop()
        srv.close()


def test_closed_loop_realistic_plant():
    """The realistic preset (delay, encoder counts, torque noise, friction, its servo at 1 kHz): after
    motion-done the true gaze jitters about the target. Measured (3 runs x 3 targets, 10 samples over
    0.2 s each): median 1.3e-3 .. 2.5e-3 rad (about 0.1 deg), worst 4.8e-3 rad; bounds here 3e-3 and
    8e-3. motion-done's tolerance is 3e-3 rad here: at the default 0.1 deg the measured error (noise,
    counts) dithers about it and motion-done took 1.0 .. 3.6 s (0.3 .. 0.6 s at 3e-3)."""
    head, srv, rob, truth = _sim_loop("realistic", seed=3)
    srv.set_options(gaze_tolerance=3e-3)
    rng = np.random.default_rng(9)
    srv.start()
    rob.start()
    errors = []
    try:
        assert wait_for(lambda: "q" in truth and srv.ticks > 10)
        for p in targets_around(head, rng, 3, 5, 20):
            srv.look_at_point(p)
            assert srv.wait_motion_done(1.5)
            for k in range(10):
                time.sleep(0.02)
                errors.append(gaze_error(head, truth["q"], p))
    finally:
        rob.stop()
        srv.close()
    assert np.median(errors) < 3e-3 and max(errors) < 8e-3, errors


# ---- 4. comm faults ---------------------------------------------------------------------------

def test_comm_timeout_hold_and_recovery_from_another_posture(cases_scale):
    head = gazectl.icub()
    comm_timeout, hold_rate = 0.08, 50.0
    srv = GazeServer(head, rate=1000.0, comm_timeout=comm_timeout, hold_rate=hold_rate)
    rng = np.random.default_rng(11)
    with srv, ServoRobot(srv, np.zeros(5)) as robot:
        for case in range(scaled(2, cases_scale)):
            p = targets_around(head, rng, 1, 10, 20)[0]
            srv.look_at_point(p)
            assert srv.wait_motion_done(1.5)
            # the robot falls silent mid-way through nothing: measure where it was last heard
            robot.feeding = False
            time.sleep(0.01)
            last_stamp, last_q = robot.sent[-1]
            n_ev, n_cmd = len(srv.events), len(robot.commands)
            assert wait_for(lambda: "comm-timeout" in _kinds(srv, n_ev), 1.0)
            ev = next(e for e in srv.events[n_ev:] if e.kind == "comm-timeout")
            # the server's own measure (the last arrival to the tick that saw the silence): within a few
            # ticks of comm_timeout; by the wall clock from the last stamp, with slack for a loaded machine
            # (a tick woken 8 ms late on a machine at load 5-8 has been seen: 20 ms of slack)
            assert comm_timeout <= ev.data["age"] <= comm_timeout + 0.02, ev.data
            # (a loaded 2-core machine stalled a thread for 0.65 s once: the wall clock gets a second)
            assert comm_timeout <= ev.time - last_stamp <= comm_timeout + 1.0, ev.time - last_stamp
            assert wait_for(lambda: srv.controller.state == "inactive")
            time.sleep(0.3)
            holds = [(t, c) for t, c in robot.commands[n_cmd:] if c.hold]
            assert all(c.hold for t, c in robot.commands[n_cmd:] if t > ev.time - time.time() + time.perf_counter() + 0.005)
            gaps = np.diff([c.time for t, c in holds])
            assert len(holds) >= 10 and abs(np.median(gaps) - 1.0 / hold_rate) < 0.2 / hold_rate, gaps
            for t, c in holds:
                np.testing.assert_allclose(c.values, last_q, rtol=0, atol=1e-9)
                assert np.all(c.qd_ref == 0)
            # a look while silent: refused (the controller is inactive)
            with pytest.raises(InputRejected) as ei:
                srv.look_at_point(p)
            assert ei.value.reason == "inactive"
            # the robot is back, restarted somewhere else
            q_new = _random_q(head, rng, 0.4)
            n_ev, n_cmd, n_sent = len(srv.events), len(robot.commands), len(robot.sent)
            robot.set_posture(q_new)
            robot.feeding = True
            assert wait_for(lambda: "comm-restored" in _kinds(srv, n_ev), 0.5)
            assert wait_for(lambda: srv.controller.state == "active", 0.5)
            assert wait_for(lambda: sum(not c.hold for t, c in robot.commands[n_cmd:]) >= 5, 0.5), \
                ([c.hold for t, c in robot.commands[n_cmd:]], _kinds(srv, n_ev), srv.controller.state)
            first = [c for t, c in robot.commands[n_cmd:] if not c.hold][:5]
            # from the new measurement on (no spring back toward the old posture): the first reference
            # at it, the next ones no further from it than the velocity limits allow since
            t_back = next(e for e in srv.events[n_ev:] if e.kind == "comm-restored").time
            vmax = np.asarray(head.velocity_limit)
            # where the robot stood when it was heard again: its first state since (q_new, unless a
            # hold command still in flight after the teleport moved it a little toward last_q: the
            # robot obeys it, as a real one would)
            q_back = robot.sent[n_sent][1]
            assert np.max(np.abs(q_back - q_new)) < 0.5 * np.max(np.abs(last_q - q_new)), (q_back, q_new, last_q)
            for c in first:  # (a spring back: 0.15 .. 0.5 rad at once)
                assert np.all(np.abs(c.q_ref - q_back) <= vmax * (c.time - t_back + 0.002) + 0.005), \
                    (c.time - t_back, c.q_ref, q_back, q_new, last_q)
            # the last look is carried on: a motion the client can wait for, done when the gaze is there
            assert srv.wait_motion_done(1.5)
            assert gaze_error(head, robot.q, p) < 3e-3, gaze_error(head, robot.q, p)
            kinds = _kinds(srv, n_ev)
            assert kinds.index("comm-restored") < kinds.index("motion-onset") < kinds.index("motion-done"), kinds
            assert srv.controller.state == "active" and "fault" not in kinds


def test_comm_restored_with_a_refused_first_state_holds_where_measured():
    """The robot returns elsewhere with a speed spike (refused): the head is held where it is
    measured, then the controller faults (a runaway), never commanded to its zero posture."""
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=0.05)
    cmds = []
    srv.on_command(cmds.append)
    rng = np.random.default_rng(29)
    with srv:
        q0 = _random_q(head, rng, 0.3)
        for i in range(30):
            srv.joint_state(srv.joint_names, q0, np.zeros(5), time.time())
            time.sleep(0.001)
        assert wait_for(lambda: srv.controller.state == "inactive", 1.0)
        q1 = _random_q(head, rng, 0.4)
        n = len(cmds)
        srv.joint_state(srv.joint_names, q1, 20.0 * np.asarray(head.velocity_limit), time.time())
        assert wait_for(lambda: len(cmds) > n and srv.controller.state == "fault", 0.5)
        for c in cmds[n:]:
            np.testing.assert_allclose(c.q_ref, q1, rtol=0, atol=1e-9)


# ---- 5. a fault ---------------------------------------------------------------------------------

def test_runaway_measurement_faults_holds_and_resets():
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=0.5)
    rng = np.random.default_rng(13)
    vmax = np.asarray(head.velocity_limit)
    with srv, ServoRobot(srv, np.zeros(5)) as robot:
        p = targets_around(head, rng, 1, 8, 15)[0]
        srv.look_at_point(p)
        assert srv.wait_motion_done(1.5)
        j = int(rng.integers(5))
        n_ev = len(srv.events)

        def runaway(q, qd):
            qd = qd.copy()
            qd[j] = 8.0 * vmax[j]  # far beyond the limit, tick after tick
            return q, qd

        robot.hook = runaway
        assert wait_for(lambda: srv.controller.state == "fault", 1.0)
        fault = next(e for e in srv.events[n_ev:] if e.kind == "fault")
        assert fault.data["reason"] not in ("", "none") and fault.data["motor"] == head.joint_names[j], fault
        robot.hook = None
        q_fault = robot.q.copy()
        time.sleep(0.1)
        t_fault = time.perf_counter() - 0.08
        later = [c for t, c in robot.commands if t > t_fault]
        assert later and all(c.hold for c in later)
        np.testing.assert_allclose(later[-1].q_ref, q_fault, rtol=0, atol=2e-3)
        for c in later:
            assert np.all(c.qd_ref == 0)
        with pytest.raises(InputRejected) as ei:
            srv.look_at_point(p)
        assert ei.value.reason == "inactive" and "reset()" in str(ei.value)
        # new settings do not clear the fault: only reset() does
        srv.reconfigure(neck_time=0.6)
        wait_ticks(srv, 10)
        assert srv.controller.state == "fault"
        assert all(c.hold for t, c in robot.commands[-5:])
        srv.reset()
        srv.activate()
        assert wait_for(lambda: srv.controller.state == "active", 0.5)
        kinds = _kinds(srv, n_ev)
        assert "active" in kinds[kinds.index("fault"):]
        assert wait_for(lambda: srv.controller.config.neck_time == 0.6, 0.5)
        wait_ticks(srv, 5)
        assert not srv.controller.has_target  # reset() forgot the look from before the fault
        p2 = targets_around(head, rng, 1, 8, 15)[0]
        srv.look_at_point(p2)
        assert srv.wait_motion_done(1.5)
        assert wait_for(lambda: gaze_error(head, robot.q, p2) < 2e-3, 0.5)


# ---- 6. reconfigure, contexts -----------------------------------------------------------------

def test_reconfigure_rejects_bad_values_naming_the_field():
    srv = GazeServer(gazectl.icub(), rate=1000.0)
    c0 = srv.controller
    for field, value in (("neck_time", -1.0), ("eye_time", math.nan), ("servo_eye_bandwidth", 0.0),
                         ("servo_neck_bandwidth", -5.0), ("neck_lambda", math.inf), ("reference", "bogus"),
                         ("neck_time", "slow")):
        with pytest.raises((ValueError, TypeError)) as ei:
            srv.reconfigure(**{field: value})
        assert field in str(ei.value), (field, str(ei.value))
    with pytest.raises(ValueError) as ei:
        srv.reconfigure(eye_bandwidth=100.0)  # not a field: the message lists the real ones
    assert "eye_bandwidth" in str(ei.value) and "servo_eye_bandwidth" in str(ei.value)
    assert srv.config == ControllerConfig.servo() and srv._pending_ctl is None and srv.controller is c0


def test_reconfigure_keeps_neck_bindings_and_target(cases_scale):
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=0.5)
    rng = np.random.default_rng(17)
    with srv, ServoRobot(srv, np.zeros(5)) as robot:
        for case in range(scaled(3, cases_scale)):
            srv.clear_neck(0), srv.clear_neck(1), srv.clear_neck(2)
            lo2, hi2 = -rng.uniform(0.2, 0.5), rng.uniform(0.2, 0.5)
            pitch = float(rng.uniform(-0.1, 0.1))
            srv.bind_neck(2, lo2, hi2)
            srv.block_neck(0, pitch)
            if case % 2:  # a relative look: the target it gave must be kept, not re-applied from elsewhere
                srv.look_at_angles(rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.1), rng.uniform(0.05, 0.1), relative=True)
            else:
                srv.look_at_point(targets_around(head, rng, 1, 5, 20)[0])
            assert wait_for(lambda: srv.controller.has_target)
            time.sleep(0.05)  # the head on its way
            old, target = srv.controller, srv.controller.target.copy()
            neck_time, bw = float(rng.uniform(0.3, 1.0)), float(rng.uniform(60.0, 140.0))
            srv.reconfigure(neck_time=neck_time, servo_eye_bandwidth=bw)
            roll = float(rng.uniform(-0.05, 0.05))
            srv.block_neck(1, roll)  # posted right after: must not be lost in the swap
            assert wait_for(lambda: srv.controller is not old, 0.5)
            new = srv.controller
            assert new.config.neck_time == neck_time and new.config.servo_eye_bandwidth == bw
            assert srv.config == new.config
            wait_ticks(srv, 3)
            assert new.neck_range(0) == (pitch, pitch)
            assert new.neck_range(1) == (roll, roll)
            assert new.neck_range(2) == (lo2, hi2)
            assert new.has_target
            np.testing.assert_allclose(new.target, target, rtol=0, atol=1e-9)
            assert srv.wait_motion_done(2.0)
            assert abs(robot.q[0] - pitch) < 0.02 and abs(robot.q[1] - roll) < 0.02
            assert lo2 - 0.02 <= robot.q[2] <= hi2 + 0.02
        assert "fault" not in _kinds(srv)


def test_contexts_round_trip():
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=10.0)
    rng = np.random.default_rng(19)
    with srv, ServoRobot(srv, np.zeros(5)):
        wait_ticks(srv, 3)
        stored = []
        for k in range(3):
            opts = dict(saccades=bool(k % 2), gaze_tolerance=float(rng.uniform(1e-3, 5e-3)),
                        vor_gain=float(rng.uniform(0.2, 1.5)), settle_time=float(rng.uniform(0.01, 0.1)))
            srv.set_options(**opts)
            srv.reconfigure(neck_time=float(rng.uniform(0.3, 1.2)))
            ranges = {j: tuple(sorted(rng.uniform(-0.3, 0.3, 2))) for j in range(3)}
            for j, (lo, hi) in ranges.items():
                srv.bind_neck(j, lo, hi)
            wait_ticks(srv, 5)
            assert all(srv.controller.neck_range(j) == ranges[j] for j in range(3))
            stored.append((srv.store_context(), dict(opts), srv.config, ranges))
        assert len({cid for cid, *_ in stored}) == 3
        for cid, opts, config, ranges in [stored[1], stored[0], stored[2]]:
            srv.restore_context(cid)
            wait_ticks(srv, 5)
            assert all(getattr(srv.options, k) == v for k, v in opts.items())
            assert srv.config == config and srv.controller.config == config
            assert all(srv.controller.neck_range(j) == ranges[j] for j in range(3))
        srv.delete_context(stored[0][0])
        for bad in (stored[0][0], 12345):
            with pytest.raises(KeyError):
                srv.restore_context(bad)
            with pytest.raises(KeyError):
                srv.delete_context(bad)
        srv.restore_context(stored[1][0])  # the others are still there


# ---- 8. stabilization with a gyro -----------------------------------------------------------

@pytest.mark.parametrize("vor_gain", [1.0, 0.5])
def test_gyro_stabilization_counter_rotates(vor_gain):
    """The base yaws at a constant rate (the gyro fed each millisecond, the robot's base turned by
    it): the gaze's azimuth in the base frame turns at -vor_gain x the rate; with gain 1 the gaze in
    the world stays on the target. Measured: gain 1.00 (+-0.01), world error < 3e-3 rad."""
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=0.5)
    rng = np.random.default_rng(23)
    up = np.asarray(head.up, dtype=np.float64)
    with srv, ServoRobot(srv, np.zeros(5)) as robot:
        srv.set_options(stabilization=True, vor_gain=vor_gain)
        p = targets_around(head, rng, 1, 3, 8, r=(1.5, 2.0))[0]  # in the base frame = the world at t0
        srv.look_at_point(p)
        assert srv.wait_motion_done(1.5)
        rate = float(rng.choice([-1, 1]) * rng.uniform(0.3, 0.5))
        n0 = len(robot.log)
        robot.gyro = rate * up
        time.sleep(0.8)
        robot.gyro = None
        log = robot.log[n0:]
    t = np.array([x[0] for x in log])
    world_err = np.array([ray_angle(R @ o, R @ d, p) for _, q, R in log for o, d in [head.gaze_ray(q)]])
    # the gaze azimuth about `up` in the base frame, unwrapped
    dirs = np.array([head.gaze_ray(q)[1] for _, q, _ in log])
    ref = dirs[0] - (dirs[0] @ up) * up
    ref /= np.linalg.norm(ref)
    side = np.cross(up, ref)
    az = np.unwrap(np.arctan2(dirs @ side, dirs @ ref))
    keep = t > t[0] + 0.2  # after the onset transient
    slope = np.polyfit(t[keep], az[keep], 1)[0]
    gain = slope / rate
    print(f"vor_gain {vor_gain}: measured gain {gain:.4f}, world error max {world_err[keep].max():.2e} rad")
    assert abs(gain + vor_gain) < 0.05, gain
    if vor_gain == 1.0:
        assert world_err[keep].max() < 5e-3
    else:  # half the turn made up: the world error grows with the turn
        turned = abs(rate) * (t[-1] - t[0])
        assert world_err[-1] > 0.3 * turned



def test_wait_motion_done_never_sees_a_new_look_with_the_old_motion(cases_scale):
    """A waiter (PointHead's result, look_at_point_sync) polling wait_motion_done(0) right after a look
    never gets True before the head moved: the tick sets the new motion and its count together. A
    slow front (each motion-onset taking 20 ms to publish, as a loaded ROS node can) made the window
    wide before: the count was taken first, then the events published, then the motion replaced, and
    the waiter saw the previous motion's done (the ROS drill's PointHead succeeded 8 ms into a 34 deg
    shift)."""
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0)
    srv.on_event(lambda e: time.sleep(0.02) if e.kind == "motion-onset" else None)
    rng = np.random.default_rng(9)
    early = 0
    with srv, ServoRobot(srv, np.zeros(5)):
        wait_ticks(srv, 20)
        for p in targets_around(head, rng, scaled(6, cases_scale), 15.0, 25.0):
            srv.look_at_point(p)
            t0 = time.perf_counter()
            while time.perf_counter() - t0 < 0.04:  # the motion takes far longer than this
                if srv.wait_motion_done(0.0):
                    early += 1
                    break
                time.sleep(0.0005)
            assert srv.wait_motion_done(3.0)
            assert gaze_error(head, srv.controller.measured_q, p) < 5e-3
    assert early == 0


def test_nothing_is_sent_while_the_robot_is_silent_by_default():
    """The default hold_rate 0: after comm-timeout no command goes out until a joint state comes
    again (a restarted robot would take a hold of its old posture as its first command), and the
    first one then is computed from that state."""
    head = gazectl.icub()
    srv = GazeServer(head, rate=1000.0, comm_timeout=0.05)
    rng = np.random.default_rng(13)
    with srv, ServoRobot(srv, np.zeros(5)) as robot:
        srv.look_at_point(targets_around(head, rng, 1, 10, 20)[0])
        assert srv.wait_motion_done(1.5)
        robot.feeding = False
        n_ev = len(srv.events)
        assert wait_for(lambda: "comm-timeout" in _kinds(srv, n_ev), 1.0)
        time.sleep(0.02)  # the commands of the states still in flight
        n_cmd = len(robot.commands)
        time.sleep(0.3)
        assert len(robot.commands) == n_cmd, "a command went out while the robot was silent"
        robot.feeding = True
        assert wait_for(lambda: len(robot.commands) > n_cmd, 1.0)
        assert wait_for(lambda: "comm-restored" in _kinds(srv, n_ev), 1.0)


@pytest.mark.parametrize("actuator", ["velocity", "torque"])
def test_velocity_and_torque_actuators_close_the_loop(actuator):
    """The other two actuators, on the MuJoCo plant (ideal) of that kind: velocity commands (qd_cmd)
    and torques (the head's motor dynamics in the core, ControllerConfig.tuned): the gaze on the
    target by the plant's ground truth, the controller active throughout, within the limits. The
    plant steps in lock-step with the server (each state answered before the next, the plant advanced
    by the wall time between them, the period the controller measures too), so a loaded machine slows
    the run down instead of adding a delay the torque law was not tuned for."""
    import threading

    from gazectl.serve.sim_robot import SimRobot

    head = gazectl.icub()
    srv = GazeServer(head, actuator=actuator, rate=1000.0, comm_timeout=2.0)  # a loaded machine's stalls
    robot = SimRobot(head, actuator, "ideal", rate=1000.0)
    got = threading.Event()
    peak = np.zeros(5)
    box = {}

    def command(c):
        box["c"] = c
        got.set()

    srv.on_command(command)
    rng = np.random.default_rng(21)
    with srv:
        last = time.perf_counter()
        for p in targets_around(head, rng, 2, 10, 20):
            srv.look_at_point(p)
            for _ in range(1500):  # 1.5 s of plant time
                got.clear()
                q, qd = robot.plant.read()
                srv.joint_state(srv.joint_names, q, qd, time.time())
                assert got.wait(1.0), "no command for a joint state"
                c = box["c"]
                assert not c.hold and srv.controller.state == "active", (srv.controller.fault_reason, srv.events[-3:])
                peak[:] = np.maximum(peak, np.abs(c.values))
                robot.plant.write(c.values)
                now = time.perf_counter()
                robot.plant.advance(min(max(now - last, 2e-4), 5e-3))
                last = now
            assert gaze_error(head, robot.plant.truth()[0], p) < 1e-3
    limit = head.effort_limit if actuator == "torque" else head.velocity_limit
    assert np.all(peak <= np.asarray(limit) * (1 + 1e-9)), (peak, limit)


def test_a_full_mailbox_is_a_refusal_not_an_exception_in_the_front():
    """More commands than the mailbox holds before a tick (a stalled tick thread under a target
    stream): the 65th is refused with reason "busy" (an InputRejected the fronts handle), not a
    BufferError that would end a middleware callback (and rclpy's executor with it); a tick then
    applies the 64 in order."""
    from gazectl.control.posting import MAILBOX_CAPACITY

    head = gazectl.icub()
    srv = GazeServer(head)  # not started: no tick drains the mailbox
    rng = np.random.default_rng(3)
    pts = targets_around(head, rng, MAILBOX_CAPACITY + 1, 5, 15)
    for p in pts[:MAILBOX_CAPACITY]:
        srv.look_at_point(p)
    with pytest.raises(InputRejected) as ei:
        srv.look_at_point(pts[-1])
    assert ei.value.reason == "busy" and srv.rejected == 1
    srv.joint_state(srv.joint_names, np.zeros(5), np.zeros(5), time.time())
    with srv:
        # (the one state goes stale after a few ticks: the first tick is the one that applies them)
        assert wait_for(lambda: srv.ticks >= 1), "the tick thread does not run"
        assert srv.controller.commands_applied == MAILBOX_CAPACITY
        np.testing.assert_allclose(srv.controller.target, pts[MAILBOX_CAPACITY - 1], atol=1e-12)
