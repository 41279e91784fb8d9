"""Drives a PointHead round trip for tests/python/test_ros_interface.py: starts
``point_head_server.py`` in a child process, sends the goals read as JSON from stdin with an rclpy
ActionClient, and prints one JSON object: what the server received, and per goal the client's
acceptance, status, feedback and goal -> result time. Both ends run in this process's network
namespace (the test may start this under ``unshare -n``). The server child is always killed.

stdin: {"action": NAME, "timeout": SECONDS, "goals": [{"target": [x, y, z], "target_frame": str,
        "pointing_axis": [x, y, z], "pointing_frame": str, "min_duration": [sec, nanosec],
        "max_velocity": float}, ...]}
"""

from __future__ import annotations

import json
import queue
import subprocess
import sys
import threading
import time
from pathlib import Path

import rclpy
from control_msgs.action import PointHead
from rclpy.action import ActionClient

SERVER = Path(__file__).resolve().with_name("point_head_server.py")
N_FEEDBACK = 3


def _goal(spec: dict) -> PointHead.Goal:
    goal = PointHead.Goal()
    goal.target.header.frame_id = spec["target_frame"]
    goal.target.point.x, goal.target.point.y, goal.target.point.z = map(float, spec["target"])
    goal.pointing_axis.x, goal.pointing_axis.y, goal.pointing_axis.z = map(float, spec["pointing_axis"])
    goal.pointing_frame = spec["pointing_frame"]
    goal.min_duration.sec, goal.min_duration.nanosec = map(int, spec["min_duration"])
    goal.max_velocity = float(spec["max_velocity"])
    return goal


def _spin_until(node, done, deadline: float) -> bool:
    while not done():
        left = deadline - time.monotonic()
        if left <= 0:
            return False
        rclpy.spin_once(node, timeout_sec=min(0.05, left))
    return True


def run(request: dict, lines: "queue.Queue[str]") -> list:
    timeout = float(request.get("timeout", 30.0))
    deadline = time.monotonic() + timeout
    while True:  # the server says READY once its ActionServer exists
        line = lines.get(timeout=max(0.1, deadline - time.monotonic()))
        if line.strip() == "READY":
            break
    rclpy.init()
    node = rclpy.create_node("gazectl_test_point_head_client")
    client = ActionClient(node, PointHead, request["action"])
    out = []
    try:
        t0 = time.monotonic()
        if not client.wait_for_server(timeout_sec=max(0.1, deadline - time.monotonic())):
            raise TimeoutError("the PointHead server was not discovered")
        discovery_s = time.monotonic() - t0
        for spec in request["goals"]:
            feedback: list = []
            start = time.perf_counter()
            sent = client.send_goal_async(
                _goal(spec), feedback_callback=lambda msg: feedback.append(msg.feedback.pointing_angle_error))
            if not _spin_until(node, sent.done, deadline):
                raise TimeoutError("no answer to send_goal")
            handle = sent.result()
            record = {"accepted": bool(handle.accepted), "discovery_s": discovery_s}
            if handle.accepted:
                # rclpy's ActionClient drops a goal's feedback callback once its result arrives, and
                # feedback (a topic) may come after the result (a service): ask for the result only
                # once the server's feedback is in (or 2 s have passed).
                _spin_until(node, lambda: len(feedback) >= N_FEEDBACK, min(deadline, time.monotonic() + 2.0))
                got = handle.get_result_async()
                if not _spin_until(node, got.done, deadline):
                    raise TimeoutError("no result")
                record["round_trip_s"] = time.perf_counter() - start
                answer = got.result()
                record["status"] = int(answer.status)
                record["result_type"] = type(answer.result).__name__
            record["feedback"] = list(feedback)
            out.append(record)
    finally:
        client.destroy()
        node.destroy_node()
        rclpy.try_shutdown()
    return out


def main() -> None:
    request = json.load(sys.stdin)
    server = subprocess.Popen([sys.executable, str(SERVER), request["action"]],
                              stdout=subprocess.PIPE, text=True)
    lines: "queue.Queue[str]" = queue.Queue()
    received = []

    def pump() -> None:
        for line in server.stdout:
            lines.put(line)
            if line.startswith("{"):
                received.append(json.loads(line))

    reader = threading.Thread(target=pump, daemon=True)
    reader.start()
    try:
        goals = run(request, lines)
    finally:
        server.kill()
        server.wait(timeout=10)
        reader.join(timeout=5)
    print(json.dumps({"server": received, "client": goals}))


if __name__ == "__main__":
    main()
