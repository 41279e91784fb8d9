"""How still a gaze can be held on the MuJoCo plant's realistic preset: the floor under issue 23's
"within 0.1 deg by the plant's ground truth" on position servos (and issue 20's final-error margins).

On iCub with its rotors at 1 kHz (the preset of :data:`gazectl.experiments.robustness.REALISTIC`:
4096-count encoders (0.088 deg a count) with a differenced velocity, 5 ms delay, noise, friction, +30 %
mass, firmware servos, the motors' speed line), each mode of the robustness grid makes the 25 deg gaze
shift over ``--seeds`` plant seeds, held for ``--duration`` (2 s); after it (from ``--from``, 1 s: the
min-jerk neck's 0.75 s are over, to the end) the true gaze error is
summarised per seed: its RMS, its 100 ms means (what bench_serve.py's "mean over 100 ms after the result"
measures) and the share of those windows within 0.1 deg. The final instant's error (the grid's
``final_error_deg``) is beside them: one sample of a noisy plant.

    python benchmarks/bench_rest.py --out benchmarks/results/bench_rest.json

Nothing here asserts; the JSON holds every seed's numbers.
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Any, Dict, List

import numpy as np

import gazectl
from gazectl.experiments import robustness as R

from _results import finish  # benchmarks/_results.py (the script's folder is on sys.path)

MODES = ("minjerk-position", "servo-position", "servo-velocity", "observed")


def _run(mode: str, seed: int, duration: float) -> Any:
    from gazectl.sim import SimConfig, simulate
    from gazectl.sim.mujoco_cpp import make_mujoco_plant
    from gazectl.sim.mujoco_plant import DIVERGENCE_SPEED

    head = gazectl.icub(rotors=True)
    imp = R.imperfections_of(R.REALISTIC)
    entry = R.CONTROLLERS[mode]
    sc = R.scenario_for(R.GAZE_SHIFT, head)
    plant = make_mujoco_plant(head, entry.actuator, imp, seed=seed, divergence_speed=DIVERGENCE_SPEED)
    return simulate(head, sc.target, entry.config(imp), SimConfig(duration=duration, q0=sc.q0.copy(),
                                                                 qd0=sc.qd0.copy()), plant=plant)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="bench_rest.json")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--from", dest="start", type=float, default=1.0, help="start of the window at rest [s]")
    ap.add_argument("--duration", type=float, default=2.0, help="the run's length [s] (the grid's shift: 1 s)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    modes: Dict[str, Any] = {}
    for mode in MODES:
        per: List[Dict[str, Any]] = []
        for seed in range(args.seeds):
            r = _run(mode, seed, args.duration)
            e = np.degrees(r.gaze_error[r.t >= args.start])
            n = len(e) // 100
            windows = e[: n * 100].reshape(n, 100).mean(axis=1)
            per.append({"seed": seed, "rms_deg": float(np.sqrt(np.mean(e ** 2))), "max_deg": float(e.max()),
                        "window_means_deg": windows.tolist(), "windows_within_0.1": int(np.sum(windows <= 0.1)),
                        "windows": int(n), "final_deg": float(e[-1]),
                        "fault": [ev["message"] for ev in r.events if ev.get("kind") in ("fault", "diverged")]})
        w_all = np.concatenate([p["window_means_deg"] for p in per])
        modes[mode] = {"rms_deg_mean": float(np.mean([p["rms_deg"] for p in per])),
                       "final_deg_mean": float(np.mean([p["final_deg"] for p in per])),
                       "window_mean_deg": {"p50": float(np.median(w_all)), "p90": float(np.quantile(w_all, 0.9)),
                                           "max": float(w_all.max())},
                       "windows_within_0.1": f"{int(np.sum(w_all <= 0.1))}/{len(w_all)}", "per_seed": per}
        print(f"{mode:18s} RMS at rest {modes[mode]['rms_deg_mean']:.3f} deg, 100 ms means p50 "
              f"{modes[mode]['window_mean_deg']['p50']:.3f} / max {modes[mode]['window_mean_deg']['max']:.3f} deg, "
              f"{modes[mode]['windows_within_0.1']} within 0.1 deg; final instant {modes[mode]['final_deg_mean']:.3f} deg")
    result = {"command": "python benchmarks/bench_rest.py --out benchmarks/results/bench_rest.json",
              "head": "icub (rotors)", "preset": R.REALISTIC, "scenario": R.GAZE_SHIFT, "window_start_s": args.start,
              "duration_s": args.duration,
              "seeds": args.seeds, "modes": modes}
    best = min(MODES[:3], key=lambda m: modes[m]["rms_deg_mean"])
    return finish(result, args.out, t0, {f"a position/velocity servo mode holds every 100 ms mean within 0.1 deg "
                                         f"(best RMS: {best})": modes[best]["windows_within_0.1"].split("/")[0]
                                         == modes[best]["windows_within_0.1"].split("/")[1]})


if __name__ == "__main__":
    raise SystemExit(main())
