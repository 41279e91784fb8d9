"""``gazectl serve`` on the robot's network: the targets of the issue "On the robot's network",
measured end to end with ``serve_drill.py`` (robot, server and client in three processes; as root in
a private network namespace, loopback only), all in one run:

* PointHead over ROS 2: 100 goals in a row against the simulated robot (position servos, the
  realistic preset's flaws; joint states and commands at 250 Hz, commands as JointTrajectory so each
  carries the stamp of the state it answers): goals lost (not succeeded), time to result, the true
  gaze error by the plant's ground truth; the same 100 goals over Zenoh with the robot at 1 kHz;
* the server's added latency (a joint state's arrival to its command's publication, measured in the
  server) and the robot's round trip (its state's stamp to the command's arrival), p50 / p99, beside
  the transport's own round trip without a controller (``serve_echo.py``) in the same run;
* the ideal plant (the same goals' error, to tell the plant's flaws from the servers');
* a torque-driven robot (the realistic flaws) over Zenoh at 1 kHz, served the ``observed`` profile;
* a frozen robot: comm-timeout and recovery.

    python benchmarks/bench_serve.py --out benchmarks/results/bench_serve.json [--goals 100]

Absolute times hold for this run's machine only; the ratios against the echo travel.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any, Dict

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _results import finish  # noqa: E402
from bench_ik import machine_info  # noqa: E402
from serve_drill import private_network, run_isolated  # noqa: E402

COMMAND = "python benchmarks/bench_serve.py --out benchmarks/results/bench_serve.json"


def goal_summary(d: Dict[str, Any]) -> Dict[str, Any]:
    g = d["goals"]
    ok = [x for x in g if x["accepted"] and x["status"] == 4]
    mean = np.array([x["mean_deg"] for x in ok])
    at = np.array([x["at_result_deg"] for x in ok])
    t = np.array([x["time"] for x in ok])
    return {"goals": len(g), "succeeded": len(ok), "lost": len(g) - len(ok),
            "time_to_result_s": {"p50": float(np.median(t)), "p90": float(np.percentile(t, 90)), "max": float(t.max())},
            "true_error_mean_100ms_deg": {"p50": float(np.median(mean)), "p90": float(np.percentile(mean, 90)),
                                          "max": float(mean.max()), "within_0.1": int((mean <= 0.1).sum())},
            "true_error_at_result_deg": {"p50": float(np.median(at)), "p90": float(np.percentile(at, 90)),
                                         "max": float(at.max()), "within_0.1": int((at <= 0.1).sum())}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--goals", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    t0 = time.perf_counter()
    load_start = os.getloadavg()[0]  # the figures hold for a quiet machine only: the load goes in the JSON
    runs: Dict[str, Any] = {}
    for name, req in (
        # the server told the robot's encoders (4096 counts per turn, its data sheet): servo_encoder
        ("ros_realistic", {"transport": "ros", "goals": a.goals, "robot_rate": 250.0, "stall": True,
                           "encoder_counts": 4096}),
        ("zenoh_realistic", {"transport": "zenoh", "goals": a.goals, "robot_rate": 1000.0, "stall": True,
                             "encoder_counts": 4096}),
        # a torque-driven robot (realistic flaws) served the observed profile over its known 5 ms
        ("zenoh_torque_realistic", {"transport": "zenoh", "goals": max(10, a.goals // 5), "robot_rate": 1000.0,
                                    "actuator": "torque", "profile": "observed", "delay": 0.005}),
        ("ros_ideal", {"transport": "ros", "goals": max(10, a.goals // 5), "robot_rate": 250.0, "flaws": "ideal"}),
        ("zenoh_ideal", {"transport": "zenoh", "goals": max(10, a.goals // 5), "robot_rate": 1000.0, "flaws": "ideal"}),
        ("ros_echo", {"transport": "ros", "robot_rate": 250.0, "echo": 6.0}),
        ("zenoh_echo", {"transport": "zenoh", "robot_rate": 1000.0, "echo": 6.0}),
    ):
        print(f"bench_serve: {name} ...", file=sys.stderr, flush=True)
        runs[name] = run_isolated(dict(req, seed=a.seed), 900.0)
    out: Dict[str, Any] = {"command": COMMAND, "cpu": machine_info(), "private_network": bool(private_network()),
                           "load_average_1min": {"start": load_start, "end": os.getloadavg()[0]},
                           "results": {}}
    res = out["results"]
    for tr in ("ros", "zenoh"):
        real, echo = runs[f"{tr}_realistic"], runs[f"{tr}_echo"]
        rs, ss, es = real["robot_stats"], real["server_stats"], echo["robot_stats"]
        rate = real["request"]["robot_rate"]
        res[tr] = {
            "robot_rate_hz": rate,
            "goals_realistic": goal_summary(real),
            "goals_ideal": goal_summary(runs[f"{tr}_ideal"]),
            "server_added_latency_ms": ss["added_latency"],
            "robot_round_trip_ms": rs["latency"],
            "echo_round_trip_ms": es["latency"],
            "round_trip_p99_over_echo": rs["latency"]["p99_ms"] / es["latency"]["p99_ms"],
            "commands_per_state": rs["commands"] / max(1, rs["steps"]),
            "robot_late_periods": rs["late"],
            "server_overruns": ss["overruns"], "server_ticks": ss["ticks"],
            "stall": real.get("stall"),
        }
    tq = runs["zenoh_torque_realistic"]
    res["zenoh_torque"] = {"goals_realistic": goal_summary(tq), "server_added_latency_ms": tq["server_stats"]["added_latency"],
                           "commands_per_state": tq["robot_stats"]["commands"] / max(1, tq["robot_stats"]["steps"])}
    r, z = res["ros"], res["zenoh"]
    out["targets"] = {
        "100 PointHead goals in a row, 0 lost": {"lost": r["goals_realistic"]["lost"], "met": r["goals_realistic"]["lost"] == 0},
        "each goal within 0.1 deg by the plant's ground truth (realistic)": {
            "within": r["goals_realistic"]["true_error_mean_100ms_deg"]["within_0.1"], "of": r["goals_realistic"]["succeeded"],
            "met": r["goals_realistic"]["true_error_mean_100ms_deg"]["max"] <= 0.1},
        "each goal within 0.1 deg (ideal plant: the server path alone)": {
            "max_deg": r["goals_ideal"]["true_error_mean_100ms_deg"]["max"],
            "met": r["goals_ideal"]["true_error_mean_100ms_deg"]["max"] <= 0.1},
        "ROS 2 at 250 Hz, p99 added latency <= 2 ms": {"p99_ms": r["server_added_latency_ms"]["p99_ms"],
                                                      "commands_per_state": r["commands_per_state"],
                                                      "met": r["server_added_latency_ms"]["p99_ms"] <= 2.0
                                                      and r["commands_per_state"] > 0.95},
        "Zenoh sustains 1 kHz": {"commands_per_state": z["commands_per_state"], "late_periods": z["robot_late_periods"],
                                 "p99_added_ms": z["server_added_latency_ms"]["p99_ms"],
                                 "met": z["commands_per_state"] > 0.95 and z["server_added_latency_ms"]["p99_ms"] <= 1.0},
        "a joint-state stall -> comm-timeout within comm_timeout (0.1 s) and recovery": {
            tr: res[tr]["stall"] for tr in ("ros", "zenoh")},
    }
    met = {k: v["met"] for k, v in out["targets"].items() if "met" in v}
    return finish(out, a.out, t0, met)


if __name__ == "__main__":
    sys.exit(main())
