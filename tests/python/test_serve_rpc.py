"""gazectl.serve.rpc: IGazeControl's call table on an in-process server. The geometry calls against
the controller's own projection (seeded random postures, points, planes, pixels), the look variants
by what they post, the errors, and every method of METHODS called at least once."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import gazectl
from gazectl.control import SafetyConfig
from gazectl.serve import GazeServer, InputRejected
from gazectl.serve.rpc import METHODS, call

from conftest import scaled
from serve_helpers import ServoRobot, gaze_error, ray_angle, wait_for, wait_ticks

TELEPORT = SafetyConfig(jump_margin=math.inf)


def _posture(head, rng):
    """Random stereo angles (controller coordinates) well inside the limits, the eyes converged."""
    lo, hi = np.asarray(head.lower), np.asarray(head.upper)
    q = 0.5 * (lo + hi) + 0.3 * rng.uniform(-0.5, 0.5, len(lo)) * (hi - lo)
    q[5] = rng.uniform(0.05, 0.5)  # vergence
    return q


def _served(start=True):
    head = gazectl.icub_stereo()
    srv = GazeServer(head, rate=1000.0, comm_timeout=10.0, safety=TELEPORT)
    if start:
        srv.start()
    return head, srv


def _measure(srv, qc):
    """Report the posture qc (controller coordinates) as the robot's joint state."""
    srv.joint_state(srv.joint_names, srv.controller.to_motors(qc), np.zeros(len(qc)), time.time())


def _visible_point(head, qc, rng):
    """A point 0.3 .. 2 m ahead of the cyclopean eye, within 15 deg of the head's face direction."""
    f = head.fk(qc)
    o = 0.5 * (f["eye_right"][:3, 3] + f["eye_left"][:3, 3])
    T = f["head_center"]
    d = T[:3, 2] + np.tan(math.radians(15)) * (rng.uniform(-1, 1) * T[:3, 0] + rng.uniform(-1, 1) * T[:3, 1])
    return o + rng.uniform(0.3, 2.0) * d / np.linalg.norm(d)


def test_triangulate_recovers_projected_points(cases_scale):
    head, srv = _served(start=False)
    c = srv.controller
    rng = np.random.default_rng(31)
    worst = 0.0
    for i in range(scaled(40, cases_scale)):
        qc = _posture(head, rng)
        _measure(srv, qc)
        p = _visible_point(head, qc, rng)
        ur, vr, zr = c.project("right", p, qc)
        ul, vl, zl = c.project("left", p, qc)
        assert zr > 0 and zl > 0
        got = np.asarray(call(srv, "triangulate", {"ur": ur, "vr": vr, "ul": ul, "vl": vl}))
        worst = max(worst, float(np.linalg.norm(got - p) / np.linalg.norm(p)))
    assert worst < 1e-9, worst
    # rays that do not meet in front of the cameras: refused with a reason
    qc = _posture(head, rng)
    _measure(srv, qc)
    with pytest.raises(InputRejected) as ei:
        call(srv, "triangulate", {"ur": 320.0, "vr": 120.0, "ul": 0.0, "vl": 120.0})  # diverging
    assert ei.value.reason == "value"


