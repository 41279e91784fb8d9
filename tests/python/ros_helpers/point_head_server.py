"""A test-only control_msgs/action/PointHead server (rclpy): ``python point_head_server.py NAME``.

For every goal it prints one JSON line with what it received, then publishes as feedback the angle
between ``pointing_axis`` and the direction of ``target.point`` (both taken in one frame, the test's
convention), scaled by 1, 2/3 and 1/3, and succeeds with an (empty) ``PointHead.Result``. It refuses
a goal with a zero axis or a target at the origin. Prints ``READY`` once the server exists; runs
until killed.
"""

from __future__ import annotations

import json
import math
import sys
import time

import rclpy
from control_msgs.action import PointHead
from rclpy.action import ActionServer, GoalResponse

FEEDBACK_SCALES = (1.0, 2.0 / 3.0, 1.0 / 3.0)


def _vec(v) -> tuple:
    return (float(v.x), float(v.y), float(v.z))


def angle_between(a, b) -> float:
    """The angle between two 3-vectors, atan2(|a x b|, a . b)."""
    cx = a[1] * b[2] - a[2] * b[1]
    cy = a[2] * b[0] - a[0] * b[2]
    cz = a[0] * b[1] - a[1] * b[0]
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


def main(name: str) -> None:
    rclpy.init()
    node = rclpy.create_node("gazectl_test_point_head_server")
    feedback_topic = f"/{name}/_action/feedback"
    waited = {"done": False}

    def on_goal(goal: PointHead.Goal) -> GoalResponse:
        axis, target = _vec(goal.pointing_axis), _vec(goal.target.point)
        if not any(axis) or not any(target):
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def execute(goal_handle) -> PointHead.Result:
        goal = goal_handle.request
        angle = angle_between(_vec(goal.pointing_axis), _vec(goal.target.point))
        print(json.dumps({
            "target": _vec(goal.target.point),
            "target_frame": goal.target.header.frame_id,
            "pointing_axis": _vec(goal.pointing_axis),
            "pointing_frame": goal.pointing_frame,
            "min_duration": [goal.min_duration.sec, goal.min_duration.nanosec],
            "max_velocity": goal.max_velocity,
            "angle": angle,
        }), flush=True)
        if not waited["done"]:
            # Feedback is a topic: publishing before the client's subscription is matched loses it.
            deadline = time.monotonic() + 5.0
            while node.count_subscribers(feedback_topic) < 1 and time.monotonic() < deadline:
                time.sleep(0.01)
            time.sleep(0.05)
            waited["done"] = True
        for scale in FEEDBACK_SCALES:
            feedback = PointHead.Feedback()
            feedback.pointing_angle_error = angle * scale
            goal_handle.publish_feedback(feedback)
        goal_handle.succeed()
        return PointHead.Result()

    server = ActionServer(node, PointHead, name, execute_callback=execute, goal_callback=on_goal)
    print("READY", flush=True)
    try:
        rclpy.spin(node)
    finally:
        server.destroy()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main(sys.argv[1])
