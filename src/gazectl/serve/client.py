"""Clients of ``gazectl serve`` for Python programs (and the project's end-to-end drills): the
IGazeControl calls as methods, the state and the events as they arrive.

* :class:`ZenohClient` — the Zenoh front's queryable RPC and its topics.
* :class:`RosClient` — an rclpy node with a ``control_msgs/action/PointHead`` client, the streamed
  target, the JSON RPC topics and the events; what an unchanged ROS program would use.

Both keep the newest message of every topic they listen to (``latest``), every event
(``events``) and the last states as they arrived (``states``: (arrival time, state), the newest
``STATE_LOG`` of them); ``truth`` is the simulated robot's ground truth when one publishes it.
"""

from __future__ import annotations

import collections
import itertools
import json
import math
import threading
import time
from typing import Any, Dict, List, Optional, Sequence

from .zenoh_front import DEFAULT_LISTEN, DEFAULT_PREFIX, dumps, open_session

__all__ = ["ZenohClient", "RosClient", "CallFailed", "STATE_LOG"]

#: How many of the newest states a client keeps in ``states``.
STATE_LOG: int = 4096


class CallFailed(RuntimeError):
    """The server refused a call: ``reason`` and the server's message."""

    def __init__(self, method: str, reply: Dict[str, Any]) -> None:
        super().__init__(f"{method}: {reply.get('error')} ({reply.get('reason')})")
        self.reason = reply.get("reason")
        self.reply = reply


class _Listener:
    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.latest: Dict[str, Any] = {}
        self.events: List[Dict[str, Any]] = []
        self.truth_log: List[tuple] = []
        self.states: collections.deque = collections.deque(maxlen=STATE_LOG)

    def _keep(self, what: str, value: Any) -> None:
        with self.lock:
            self.latest[what] = value
            if what == "events":
                self.events.append(value)
            elif what == "truth":
                self.truth_log.append((time.time(), value))
            elif what == "state":
                self.states.append((time.time(), value))

    def first_state(self, since: float, timeout: float, condition: Any = None) -> Optional[Dict[str, Any]]:
        """The first state kept whose measurement ``stamp`` is after ``since`` [s, wall] (and for which
        ``condition(state)`` holds), waiting up to ``timeout`` [s] for one; None if none came."""
        end = time.time() + timeout
        while True:
            with self.lock:
                for _, st in self.states:
                    if st.get("stamp", 0.0) > since and (condition is None or condition(st)):
                        return st
            if time.time() >= end:
                return None
            time.sleep(0.005)

    def event_kinds(self, since: float = 0.0) -> List[str]:
        with self.lock:
            return [e["kind"] for e in self.events if e["time"] >= since]

    def wait_event(self, kind: str, since: float, timeout: float) -> Optional[Dict[str, Any]]:
        end = time.time() + timeout
        while time.time() < end:
            with self.lock:
                for e in self.events:
                    if e["kind"] == kind and e["time"] >= since:
                        return e
            time.sleep(0.005)
        return None

    def truth(self) -> Optional[List[float]]:
        with self.lock:
            t = self.latest.get("truth")
        return None if t is None else list(t)

    def wait_for(self, what: str, timeout: float) -> bool:
        end = time.time() + timeout
        while time.time() < end:
            with self.lock:
                if what in self.latest:
                    return True
            time.sleep(0.01)
        return False


