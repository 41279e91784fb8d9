"""Benchmark of the MuJoCo plant (gazectl.sim.mujoco_plant): its cost per control period and the
convergence of the generated MJCF's time step.

1. Cost. A 1 kHz loop driven from Python: each tick ``read()``, ``write(u)``, ``advance(1 ms)``
   on the iCub head (one eye), for each plant (Python, C++), each actuator, ideal and with imperfections
   (mass=1.3, friction=0.02, delay=5ms, encoder=4096, jitter=50us), at MuJoCo steps of 1 ms (the
   default) and 0.5 ms. Reported per tick [us] (p50, p99, max over the ticks of every repeat) and
   as the real-time factor (simulated s / wall s; median and worst repeat). Baselines in the
   same run: MuJoCo's own ``mj_step`` with no Python around it (what the plant adds), and the
   Pinocchio plant of ``gazectl._sim`` (C++, RK4, 2 substeps per tick, the closed-loop
   simulator's default) called once per tick from Python the same way.
2. Closed loop. The real-time factor of ``gazectl.sim.simulate`` at 1 kHz control (the tuned
   profile on the paper's step, 2 s) with the MuJoCo plant (torque motors; ideal, and with the
   imperfections above), the Python plant (``MujocoPlant``, the loop calling it each tick) and the
   C++ one (``CppMujocoPlant``, the whole loop in C++), beside the same run on the Pinocchio plant
   and bare ``mj_step`` on the same model in the same run of this script: the closed loop's wall
   time over ``mj_step``'s for as many 1 ms steps as the run has ticks (from mid-range, ctrl 0: the
   physics alone), and over ``mj_step``'s for as many steps as the plant took (a jittered period is
   a whole step and a short one, or one short step); the loop's own split of the time (controller,
   dynamics, integration = the plant's write + advance, other). Also, in the same way, Python plant
   against C++ plant in one run: the one-eye head on iCub's moving torso (the torso-walk scenario,
   2 s, tuned torque law; ideal and imperfect) and a pan-tilt head (PR2's from its URDF, a 2 s
   gaze shift, tuned torque law and position servos).
3. Python overhead per tick. Each of the adapter's calls (``read``, ``write``, ``advance``, two
   ``truth``) timed inside one loop against ``mj_step`` alone on the same states (the ctrl written
   directly): what the plant's Python adds to MuJoCo per control period.
4. The robustness grid (``gazectl robustness``): its wall time, ``--quick`` on 1 and 2 workers and
   (with ``--grid full``) the full grid on 2 workers.
5. Convergence. Under seeded smooth held torques (the inverse dynamics of slow sinusoids about
   mid-range, one per tick), 0.3 s of open-loop motion from MuJoCo at each integrator and time
   step against Pinocchio's plant (``gazectl._sim``) at a 64-substep RK4 (1/64 ms): the largest
   joint-angle difference [rad].

    python benchmarks/bench_mujoco.py [--repeats 5] [--ticks 2000] [--grid none|quick|full] [--out bench_mujoco.json]
    python benchmarks/bench_mujoco.py --only torso-pan-tilt [--repeats 5]   # those closed-loop rows alone

Nothing here asserts; the target is a real-time factor >= 50 at 1 kHz on one core. The machine's
load average is saved beside the numbers: shared machines are noisy, compare ratios in one run.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Tuple

import numpy as np

import gazectl
from gazectl import _sim
from gazectl.sim.imperfections import Imperfections
from gazectl.sim.mujoco_cpp import CppMujocoPlant, CppPanTiltMujocoPlant, cpp_status
from gazectl.sim.mujoco_pan_tilt import PanTiltMujocoPlant
from gazectl.sim.mujoco_plant import MujocoPlant

IMPERFECT = "mass=1.3,friction=0.02,delay=5ms,encoder=4096,jitter=50us"
DT = 1e-3


def _pct(x: List[float]) -> Dict[str, float]:
    a = np.asarray(x, dtype=float)
    return {"p50": float(np.median(a)), "p99": float(np.percentile(a, 99)), "max": float(a.max()), "samples": int(a.size)}


PLANTS = {"python": MujocoPlant, "cpp": CppMujocoPlant}


def _commands(head: gazectl.HeadModel, plant: Any, ticks: int) -> np.ndarray:
    """Per-tick commands that keep the head moving inside its range: slow sinusoids about mid-range
    as q_ref (position), their rate (velocity), or the gravity hold plus a small sinusoid (torque)."""
    t = np.arange(ticks)[:, None] * DT
    mid, span = 0.5 * (head.lower + head.upper), 0.2 * (head.upper - head.lower)
    q = mid + span * np.sin(2 * np.pi * 0.5 * t + np.arange(5))
    if plant.command_mode == "position":
        return q
    if plant.command_mode == "velocity":
        return span * 2 * np.pi * 0.5 * np.cos(2 * np.pi * 0.5 * t + np.arange(5))
    import mujoco

    m = mujoco.MjModel.from_xml_string(plant.mjcf)
    d = mujoco.MjData(m)
    d.qpos[:] = mid
    mujoco.mj_forward(m, d)
    return d.qfrc_bias + 0.02 * head.effort_limit * np.sin(2 * np.pi * 0.5 * t + np.arange(5))


def time_plant(head, actuator: str, imperfect: bool, timestep: float, repeats: int, ticks: int,
               engine: str = "python") -> Dict[str, Any]:
    imp = Imperfections.parse(IMPERFECT) if imperfect else None
    plant = PLANTS[engine](head, actuator, imp, timestep=timestep)
    U = _commands(head, plant, ticks)
    mid = 0.5 * (head.lower + head.upper)
    per_tick: List[float] = []
    rtf: List[float] = []
    for _ in range(repeats + 1):  # the first is a warm-up
        plant.reset(mid)
        stamps = np.empty(ticks + 1)
        stamps[0] = time.perf_counter()
        for k in range(ticks):
            plant.read()
            plant.write(U[k])
            plant.advance(DT)
            stamps[k + 1] = time.perf_counter()
        if _ == 0:
            continue
        per_tick += list(np.diff(stamps) * 1e6)
        rtf.append(ticks * DT / (stamps[-1] - stamps[0]))
    return {"plant": engine, "actuator": actuator, "imperfections": IMPERFECT if imperfect else "ideal", "timestep_s": timestep,
            "per_tick_us": _pct(per_tick), "real_time_factor": {"median": float(np.median(rtf)), "worst": float(min(rtf))}}


def time_mj_step(head, timestep: float, repeats: int, ticks: int) -> Dict[str, Any]:
    import mujoco

    plant = MujocoPlant(head, "torque", timestep=timestep)
    n = int(round(DT / timestep))
    rtf = []
    for _ in range(repeats):
        plant.reset(0.5 * (head.lower + head.upper))
        t0 = time.perf_counter()
        mujoco.mj_step(plant.model, plant.data, n * ticks)
        rtf.append(ticks * DT / (time.perf_counter() - t0))
    return {"timestep_s": timestep, "per_tick_us_median": 1e6 * DT / float(np.median(rtf)),
            "real_time_factor": {"median": float(np.median(rtf)), "worst": float(min(rtf))}}


def time_pinocchio_plant(head, repeats: int, ticks: int, substeps: int = 2) -> Dict[str, Any]:
    """gazectl._sim's C++ Pinocchio plant, one call per tick from Python (constant torque = 0)."""
    q = 0.5 * (head.lower + head.upper)
    qd = np.zeros(5)
    tau = np.zeros(5)
    per_tick: List[float] = []
    rtf: List[float] = []
    for _ in range(repeats + 1):
        stamps = np.empty(ticks + 1)
        stamps[0] = time.perf_counter()
        for k in range(ticks):
            Q, QD = _sim.rollout(head._core, q, qd, tau, 1.0 / DT, substeps, 2, True, True)
            stamps[k + 1] = time.perf_counter()
        if _ == 0:
            continue
        per_tick += list(np.diff(stamps) * 1e6)
        rtf.append(ticks * DT / (stamps[-1] - stamps[0]))
    return {"substeps": substeps, "per_tick_us": _pct(per_tick),
            "real_time_factor": {"median": float(np.median(rtf)), "worst": float(min(rtf))}}


