"""The Zenoh front of ``gazectl serve`` (``pip install "gazectl[zenoh]"``).

Key expressions under a prefix (default ``gazectl/head``); every payload is UTF-8 JSON:

==============================  =========  ==========================================================
key                             direction  payload
==============================  =========  ==========================================================
``<prefix>/joint_states``       in         ``{"name": [...], "position": [...], "velocity": [...], "stamp": s}``
``<prefix>/target``             in         ``{"point": [x, y, z], "frame": ""}`` (a streamed target)
``<prefix>/gyro``               in         ``{"omega": [wx, wy, wz]}`` [rad/s, base frame]
``<prefix>/commands``           out        ``{"stamp", "time", "actuator", "name", "values", "q_ref", "qd_ref", "hold"}``
``<prefix>/state``              out        :meth:`gazectl.serve.ServeState.to_dict`
``<prefix>/events``             out        ``{"kind", "time", "message", "data"}``
``<prefix>/rpc/<method>``       query      the method's keyword arguments -> ``{"ok": true, "result": ...}`` or
                                           ``{"ok": false, "error": "...", "reason": "..."}``
==============================  =========  ==========================================================

The methods are :data:`gazectl.serve.rpc.METHODS`. The server's session is a Zenoh router listening
on ``tcp/127.0.0.1:7447`` by default, multicast scouting off: the robot and the clients connect to
it in client mode, and nothing outside the host reaches it unless ``listen`` (or ``connect``) says
otherwise (``--listen tcp/0.0.0.0:7447`` opens it). A listen port in use is an error that names it.
"""

from __future__ import annotations

import json
import math
from typing import Any, Optional, Sequence

from .core import GazeServer
from .types import Command, Event, InputRejected, ServeState
from .rpc import call

__all__ = ["ZenohFront", "ZenohRobot", "zenoh_config", "open_session", "DEFAULT_LISTEN", "DEFAULT_PREFIX"]

DEFAULT_LISTEN = ("tcp/127.0.0.1:7447",)
DEFAULT_PREFIX = "gazectl/head"


def _import_zenoh() -> Any:
    try:
        import zenoh
    except ImportError:
        raise ImportError('the Zenoh front needs eclipse-zenoh: pip install "gazectl[zenoh]"') from None
    return zenoh


def zenoh_config(listen: Sequence[str] = (), connect: Sequence[str] = (), mode: str = "client") -> Any:
    """A configuration: ``mode`` ("router" for the server, which routes between the robot and its
    clients; "client" for those, which connect to it), these endpoints, multicast scouting off
    (loopback only by default)."""
    zenoh = _import_zenoh()
    c = zenoh.Config()
    c.insert_json5("mode", json.dumps(mode))
    c.insert_json5("scouting/multicast/enabled", "false")
    if listen:
        c.insert_json5("listen/endpoints", json.dumps(list(listen)))
    if connect:
        c.insert_json5("connect/endpoints", json.dumps(list(connect)))
    return c


def open_session(listen: Sequence[str] = (), connect: Sequence[str] = (), mode: str = "client") -> Any:
    zenoh = _import_zenoh()
    try:
        return zenoh.open(zenoh_config(listen, connect, mode))
    except Exception as e:  # noqa: BLE001 (zenoh.ZError)
        what = str(e)
        if "in use" in what:
            raise OSError(f"Zenoh cannot listen on {', '.join(listen)}: the port is in use (another gazectl serve?); "
                          f"choose another with --listen tcp/127.0.0.1:PORT") from None
        raise OSError(f"Zenoh cannot open a session (listen {list(listen)}, connect {list(connect)}): {what}") from None