def test_point_on_plane_lies_on_the_plane_and_the_pixel_ray(cases_scale):
    head, srv = _served(start=False)
    c = srv.controller
    rng = np.random.default_rng(37)
    for i in range(scaled(40, cases_scale)):
        qc = _posture(head, rng)
        _measure(srv, qc)
        eye = ("right", "left")[i % 2]
        u, v = rng.uniform(0, 320), rng.uniform(0, 240)
        X = c.pixel_point(eye, u, v, rng.uniform(0.3, 2.0), qc)  # where the plane will cut the ray
        n = rng.normal(size=3)
        n *= rng.uniform(0.5, 3.0) / np.linalg.norm(n)  # any scale: the plane's equation, not a unit normal
        o = c.pixel_point(eye, u, v, 1e-9, qc)
        ray = (X - o) / np.linalg.norm(X - o)
        if abs(n @ ray) < 0.2 * np.linalg.norm(n):
            n = n + 2.0 * np.linalg.norm(n) * ray
        plane = [*n, -float(n @ X)]
        got = np.asarray(call(srv, "get_3d_point_on_plane", {"eye": eye, "u": u, "v": v, "plane": plane}))
        assert abs(n @ got + plane[3]) <= 1e-9 * np.linalg.norm(n) * (1 + np.linalg.norm(got))
        pu, pv, depth = c.project(eye, got, qc)
        assert depth > 0 and abs(pu - u) < 1e-7 and abs(pv - v) < 1e-7, (pu, u, pv, v)
        # the same plane moved behind the camera, and one parallel to the ray: no point
        behind = [*n, -float(n @ (o - (X - o)))]
        assert call(srv, "get_3d_point_on_plane", {"eye": eye, "u": u, "v": v, "plane": behind}) is None
        m = np.cross(ray, rng.normal(size=3))
        assert call(srv, "get_3d_point_on_plane", {"eye": eye, "u": u, "v": v,
                                                     "plane": [*m, -float(m @ X) + 1.0]}) is None


def test_mono_pixel_with_vergence_and_block_eyes(cases_scale):
    head, srv = _served()
    c = srv.controller
    rng = np.random.default_rng(41)
    try:
        for i in range(scaled(20, cases_scale)):
            qc = _posture(head, rng)
            _measure(srv, qc)
            eye = ("right", "left")[i % 2]
            u, v = rng.uniform(60, 260), rng.uniform(40, 200)
            want = c.angles_of(c.pixel_point(eye, u, v, rng.uniform(0.3, 1.5), qc))[2]
            r = call(srv, "look_at_mono_pixel_with_vergence", {"eye": eye, "u": u, "v": v, "vergence": want})
            p = np.asarray(r["point"])
            assert abs(c.angles_of(p)[2] - want) < 1e-9
            pu, pv, depth = c.project(eye, p, qc)  # on the pixel's ray
            assert depth > 0 and abs(pu - u) < 1e-6 and abs(pv - v) < 1e-6
            assert wait_for(lambda: c.has_target and np.allclose(c.target, p, rtol=0, atol=1e-12))
        with pytest.raises(ValueError):
            call(srv, "look_at_mono_pixel_with_vergence", {"eye": "right", "u": 160, "v": 120, "vergence": 3.5})
        # block_eyes: every later look keeps that vergence, its azimuth and elevation the asked point's
        ver = float(rng.uniform(0.1, 0.4))
        assert call(srv, "block_eyes", {"vergence": ver}) == {"vergence": ver}
        for i in range(scaled(15, cases_scale)):
            qc = _posture(head, rng)
            _measure(srv, qc)
            asked = _visible_point(head, qc, rng)
            p = np.asarray(call(srv, "look_at_point", {"point": asked.tolist()})["point"])
            a, b = c.angles_of(p), c.angles_of(asked)
            assert abs(a[2] - ver) < 1e-9 and abs(a[0] - b[0]) < 1e-9 and abs(a[1] - b[1]) < 1e-9
        call(srv, "clear_eyes")
        asked = _visible_point(head, qc, rng)
        np.testing.assert_array_equal(call(srv, "look_at_point", {"point": asked.tolist()})["point"], asked)
        # block_eyes() without a vergence: the current one
        wait_ticks(srv, 3, refresh=lambda: _measure(srv, qc))
        cur = c.angles()[2]
        assert call(srv, "block_eyes")["vergence"] == pytest.approx(cur, abs=1e-12)
        with pytest.raises(ValueError):
            call(srv, "block_eyes", {"vergence": -0.1})
    finally:
        srv.close()
    mono = GazeServer(gazectl.icub(), rate=1000.0)
    with pytest.raises(ValueError, match="two eyes"):
        call(mono, "block_eyes", {"vergence": 0.2})


