"""The ROS 2 front of ``gazectl serve`` (rclpy; ``pip install "gazectl[ros]" ./ros/control_msgs``).

One node (default ``/gaze_controller``) in the conventions of ROS users and ros2_control:

=====================================  ===================================  ============================================
name                                   type                                 what
=====================================  ===================================  ============================================
``/joint_states`` (in)                 sensor_msgs/JointState               the robot's joints, the file's names
``/robot_description`` (in)            std_msgs/String (transient local)    the URDF (or the ``robot_description`` parameter)
``~/target_point`` (in)                geometry_msgs/PointStamped           a streamed target, any frame of the head or the URDF
``~/imu`` (in)                         sensor_msgs/Imu                      the base's gyro (stabilization, the VOR)
``~/point_head`` (action)              control_msgs/action/PointHead        a goal; feedback ``pointing_angle_error``
``/head_controller/commands`` (out)    std_msgs/Float64MultiArray           forward command controller (or a
                                                                            trajectory_msgs/JointTrajectory)
``~/joint_references`` (out)           sensor_msgs/JointState               q_ref, qd_ref, stamped with the measurement
``~/fixation_point`` (out)             geometry_msgs/PointStamped           at the measured posture
``~/head_pose``, ``~/eye_pose/<eye>``  geometry_msgs/PoseStamped            stamped with the measurement's time
``~/state``, ``~/events`` (out)        std_msgs/String                      JSON (ServeState, Event)
``~/activate`` ... ``~/stop``          std_srvs/Trigger                     activate, deactivate, reset, stop
``~/rpc/request`` -> ``~/rpc/reply``   std_msgs/String                      JSON ``{"id", "method", "args"}`` -> ``{"id", "ok",
                                                                            "result" | "error", "reason"}``: every call of
                                                                            :data:`gazectl.serve.rpc.METHODS`
=====================================  ===================================  ============================================

Parameters (changeable at run time; a refused value is refused with the reason): the modes of
:meth:`GazeServer.set_options` (``tracking``, ``stabilization``, ``vor_gain``, ``saccades``,
``saccade_activation``, ``saccade_inhibition``, ``gaze_tolerance``, ``neck_tolerance``, ...) and the
controller's fields of :class:`gazectl.ControllerConfig` that are numbers (``neck_time``,
``eye_time``, gains, bandwidths, ``servo_lead``, ...).

PointHead: ``pointing_frame`` must be one of the head's camera frames (the eyes', ``head_center``;
empty: the gaze) and ``pointing_axis`` that frame's optical axis (+z; zero: the default); any other
frame or axis is refused, as is a goal while the controller is not active or with a non-finite
target. The target moves to the goal along a minimum-jerk path of at least ``min_duration`` whose
peak angular speed is ``max_velocity`` (0: no limit). The result (PointHead's is empty) comes when
``motion-done`` says the gaze is within ``gaze_tolerance``; a target out of reach (the IK's best
posture within the limits misses it by more than that), a fault, ``comm-timeout`` or a newer goal
aborts it, a cancel stops the head.

Discovery stays on the host unless ``ROS_AUTOMATIC_DISCOVERY_RANGE`` says otherwise (the server
sets ``LOCALHOST`` when it is unset).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import threading
import time
from typing import Any, Dict, Optional

import numpy as np

from ..heads.base import angle_between
from .core import GazeServer
from .types import Command, Event, InputRejected, ServeState
from .rpc import call
from .zenoh_front import _finite

__all__ = ["RosFront", "RosRobot", "serve_ros", "ros_time"]


def _import_rclpy() -> Any:
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    try:
        import rclpy
    except ImportError:
        raise ImportError('the ROS 2 front needs rclpy: pip install "gazectl[ros]" ./ros/control_msgs') from None
    return rclpy


def ros_time(stamp: Any) -> Optional[float]:
    t = stamp.sec + 1e-9 * stamp.nanosec
    return t if t > 0 else None


def _stamp(msg_stamp: Any, t: float) -> None:
    sec = int(math.floor(t))
    msg_stamp.sec, msg_stamp.nanosec = sec, int((t - sec) * 1e9)


def _pose_msg(PoseStamped: Any, T: np.ndarray, frame: str, t: float) -> Any:
    m = PoseStamped()
    m.header.frame_id = frame
    _stamp(m.header.stamp, t)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in T[:3, 3])
    R = T[:3, :3]
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    x = math.copysign(math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2.0, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2.0, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2.0, R[1, 0] - R[0, 1])
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = x, y, z, w
    return m


def _slerp(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    ang = math.acos(max(-1.0, min(1.0, float(np.dot(a, b)))))
    if ang < 1e-9:
        return b
    return (math.sin((1 - s) * ang) * a + math.sin(s * ang) * b) / math.sin(ang)


class _Yield:
    """Awaitable: hand the executor back once (it resumes the goal's coroutine when it next wakes)."""

    def __await__(self) -> Any:
        yield


class RosFront:
    """Serves a :class:`GazeServer` on a ROS 2 node (module docstring)."""

    def __init__(self, server: GazeServer, node: Any, command_topic: str = "/head_controller/commands",
                 command_type: str = "forward", joint_state_topic: str = "/joint_states",
                 action_node: Optional[Any] = None) -> None:
        from geometry_msgs.msg import PointStamped, PoseStamped
        from rclpy.action import ActionServer, CancelResponse, GoalResponse
        from rclpy.qos import QoSProfile, qos_profile_sensor_data
        from sensor_msgs.msg import Imu, JointState
        from std_msgs.msg import Float64MultiArray, String
        from std_srvs.srv import Trigger
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
        from control_msgs.action import PointHead

        self.server, self.node = server, node
        self._m = {"PointStamped": PointStamped, "PoseStamped": PoseStamped, "JointState": JointState, "String": String,
                   "Float64MultiArray": Float64MultiArray, "JointTrajectory": JointTrajectory,
                   "JointTrajectoryPoint": JointTrajectoryPoint, "PointHead": PointHead}
        self._GoalResponse, self._CancelResponse = GoalResponse, CancelResponse
        self.command_type = command_type
        q = QoSProfile(depth=10)
        if command_type == "forward":
            self._pub_cmd = node.create_publisher(Float64MultiArray, command_topic, q)
        else:
            self._pub_cmd = node.create_publisher(JointTrajectory, command_topic, q)
        self._pub_ref = node.create_publisher(JointState, "~/joint_references", q)
        self._pub_fix = node.create_publisher(PointStamped, "~/fixation_point", q)
        self._pub_head = node.create_publisher(PoseStamped, "~/head_pose", q)
        self._pub_eyes = {k: node.create_publisher(PoseStamped, f"~/eye_pose/{k.replace('eye_', '') or 'eye'}", q)
                          for k in ("eye", "eye_right", "eye_left", "camera")}
        self._pub_state = node.create_publisher(String, "~/state", q)
        self._pub_event = node.create_publisher(String, "~/events", QoSProfile(depth=100))
        self._pub_reply = node.create_publisher(String, "~/rpc/reply", QoSProfile(depth=100))
        self._subs = [
            node.create_subscription(JointState, joint_state_topic, self._on_joint_state, qos_profile_sensor_data),
            node.create_subscription(PointStamped, "~/target_point", self._on_target, q),
            node.create_subscription(Imu, "~/imu", self._on_imu, qos_profile_sensor_data),
            node.create_subscription(String, "~/rpc/request", self._on_rpc, QoSProfile(depth=100)),
        ]
        self._services = [node.create_service(Trigger, f"~/{name}", self._trigger(name))
                          for name in ("activate", "deactivate", "reset", "stop")]
        self._goal_lock = threading.Lock()
        self._goal_id = 0
        # The action on a node of its own, spun by its own thread: a goal's execution (a coroutine that
        # waits in short sleeps) never holds up the joint states (rclpy's executors resume an
        # in-progress coroutine on every turn; rclpy's MultiThreadedExecutor busy-spins).
        self.action_node = action_node or node
        # rclpy resumes a waiting coroutine only when its executor wakes: this timer wakes it at 200 Hz.
        self._wake = self.action_node.create_timer(0.005, lambda: None)
        self._action = ActionServer(self.action_node, PointHead, f"{node.get_fully_qualified_name()}/point_head",
                                    execute_callback=self._execute, goal_callback=self._on_goal,
                                    cancel_callback=lambda _: CancelResponse.ACCEPT)
        from concurrent.futures import ThreadPoolExecutor

        self._rpc_pool = ThreadPoolExecutor(max_workers=2, thread_name_prefix="gazectl-rpc")
        self._declare_parameters()
        server.on_command(self._command)
        server.on_state(self._state)
        server.on_event(self._event)
        self.base_frame = server.frames.base_frame

    # ---- parameters ----
    def _declare_parameters(self) -> None:
        from rcl_interfaces.msg import SetParametersResult

        self._Result = SetParametersResult
        s = self.server
        for k, v in dataclasses.asdict(s.options).items():
            self.node.declare_parameter(k, v)
        self._config_params = [f.name for f in dataclasses.fields(s.config)
                               if isinstance(getattr(s.config, f.name), float)]
        for k in self._config_params:
            self.node.declare_parameter(k, float(getattr(s.config, k)))
        self.node.add_on_set_parameters_callback(self._on_parameters)

    def _on_parameters(self, params: Any) -> Any:
        option_names = {f.name for f in dataclasses.fields(self.server.options)}
        opts = {p.name: p.value for p in params if p.name in option_names}
        cfg = {p.name: p.value for p in params if p.name in self._config_params}
        try:
            if opts:
                self.server.set_options(**opts)
            if cfg:
                self.server.reconfigure(**{k: float(v) for k, v in cfg.items()})
        except (ValueError, TypeError) as e:
            return self._Result(successful=False, reason=str(e))
        return self._Result(successful=True)

    # ---- in ----
    def _on_joint_state(self, m: Any) -> None:
        try:
            self.server.joint_state(m.name, m.position, m.velocity, ros_time(m.header.stamp))
        except InputRejected:
            pass

    def _on_target(self, m: Any) -> None:
        try:
            call(self.server, "look_at_point", {"point": [m.point.x, m.point.y, m.point.z], "frame": m.header.frame_id})
        except (InputRejected, ValueError, TypeError):
            pass

    def _on_imu(self, m: Any) -> None:
        try:
            self.server.gyro([m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z])
        except InputRejected:
            pass

    def _on_rpc(self, m: Any) -> None:
        # on a worker: a call may block (wait_motion_done, the ...Sync looks); the executor must not
        self._rpc_pool.submit(self._rpc, m)

    def _rpc(self, m: Any) -> None:
        rid = None
        try:
            req = json.loads(m.data)
            rid = req.get("id")
            out = {"id": rid, "ok": True, "result": call(self.server, req["method"], req.get("args") or {})}
        except InputRejected as e:
            out = {"id": rid, "ok": False, "error": str(e), "reason": e.reason}
        except (ValueError, KeyError, TypeError, RuntimeError, AttributeError) as e:
            out = {"id": rid, "ok": False, "error": str(e).strip("'\""), "reason": type(e).__name__}
        msg = self._m["String"]()
        msg.data = json.dumps(_finite(out))
        self._pub_reply.publish(msg)

    def _trigger(self, name: str) -> Any:
        def cb(request: Any, response: Any) -> Any:
            try:
                getattr(self.server, name)()
                response.success, response.message = True, f"{name}: posted"
            except (InputRejected, RuntimeError, ValueError) as e:
                response.success, response.message = False, str(e)
            return response
        return cb

    # ---- PointHead ----
    def _pointing(self, goal: Any) -> None:
        """Refuse a pointing frame / axis the head cannot honour (InputRejected)."""
        s = self.server
        frame = goal.pointing_frame
        axis = np.array([goal.pointing_axis.x, goal.pointing_axis.y, goal.pointing_axis.z], dtype=np.float64)
        cams = {"", "head_center", "eye", "eye_right", "eye_left", "camera"} | set(s.frames.aliases)
        if frame not in cams:
            raise s._reject("pointing", f"pointing_frame {frame!r} is not a camera frame of the head; allowed: "
                            f"{sorted(cams - {''})} (or empty: the gaze)")
        n = float(np.linalg.norm(axis))
        if not np.all(np.isfinite(axis)):
            raise s._reject("non_finite", "pointing_axis is not finite")
        if n > 0 and np.linalg.norm(axis / n - np.array([0.0, 0.0, 1.0])) > 1e-6:
            raise s._reject("pointing", f"pointing_axis {axis.tolist()} is not the optical axis (0, 0, 1) of "
                            f"{frame or 'the gaze'}; gazectl points the cameras' optical axes only")

    def _on_goal(self, goal: Any) -> Any:
        s = self.server
        try:
            self._pointing(goal)
            p = goal.target.point
            s.resolve([p.x, p.y, p.z], goal.target.header.frame_id)
            if s.controller.state != "active":
                raise s._reject("inactive", f"a PointHead goal while the controller is {s.controller.state}")
            d = goal.min_duration.sec + 1e-9 * goal.min_duration.nanosec
            if not (math.isfinite(goal.max_velocity) and goal.max_velocity >= 0) or d < 0:
                raise s._reject("value", f"max_velocity must be >= 0 and min_duration >= 0, got "
                                f"{goal.max_velocity} and {d}")
        except InputRejected as e:
            self.node.get_logger().warn(f"PointHead goal refused: {e}")
            return self._GoalResponse.REJECT
        return self._GoalResponse.ACCEPT

    def _angle_error(self, frame: str, target: np.ndarray) -> float:
        s = self.server
        with s._lock:
            latest = s._latest
        if latest is None:
            return math.nan
        fk = s.head.fk(s.controller.to_control(latest[0]))
        key = s.frames.aliases.get(frame, frame)
        # the gaze (no frame): each eye's optical axis to THIS goal's target, the worse one (not the
        # controller's own error, which is about its current target until the goal's look is applied)
        keys = [k for k in ("eye", "eye_right", "eye_left", "camera") if k in fk] if key in ("", "gaze") else [key]

        return max(angle_between(fk[k][:3, 2], target - fk[k][:3, 3]) for k in keys)

    async def _execute(self, gh: Any) -> Any:
        PointHead = self._m["PointHead"]
        s = self.server
        goal = gh.request
        with self._goal_lock:
            self._goal_id += 1
            me = self._goal_id
        p = goal.target.point
        try:
            target = s.resolve([p.x, p.y, p.z], goal.target.header.frame_id)
        except InputRejected as e:
            self.node.get_logger().warn(f"PointHead: {e}")
            gh.abort()
            return PointHead.Result()
        start_fix = s.controller.fixation_point()
        origin = s.head.fk(s.controller.to_control(s.controller.measured_q))["head_center"][:3, 3]
        T = goal.min_duration.sec + 1e-9 * goal.min_duration.nanosec
        if start_fix is not None and goal.max_velocity > 0:
            a, b = start_fix - origin, target - origin
            ang = math.acos(max(-1.0, min(1.0, float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b))))))
            T = max(T, 1.875 * ang / goal.max_velocity)  # the min-jerk path's peak speed is 1.875 x its mean
        t0 = time.monotonic()
        fb = PointHead.Feedback()
        last_fb = 0.0
        deadline = t0 + T + 10.0
        final_posted = False
        try:
            while True:
                now = time.monotonic()
                if self._goal_id != me:
                    gh.abort()
                    return PointHead.Result()
                if gh.is_cancel_requested:
                    s.stop()
                    gh.canceled()
                    return PointHead.Result()
                if s.controller.state != "active" or not s._comm_ok or now > deadline:
                    self.node.get_logger().warn(f"PointHead aborted: controller {s.controller.state}, "
                                                f"comm {'ok' if s._comm_ok else 'lost'}")
                    gh.abort()
                    return PointHead.Result()
                ramp = T > 0 and start_fix is not None and now - t0 < T
                if ramp:
                    x = (now - t0) / T
                    sm = x * x * x * (10 - 15 * x + 6 * x * x)
                    a, b = start_fix - origin, target - origin
                    r = (1 - sm) * np.linalg.norm(a) + sm * np.linalg.norm(b)
                    s.look_at_point(origin + r * _slerp(a, b, sm))
                elif not final_posted:
                    s.look_at_point(target)
                    final_posted = True
                if now - last_fb >= 0.05:
                    fb.pointing_angle_error = float(self._angle_error(goal.pointing_frame, target))
                    gh.publish_feedback(fb)
                    last_fb = now
                if final_posted and s.wait_motion_done(0.0):
                    err = float(self._angle_error(goal.pointing_frame, target))
                    fb.pointing_angle_error = err
                    gh.publish_feedback(fb)
                    c = s.controller  # out of reach: the IK's own best posture within the limits misses it
                    reach = max(c.gaze_errors(c.goal.q)) if c.has_target else math.inf
                    if not reach <= s.options.gaze_tolerance:
                        self.node.get_logger().warn(
                            f"PointHead aborted: out of reach: the best posture within the limits looks "
                            f"{math.degrees(reach):.3g} deg off the target (gaze_tolerance "
                            f"{math.degrees(s.options.gaze_tolerance):.3g} deg); the head is at rest there")
                        gh.abort()
                        return PointHead.Result()
                    gh.succeed()
                    return PointHead.Result()
                await _Yield()  # resumed at the action node's next wake-up (its 200 Hz timer)
        except (InputRejected, RuntimeError) as e:
            self.node.get_logger().warn(f"PointHead aborted: {e}")
            gh.abort()
            return PointHead.Result()

    # ---- out ----
    def _command(self, c: Command) -> None:
        if self.command_type == "forward":
            m = self._m["Float64MultiArray"]()
            m.data = c.values.tolist()
        else:
            m = self._m["JointTrajectory"]()
            _stamp(m.header.stamp, c.stamp)
            m.joint_names = list(c.names)
            pt = self._m["JointTrajectoryPoint"]()
            pt.positions, pt.velocities = c.q_ref.tolist(), c.qd_ref.tolist()
            pt.time_from_start.nanosec = int(1e9 / self.server.rate)
            m.points = [pt]
        self._pub_cmd.publish(m)

    def _state(self, st: ServeState) -> None:
        M = self._m
        ref = M["JointState"]()
        _stamp(ref.header.stamp, st.stamp)
        ref.name, ref.position, ref.velocity = list(st.names), st.q_ref.tolist(), st.qd_ref.tolist()
        self._pub_ref.publish(ref)
        if st.fixation_point is not None:
            f = M["PointStamped"]()
            f.header.frame_id = self.base_frame
            _stamp(f.header.stamp, st.stamp)
            f.point.x, f.point.y, f.point.z = (float(v) for v in st.fixation_point)
            self._pub_fix.publish(f)
        for k, T in st.poses.items():
            pub = self._pub_head if k == "head_center" else self._pub_eyes.get(k)
            if pub is not None:
                pub.publish(_pose_msg(M["PoseStamped"], T, self.base_frame, st.stamp))
        m = M["String"]()
        m.data = json.dumps(_finite(st.to_dict()))
        self._pub_state.publish(m)

    def _event(self, e: Event) -> None:
        m = self._m["String"]()
        m.data = json.dumps(_finite(e.to_dict()))
        self._pub_event.publish(m)

    def close(self) -> None:
        for lst, cb in ((self.server._on_command, self._command), (self.server._on_state, self._state),
                        (self.server._on_event, self._event)):
            if cb in lst:
                lst.remove(cb)
        self._action.destroy()
        self._rpc_pool.shutdown(wait=False, cancel_futures=True)