def _bare_mj_step(mjcf: str, steps: int, repeats: int, mid: np.ndarray) -> float:
    """The median wall time [s] of ``steps`` bare mj_step calls (one C loop: mj_step(m, d, steps)) on
    the model of ``mjcf`` from mid-range at rest, ctrl 0."""
    import mujoco

    m = mujoco.MjModel.from_xml_string(mjcf)
    d = mujoco.MjData(m)
    walls = []
    for _ in range(repeats + 1):
        mujoco.mj_resetData(m, d)
        d.qpos[:] = mid
        mujoco.mj_forward(m, d)
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, steps)
        walls.append(time.perf_counter() - t0)
    return float(np.median(walls[1:]))


def time_closed_loop(head, repeats: int, duration: float = 2.0) -> Dict[str, Any]:
    """simulate() at 1 kHz, tuned profile, paper step: MuJoCo (ideal, imperfect; the Python and the
    C++ plant) and Pinocchio; bare mj_step on each MuJoCo model in the same run."""
    from gazectl.control import ControllerConfig
    from gazectl.experiments.scenarios import get_scenario
    from gazectl.sim import SimConfig, simulate

    sc = get_scenario("paper-step", head)
    cfg = SimConfig(duration=duration)
    ticks = cfg.n_ticks
    mid = 0.5 * (head.lower + head.upper)
    out: Dict[str, Any] = {"scenario": "paper-step", "profile": "tuned", "duration_s": duration, "rate_hz": 1.0 / DT,
                           "ticks": ticks}
    imp = Imperfections.parse(IMPERFECT)
    cases = {"pinocchio": lambda: None, "mujoco_ideal": lambda: MujocoPlant(head),
             "mujoco_imperfect": lambda: MujocoPlant(head, "torque", imp),
             "mujoco_cpp_ideal": lambda: CppMujocoPlant(head), "mujoco_cpp_imperfect": lambda: CppMujocoPlant(head, "torque", imp)}
    for name, make in cases.items():
        rtf, split, walls, loop = [], [], [], []
        for _ in range(repeats + 1):
            plant = make()
            t0 = time.perf_counter()
            res = simulate(head, sc.target, ControllerConfig.tuned(), cfg, plant=plant)
            wall = time.perf_counter() - t0
            walls.append(wall)
            loop.append(res.timing["total"])
            rtf.append(duration / wall)
            split.append({k: v / res.timing["total"] for k, v in res.timing.items() if k != "total"})
        rtf, split, walls, loop = rtf[1:], split[1:], walls[1:], loop[1:]  # the first is a warm-up
        row: Dict[str, Any] = {"real_time_factor": {"median": float(np.median(rtf)), "worst": float(min(rtf))},
                               "per_tick_us_median": 1e6 * DT / float(np.median(rtf)),
                               "wall_s_median": float(np.median(walls)), "loop_s_median": float(np.median(loop)),
                               "time_split": {k: float(np.median([s[k] for s in split])) for k in split[0]}}
        if plant is not None:
            # bare mj_step on this very model, in this run: as many 1 ms steps as ticks, and as many
            # steps as the plant took (the C++ plant counts them; the Python plant takes the same)
            bare = _bare_mj_step(plant.mjcf, ticks - 1, repeats, mid)
            row["mj_step_per_tick_s"] = bare
            row["closed_loop_over_mj_step"] = row["wall_s_median"] / bare
            row["loop_over_mj_step"] = row["loop_s_median"] / bare
            if isinstance(plant, CppMujocoPlant):
                taken = int(plant._c.steps_taken)
                row["steps_taken"] = taken
                bare_taken = _bare_mj_step(plant.mjcf, taken, repeats, mid)
                row["mj_step_same_steps_s"] = bare_taken
                row["closed_loop_over_mj_step_same_steps"] = row["wall_s_median"] / bare_taken
        out[name] = row
    base = out["pinocchio"]["real_time_factor"]["median"]
    for name in ("mujoco_ideal", "mujoco_imperfect", "mujoco_cpp_ideal", "mujoco_cpp_imperfect"):
        out[name]["rtf_ratio_to_pinocchio"] = out[name]["real_time_factor"]["median"] / base
    return out