def test_neck_tolerance_blocks_the_neck_for_near_targets(cases_scale):
    head, srv = _served()
    c = srv.controller
    rng = np.random.default_rng(43)
    full = [c.neck_range(j) for j in range(3)]
    tol = math.radians(8.0)
    call(srv, "set_neck_tolerance", {"angle": tol})
    try:
        for i in range(scaled(16, cases_scale)):
            qc = _posture(head, rng)
            _measure(srv, qc)
            T = head.fk(qc)["head_center"]
            o, f = T[:3, 3], T[:3, 2]
            near = i % 2 == 0
            amp = math.radians(rng.uniform(1.0, 6.0) if near else rng.uniform(11.0, 20.0))
            side = np.cross(f, rng.normal(size=3))
            side /= np.linalg.norm(side)
            p = o + rng.uniform(0.5, 1.5) * (math.cos(amp) * f + math.sin(amp) * side)
            assert abs(ray_angle(o, f, p) - amp) < 1e-9
            call(srv, "look_at_point", {"point": p.tolist()})
            wait_ticks(srv, 3, refresh=lambda: _measure(srv, qc))
            for j in range(3):
                want = (float(qc[j]), float(qc[j])) if near else full[j]
                assert c.neck_range(j) == pytest.approx(want, abs=1e-12), (i, j, c.neck_range(j), want)
    finally:
        srv.close()


def test_call_errors_are_clear():
    head, srv = _served(start=False)
    with pytest.raises(KeyError) as ei:
        call(srv, "look_at_nothing", {})
    assert "look_at_nothing" in str(ei.value) and "look_at_point" in str(ei.value)
    with pytest.raises(TypeError) as ei:
        call(srv, "look_at_point", {})  # the point missing
    assert "look_at_point" in str(ei.value) and "point" in str(ei.value)
    with pytest.raises(TypeError) as ei:
        call(srv, "set_vor_gain", {"gain": 1.0, "extra": 2})
    assert "set_vor_gain" in str(ei.value) and "extra" in str(ei.value)
    with pytest.raises(ValueError):
        call(srv, "set_vor_gain", {"gain": 3.0})
    with pytest.raises(TypeError):
        call(srv, "set_tracking_mode", {"on": "yes"})
    with pytest.raises(InputRejected) as ei:
        call(srv, "triangulate", {"ur": 1, "vr": 2, "ul": 3, "vl": 4})  # no joint state yet
    assert ei.value.reason == "no_state"
    with pytest.raises(InputRejected) as ei:
        call(srv, "get_head_pose")  # no tick yet
    assert ei.value.reason == "no_state"
    with pytest.raises(KeyError):
        call(srv, "restore_context", {"id": 99})
    with pytest.raises(ValueError):
        call(srv, "register_checkpoint", {"fraction": 1.5})
    with pytest.raises(InputRejected) as ei:
        call(srv, "look_at_point", {"point": [0, 0, 1], "frame": "nowhere"})
    assert ei.value.reason in ("unknown_frame", "no_state")


