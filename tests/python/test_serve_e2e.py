"""``gazectl serve`` end to end, over Zenoh and over ROS 2: the robot is a separate process
(``gazectl sim-robot``: the MuJoCo plant on position servos with the realistic preset's flaws, in
real time), the server another, this test's driver (``benchmarks/serve_drill.py``) the client: goals
in a row judged by the plant's ground truth, a streamed target, the robot frozen and resumed, killed
and restarted elsewhere, malformed input. As root, where ``unshare -n`` works, the three run in a
private network namespace with only loopback.

The bounds are the realistic plant's: 4,096-count encoders (0.088 deg per count), 5 ms of delay and
the noise keep the eyes within a few hundredths of a degree, not on the dot (the controller alone,
in-process, held still: 0.044 deg RMS, benchmarks/bench_rest.py); ``benchmarks/bench_serve.py``
measures 100 goals (each within 0.1 deg on a quiet machine), on this plant and on the ideal one.
"""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest

from serve_drill import run_isolated  # benchmarks/serve_drill.py (conftest.py puts benchmarks/ on sys.path)

SUCCEEDED = 4  # action_msgs/msg/GoalStatus.STATUS_SUCCEEDED


def _drill(request: dict, timeout: float = 240.0) -> dict:
    return run_isolated(request, timeout)


