"""Servo modes against torque modes and iCub's min-jerk baseline on the MuJoCo plant (issue 20).

On iCub at 1 kHz, every registered controller of the robustness report (torque modes, iCub's
min-jerk baseline on position servos, gazectl's servo modes on position and velocity servos) on
the ideal plant and on the realistic preset (:data:`gazectl.experiments.robustness.REALISTIC`, on iCub with its
motors' rotor inertia, ``icub(rotors=True)``, which the controllers' model knows; also on the bare rigid bodies):
and on "all together" (the same flaws with ideal servos), per mode the 25 deg gaze shift's time to gaze (0.5 deg for good) and final error, the paper step's
final error, the paper's moving target's pursuit RMS. Then every mode with each flaw ALONE
(what each flaw costs the tuned sliding mode, and the others), and the main sequence: eye-only saccades of 5-40 deg
(the neck blocked at 0) against 2.2 ms/deg + 21 ms, the duration measured as eye-movement studies
do (the eyes' speed above 30 deg/s, first to last crossing; the time to gaze within 0.5 deg beside). The targets are checked and written, met or
not, with the numbers.

The main grid runs on ``--seeds`` plant seeds (default 8: the noise and jitter draws) and its numbers are means
over them, each seed's beside: a final error is one instant of a noisy plant (the min-jerk baseline's 25 deg
shift ends 0.006-0.17 deg off over seeds 0-7), too noisy for a +0.01 deg margin on one seed. The best-per-cell
ranking, the single-flaw runs and the main sequence are seed 0's.

    python benchmarks/bench_servo.py --out benchmarks/results/bench_servo.json            # full size
    python benchmarks/bench_servo.py --out /tmp/b.json --quick                            # short runs

Needs the ``mujoco`` extra. Wall time on 2 shared cores: a few minutes (full).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from typing import Any, Dict, List

import numpy as np

import gazectl
from gazectl.experiments import robustness as R
from gazectl.experiments.robustness_report import fault_text

from _results import finish  # benchmarks/_results.py (the script's folder is on sys.path)

COMMAND = "python benchmarks/bench_servo.py --out benchmarks/results/bench_servo.json"
TORQUE = ("paper", "tuned", "tuned+delay-compensation", "ctpd", "observed")
SERVO = ("servo-position", "servo-velocity")
BASELINE = "minjerk-position"
SACCADES_DEG = (5.0, 10.0, 20.0, 30.0, 40.0)
#: The realistic preset less its torque noise (on the head with its rotors, as the realistic row).
NO_TORQUE_NOISE = "realistic without torque noise"
#: The realistic preset on the bare rigid bodies (no rotor inertia: the eyes ~1.5e-6 kg m^2), as before issue 20's
#: rotors: what the torque noise does to an eye without its motor.
BARE = "realistic, bare rigid bodies"
#: The speed threshold that delimits a saccade [deg/s] (the usual 30 deg/s onset/offset criterion).
SACCADE_SPEED_DEG_S = 30.0


def _deg(x: Any) -> Any:
    return None if x is None or not math.isfinite(x) else math.degrees(x)


def _fault(r: Any) -> Any:
    return fault_text(r) or None  # the controller fault the run ended in, or None


def _summary(report: R.RobustnessReport, imperfection: str, controllers) -> Dict[str, Any]:
    out = {}
    for c in controllers:
        g = report.cell(R.GAZE_SHIFT, imperfection, c)
        st = report.cell("paper-step", imperfection, c)
        mv = report.cell("paper-moving", imperfection, c)
        out[c] = {"gaze_shift_25": {"status": g.status, "time_to_gaze_s": g.time_to_gaze_05_s,
                                    "final_error_deg": _deg(g.final_gaze_error_rad), "fault": _fault(g)},
                  "paper_step": {"status": st.status, "final_error_deg": _deg(st.final_gaze_error_rad),
                                 "fault": _fault(st)},
                  "paper_moving": {"status": mv.status, "pursuit_rms_deg": _deg(mv.pursuit_rms_rad),
                                   "fault": _fault(mv)}}
    return out


def _mean_over_seeds(per_seed: List[Dict[str, Any]]) -> Dict[str, Any]:
    """One mode's summary over the seeds: each number the mean over seeds (None if any seed has none:
    a time to gaze never reached), each status as its count ("reached 7/8"), the first fault, and
    every seed's numbers in ``per_seed``."""
    n = len(per_seed)
    out: Dict[str, Any] = {}
    for c in per_seed[0]:
        out[c] = {}
        for scen, first in per_seed[0][c].items():
            xs = [ps[c][scen] for ps in per_seed]
            agg: Dict[str, Any] = {}
            for k in first:
                vals = [x[k] for x in xs]
                if k == "status":
                    counts = {v: vals.count(v) for v in dict.fromkeys(vals)}
                    agg[k] = vals[0] if len(counts) == 1 else ", ".join(f"{v} {m}/{n}" for v, m in counts.items())
                elif k == "fault":
                    agg[k] = next((v for v in vals if v), None)
                else:
                    agg[k] = None if any(v is None for v in vals) else float(np.mean(vals))
            agg["per_seed"] = {k: [x[k] for x in xs] for k in first if k not in ("status", "fault")}
            out[c][scen] = agg
    return out