class ZenohClient(_Listener):
    """A client of the Zenoh front: ``call(method, **args)`` (raises :class:`CallFailed` on a
    refusal), ``target(point, frame)`` streams a target, ``joint_state(...)`` publishes as a robot
    would (for tests of the server's input checks)."""

    def __init__(self, prefix: str = DEFAULT_PREFIX, connect: Sequence[str] = DEFAULT_LISTEN) -> None:
        super().__init__()
        self.prefix = prefix.rstrip("/")
        self.session = open_session((), connect)
        p = self.prefix
        self._subs = [self.session.declare_subscriber(f"{p}/{k}", self._cb(k)) for k in ("state", "events", "commands")]
        self._subs.append(self.session.declare_subscriber(f"{p}/truth", self._truth_cb))
        self._target = self.session.declare_publisher(f"{p}/target")
        self._js = self.session.declare_publisher(f"{p}/joint_states")

    def _cb(self, what: str) -> Any:
        return lambda sample: self._keep(what, json.loads(sample.payload.to_bytes()))

    def _truth_cb(self, sample: Any) -> None:
        self._keep("truth", json.loads(sample.payload.to_bytes())["position"])

    def call(self, method: str, timeout: float = 15.0, **args: Any) -> Any:
        replies = list(self.session.get(f"{self.prefix}/rpc/{method}", payload=dumps(args), timeout=timeout))
        if not replies or replies[0].ok is None:
            raise TimeoutError(f"{method}: no reply from {self.prefix}/rpc within {timeout} s")
        reply = json.loads(replies[0].ok.payload.to_bytes())
        if not reply.get("ok"):
            raise CallFailed(method, reply)
        return reply.get("result")

    def target(self, point: Sequence[float], frame: str = "") -> None:
        self._target.put(dumps({"point": [float(v) for v in point], "frame": frame}))

    def joint_state(self, names: Sequence[str], position: Sequence[float], stamp: Optional[float] = None) -> None:
        self._js.put(json.dumps({"name": list(names), "position": [float(v) for v in position],
                                 "stamp": time.time() if stamp is None else stamp}).encode())

    def close(self) -> None:
        for s in self._subs + [self._target, self._js]:
            try:
                s.undeclare()
            except Exception:  # noqa: BLE001
                pass
        self.session.close()