def _closed_loop_rtf(run: Any, repeats: int, duration: float) -> Dict[str, Any]:
    """The real-time factor of ``run()`` (one simulate call; the first of repeats + 1 a warm-up)."""
    rtf = []
    for _ in range(repeats + 1):
        t0 = time.perf_counter()
        run()
        rtf.append(duration / (time.perf_counter() - t0))
    rtf = rtf[1:]
    return {"median": float(np.median(rtf)), "worst": float(min(rtf))}


PR2 = Path(__file__).resolve().parents[1] / "tests" / "data" / "robots" / "pr2" / "pr2.urdf"


def time_closed_loop_torso_pan_tilt(head, repeats: int, duration: float = 2.0) -> Dict[str, Any]:
    """simulate() at 1 kHz, the Python plant against the C++ one in the same run: the one-eye head
    on iCub's torso (torso-walk, tuned torque law; ideal and imperfect) and PR2's pan-tilt head (a
    gaze shift; tuned torque law and position servos). Each row: both real-time factors, their
    ratio and the largest difference of the two runs' joint trajectories."""
    from gazectl.control import ControllerConfig
    from gazectl.descriptions.read import load_urdf
    from gazectl.experiments.torso_scenarios import torso_scenario
    from gazectl.sim import SimConfig, simulate

    rows: List[Dict[str, Any]] = []
    ts = torso_scenario("torso-walk", head)
    cfg = SimConfig(duration=duration, q0=ts.scenario.q0, torso=ts.torso)
    imp = Imperfections.parse(IMPERFECT)
    for text, im in (("ideal", None), (IMPERFECT, imp)):
        row: Dict[str, Any] = {"case": "torso", "head": head.name, "scenario": "torso-walk", "actuator": "torque",
                               "profile": "tuned", "imperfections": text, "duration_s": duration}
        res = {}
        for engine, cls in PLANTS.items():
            def one(cls=cls, engine=engine):
                res[engine] = simulate(head, ts.scenario.target, ControllerConfig.tuned(), cfg,
                                       plant=cls(head, "torque", im, torso=True))
            row[f"rtf_{engine}"] = _closed_loop_rtf(one, repeats, duration)
        row["cpp_over_python"] = row["rtf_cpp"]["median"] / row["rtf_python"]["median"]
        row["max_q_difference"] = float(np.nanmax(np.abs(res["python"].q - res["cpp"].q)))
        rows.append(row)
    pt = load_urdf(PR2).head
    target = np.array([2.0, 0.6, 1.4])
    for actuator, law in (("torque", ControllerConfig.tuned()), ("position", ControllerConfig.servo())):
        row = {"case": "pan_tilt", "head": pt.name, "scenario": "gaze shift to (2, 0.6, 1.4) m", "actuator": actuator,
               "profile": "tuned" if actuator == "torque" else "servo", "imperfections": "ideal", "duration_s": duration}
        res = {}
        for engine, cls in (("python", PanTiltMujocoPlant), ("cpp", CppPanTiltMujocoPlant)):
            def one(cls=cls, engine=engine):
                res[engine] = simulate(pt, target, law, SimConfig(duration=duration), plant=cls(pt, actuator))
            row[f"rtf_{engine}"] = _closed_loop_rtf(one, repeats, duration)
        row["cpp_over_python"] = row["rtf_cpp"]["median"] / row["rtf_python"]["median"]
        row["max_q_difference"] = float(np.nanmax(np.abs(res["python"].q - res["cpp"].q)))
        rows.append(row)
    return {"rate_hz": 1.0 / DT, "rows": rows}