def _spin(rclpy: Any, node: Any) -> Any:
    """A SingleThreadedExecutor spinning ``node`` on a thread of its own."""
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor()
    ex.add_node(node)
    t = threading.Thread(target=ex.spin, name=f"ros-{node.get_name()}", daemon=True)
    t.start()
    ex._gazectl_thread = t
    return ex


def _stop(rclpy: Any, executors: Any, nodes: Any) -> None:
    """Shut the executors down, wait for their threads, destroy the nodes, then rclpy."""
    for e in executors:
        e.shutdown(timeout_sec=2.0)
        e._gazectl_thread.join(timeout=2.0)
    for n in nodes:
        n.destroy_node()
    rclpy.try_shutdown()


def _init(rclpy: Any) -> None:
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)


def serve_ros(args: Any) -> int:
    """``gazectl serve --transport ros``: the node; the head from ``--head`` or, with ``--head
    description``, from the ``robot_description`` parameter or topic whenever it comes."""
    from .process import names_arg as _names, profile_config as _config, run_until_stopped as _run_until_stopped
    from .setup import served_head, served_head_from_urdf

    rclpy = _import_rclpy()
    from std_msgs.msg import String
    from rclpy.qos import DurabilityPolicy, QoSProfile

    _init(rclpy)
    node = rclpy.create_node(args.node_name)
    action_node = rclpy.create_node(args.node_name + "_actions")
    holder: Dict[str, Any] = {}
    lock = threading.Lock()

    def build(sh: Any) -> None:
        with lock:
            if "server" in holder:
                return
            server = GazeServer(sh.head, _config(args.profile, args.delay, args.encoder_counts), actuator=args.actuator, rate=args.rate,
                                joint_names=_names(args.joint_names) or sh.joint_names, comm_timeout=args.comm_timeout,
                                frames=sh.frames, state_every=args.state_every, hold_rate=args.hold_rate)
            holder["front"] = RosFront(server, node, args.command_topic, args.command_type, action_node=action_node)
            holder["server"] = server.start()
            print(f"ready ros {node.get_fully_qualified_name()} head={sh.source} joints={','.join(server.joint_names)}",
                  flush=True)

    def from_description(text: str) -> None:
        try:
            build(served_head_from_urdf(text))
        except (ValueError, OSError) as e:
            node.get_logger().error(f"robot_description refused: {e}")

    if args.head == "description":
        node.declare_parameter("robot_description", "")
        text = node.get_parameter("robot_description").value
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(String, "/robot_description", lambda m: from_description(m.data), latched)
        if text:
            from_description(text)
        else:
            print(f"waiting for robot_description ({node.get_fully_qualified_name()})", flush=True)
    else:
        build(served_head(args.head))
    ex, ex_action = _spin(rclpy, node), _spin(rclpy, action_node)

    def stats() -> Dict[str, Any]:
        return holder["server"].stats() if "server" in holder else {"server": "never built (no robot_description)"}

    def close() -> None:
        if "server" in holder:
            holder["server"].close()
            holder["front"].close()
        _stop(rclpy, (ex, ex_action), (node, action_node))

    return _run_until_stopped(args.duration, stats, args.stats, [close])