class RosClient(_Listener):
    """A ROS 2 client of the ROS front (its node ``server_node``, default ``/gaze_controller``):
    :meth:`point_head` (a PointHead goal to its result), :meth:`target` (a PointStamped),
    :meth:`call` (the JSON RPC), :meth:`trigger` (the Trigger services)."""

    def __init__(self, server_node: str = "/gaze_controller", name: str = "gazectl_client") -> None:
        super().__init__()
        import rclpy
        from control_msgs.action import PointHead
        from geometry_msgs.msg import PointStamped
        from rclpy.action import ActionClient
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String
        from std_srvs.srv import Trigger

        if not rclpy.ok():
            rclpy.init()
        self._rclpy = rclpy
        self.node = rclpy.create_node(name)
        self.PointHead, self.PointStamped, self.JointState, self.String = PointHead, PointStamped, JointState, String
        ns = server_node.rstrip("/")
        self.ns = ns
        self.action = ActionClient(self.node, PointHead, f"{ns}/point_head")
        q = QoSProfile(depth=100)
        self.node.create_subscription(String, f"{ns}/events", lambda m: self._keep("events", json.loads(m.data)), q)
        self.node.create_subscription(String, f"{ns}/state", lambda m: self._keep("state", json.loads(m.data)), q)
        self.node.create_subscription(String, f"{ns}/rpc/reply", self._on_reply, q)
        self.node.create_subscription(JointState, "/sim/true_joint_states", lambda m: self._keep("truth", list(m.position)), q)
        self._target = self.node.create_publisher(PointStamped, f"{ns}/target_point", q)
        self._rpc = self.node.create_publisher(String, f"{ns}/rpc/request", q)
        self._js = self.node.create_publisher(JointState, "/joint_states", q)
        self._triggers = {k: self.node.create_client(Trigger, f"{ns}/{k}") for k in ("activate", "deactivate", "reset", "stop")}
        self._Trigger = Trigger
        self._replies: Dict[Any, Dict[str, Any]] = {}
        self._ids = itertools.count()
        self._ex = SingleThreadedExecutor()
        self._ex.add_node(self.node)
        self._thread = threading.Thread(target=self._ex.spin, daemon=True)
        self._thread.start()

    def _on_reply(self, m: Any) -> None:
        r = json.loads(m.data)
        with self.lock:
            self._replies[r.get("id")] = r

    def _wait(self, future: Any, timeout: float) -> Any:
        end = time.time() + timeout
        while not future.done():
            if time.time() > end:
                raise TimeoutError(f"no answer within {timeout} s")
            time.sleep(0.002)
        return future.result()

    def wait_for_server(self, timeout: float = 10.0) -> bool:
        return bool(self.action.wait_for_server(timeout_sec=timeout))

    def point_head(self, point: Sequence[float], frame: str = "", pointing_frame: str = "", axis: Sequence[float] = (0, 0, 1),
                   min_duration: float = 0.0, max_velocity: float = 0.0, timeout: float = 20.0,
                   cancel_after: Optional[float] = None) -> Dict[str, Any]:
        """Send a PointHead goal and wait for its result: ``{"accepted", "status", "time", "feedback"}``
        (status: action_msgs/GoalStatus: 4 succeeded, 5 canceled, 6 aborted); ``cancel_after`` [s]:
        ask to cancel it that long after it was accepted."""
        g = self.PointHead.Goal()
        g.target.header.frame_id = frame
        g.target.point.x, g.target.point.y, g.target.point.z = (float(v) for v in point)
        g.pointing_axis.x, g.pointing_axis.y, g.pointing_axis.z = (float(v) for v in axis)
        g.pointing_frame = pointing_frame
        sec = int(math.floor(min_duration))
        g.min_duration.sec, g.min_duration.nanosec = sec, int((min_duration - sec) * 1e9)
        g.max_velocity = float(max_velocity)
        feedback: List[float] = []
        t0 = time.time()
        gh = self._wait(self.action.send_goal_async(g, feedback_callback=lambda f: feedback.append(
            f.feedback.pointing_angle_error)), timeout)
        if not gh.accepted:
            return {"accepted": False, "status": None, "time": time.time() - t0, "feedback": feedback}
        if cancel_after is not None:
            time.sleep(cancel_after)
            self._wait(gh.cancel_goal_async(), timeout)
        res = self._wait(gh.get_result_async(), timeout)
        return {"accepted": True, "status": int(res.status), "time": time.time() - t0, "feedback": feedback}

    def target(self, point: Sequence[float], frame: str = "") -> None:
        self._matched(self._target)
        m = self.PointStamped()
        m.header.frame_id = frame
        m.point.x, m.point.y, m.point.z = (float(v) for v in point)
        self._target.publish(m)

    def joint_state(self, names: Sequence[str], position: Sequence[float]) -> None:
        m = self.JointState()
        m.name, m.position = list(names), [float(v) for v in position]
        self._js.publish(m)

    def _matched(self, pub: Any, timeout: float = 5.0) -> None:
        """A topic message is lost before discovery matched the server's subscription: wait for it."""
        end = time.time() + timeout
        while pub.get_subscription_count() < 1:
            if time.time() > end:
                raise TimeoutError(f"no subscriber on {pub.topic_name} within {timeout} s (is gazectl serve running?)")
            time.sleep(0.01)

    def call(self, method: str, timeout: float = 15.0, **args: Any) -> Any:
        self._matched(self._rpc)
        rid = next(self._ids)
        self._rpc.publish(self.String(data=dumps({"id": rid, "method": method, "args": args}).decode()))
        end = time.time() + timeout
        while time.time() < end:
            with self.lock:
                r = self._replies.pop(rid, None)
            if r is not None:
                if not r.get("ok"):
                    raise CallFailed(method, r)
                return r.get("result")
            time.sleep(0.002)
        raise TimeoutError(f"{method}: no reply on {self.ns}/rpc/reply within {timeout} s")

    def set_parameters(self, timeout: float = 5.0, **values: Any) -> List[tuple]:
        """Set the server node's parameters; one (successful, reason) per parameter."""
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient

        pc = AsyncParameterClient(self.node, self.ns)
        if not pc.wait_for_services(timeout_sec=timeout):
            raise TimeoutError(f"{self.ns}'s parameter services are not up")
        r = self._wait(pc.set_parameters([Parameter(k, value=v) for k, v in values.items()]), timeout)
        return [(bool(x.successful), x.reason) for x in r.results]

    def get_parameters(self, names: Sequence[str], timeout: float = 5.0) -> List[Any]:
        from rclpy.parameter import parameter_value_to_python
        from rclpy.parameter_client import AsyncParameterClient

        pc = AsyncParameterClient(self.node, self.ns)
        pc.wait_for_services(timeout_sec=timeout)
        r = self._wait(pc.get_parameters(list(names)), timeout)
        return [parameter_value_to_python(v) for v in r.values]

    def trigger(self, name: str, timeout: float = 5.0) -> Any:
        c = self._triggers[name]
        if not c.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"{self.ns}/{name} is not served")
        r = self._wait(c.call_async(self._Trigger.Request()), timeout)
        return bool(r.success), r.message

    def close(self) -> None:
        self._ex.shutdown(timeout_sec=2.0)
        self._thread.join(timeout=2.0)
        self.node.destroy_node()
        self._rclpy.try_shutdown()
