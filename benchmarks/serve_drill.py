"""An end-to-end drill of ``gazectl serve``: the simulated robot (``gazectl sim-robot``: the MuJoCo
plant on position servos with its realistic flaws, in real time, in its own process) and the server
(``gazectl serve``, another process) talking over ROS 2 or Zenoh, and this process as the client
(PointHead goals over ROS 2; the ``look_at_point_sync`` call over Zenoh), judging the gaze by the
plant's ground truth.

    python benchmarks/serve_drill.py < request.json > result.json

The request (JSON on stdin; every key optional): ``transport`` ("ros" | "zenoh"), ``goals`` (how
many seeded random targets in a row), ``seed``, ``robot_rate`` [Hz], ``server_rate`` [Hz],
``flaws`` (sim-robot's --flaws), ``command_type`` ("forward" | "trajectory"; ros), ``pursuit``
(seconds of a streamed circling target), ``stall`` (freeze the robot for 0.5 s), ``restart`` (kill
the robot, start it again from another posture), ``cancel`` (ros: a goal canceled on its way), ``malformed`` (NaN target, unknown frame, wrong
joint names, a goal while inactive), ``comm_timeout`` [s], ``port`` (zenoh), ``echo`` (seconds: the
robot against ``serve_echo.py`` instead of the server, the transport's own round trip), ``actuator``
(both processes' --actuator: "position", "velocity" or "torque"), ``profile`` and ``delay`` [s] (the
server's --profile and --delay, e.g. a torque-driven robot with ``"profile": "observed", "delay": 0.005``),
``encoder_counts`` (the server's --encoder-counts: the robot's counts per turn, 4096 on the realistic preset; default 0).

As root, run it inside ``unshare -n`` (loopback only): the tests and ``bench_serve.py`` do.
Everything measured goes to stdout as one JSON object. Units: seconds, radians (``*_deg``: degrees).
"""

from __future__ import annotations

import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np

HEAD = "icub"


def _log(*a: Any) -> None:
    print(*a, file=sys.stderr, flush=True)


class Proc:
    """A gazectl process; ``ready`` waits for its 'ready' line."""

    def __init__(self, args: List[str], env: Dict[str, str]) -> None:
        self.p = subprocess.Popen([sys.executable, "-m", "gazectl.cli"] + args, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True, env=env)
        self.args = args

    def ready(self, timeout: float = 30.0) -> str:
        import selectors

        sel = selectors.DefaultSelector()
        sel.register(self.p.stdout, selectors.EVENT_READ)
        end = time.time() + timeout
        while time.time() < end:
            if self.p.poll() is not None:
                raise RuntimeError(f"{self.args[0]} exited ({self.p.returncode}): {self.p.stderr.read()[-2000:]}")
            if sel.select(timeout=0.1):
                line = self.p.stdout.readline()
                if line.startswith("ready"):
                    return line.strip()
        raise TimeoutError(f"{self.args[0]} not ready within {timeout} s")

    def stop(self, timeout: float = 15.0) -> Optional[Dict[str, Any]]:
        """SIGINT, then its statistics (the last JSON line it printed)."""
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGINT)
        try:
            out, err = self.p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.p.kill()
            out, err = self.p.communicate()
        lines = [ln for ln in out.splitlines() if ln.startswith("{")]
        if self.p.returncode not in (0, -2):
            _log(f"{self.args[0]} ended with {self.p.returncode}: {err[-2000:]}")
        return json.loads(lines[-1]) if lines else None


def true_error(head: Any, q: Any, target: np.ndarray) -> float:
    """The angle between the eye's optical axis at the true posture q and the target [rad]."""
    o, d = head.gaze_ray(np.asarray(q, dtype=np.float64))
    v = target - o
    return math.atan2(float(np.linalg.norm(np.cross(d, v))), float(np.dot(d, v)))


def random_targets(head: Any, n: int, seed: int) -> List[np.ndarray]:
    """Reachable targets ahead: azimuth within 25 deg, elevation -15..20 deg, 0.5-1.5 m from the face."""
    rng = np.random.default_rng(seed)
    T = head.fk(np.zeros(5))["head_center"]
    out = []
    for _ in range(n):
        az, el, r = math.radians(rng.uniform(-25, 25)), math.radians(rng.uniform(-15, 20)), rng.uniform(0.5, 1.5)
        d_face = np.array([math.sin(az) * math.cos(el), -math.sin(el), math.cos(az) * math.cos(el)])  # face: z fwd, x right, y down
        out.append(T[:3, 3] + T[:3, :3] @ (r * d_face))
    return out