def _print_torso_pan_tilt(block: Dict[str, Any]) -> None:
    print("closed loop, Python plant vs C++ plant in one run, real-time factor (median / worst):")
    for r in block["rows"]:
        print(f"  {r['case']:>8} {r['head']:>6} {r['actuator']:>8} {('imperfect' if r['imperfections'] != 'ideal' else 'ideal'):>9}: "
              f"python {r['rtf_python']['median']:6.1f} / {r['rtf_python']['worst']:6.1f}, "
              f"c++ {r['rtf_cpp']['median']:7.1f} / {r['rtf_cpp']['worst']:7.1f}: x{r['cpp_over_python']:.1f} "
              f"(q differs by {r['max_q_difference']:.2g} rad)")


def time_overhead(head, repeats: int, ticks: int, plant_class: Any = MujocoPlant, imperfect: bool = False) -> Dict[str, Any]:
    """Per tick: each adapter call [us] (median over the ticks of every repeat), and mj_step alone
    on the same states (the same torques written to ctrl directly)."""
    import mujoco

    imp = Imperfections.parse(IMPERFECT) if imperfect else None
    plant = plant_class(head, "torque", imp)
    U = _commands(head, plant, ticks)
    mid = 0.5 * (head.lower + head.upper)
    calls: Dict[str, List[float]] = {"read": [], "write": [], "advance": [], "truth_x2": [], "mj_step_alone": []}
    clock = time.perf_counter
    for rep in range(repeats + 1):
        plant.reset(mid)
        rows = np.empty((ticks, 5))
        for k in range(ticks):
            t0 = clock()
            plant.read()
            t1 = clock()
            plant.write(U[k])
            t2 = clock()
            plant.advance(DT)
            t3 = clock()
            plant.truth()
            plant.truth()
            t4 = clock()
            rows[k] = (t1 - t0, t2 - t1, t3 - t2, t4 - t3, 0.0)
        plant.reset(mid)
        n = int(round(DT / plant.timestep))
        for k in range(ticks):
            plant.data.ctrl[:] = U[k]
            t0 = clock()
            mujoco.mj_step(plant.model, plant.data, n)
            rows[k, 4] = clock() - t0
        if rep:
            for i, key in enumerate(calls):
                calls[key] += list(rows[:, i] * 1e6)
    med = {k: float(np.median(v)) for k, v in calls.items()}
    adapter = med["read"] + med["write"] + med["advance"] + med["truth_x2"]
    return {"imperfections": IMPERFECT if imperfect else "ideal", "per_call_us_median": med,
            "per_call_us_p99": {k: float(np.percentile(v, 99)) for k, v in calls.items()},
            "adapter_calls_us": adapter, "python_overhead_us": adapter - med["mj_step_alone"]}