def _saccade(head, config, imp_text: str, amplitude_deg: float, duration: float) -> Dict[str, Any]:
    """One eye-only saccade from rest at zero to a target amplitude_deg to the right, 1 m away."""
    from gazectl.control import GazeController
    from gazectl.experiments.sweep.targets import gaze_frame
    from gazectl.sim import SimConfig, simulate
    from gazectl.sim.mujoco_cpp import make_mujoco_plant
    from gazectl.sim.mujoco_plant import DIVERGENCE_SPEED

    imp = R.imperfections_of(imp_text)
    entry = R.CONTROLLERS[config]
    c = GazeController(head, entry.config(imp), 1000.0)
    for j in range(3):
        c.block_neck(j, 0.0)
    p = gaze_frame(head).point(math.radians(amplitude_deg), 0.0, 1.0)
    plant = make_mujoco_plant(head, entry.actuator, imp, seed=0, divergence_speed=DIVERGENCE_SPEED)
    res = simulate(c, p, config=SimConfig(duration=duration, rate=1000.0), plant=plant)
    e = np.degrees(res.gaze_error)
    bad = np.flatnonzero(~(e <= 0.5))
    t05 = None if bad.size and bad[-1] == len(e) - 1 else (float(res.t[bad[-1] + 1]) if bad.size else 0.0)
    # the saccade's duration as eye-movement studies measure it: the eyes' (true) angular speed above
    # SACCADE_SPEED_DEG_S from its first to its last crossing
    speed = np.degrees(np.linalg.norm(res.qd[:, 3:5], axis=1))
    fast = np.flatnonzero(speed > SACCADE_SPEED_DEG_S)
    dur = None if fast.size == 0 or fast[-1] == len(speed) - 1 else float(res.t[fast[-1] + 1] - res.t[fast[0]])
    return {"amplitude_deg": amplitude_deg, "duration_s": dur, "time_to_gaze_05_s": t05, "final_error_deg": float(e[-1]),
            "peak_speed_deg_s": float(speed.max()), "main_sequence_s": (2.2 * amplitude_deg + 21.0) * 1e-3,
            "fault": next((f"{e['message']} at t = {e['t']:.3f} s" for e in res.events if e["kind"] == "fault"), None)}