def _check(d: dict, comm_timeout: float) -> None:
    goals = d["goals"]
    assert goals and all(g["accepted"] and g["status"] == SUCCEEDED for g in goals), goals
    means = sorted(g["mean_deg"] for g in goals)
    # on target by the plant's ground truth (mean over 100 ms after the result): the median within
    # the target's 0.1 deg, every goal within 0.2 deg (a test machine may be loaded: bench_serve's 100
    # quiet goals all end within 0.1 deg, median 0.035-0.043). The controller in-process on the same
    # plant holds 0.044 deg RMS at rest: the servers and the transport add little beyond it
    assert means[len(means) // 2] <= 0.1 and means[-1] <= 0.2, means
    assert d["pursuit"]["samples"] > 20 and d["pursuit"]["rms_deg"] < 1.0, d["pursuit"]
    st = d["stall"]
    assert st["comm_timeout_after_s"] is not None and st["comm_timeout_after_s"] <= comm_timeout + 0.06, st
    assert st["state_during"] == "inactive" and st["comm_ok_during"] is False, st
    assert st["restored_after_s"] is not None and st["restored_after_s"] < 0.5 and st["gaze_after_deg"] < 0.3, st
    rs = d["restart"]
    assert rs["comm_timeout_seen"] and rs["restored_seen"], rs
    # no stale posture: the first references after the restart start where the robot now stands (the
    # state goes out at the restoring tick) and move from there within the velocity limits
    assert rs["old_posture_minus_q0"] > 0.2 and rs["first_q_ref_minus_q0"] < 0.3 * rs["old_posture_minus_q0"], rs
    assert rs["travel_over_velocity_limits"] <= 1.0, rs
    assert rs["gaze_after_deg"] < 0.3, rs  # and the last target is carried on
    m = d["malformed"]
    assert (m["nan_target"], m["unknown_frame"], m["joint_names"]) == ("non_finite", "unknown_frame", "joint_names"), m
    assert m["goal_while_inactive_accepted"] is False and m["goal_after_activate"] == SUCCEEDED, m
    kinds = set(d["events"])
    assert {"motion-onset", "motion-done", "comm-timeout", "comm-restored", "rejected", "inactive", "active"} <= kinds
    assert d["robot_stats"]["dropped"] == 0 and d["robot_stats"]["commands"] > 100
    assert d["server_stats"]["rejected"] >= 3 and d["server_stats"]["commands_dropped"] == 0


REQUEST = {"goals": 6, "pursuit": 2.0, "stall": True, "restart": True, "malformed": True, "comm_timeout": 0.1,
           "encoder_counts": 4096}  # the server told the robot's encoders (servo_encoder)


def test_zenoh_end_to_end():
    pytest.importorskip("zenoh", reason='eclipse-zenoh is not installed (pip install "gazectl[zenoh]")')
    d = _drill(dict(REQUEST, transport="zenoh"))
    _check(d, 0.1)
    lat = d["robot_stats"]["latency"]
    assert lat["n"] > 1000  # every command carried the stamp of the state it answered


def test_zenoh_torque_robot_observed():
    """A torque-driven robot (the ideal MuJoCo plant with iCub's rotors) served the ``observed``
    profile: the server's model of the built-in iCub has the same rotor inertia as the robot, so the
    observer's input gain is right. With the bare rigid bodies as the server's model (the eyes ~100-400 x
    lighter than the robot's rotors make them) the goals ended 10-39 deg off, none done in 10 s."""
    pytest.importorskip("zenoh", reason='eclipse-zenoh is not installed (pip install "gazectl[zenoh]")')
    d = _drill({"transport": "zenoh", "goals": 4, "actuator": "torque", "profile": "observed", "flaws": "ideal",
                "robot_rate": 1000, "server_rate": 1000})
    goals = d["goals"]
    assert len(goals) == 4 and all(g["accepted"] and g["status"] == SUCCEEDED for g in goals), goals
    # in-process on the ideal plant the same mode settles within 0.03 deg; over the network 0.2 deg is
    # the bound (the commands arrive a varying fraction of a tick late on a loaded machine)
    assert max(g["mean_deg"] for g in goals) <= 0.2, [g["mean_deg"] for g in goals]
    assert all(g["time"] < 2.0 for g in goals), [g["time"] for g in goals]
    assert d["robot_stats"]["commands"] > 200 and d["server_stats"]["commands_dropped"] == 0


def test_ros_end_to_end_point_head():
    pytest.importorskip("rclpy", reason='rclpy is not installed (pip install "gazectl[ros]" ./ros/control_msgs)')
    pytest.importorskip("control_msgs.action", reason="control_msgs is not installed (pip install ./ros/control_msgs)")
    d = _drill(dict(REQUEST, transport="ros", description=True, parameters=True, cancel=True))
    # the server started before the robot and waited for its /robot_description (a late description)
    assert d["server_waiting"] and "head=robot_description" in d["server_ready"], d["server_ready"]
    _check(d, 0.1)
    p = d["parameters"]  # run-time parameters: a good value taken, bad ones refused with the reason
    assert p["good"] == [[True, ""]] and abs(p["gaze_tolerance_now"] - 0.0015) < 1e-15, p
    assert not p["vor_gain_5"][0][0] and "vor_gain" in p["vor_gain_5"][0][1], p
    assert not p["neck_time_negative"][0][0] and "neck_time" in p["neck_time_negative"][0][1], p
    cancel = d["cancel"]  # a goal canceled 80 ms in: CANCELED, the head at rest short of its target
    assert cancel["status"] == 5 and cancel["target_error_deg"] > 2.0 and cancel["moved_later_rad"] < 0.01, cancel
    for g in d["goals"]:
        assert g["feedback"], "PointHead feedback (pointing_angle_error) arrives during each goal"
        if g.get("min_duration"):
            assert g["time"] >= g["min_duration"], g  # min_duration honoured


def test_zenoh_port_in_use_is_a_clear_error():
    pytest.importorskip("zenoh")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        r = subprocess.run([sys.executable, "-m", "gazectl.cli", "serve", "--transport", "zenoh", "--listen",
                            f"tcp/127.0.0.1:{port}", "--duration", "1"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "in use" in r.stderr and str(port) in r.stderr, r.stderr[-2000:]


def test_a_missing_middleware_is_a_clear_error():
    """Without rclpy (the ros extra not installed), `gazectl serve --transport ros` says what to
    install, exit status 2, no traceback."""
    code = ("import sys, builtins\n"
            "real = builtins.__import__\n"
            "def fake(name, *a, **k):\n"
            "    if name == 'rclpy' or name.startswith('rclpy.'):\n"
            "        raise ImportError('No module named rclpy')\n"
            "    return real(name, *a, **k)\n"
            "builtins.__import__ = fake\n"
            "from gazectl.cli.main import main\n"
            "sys.exit(main(['serve', '--transport', 'ros', '--duration', '1']))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and 'pip install "gazectl[ros]"' in r.stderr and "Traceback" not in r.stderr, r.stderr