def test_every_method_is_callable():
    """A tour of the whole table on a running stereo head (a servo robot), each call's result checked."""
    head = gazectl.icub_stereo()
    srv = GazeServer(head, rate=1000.0, comm_timeout=0.5)
    c = srv.controller
    called = set()
    rng = np.random.default_rng(47)

    def rpc(method, **args):
        called.add(method)
        return call(srv, method, args)

    def q_now():
        return srv.controller.measured_q

    with srv, ServoRobot(srv, np.zeros(6), names=srv.joint_names):
        wait_ticks(srv, 25)
        c = srv.controller
        p = _visible_point(head, q_now(), rng)
        r = rpc("look_at_point_sync", point=p.tolist(), timeout=2.0)
        assert r["done"] and gaze_error(head, q_now(), p) < 3e-3
        fix = np.asarray(rpc("get_fixation_point"))
        assert np.linalg.norm(fix - p) < 0.05 * np.linalg.norm(p)
        az, el, ver = rpc("get_angles")
        np.testing.assert_allclose([az, el, ver], c.angles_of(p), atol=5e-3)
        assert rpc("check_motion_done") is True and rpc("wait_motion_done", timeout=0.1) is True
        st = rpc("get_state")
        assert st["state"] == "active" and st["has_target"] and len(st["q"]) == 6
        np.testing.assert_allclose(st["target"], p, atol=1e-12)
        # the poses at the measured posture (the head at rest on the target: the state's posture)
        hp, ep = rpc("get_head_pose"), rpc("get_eye_pose", eye="left")
        # each at the measured posture of its stamp (the state's; a state is published every 20 ticks)
        fh = head.fk(c.to_control(srv.posture_at(hp["stamp"])[1]))
        fe = head.fk(c.to_control(srv.posture_at(ep["stamp"])[1]))
        np.testing.assert_allclose(np.asarray(hp["pose"]), fh["head_center"], atol=1e-9)
        np.testing.assert_allclose(np.asarray(ep["pose"]), fe["eye_left"], atol=1e-9)
        rpc("look_at_point", point=_visible_point(head, q_now(), rng).tolist())
        d = np.array([0.3, 0.1, 1.0]) @ head.fk(q_now())["head_center"][:3, :3].T
        rpc("look_at_direction", direction=d.tolist())
        assert wait_for(lambda: c.has_target and ray_angle(np.zeros(3), d, c.target - c.gaze_origin) < 1e-2)
        rpc("look_at_angles", azimuth=0.1, elevation=0.05, vergence=0.2)
        assert wait_for(lambda: np.allclose(c.angles_of(c.target), (0.1, 0.05, 0.2), atol=1e-9))
        assert rpc("look_at_angles_sync", azimuth=-0.05, elevation=0.0, vergence=0.15, relative=False, timeout=2.0) is True
        np.testing.assert_allclose(c.angles(), (-0.05, 0.0, 0.15), atol=5e-3)
        qm = q_now().copy()
        rpc("look_at_mono_pixel", eye="right", u=200.0, v=100.0, depth=0.8)
        assert wait_for(lambda: np.allclose(c.project("right", c.target, qm)[:2], (200.0, 100.0), atol=0.5))
        qm = q_now().copy()
        pt = _visible_point(head, qm, rng)
        ur, vr, _ = c.project("right", pt, qm)
        ul, vl, _ = c.project("left", pt, qm)
        tri = np.asarray(rpc("triangulate", ur=ur, vr=vr, ul=ul, vl=vl))
        assert np.linalg.norm(tri - pt) < 0.02  # the robot moves a little between the two reads
        # streamed (test_stereo_servo.py): one call with kp = 1 corrects the whole disparity at once
        assert rpc("set_stereo_options", kp=1.0)["kp"] == 1.0 and rpc("get_stereo_options")["dominant_eye"] == "left"
        r = rpc("look_at_stereo_pixels", ur=ur, vr=vr, ul=ul, vl=vl)
        assert np.linalg.norm(np.asarray(r["point"]) - pt) < 0.02
        p3 = np.asarray(rpc("get_3d_point", eye="left", u=150.0, v=110.0, depth=0.9))
        u3, v3, z3 = c.project("left", p3, q_now())
        assert abs(z3 - 0.9) < 0.05 and abs(u3 - 150) < 10 and abs(v3 - 110) < 10
        cam = head.fk(q_now())["eye_right"]  # a plane 0.7 m ahead of the right camera, square to it
        n = cam[:3, 2]
        pp = np.asarray(rpc("get_3d_point_on_plane", eye="right", u=160.0, v=120.0,
                            plane=[*n, -float(n @ (cam[:3, 3] + 0.7 * n))]))
        assert abs(n @ (pp - cam[:3, 3]) - 0.7) < 1e-6
        r = rpc("look_at_mono_pixel_with_vergence", eye="left", u=160.0, v=120.0, vergence=0.2)
        assert abs(c.angles_of(r["point"])[2] - 0.2) < 1e-9
        rpc("stop")
        assert wait_for(lambda: not c.has_target)
        rpc("block_neck", joint=0, value=0.05)
        rpc("bind_neck", joint="neck_yaw", lower=-0.2, upper=0.3)
        wait_ticks(srv, 3)
        assert rpc("get_neck_range", joint=0) == [0.05, 0.05] and rpc("get_neck_range", joint=2) == [-0.2, 0.3]
        rpc("clear_neck", joint=0)
        wait_ticks(srv, 3)
        assert rpc("get_neck_range", joint="neck_pitch") == list(head.lower[:1]) + list(head.upper[:1])
        assert rpc("block_eyes", vergence=0.25) == {"vergence": 0.25}
        rpc("clear_eyes")
        assert srv._blocked_vergence is None
        rpc("set_neck_trajectory_time", time=0.6)
        rpc("set_eyes_trajectory_time", time=0.2)
        rpc("reconfigure", servo_neck_kp=12.0)
        k = 4.744 / 0.812  # the servo profile's tracker: bandwidth 5.84 / T (test_trajectory_times_by_profile)
        assert wait_for(lambda: math.isclose(srv.controller.config.servo_neck_bandwidth, k / 0.6)
                        and math.isclose(srv.controller.config.servo_eye_bandwidth, k / 0.2)
                        and srv.controller.config.servo_neck_kp == 12.0)
        c = srv.controller
        assert c.neck_range(2) == (-0.2, 0.3)
        rpc("set_tracking_mode", on=False)
        assert rpc("get_tracking_mode") is False
        rpc("set_stabilization_mode", on=True)
        assert rpc("get_stabilization_mode") is True
        rpc("set_vor_gain", gain=0.7)
        rpc("gyro", omega=[0.0, 0.0, 0.0])
        rpc("set_stabilization_mode", on=False)
        rpc("set_saccades_mode", on=False)
        rpc("set_saccades_inhibition_period", period=0.2)
        rpc("set_saccades_activation_angle", angle=0.3)
        rpc("set_neck_tolerance", angle=0.0)
        rpc("set_gaze_tolerance", angle=0.002)
        o = srv.options
        assert (o.tracking, o.vor_gain, o.saccades, o.saccade_inhibition, o.saccade_activation, o.gaze_tolerance) == \
            (False, 0.7, False, 0.2, 0.3, 0.002)
        assert [e.kind for e in srv.events].count("stabilization-on") == 1
        rpc("register_checkpoint", fraction=0.5)
        assert srv._checkpoints == [0.5]
        cid = rpc("store_context")
        rpc("set_saccades_mode", on=True)
        rpc("restore_context", id=cid)
        assert srv.options.saccades is False
        rpc("delete_context", id=cid)
        with pytest.raises(KeyError):
            rpc("restore_context", id=cid)
        rpc("set_saccades_mode", on=True)
        rpc("set_saccades_activation_angle", angle=math.radians(5))
        p = _visible_point(head, q_now(), rng)
        rpc("look_at_point", point=p.tolist())
        assert rpc("wait_saccade_done", timeout=2.0) is True
        assert rpc("check_saccade_done") is True
        rpc("deactivate")
        assert wait_for(lambda: srv.controller.state == "inactive")
        with pytest.raises(InputRejected):
            rpc("look_at_point", point=p.tolist())
        rpc("reset")  # nothing to leave: inactive stays inactive
        wait_ticks(srv, 3)
        assert srv.controller.state == "inactive"
        rpc("activate")
        assert wait_for(lambda: srv.controller.state == "active")
    assert called == set(METHODS), sorted(set(METHODS) ^ called)


