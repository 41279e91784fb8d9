"""``look_at_stereo_pixels`` streamed (gazectl.serve.stereo_servo): the PID on the disparity against
its formula on seeded random error sequences (a fake clock: the reset after a pause, the clamp), the
options refused with what is allowed, and the closed loop: a stereo head on a servo robot, the
target's pixels projected into both cameras at the robot's true posture at 30 Hz, converging on
seeded random targets 0.3-2 m away until both images have the target on their principal points."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import gazectl
from gazectl.serve import GazeServer
from gazectl.serve.rpc import call
from gazectl.serve.stereo_servo import StereoOptions, StereoPixelServo

from serve_helpers import ServoRobot, gaze_error, wait_ticks


class _Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_the_pid_is_its_formula_with_reset_and_clamp():
    rng = np.random.default_rng(5)
    for case in range(20):
        o = StereoOptions(kp=rng.uniform(0, 1), ki=rng.uniform(0, 3), kd=rng.uniform(0, 0.005),
                          ts=rng.uniform(0.01, 0.05), max_step=rng.uniform(0.01, 0.2))
        if o.kp + o.ki * o.ts + o.kd / o.ts > 2.0:
            continue
        clk = _Clock()
        sv = StereoPixelServo(o, clock=clk)
        integral, prev = 0.0, None
        for k in range(60):
            pause = rng.uniform() < 0.1
            clk.t += o.ts * (o.reset_after + 1.0 if pause else rng.uniform(0.8, 1.2))
            if pause:
                integral, prev = 0.0, None  # a stream that paused starts afresh
            e = rng.normal(0, 0.05)
            integral += e * o.ts
            want = o.kp * e + o.ki * integral + (0.0 if prev is None else o.kd * (e - prev) / o.ts)
            prev = e
            want = max(-o.max_step, min(o.max_step, want))
            assert sv.vergence_step(e) == pytest.approx(want, abs=1e-15), (case, k)


@pytest.mark.parametrize("bad", [{"kp": -0.1}, {"ki": float("nan")}, {"ts": 0.0}, {"max_step": -1.0},
                                 {"dominant_eye": "middle"}, {"kp": 1.5, "kd": 0.03}, {"gain": 1.0}])
def test_bad_options_are_refused_with_what_is_allowed(bad):
    sv = StereoPixelServo()
    with pytest.raises((ValueError, KeyError)) as ei:
        sv.set_options(**bad)
    assert next(iter(bad)) in str(ei.value) or "kp + ki ts" in str(ei.value)
    assert sv.options == StereoOptions()  # unchanged


def _project_both(c, head, p, q):
    ur, vr, zr = c.project("right", p, q)
    ul, vl, zl = c.project("left", p, q)
    assert zr > 0 and zl > 0
    return ur, vr, ul, vl


@pytest.mark.parametrize("dominant", ["left", "right"])
def test_the_stream_converges_on_the_target_at_its_depth(dominant):
    head = gazectl.icub_stereo()
    srv = GazeServer(head, rate=1000.0, comm_timeout=2.0)  # (not what this tests: a stall of the test process must not end it)
    rng = np.random.default_rng(61 if dominant == "left" else 62)
    with srv, ServoRobot(srv, np.zeros(6), names=srv.joint_names) as robot:
        wait_ticks(srv, 25)
        c = srv.controller
        call(srv, "set_stereo_options", {"dominant_eye": dominant})
        for trial in range(3):
            q = c.to_control(robot.q)
            f = head.fk(q)
            o = 0.5 * (f["eye_right"][:3, 3] + f["eye_left"][:3, 3])
            T = f["head_center"]
            d = T[:3, 2] + math.tan(math.radians(12)) * (rng.uniform(-1, 1) * T[:3, 0] + rng.uniform(-1, 1) * T[:3, 1])
            p = o + rng.uniform(0.3, 2.0) * d / np.linalg.norm(d)
            ver_start = c.angles(q)[2]
            kr, kl = c.intrinsics("right"), c.intrinsics("left")
            for k in range(150):  # at most 5 s at 30 Hz: the pixels of the cameras as they stand now
                q = c.to_control(robot.q)
                ur, vr, ul, vl = _project_both(c, head, p, q)
                if k >= 75 and max(abs(ur - kr.cx), abs(vr - kr.cy), abs(ul - kl.cx), abs(vl - kl.cy)) < 0.5:
                    break  # 2.5 s on a quiet machine; a loaded one may need longer
                r = call(srv, "look_at_stereo_pixels", {"ur": ur, "vr": vr, "ul": ul, "vl": vl})
                time.sleep(1.0 / 30.0)
            q = c.to_control(robot.q)
            ur, vr, ul, vl = _project_both(c, head, p, q)
            off = max(abs(ur - kr.cx), abs(vr - kr.cy), abs(ul - kl.cx), abs(vl - kl.cy))
            print(f"\n  {dominant} trial {trial}: target at {np.linalg.norm(p - o):.2f} m, vergence {math.degrees(ver_start):.2f}"
                  f" -> {math.degrees(c.angles(q)[2]):.2f} deg (needed {math.degrees(c.angles_of(p)[2]):.2f}), "
                  f"pixels {off:.2f} px off centre, gaze {math.degrees(gaze_error(head, q, p)):.3f} deg")
            assert off < 1.0, off  # both images have the target on their principal points
            assert gaze_error(head, q, p) < math.radians(0.1)
            assert abs(c.angles(q)[2] - c.angles_of(p)[2]) < math.radians(0.1)
            assert abs(r["vergence_error"]) < math.radians(0.2)


def test_without_gains_the_depth_does_not_move():
    """kp = ki = kd = 0: every call keeps the measured vergence (the direction still follows the
    dominant eye's pixel): the depth comes from the PID and nothing else."""
    head = gazectl.icub_stereo()
    srv = GazeServer(head, rate=1000.0, comm_timeout=2.0)  # (not what this tests: a stall of the test process must not end it)
    with srv, ServoRobot(srv, np.zeros(6), names=srv.joint_names) as robot:
        wait_ticks(srv, 25)
        c = srv.controller
        call(srv, "set_stereo_options", {"kp": 0.0})
        q = c.to_control(robot.q)
        f = head.fk(q)
        o = 0.5 * (f["eye_right"][:3, 3] + f["eye_left"][:3, 3])
        p = o + 0.4 * f["head_center"][:3, 2]
        for k in range(20):
            q = c.to_control(robot.q)
            r = call(srv, "look_at_stereo_pixels", dict(zip(("ur", "vr", "ul", "vl"), _project_both(c, head, p, q))))
            assert abs(r["vergence"] - c.angles(q)[2]) < 1e-9 and abs(r["vergence_error"]) > math.radians(1)
            time.sleep(1.0 / 30.0)