def _after(client: Any, head: Any, target: np.ndarray, window: float) -> Dict[str, float]:
    """The true gaze error now and its mean over the next ``window`` seconds [deg]."""
    errs = []
    end = time.time() + window
    first = None
    while time.time() < end:
        q = client.truth()
        if q is not None:
            e = true_error(head, q, target)
            first = e if first is None else first
            errs.append(e)
        time.sleep(0.004)
    return {"at_result_deg": math.degrees(first) if first is not None else math.nan,
            "mean_deg": math.degrees(float(np.mean(errs))) if errs else math.nan,
            "max_deg": math.degrees(float(np.max(errs))) if errs else math.nan}


def _echo(req: Dict[str, Any], transport: str, env: Dict[str, str], ep: str, robot_rate: float, seed: int,
          rargs: List[str], ros_cmd: List[str]) -> Dict[str, Any]:
    """The baseline: the robot against serve_echo.py (each state straight back as a command)."""
    echo = subprocess.Popen([sys.executable, str(Path(__file__).with_name("serve_echo.py")), transport, ep],
                            stdout=subprocess.PIPE, text=True, env=env)
    try:
        if not echo.stdout.readline().startswith("ready"):
            raise RuntimeError("serve_echo.py did not start")
        robot = Proc(["sim-robot", "--transport", transport, "--head", HEAD, "--rate", str(robot_rate), "--flaws",
                      req.get("flaws", "realistic"), "--seed", str(seed)] + rargs + ros_cmd, env)
        robot.ready()
        time.sleep(float(req["echo"]))
        return {"request": req, "transport": transport, "echo": True, "robot_stats": robot.stop()}
    finally:
        echo.send_signal(signal.SIGINT)
        try:
            echo.wait(timeout=10)
        except subprocess.TimeoutExpired:
            echo.kill()