def test_poses_at_a_capture_time_interpolate_the_joint_states(cases_scale):
    """get_head_pose / get_eye_pose(time=t): the head's FK at the posture interpolated between the two
    joint states around t (seeded random postures and times), the oldest / newest one outside them."""
    head, srv = _served(start=False)
    c = srv.controller
    rng = np.random.default_rng(5)
    t0 = 1000.0
    qs = [_posture(head, rng) for _ in range(scaled(30, cases_scale))]
    for k, qc in enumerate(qs):
        srv.joint_state(srv.joint_names, c.to_motors(qc), np.zeros(6), t0 + 0.01 * k)
    worst = 0.0
    for _ in range(scaled(50, cases_scale)):
        k = int(rng.integers(0, len(qs) - 1))
        w = float(rng.uniform(0, 1))
        t = t0 + 0.01 * (k + w)
        qm = (1 - w) * c.to_motors(qs[k]) + w * c.to_motors(qs[k + 1])  # the motors move linearly between
        f = head.fk(c.to_control(qm))
        r = call(srv, "get_head_pose", {"time": t})
        e = call(srv, "get_eye_pose", {"eye": "left", "time": t})
        assert abs(r["stamp"] - t) < 1e-9
        worst = max(worst, np.abs(np.asarray(r["pose"]) - f["head_center"]).max(),
                    np.abs(np.asarray(e["pose"]) - f["eye_left"]).max())
    assert worst < 1e-10, worst  # the version/vergence <-> pans conversions round at ~1e-12
    before, after = call(srv, "get_head_pose", {"time": t0 - 5}), call(srv, "get_head_pose", {"time": t0 + 5})
    assert before["stamp"] == t0 and abs(after["stamp"] - (t0 + 0.01 * (len(qs) - 1))) < 1e-9
    with pytest.raises(ValueError):
        call(srv, "get_head_pose", {"time": float("nan")})


