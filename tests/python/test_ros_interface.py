"""ROS 2 interface: control_msgs/action/PointHead (``ros/control_msgs``, a pip package generated
with the ROS 2 wheels' rosidl) completes goal round trips between an rclpy ActionServer and an
ActionClient in two processes over Fast DDS.

The driver (``ros_helpers/point_head_driver.py``) starts the server
(``ros_helpers/point_head_server.py``) and sends the goals; as root, where ``unshare -n`` works,
both run in a private network namespace with only loopback. Skipped without rclpy or control_msgs
(``pip install ./ros/control_msgs``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy", reason="rclpy is not installed (pip install ./ros/control_msgs)")
pytest.importorskip("control_msgs.action", reason="control_msgs is not installed (pip install ./ros/control_msgs)")

from serve_drill import private_network, run_isolated  # noqa: E402  (benchmarks/serve_drill.py: conftest.py puts benchmarks/ on sys.path)

DRIVER = Path(__file__).resolve().parent / "ros_helpers" / "point_head_driver.py"
TIMEOUT_S = 45.0
GOAL_SUCCEEDED = 4  # action_msgs/msg/GoalStatus.STATUS_SUCCEEDED

GOALS = [
    {"target": [1.0, 0.2, -0.1], "target_frame": "head_base", "pointing_axis": [1.0, 0.0, 0.0],
     "pointing_frame": "left_eye", "min_duration": [0, 250_000_000], "max_velocity": 1.5},
    {"target": [0.3, -0.8, 0.5], "target_frame": "torso", "pointing_axis": [0.0, 0.0, 1.0],
     "pointing_frame": "right_eye", "min_duration": [1, 500_000_000], "max_velocity": 0.75},
    {"target": [-0.4, 0.1, 2.0], "target_frame": "world", "pointing_axis": [0.0, 0.6, 0.8],
     "pointing_frame": "cyclopean_eye", "min_duration": [3, 0], "max_velocity": 2.25},
]
FEEDBACK_SCALES = (1.0, 2.0 / 3.0, 1.0 / 3.0)  # what the test server publishes, times the angle


def _angle(axis, target) -> float:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    d = np.asarray(target, float) / np.linalg.norm(target)
    return float(np.arccos(np.clip(a @ d, -1.0, 1.0)))


def test_point_head_goal_round_trips():
    request = {"action": f"gazectl_test_point_head_{os.getpid()}", "timeout": TIMEOUT_S - 10, "goals": GOALS}
    report = run_isolated(request, TIMEOUT_S, DRIVER)  # fails (RuntimeError, the driver's stderr) unless it exits 0

    # The server received exactly the goals sent, in order.
    server = report["server"]
    assert len(server) == len(GOALS)
    for got, sent in zip(server, GOALS):
        assert got["target"] == sent["target"]
        assert got["target_frame"] == sent["target_frame"]
        assert got["pointing_axis"] == sent["pointing_axis"]
        assert got["pointing_frame"] == sent["pointing_frame"]
        assert got["min_duration"] == sent["min_duration"]
        assert got["max_velocity"] == sent["max_velocity"]
        assert got["angle"] == pytest.approx(_angle(sent["pointing_axis"], sent["target"]), abs=1e-9)

    # The client got, per goal, the feedback the server computed from that goal, and a result.
    client = report["client"]
    assert len(client) == len(GOALS)
    angles = [_angle(g["pointing_axis"], g["target"]) for g in GOALS]
    assert len(set(round(a, 6) for a in angles)) == len(angles)  # distinct goals, distinct answers
    for got, angle in zip(client, angles):
        assert got["accepted"]
        assert got["status"] == GOAL_SUCCEEDED
        assert got["result_type"] == "PointHead_Result"
        assert got["feedback"] == pytest.approx([angle * s for s in FEEDBACK_SCALES], abs=1e-9)
        assert 0.0 < got["round_trip_s"] < TIMEOUT_S
    print("PointHead goal -> result (s):", [round(g["round_trip_s"], 4) for g in client],
          "discovery (s):", round(client[0]["discovery_s"], 3), "netns:", bool(private_network()))