def private_network() -> List[str]:
    """The command prefix that runs a process in a private network namespace with loopback only
    (``unshare -n``, as root), or [] where that is not to be had (not root, no unshare or ip, refused)."""
    if os.name != "posix" or os.geteuid() != 0 or not (shutil.which("unshare") and shutil.which("ip")):
        return []
    try:
        probe = subprocess.run(["unshare", "-n", "sh", "-c", "ip link set lo up"], capture_output=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return []
    return ["unshare", "-n", "sh", "-c", 'ip link set lo up && exec "$0" "$@"'] if probe.returncode == 0 else []


def run_isolated(request: Dict[str, Any], timeout: float, script: Optional[Path] = None) -> Dict[str, Any]:
    """This drill (or ``script``, a driver reading a JSON request on stdin and printing its JSON report
    as the last line) for ``request`` in its own process (in a private network namespace where one can
    be had), on a ROS domain of its own, killed with everything it started if it outlives ``timeout``
    [s]. RuntimeError with the end of its stderr if it fails."""
    env = dict(os.environ, PYTHONUNBUFFERED="1", ROS_DOMAIN_ID=str(random.randint(1, 100)),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.pop("ROS_STATIC_PEERS", None)
    p = subprocess.Popen(private_network() + [sys.executable, str(script or Path(__file__).resolve())], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)
    try:
        out, err = p.communicate(json.dumps(request), timeout=timeout)
    finally:
        if p.poll() is None:  # the drill and the processes it started share the session it got
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=10)
    if p.returncode != 0:
        raise RuntimeError(f"{(script or Path(__file__)).name} {request} failed:\n{err[-4000:]}")
    return json.loads(out.strip().splitlines()[-1])


def run(req: Dict[str, Any]) -> Dict[str, Any]:
    import gazectl

    transport = req.get("transport", "ros")
    seed = int(req.get("seed", 0))
    head = gazectl.icub()
    # this process is the client: it must be on the robot's and the server's ROS domain
    os.environ.setdefault("ROS_DOMAIN_ID", str(random.Random(os.getpid()).randint(1, 100)))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    port = int(req.get("port", 17447 + os.getpid() % 1000))
    robot_rate = float(req.get("robot_rate", 250.0 if transport == "ros" else 1000.0))
    ep = f"tcp/127.0.0.1:{port}"
    zargs = ["--listen", ep] if transport == "zenoh" else []
    rargs = ["--connect", ep] if transport == "zenoh" else []
    ctype = req.get("command_type", "trajectory" if transport == "ros" else "forward")
    comm_timeout = float(req.get("comm_timeout", 0.1))
    topic = "/head_controller/joint_trajectory" if ctype == "trajectory" else "/head_controller/commands"
    ros_cmd = ["--command-type", ctype, "--command-topic", topic] if transport == "ros" else []
    if req.get("echo"):
        return _echo(req, transport, env, ep, robot_rate, seed, rargs, ros_cmd)
    late_description = transport == "ros" and bool(req.get("description"))
    server = Proc(["serve", "--transport", transport, "--head", "description" if late_description else HEAD, "--rate", str(req.get("server_rate", 1000.0)),
                   "--comm-timeout", str(comm_timeout), "--actuator", req.get("actuator", "position"),
                   "--profile", req.get("profile", "servo"), "--delay", str(req.get("delay", 0.0)),
                   "--encoder-counts", str(int(req.get("encoder_counts", 0)))] + zargs + ros_cmd, env)
    out: Dict[str, Any] = {"request": req, "transport": transport}
    robot = None
    client = None
    try:
        if late_description:  # the server waits for the robot's /robot_description
            time.sleep(1.0)
            out["server_waiting"] = server.p.poll() is None
        else:
            out["server_ready"] = server.ready()

        def start_robot(q0: Optional[str] = None) -> Proc:
            r = Proc(["sim-robot", "--transport", transport, "--head", HEAD, "--rate", str(robot_rate), "--flaws",
                      req.get("flaws", "realistic"), "--seed", str(seed), "--actuator", req.get("actuator", "position")]
                     + (["--q0", q0] if q0 else []) + rargs + ros_cmd
                     + (["--publish-description"] if late_description else []), env)
            r.ready()
            return r

        robot = start_robot()
        if late_description:
            out["server_ready"] = server.ready()
        if transport == "ros":
            from gazectl.serve.client import RosClient

            client = RosClient()
            if not client.wait_for_server(15.0):
                raise TimeoutError("no PointHead server")
        else:
            from gazectl.serve.client import ZenohClient

            client = ZenohClient(connect=[ep])
        if not client.wait_for("truth", 15.0):
            raise TimeoutError("no ground truth from the robot")
        time.sleep(0.3)

        def goal(p: np.ndarray, **kw: Any) -> Dict[str, Any]:
            if transport == "ros":
                return client.point_head(p.tolist(), **kw)
            t0 = time.time()
            try:
                r = client.call("look_at_point_sync", point=p.tolist(), timeout=10.0)
                return {"accepted": True, "status": 4 if r["done"] else 6, "time": time.time() - t0}
            except Exception as e:  # noqa: BLE001 (CallFailed: recorded)
                return {"accepted": False, "status": None, "time": time.time() - t0, "error": str(e)}

        # ---- parameters at run time (ros) ----
        if transport == "ros" and req.get("parameters"):
            ok = client.set_parameters(gaze_tolerance=0.0015)
            bad = client.set_parameters(vor_gain=5.0)
            bad2 = client.set_parameters(neck_time=-1.0)
            out["parameters"] = {"good": ok, "vor_gain_5": bad, "neck_time_negative": bad2,
                                 "gaze_tolerance_now": client.get_parameters(["gaze_tolerance"])[0]}
        # ---- goals in a row ----
        goals = []
        for i, p in enumerate(random_targets(head, int(req.get("goals", 10)), seed)):
            kw = {}
            if transport == "ros" and i % 4 == 3:  # every fourth goal with a duration and a speed to honour
                kw = {"min_duration": 0.6, "max_velocity": 1.0}
            r = goal(p, **kw)
            r.update(_after(client, head, p, 0.1))
            r["target"] = p.tolist()
            r.update(kw)
            goals.append(r)
        out["goals"] = goals
        last = random_targets(head, 1, seed + 1000)[0]
        goal(last)
        # ---- a goal canceled on its way (ros): CANCELED, and the head comes to rest short of it ----
        if transport == "ros" and req.get("cancel"):
            far = random_targets(head, 1, seed + 3)[0]
            r = client.point_head(far.tolist(), cancel_after=0.08)
            q1 = np.array(client.truth())
            time.sleep(0.4)
            q2 = np.array(client.truth())
            time.sleep(0.2)
            q3 = np.array(client.truth())
            out["cancel"] = {"status": r["status"], "time": r["time"], "target_error_deg": math.degrees(true_error(head, q3, far)),
                             "moved_after_result_rad": float(np.max(np.abs(q2 - q1))),
                             "moved_later_rad": float(np.max(np.abs(q3 - q2)))}
            goal(last)
        # ---- a streamed target ----
        if req.get("pursuit", 0) > 0:
            dur = float(req["pursuit"])
            c0 = random_targets(head, 1, seed + 7)[0]
            errs, t0 = [], time.time()
            while time.time() - t0 < dur:
                t = time.time() - t0
                p = c0 + 0.08 * np.array([0.0, math.cos(0.5 * 2 * math.pi * t), math.sin(0.5 * 2 * math.pi * t)])
                client.target(p.tolist())
                q = client.truth()
                if t > dur / 2 and q is not None:
                    errs.append(true_error(head, q, p))
                time.sleep(0.02)
            out["pursuit"] = {"rms_deg": math.degrees(math.sqrt(float(np.mean(np.square(errs))))) if errs else math.nan,
                              "samples": len(errs), "speed_deg_s": math.degrees(0.08 * math.pi / 1.0)}
            last = p
            goal(last)
        # ---- the robot freezes, then comes back ----
        if req.get("stall"):
            t0 = time.time()
            os.kill(robot.p.pid, signal.SIGSTOP)
            ev = client.wait_event("comm-timeout", t0, 2.0)
            time.sleep(0.5)
            st = client.latest.get("state", {})
            t1 = time.time()
            os.kill(robot.p.pid, signal.SIGCONT)
            back = client.wait_event("comm-restored", t1, 3.0)
            time.sleep(1.0)
            out["stall"] = {"comm_timeout_after_s": None if ev is None else ev["time"] - t0,
                            "server_age_s": None if ev is None else ev["data"].get("age"),
                            "state_during": st.get("state"), "comm_ok_during": st.get("comm_ok"),
                            "restored_after_s": None if back is None else back["time"] - t1,
                            "gaze_after_deg": _after(client, head, last, 0.1)["mean_deg"]}
        # ---- the robot is killed and started again elsewhere ----
        if req.get("restart"):
            t0 = time.time()
            q_old = np.array(client.truth())
            robot.stop()
            ev = client.wait_event("comm-timeout", t0, 3.0)
            q0 = [0.1, 0.0, 0.3, -0.1, -0.2]
            t1 = time.time()
            robot = start_robot(",".join(map(str, q0)))
            back = client.wait_event("comm-restored", t1, 10.0)
            # the first state after the robot came back, as the server published it (the client's log:
            # polling the newest state on a loaded machine can miss the first ones)
            first = client.first_state(t1, 3.0, lambda st: bool(st.get("comm_ok")))
            time.sleep(1.5)
            # the references' travel from q0 in the time since the robot came back, over what the velocity
            # limits allow in that time (plus one 4 ms period): <= 1 is no spring to the old posture
            travel = None
            if first is not None and back is not None:
                dt = max(first["time"] - back["time"], 0.0) + 0.004
                travel = float(np.max(np.abs(np.array(first["q_ref"]) - q0) / (np.asarray(head.velocity_limit) * dt)))
            out["restart"] = {"comm_timeout_seen": ev is not None, "restored_seen": back is not None,
                              "first_q_ref_minus_q0": None if first is None else
                              float(np.max(np.abs(np.array(first["q_ref"]) - q0))),
                              "first_state_after_restore_s": None if first is None or back is None else
                              first["time"] - back["time"],
                              "travel_over_velocity_limits": travel,
                              "old_posture_minus_q0": float(np.max(np.abs(q_old - q0))),
                              "gaze_after_deg": _after(client, head, last, 0.1)["mean_deg"]}
        # ---- malformed input ----
        if req.get("malformed"):
            t0 = time.time()
            m: Dict[str, Any] = {}
            client.target([math.nan, 0.0, 0.4])
            e = client.wait_event("rejected", t0, 2.0)
            m["nan_target"] = None if e is None else e["data"].get("reason")
            t0 = time.time()
            client.target([-1.0, 0.0, 0.4], frame="no_such_frame")
            e = client.wait_event("rejected", t0, 2.0)
            m["unknown_frame"] = None if e is None else e["data"].get("reason")
            t0 = time.time()
            client.joint_state(["a", "b", "c", "d", "e"], [0.0] * 5)
            e = client.wait_event("rejected", t0, 2.0)
            m["joint_names"] = None if e is None else e["data"].get("reason")
            if transport == "ros":
                m["deactivate"] = client.trigger("deactivate")[0]
            else:
                client.call("deactivate")
            time.sleep(0.1)
            r = goal(last)
            m["goal_while_inactive_accepted"] = r["accepted"]
            if transport == "ros":
                m["activate"] = client.trigger("activate")[0]
            else:
                client.call("activate")
            time.sleep(0.1)
            m["goal_after_activate"] = goal(last)["status"]
            out["malformed"] = m
        out["events"] = client.event_kinds()
    finally:
        if client is not None:
            client.close()
        out["robot_stats"] = robot.stop() if robot is not None else None
        out["server_stats"] = server.stop()
    return out


if __name__ == "__main__":
    req = json.loads(sys.stdin.read() or "{}")
    print(json.dumps(run(req), default=lambda x: None))