class RosRobot:
    """A robot (:class:`gazectl.serve.sim_robot.SimRobot`) on ROS 2: publishes ``/joint_states`` and
    ``/sim/true_joint_states``, takes the commands (Float64MultiArray in joint order, or a
    JointTrajectory whose stamp is the state it was computed from)."""

    def __init__(self, robot: Any, command_topic: str = "/head_controller/commands", command_type: str = "forward",
                 description: Optional[str] = None) -> None:
        rclpy = _import_rclpy()
        from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray, String
        from trajectory_msgs.msg import JointTrajectory

        _init(rclpy)
        self._rclpy = rclpy
        self.robot = robot
        self.node = rclpy.create_node("sim_robot")
        self._JS = JointState
        self._pub = self.node.create_publisher(JointState, "/joint_states", qos_profile_sensor_data)
        self._truth = self.node.create_publisher(JointState, "/sim/true_joint_states", QoSProfile(depth=10))
        if command_type == "forward":
            self.node.create_subscription(Float64MultiArray, command_topic, lambda m: robot.command(m.data),
                                          QoSProfile(depth=10))
        else:
            self.node.create_subscription(JointTrajectory, command_topic, self._on_trajectory, QoSProfile(depth=10))
        if description:
            latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
            self._desc = self.node.create_publisher(String, "/robot_description", latched)
            self._desc.publish(String(data=description))
        robot.publish_state = self._state
        robot.publish_truth = lambda names, q, stamp: self._publish(self._truth, names, q, None, stamp)
        self._ex = _spin(rclpy, self.node)

    def _publish(self, pub: Any, names: Any, q: Any, qd: Any, stamp: float) -> None:
        m = self._JS()
        _stamp(m.header.stamp, stamp)
        m.name, m.position = list(names), q.tolist()
        if qd is not None:
            m.velocity = qd.tolist()
        pub.publish(m)

    def _state(self, names: Any, q: Any, qd: Any, stamp: float) -> None:
        self._publish(self._pub, names, q, qd, stamp)

    def _on_trajectory(self, m: Any) -> None:
        if not m.points:
            self.robot.dropped += 1
            return
        pt = m.points[0]
        self.robot.command(pt.positions, m.joint_names, ros_time(m.header.stamp), pt.velocities or None)

    def close(self) -> None:
        _stop(self._rclpy, (self._ex,), (self.node,))