def _finite(x: Any) -> Any:
    """JSON has no NaN: non-finite numbers go out as null."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


def dumps(x: Any) -> bytes:
    return json.dumps(_finite(x), allow_nan=False).encode()


class ZenohFront:
    """Serves a :class:`GazeServer` over Zenoh (module docstring); ``close()`` undeclares everything."""

    def __init__(self, server: GazeServer, prefix: str = DEFAULT_PREFIX, listen: Sequence[str] = DEFAULT_LISTEN,
                 connect: Sequence[str] = (), session: Optional[Any] = None) -> None:
        self.server = server
        self.prefix = prefix.rstrip("/")
        self._own = session is None
        self.session = open_session(listen, connect, "router") if session is None else session
        p = self.prefix
        s = self.session
        self._pub_cmd = s.declare_publisher(f"{p}/commands")
        self._pub_state = s.declare_publisher(f"{p}/state")
        self._pub_event = s.declare_publisher(f"{p}/events")
        self._subs = [s.declare_subscriber(f"{p}/joint_states", self._on_joint_state),
                      s.declare_subscriber(f"{p}/target", self._on_target),
                      s.declare_subscriber(f"{p}/gyro", self._on_gyro)]
        self._rpc = s.declare_queryable(f"{p}/rpc/*", self._on_query)
        server.on_command(self._command)
        server.on_state(self._state)
        server.on_event(self._event)

    # ---- in ----
    @staticmethod
    def _json(sample: Any) -> Any:
        return json.loads(sample.payload.to_bytes())

    def _on_joint_state(self, sample: Any) -> None:
        try:
            m = self._json(sample)
            self.server.joint_state(m["name"], m["position"], m.get("velocity"), m.get("stamp"))
        except InputRejected:
            pass  # counted and published as a "rejected" event by the server
        except (ValueError, KeyError, TypeError) as e:
            self.server._reject("malformed", f"{self.prefix}/joint_states: malformed message ({type(e).__name__}: {e})")

    def _on_target(self, sample: Any) -> None:
        try:
            m = self._json(sample)
            call(self.server, "look_at_point", {"point": m["point"], "frame": m.get("frame", "")})
        except InputRejected:
            pass
        except (ValueError, KeyError, TypeError) as e:
            self.server._reject("malformed", f"{self.prefix}/target: malformed message ({type(e).__name__}: {e})")

    def _on_gyro(self, sample: Any) -> None:
        try:
            self.server.gyro(self._json(sample)["omega"])
        except InputRejected:
            pass
        except (ValueError, KeyError, TypeError) as e:
            self.server._reject("malformed", f"{self.prefix}/gyro: malformed message ({type(e).__name__}: {e})")

    def _on_query(self, query: Any) -> None:
        method = str(query.key_expr).rsplit("/", 1)[-1]
        try:
            args = json.loads(query.payload.to_bytes()) if query.payload is not None else {}
            if not isinstance(args, dict):
                raise TypeError(f"the arguments must be a JSON object, got {type(args).__name__}")
            out = {"ok": True, "result": call(self.server, method, args)}
        except InputRejected as e:
            out = {"ok": False, "error": str(e), "reason": e.reason}
        except (ValueError, KeyError, TypeError, RuntimeError) as e:
            out = {"ok": False, "error": str(e).strip("'\""), "reason": type(e).__name__}
        query.reply(query.key_expr, dumps(out))

    # ---- out ----
    def _command(self, c: Command) -> None:
        self._pub_cmd.put(dumps({"stamp": c.stamp, "time": c.time, "actuator": c.actuator, "name": list(c.names),
                                 "values": c.values.tolist(), "q_ref": c.q_ref.tolist(), "qd_ref": c.qd_ref.tolist(),
                                 "hold": c.hold}))

    def _state(self, st: ServeState) -> None:
        self._pub_state.put(dumps(st.to_dict()))

    def _event(self, e: Event) -> None:
        self._pub_event.put(dumps(e.to_dict()))

    def close(self) -> None:
        for cb_list, cb in ((self.server._on_command, self._command), (self.server._on_state, self._state),
                            (self.server._on_event, self._event)):
            if cb in cb_list:
                cb_list.remove(cb)
        for x in self._subs + [self._rpc, self._pub_cmd, self._pub_state, self._pub_event]:
            try:
                x.undeclare()
            except Exception:  # noqa: BLE001
                pass
        if self._own:
            self.session.close()


class ZenohRobot:
    """A robot (:class:`gazectl.serve.sim_robot.SimRobot`) on Zenoh: publishes ``<prefix>/joint_states``
    and ``<prefix>/truth``, takes ``<prefix>/commands``."""

    def __init__(self, robot: Any, prefix: str = DEFAULT_PREFIX, connect: Sequence[str] = DEFAULT_LISTEN,
                 listen: Sequence[str] = ()) -> None:
        self.robot = robot
        p = prefix.rstrip("/")
        self.session = open_session(listen, connect)
        self._pub = self.session.declare_publisher(f"{p}/joint_states")
        self._truth = self.session.declare_publisher(f"{p}/truth")
        self._sub = self.session.declare_subscriber(f"{p}/commands", self._on_command)
        robot.publish_state = self._state
        robot.publish_truth = lambda names, q, stamp: self._truth.put(
            dumps({"name": list(names), "position": q.tolist(), "stamp": stamp}))

    def _state(self, names: Sequence[str], q: Any, qd: Any, stamp: float) -> None:
        self._pub.put(dumps({"name": list(names), "position": q.tolist(), "velocity": qd.tolist(), "stamp": stamp}))

    def _on_command(self, sample: Any) -> None:
        try:
            m = json.loads(sample.payload.to_bytes())
            qd = m.get("qd_ref") if m.get("actuator") == "position" else None
            self.robot.command(m["values"], m.get("name"), m.get("stamp"), qd)
        except (ValueError, KeyError, TypeError):
            self.robot.dropped += 1

    def close(self) -> None:
        for x in (self._sub, self._pub, self._truth):
            try:
                x.undeclare()
            except Exception:  # noqa: BLE001
                pass
        self.session.close()