def time_grid(which: str) -> List[Dict[str, Any]]:
    """Wall time of the robustness grid: quick on 1 and 2 workers; full on 2 (``which="full"``)."""
    from gazectl.experiments.robustness import Grid, run_robustness

    rows = []
    plans = [("quick", 1), ("quick", 2)] + ([("full", 2)] if which == "full" else [])
    for name, workers in plans:
        grid = Grid.quick_grid() if name == "quick" else Grid.full()
        t0 = time.perf_counter()
        rep = run_robustness(grid, workers=workers)
        wall = time.perf_counter() - t0
        simulated = sum(r.duration_s or 0.0 for r in rep.rows)
        rows.append({"grid": name, "workers": workers, "plant": "cpp" if cpp_status()[0] else "python", "runs": len(rep.rows), "simulated_s": simulated,
                     "wall_time_s": wall, "simulated_s_per_wall_s": simulated / wall,
                     "statuses": {s: sum(r.status == s for r in rep.rows) for s in ("reached", "not_reached", "diverged", "error")}})
    return rows


def _held_torques(head, seed: int, ticks: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q0, qd0, torques (ticks, 5)): the inverse dynamics of seeded slow sinusoids about
    mid-range, one torque per tick (held), so the open-loop motion stays inside the limits."""
    from gazectl.dynamics import Dynamics

    dyn = Dynamics(head)
    rng = np.random.default_rng(seed)
    amp = rng.uniform(0.05, 0.15, 5) * (head.upper - head.lower)
    w = rng.uniform(3.0, 9.0, 5)
    phase = rng.uniform(0.0, 2 * np.pi, 5)
    mid = 0.5 * (head.lower + head.upper)
    t = np.arange(ticks) * DT
    tau = np.array([dyn.inverse_dynamics(mid + amp * np.sin(w * s + phase), amp * w * np.cos(w * s + phase),
                                         -amp * w * w * np.sin(w * s + phase)) for s in t])
    return mid + amp * np.sin(phase), amp * w * np.cos(phase), tau


def convergence(head, seeds=(0, 1, 2), duration: float = 0.3) -> Tuple[List[Dict[str, Any]], List[bool], float]:
    """Max joint difference of MuJoCo (each integrator and step) from Pinocchio's plant at a
    64-substep RK4, under the same held torques; plus whether the references stayed inside the
    limits and how far they moved [rad]."""
    ticks = int(round(duration / DT))
    cases = []
    for seed in seeds:
        q0, qd0, tau = _held_torques(head, seed, ticks)
        Q = np.empty((ticks, 5))
        q, qd = q0, qd0
        for k in range(ticks):
            Qk, QDk = _sim.rollout(head._core, q, qd, tau[k], 1.0 / DT, 64, 2, True, False)
            q, qd = Qk[1], QDk[1]
            Q[k] = q
        cases.append((q0, qd0, tau, Q))
    rows = []
    for integrator in ("RK4", "Euler", "implicitfast"):
        for timestep in (1e-3, 5e-4, 2.5e-4, 1e-4):
            err = 0.0
            for q0, qd0, tau, Q in cases:
                plant = MujocoPlant(head, timestep=timestep, integrator=integrator)
                plant.reset(q0, qd0)
                got = np.empty_like(Q)
                for k in range(ticks):
                    plant.write(tau[k])
                    plant.advance(DT)
                    got[k] = plant.truth()[0]
                err = max(err, float(np.abs(got - Q).max()))
            rows.append({"integrator": integrator, "timestep_s": timestep, "max_joint_error_rad": err})
    inside = [bool(np.all((c[3] > head.lower) & (c[3] < head.upper))) for c in cases]
    return rows, inside, float(max(np.abs(c[3] - c[0]).max() for c in cases))


def run(repeats: int, ticks: int, grid: str = "quick") -> Dict[str, Any]:
    import mujoco

    head = gazectl.icub()
    out: Dict[str, Any] = {
        "model": head.name,
        "control_period_s": DT,
        "machine": {"python": sys.version.split()[0], "platform": platform.platform(), "mujoco": mujoco.__version__,
                    "cores": os.cpu_count(), "load_average_before": list(os.getloadavg())},
        "date": _dt.datetime.now().isoformat(timespec="seconds"),
        "plant": [],
    }
    out["machine"]["cpp_plant"] = list(cpp_status())
    for engine in PLANTS:
        for timestep in (1e-3, 5e-4):
            for actuator in ("torque", "position", "velocity"):
                for imperfect in (False, True):
                    out["plant"].append(time_plant(head, actuator, imperfect, timestep, repeats, ticks, engine))
    out["mj_step_alone"] = [time_mj_step(head, ts, repeats, ticks) for ts in (1e-3, 5e-4)]
    out["pinocchio_plant"] = time_pinocchio_plant(head, repeats, ticks)
    base = out["pinocchio_plant"]["real_time_factor"]["median"]
    for row in out["plant"]:
        row["rtf_ratio_to_pinocchio_plant"] = row["real_time_factor"]["median"] / base
    out["closed_loop"] = time_closed_loop(head, repeats)
    out["closed_loop_torso_pan_tilt"] = time_closed_loop_torso_pan_tilt(head, repeats)
    out["python_overhead"] = [time_overhead(head, repeats, ticks, imperfect=imp) for imp in (False, True)]
    if grid != "none":
        out["robustness_grid"] = time_grid(grid)
    rows, inside, moved = convergence(head)
    out["convergence"] = {"reference": "gazectl._sim Pinocchio plant, RK4, 64 substeps per 1 ms", "duration_s": 0.3,
                          "reference_inside_limits": inside, "largest_motion_rad": moved, "rows": rows}
    out["machine"]["load_average_after"] = list(os.getloadavg())
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--ticks", type=int, default=2000)
    ap.add_argument("--grid", default="quick", choices=["none", "quick", "full"],
                    help="time the robustness grid: quick (1 and 2 workers), also full (2 workers), or none")
    ap.add_argument("--out", help="write the results as JSON")
    ap.add_argument("--only", choices=["torso-pan-tilt"],
                    help="run one part alone: the torso and pan-tilt closed-loop rows (printed; with --out written)")
    args = ap.parse_args()
    if args.only:
        block = time_closed_loop_torso_pan_tilt(gazectl.icub(), args.repeats)
        block["load_average"] = list(os.getloadavg())
        _print_torso_pan_tilt(block)
        print(f"load average after: {block['load_average']}")
        if args.out:
            Path(args.out).write_text(json.dumps(block, indent=2))
            print(f"wrote {args.out}")
        return 0
    res = run(args.repeats, args.ticks, args.grid)
    print(f"{'plant':>6} {'timestep':>9} {'actuator':>9} {'imperfections':>14} {'p50 us':>8} {'p99 us':>8} {'RTF':>7} {'x pin':>6}")
    for r in res["plant"]:
        print(f"{r['plant']:>6} {r['timestep_s'] * 1e3:7.2f}ms {r['actuator']:>9} {('imperfect' if r['imperfections'] != 'ideal' else 'ideal'):>14} "
              f"{r['per_tick_us']['p50']:8.1f} {r['per_tick_us']['p99']:8.1f} {r['real_time_factor']['median']:7.1f} "
              f"{r['rtf_ratio_to_pinocchio_plant']:6.2f}")
    for r in res["mj_step_alone"]:
        print(f"mj_step alone at {r['timestep_s'] * 1e3:.2f} ms: {r['per_tick_us_median']:.1f} us per tick, "
              f"RTF {r['real_time_factor']['median']:.1f}")
    p = res["pinocchio_plant"]
    print(f"Pinocchio plant (_sim.rollout per tick, {p['substeps']} RK4 substeps): {p['per_tick_us']['p50']:.1f} us, "
          f"RTF {p['real_time_factor']['median']:.1f}")
    cl = res["closed_loop"]
    print(f"closed loop (simulate, tuned, paper step {cl['duration_s']:g} s at 1 kHz), real-time factor (median / worst):")
    for name in ("pinocchio", "mujoco_ideal", "mujoco_imperfect", "mujoco_cpp_ideal", "mujoco_cpp_imperfect"):
        r = cl[name]
        ratio = f", x{r['rtf_ratio_to_pinocchio']:.2f} of Pinocchio's" if "rtf_ratio_to_pinocchio" in r else ""
        split = ", ".join(f"{k} {100 * v:.0f}%" for k, v in r["time_split"].items())
        print(f"  {name:>20}: {r['real_time_factor']['median']:7.1f} / {r['real_time_factor']['worst']:7.1f}"
              f" ({r['per_tick_us_median']:.1f} us per tick{ratio}; {split})")
        if "closed_loop_over_mj_step" in r:
            same = (f"; over mj_step for the {r['steps_taken']} steps taken: {r['closed_loop_over_mj_step_same_steps']:.2f}"
                    if "steps_taken" in r else "")
            print(f"  {'':>20}  closed loop over bare mj_step (1 step per tick, same model): "
                  f"{r['closed_loop_over_mj_step']:.2f} (the loop alone {r['loop_over_mj_step']:.2f}){same}")
    _print_torso_pan_tilt(res["closed_loop_torso_pan_tilt"])
    for r in res["python_overhead"]:
        m = r["per_call_us_median"]
        print(f"per tick [us, median], {r['imperfections']}: read {m['read']:.2f}, write {m['write']:.2f}, advance "
              f"{m['advance']:.2f}, truth x2 {m['truth_x2']:.2f}; mj_step alone {m['mj_step_alone']:.2f}; "
              f"Python overhead {r['python_overhead_us']:.2f}")
    for r in res.get("robustness_grid", []):
        print(f"robustness grid {r['grid']} on {r['workers']} worker(s): {r['runs']} runs, {r['simulated_s']:.1f} s "
              f"simulated in {r['wall_time_s']:.1f} s wall ({r['simulated_s_per_wall_s']:.1f}x)")
    print("convergence (max joint error [rad] against a 64-substep Pinocchio RK4):")
    for r in res["convergence"]["rows"]:
        print(f"  {r['integrator']:>12} {r['timestep_s'] * 1e3:6.2f} ms  {r['max_joint_error_rad']:.2e}")
    print(f"load average before/after: {res['machine']['load_average_before']} / {res['machine']['load_average_after']}")
    if args.out:
        Path(args.out).write_text(json.dumps(res, indent=2))
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