def test_trajectory_times_by_profile():
    """setNeckTrajTime / setEyesTrajTime: the minimum-jerk profile's times; the servo profile's tracker
    bandwidth 5.84 / T (its 95 % time that of a minimum-jerk move of T); refused, with the reason, for
    a profile without either, and for a time <= 0."""
    head = gazectl.icub()
    srv = GazeServer(head, gazectl.ControllerConfig.minimum_jerk())
    call(srv, "set_neck_trajectory_time", {"time": 0.6})
    call(srv, "set_eyes_trajectory_time", {"time": 0.2})
    assert (srv.config.neck_time, srv.config.eye_time) == (0.6, 0.2)
    srv = GazeServer(head)  # the servo profile
    call(srv, "set_neck_trajectory_time", {"time": 0.5})
    call(srv, "set_eyes_trajectory_time", {"time": 0.1})
    assert math.isclose(srv.config.servo_neck_bandwidth, 4.744 / 0.812 / 0.5)
    assert math.isclose(srv.config.servo_eye_bandwidth, 4.744 / 0.812 / 0.1)
    # the tracker's double pole at w reaches 95 % at 4.744 / w: check the constant itself
    w = 3.0
    tt = 4.744 / w
    assert abs((1 - (1 + w * tt) * math.exp(-w * tt)) - 0.95) < 1e-4
    x = 0.812
    assert abs(10 * x**3 - 15 * x**4 + 6 * x**5 - 0.95) < 1e-3
    srv = GazeServer(head, gazectl.ControllerConfig.tuned())
    with pytest.raises(ValueError, match="no trajectory time"):
        call(srv, "set_neck_trajectory_time", {"time": 0.5})
    with pytest.raises(ValueError, match="> 0"):
        call(GazeServer(head), "set_neck_trajectory_time", {"time": -1.0})
