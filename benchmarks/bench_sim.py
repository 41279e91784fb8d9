"""Benchmark of the closed-loop simulator (gazectl.sim): real-time factor and where the time goes.

The scenario: the paper's step test (Alshakhs et al. 2023, Sec. III, Fig. 8), 4 s at 1 kHz, a
target for 0-2 s then another, in gazectl's iCub frame (root: x backward, y right, z up) with a
geometry like the paper's: [-1.7, 0.1, 1.55] m then [-1.1, 1.0, 0.95] m. For each controller
profile and substep count it runs the scenario `--repeats` times and reports the real-time factor
(simulated s / wall s: median, p99 and worst over the repeats), the C++ timing breakdown of the
median run per control tick [us] (IK, M and bias for the law, the plant's RK4, the rest), and the
largest joint-angle difference from a 32-substep run (how converged the integration is). The
substep counts are RK4's (``integrator="rk4"``; the simulator's default ``auto`` and ``rk5`` are
measured by benchmarks/bench_loop.py).

    python benchmarks/bench_sim.py [--repeats 7] [--out bench_sim.json]

Nothing here asserts; the target is a real-time factor >= 100 at 1 kHz.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import platform
import sys
from pathlib import Path
from typing import Any, Dict, List

import numpy as np

import gazectl
from gazectl.control import ControllerConfig
from gazectl.sim import SimConfig, simulate

TARGETS_M = ([-1.7, 0.1, 1.55], [-1.1, 1.0, 0.95])
DURATION_S = 4.0
SWITCH_TIME_S = 2.0


def step_targets(rate: float) -> np.ndarray:
    n = int(round(DURATION_S * rate)) + 1
    t = np.arange(n) / rate
    return np.where((t < SWITCH_TIME_S)[:, None], np.array(TARGETS_M[0]), np.array(TARGETS_M[1]))


def _pct(x: List[float]) -> Dict[str, float]:
    a = np.asarray(x, dtype=float)
    return {"p50": float(np.median(a)), "p99": float(np.percentile(a, 99)), "min": float(a.min()),
            "max": float(a.max()), "samples": int(a.size)}


def run(repeats: int = 7, substeps=(2, 4, 1), rate: float = 1000.0) -> Dict[str, Any]:
    model = gazectl.icub()
    targets = step_targets(rate)
    profiles = {"paper": ControllerConfig.paper(), "tuned": ControllerConfig.tuned()}
    out: Dict[str, Any] = {
        "scenario": {"model": model.name, "duration_s": DURATION_S, "rate_hz": rate, "targets_m": TARGETS_M,
                     "switch_time_s": SWITCH_TIME_S},
        "machine": {"python": sys.version.split()[0], "platform": platform.platform(), "processor": platform.processor()},
        "date": _dt.datetime.now().isoformat(timespec="seconds"),
        "runs": [],
    }
    try:
        import pinocchio

        out["machine"]["pinocchio"] = pinocchio.__version__
    except ImportError:  # pragma: no cover
        pass
    for pname, ctrl in profiles.items():
        ref = simulate(model, targets, ctrl, SimConfig(duration=DURATION_S, rate=rate, substeps=32, integrator="rk4"))
        for sub in substeps:
            cfg = SimConfig(duration=DURATION_S, rate=rate, substeps=sub, integrator="rk4")
            simulate(model, targets, ctrl, cfg)  # warm-up
            results = [simulate(model, targets, ctrl, cfg) for _ in range(repeats)]
            rtf = [r.real_time_factor for r in results]
            med = results[int(np.argsort(rtf)[len(rtf) // 2])]
            ticks = len(med)
            per_tick_us = {k: 1e6 * v / ticks for k, v in med.timing.items()}
            row = {
                "profile": pname,
                "substeps": sub,
                "real_time_factor": _pct(rtf),
                # the worst repeat has the lowest factor: report it as the tail
                "real_time_factor_worst": float(min(rtf)),
                "wall_time_s": _pct([r.wall_time for r in results]),
                "timing_per_tick_us": per_tick_us,
                "timing_share": {k: v / med.timing["total"] for k, v in med.timing.items() if k != "total"},
                "max_q_diff_vs_32_substeps_rad": float(np.max(np.abs(med.q - ref.q))),
                "final_gaze_error_deg": float(np.degrees(med.gaze_error[-1])),
            }
            out["runs"].append(row)
    return out


def format_table(res: Dict[str, Any]) -> str:
    lines = [
        f"closed loop, {res['scenario']['model']}, {res['scenario']['duration_s']} s at {res['scenario']['rate_hz']:.0f} Hz "
        f"(step scenario), real-time factor = simulated s / wall s",
        f"{'profile':7s} {'sub':>3s} {'RTF p50':>8s} {'worst':>7s} | per tick [us]: {'ctl':>5s} {'dyn':>5s} {'rk4':>6s} "
        f"{'other':>5s} {'total':>6s} | max |q - q(32 sub)| [rad]",
    ]
    for r in res["runs"]:
        t = r["timing_per_tick_us"]
        lines.append(
            f"{r['profile']:7s} {r['substeps']:3d} {r['real_time_factor']['p50']:8.1f} {r['real_time_factor_worst']:7.1f} | "
            f"{'':14s} {t['controller']:5.2f} {t['dynamics']:5.2f} {t['integration']:6.2f} {t['other']:5.2f} {t['total']:6.2f} | "
            f"{r['max_q_diff_vs_32_substeps_rad']:.2g}"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7, help="runs per configuration (default 7)")
    ap.add_argument("--substeps", type=int, nargs="+", default=[2, 4, 1], help="RK4 substep counts (default 2 4 1)")
    ap.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    ap.add_argument("--out", type=Path, default=Path("bench_sim.json"), help="JSON output (default bench_sim.json)")
    a = ap.parse_args(argv)
    if a.repeats < 1:
        ap.error("--repeats must be >= 1")
    res = run(a.repeats, tuple(a.substeps), a.rate)
    print(format_table(res))
    a.out.write_text(json.dumps(res, indent=2))
    print(f"saved {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