def main(argv: List[str] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="JSON file to write")
    ap.add_argument("--quick", action="store_true", help="short runs (development): the quick grid's durations")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=8,
                    help="the main grid's plant seeds 0..N-1 (noise, jitter); its numbers are means over them")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    head = gazectl.icub()
    make = R.Grid.quick_grid if args.quick else R.Grid.full
    controllers = TORQUE + (BASELINE,) + SERVO
    g = make(list(controllers))
    rows = tuple(c for c in R.IMPERFECTIONS if c.label in ("ideal", "all together", "realistic")) + (
        R.ImperfectionCase(NO_TORQUE_NOISE, ",".join(x for x in R.REALISTIC.split(",") if not x.startswith("torque_noise")),
                           rotors=True),
        R.ImperfectionCase(BARE, R.REALISTIC))
    grid = R.Grid(g.controllers, rows, g.scenarios, g.durations, quick=g.quick).checked()
    if args.seeds < 1:
        ap.error(f"--seeds must be >= 1, got {args.seeds}")
    reports = [R.run_robustness(dataclasses.replace(grid, seed=seed), workers=args.workers) for seed in range(args.seeds)]
    main_report = reports[0]
    labels = ("ideal", "all together", "realistic", NO_TORQUE_NOISE, BARE)
    singles = tuple(c for c in R.IMPERFECTIONS if c.label == "ideal" or c.label in [s.label for s in R._SINGLE])
    sgrid = R.Grid(controllers, singles, g.scenarios, g.durations, quick=g.quick).checked()
    single_report = R.run_robustness(sgrid, workers=args.workers)

    result: Dict[str, Any] = {
        "command": COMMAND + (" --quick" if args.quick else ""),
        "head": "icub", "rate_hz": 1000.0, "quick": bool(args.quick),
        "realistic_preset": R.REALISTIC,
        "durations_s": g.durations,
        "seeds": args.seeds,
        "modes": {label: _mean_over_seeds([_summary(r, label, controllers) for r in reports]) for label in labels},
        "rows": [{"label": c.label, "text": c.text or "ideal", "rotors": c.rotors} for c in rows],
        "best_per_cell": main_report.best_per_cell(),  # seed 0's grid
        "single_flaw": {c: {case.label: _summary(single_report, case.label, [c])[c] for case in singles}
                        for c in controllers},
    }
    # the main sequence: eye-only saccades, neck blocked
    ms: Dict[str, Any] = {}
    for c in ("tuned", "tuned+delay-compensation", "observed") + SERVO:
        ms[c] = {}
        for label, text, h in (("ideal", "", head), ("realistic", R.REALISTIC, gazectl.icub(rotors=True))):
            ms[c][label] = [_saccade(h, c, text, a, 0.3 if args.quick else 0.5) for a in SACCADES_DEG]
    result["main_sequence"] = ms

    # targets
    targets: Dict[str, Any] = {}
    for preset, s in [(p, x) for p in ("realistic", NO_TORQUE_NOISE, "all together", BARE)
                      for x in SERVO + ("observed",)]:
        real = result["modes"][preset]
        mj = real[BASELINE]
        m = real[s]
        t_ok = (m["gaze_shift_25"]["time_to_gaze_s"] is not None and mj["gaze_shift_25"]["time_to_gaze_s"] is not None
                and m["gaze_shift_25"]["time_to_gaze_s"] <= 0.5 * mj["gaze_shift_25"]["time_to_gaze_s"])
        e_ok = m["gaze_shift_25"]["final_error_deg"] <= mj["gaze_shift_25"]["final_error_deg"] + 0.01
        st_ok = m["paper_step"]["final_error_deg"] <= mj["paper_step"]["final_error_deg"] + 0.01
        p_ok = m["paper_moving"]["pursuit_rms_deg"] <= mj["paper_moving"]["pursuit_rms_deg"]
        targets[f"{s} beats min-jerk ({preset})"] = {
            "gaze_shift_time <= 0.5x": t_ok, "gaze_shift_final <= +0.01 deg": e_ok,
            "paper_step_final <= +0.01 deg": st_ok, "pursuit_rms <=": p_ok, "all": t_ok and e_ok and st_ok and p_ok}
    for c, per in ms.items():
        for label, tol in (("ideal", 0.25), ("realistic", 0.5)):
            ok = [x["duration_s"] is not None and abs(x["duration_s"] - x["main_sequence_s"]) <= tol * x["main_sequence_s"]
                  for x in per[label]]
            targets[f"main sequence {c} {label} (within {int(tol * 100)} %)"] = {
                "per_amplitude": dict(zip([f"{a:g} deg" for a in SACCADES_DEG], ok)), "all": all(ok)}
    two_x = []
    for b in result["best_per_cell"]:  # the target's cells: the realistic preset's
        if b["imperfection"] != "realistic":
            continue
        r = b["torque_over_servo"]
        two_x.append({"scenario": b["scenario"], "imperfection": b["imperfection"], "torque_over_servo": r,
                      "within_2x": r is not None and r <= 2.0})
    targets["best torque within 2x best servo (realistic)"] = {"cells": two_x, "all": all(x["within_2x"] for x in two_x)}
    result["targets"] = targets
    return finish(result, args.out, t0, {k: v["all"] for k, v in targets.items()})


if __name__ == "__main__":
    raise SystemExit(main())
