"""Benchmark of the one control loop: real-time factor of the one-eye, stereo and moving-torso runs.

Each run is 4 s at 1 kHz with the tuned controller on the Pinocchio plant, on the simulator's
default integrator (``auto`` with 2 substeps: one 5th-order step per tick where no joint stop acts,
two RK4 substeps where one does), or ``--integrator rk4`` (2 RK4 substeps) or ``--integrator rk5
--substeps 1`` (one 5th-order step per tick, stops or not):
  one-eye:  gazectl.icub(), the paper's step scenario (two targets, 2 s each);
  stereo:   gazectl.icub_stereo(), the first 4 s of the stereo-depths scenario (2 m, then 0.5 m);
  torso:    gazectl.icub() on iCub's torso swaying in yaw (+-10 deg, 1 Hz) under a fixed world target.
For each, `--repeats` runs give the real-time factor (simulated s / wall s of the whole call:
median, worst) and, of the median run, the loop's time per tick [us] (controller, the controller
model's M and b, the plant, recording).

`--baseline-python PY` runs the same measurement, in the same invocation, with another Python
environment's gazectl (e.g. an install of an earlier commit): the ratio of the two medians is the
number that travels between machines. Both APIs are handled (gazectl.sim and the earlier
gazectl.simulate).

    python benchmarks/bench_loop.py [--repeats 7] [--baseline-python OTHER/bin/python] [--out bench_loop.json]

Per case the JSON also holds the largest joint-angle difference of the measured setting's run from
the same run on RK4 at 64 substeps per period (``max_q_error_vs_rk4_64_substeps_rad``): the plant's
accuracy, which a faster setting must keep.

Nothing here asserts; the target is a real-time factor >= 100 for all three on one core.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any, Dict, List

import numpy as np

DURATION_S = 4.0
RATE_HZ = 1000.0
SUBSTEPS = 2  # integrator steps per control period (the simulator's default; --substeps)
INTEGRATOR = "auto"  # the Pinocchio plant's step (--integrator; the simulator's default: rk5 where no stop acts, else RK4)
REFERENCE_SUBSTEPS = 64  # the accuracy reference: RK4 at 64 substeps per period


def _cases(integrator=None, substeps=None):
    """(name, callable running one simulation and returning its result) for the installed gazectl."""
    integrator = INTEGRATOR if integrator is None else integrator
    substeps = SUBSTEPS if substeps is None else substeps
    import gazectl
    from gazectl.experiments import scenarios

    try:  # the one loop
        from gazectl.control import ControllerConfig
        from gazectl.sim import SimConfig, simulate

        stereo_sim = simulate
    except ImportError:  # an earlier gazectl: two loops
        from gazectl.simulate import ControllerConfig, SimConfig, simulate, simulate_stereo as stereo_sim
    from gazectl.heads.torso import TorsoMotion

    mono, stereo = gazectl.icub(), gazectl.icub_stereo()
    step = scenarios.builtin("paper-step", mono)
    depths = scenarios.stereo_scenario("stereo-depths", stereo)
    ahead = scenarios.torso_scenario("torso-sway-yaw", mono).scenario.target(np.zeros(1))[0]
    tuned = ControllerConfig.tuned()
    # an earlier gazectl has RK4 only (no SimConfig.integrator); a later one's default is auto
    import dataclasses

    has = any(f.name == "integrator" for f in dataclasses.fields(SimConfig))
    if not has and integrator != "rk4":
        raise SystemExit(f"this gazectl has RK4 only: --integrator {integrator} cannot be measured")
    ik = {"integrator": integrator} if has else {}
    cfg = SimConfig(duration=DURATION_S, rate=RATE_HZ, q0=step.q0.copy(), substeps=substeps, **ik)
    return [
        ("one-eye", lambda: simulate(mono, step.target, tuned, cfg)),
        ("stereo", lambda: stereo_sim(stereo, depths.target, tuned,
                                      SimConfig(duration=DURATION_S, rate=RATE_HZ, substeps=substeps, **ik))),
        ("torso", lambda: simulate(mono, ahead, tuned, SimConfig(duration=DURATION_S, rate=RATE_HZ, substeps=substeps,
                                                                 torso=TorsoMotion.sway("yaw", np.radians(10), 1.0), **ik))),
    ]


def accuracy() -> Dict[str, float]:
    """Per case, the largest joint-angle difference [rad] of the measured setting's run from the same
    run on RK4 at REFERENCE_SUBSTEPS substeps per period (how converged the plant's integration is)."""
    ref = dict(_cases("rk4", REFERENCE_SUBSTEPS))
    return {name: float(np.max(np.abs(np.asarray(run().q) - np.asarray(ref[name]().q)))) for name, run in _cases()}


def _final_gaze_error(r: Any) -> float:
    """The worst eye's gaze error at the end [rad] (either API's result)."""
    if hasattr(r, "gaze_errors"):
        return float(np.nanmax(r.gaze_errors[-1]))
    if hasattr(r, "gaze_error_right"):
        return float(max(r.gaze_error_right[-1], r.gaze_error_left[-1]))
    return float(r.gaze_error[-1])


def measure(repeats: int) -> Dict[str, Any]:
    import gazectl

    out: Dict[str, Any] = {"gazectl": getattr(gazectl, "__version__", "?"), "python": platform.python_version(),
                           "cases": {}}
    for name, run in _cases():
        run()  # warm-up
        res = [run() for _ in range(repeats)]
        rtf = [r.real_time_factor for r in res]
        med = res[int(np.argsort(rtf)[len(rtf) // 2])]
        ticks = len(med)
        out["cases"][name] = {
            "integrator": INTEGRATOR, "substeps": SUBSTEPS,
            "real_time_factor_p50": float(np.median(rtf)),
            "real_time_factor_worst": float(min(rtf)),
            "real_time_factor_all": [float(x) for x in rtf],
            "per_tick_us": {k: 1e6 * float(v) / ticks for k, v in med.timing.items()},
            "final_gaze_error_deg": float(np.degrees(_final_gaze_error(med))),
        }
    for name, err in accuracy().items():
        out["cases"][name][f"max_q_error_vs_rk4_{REFERENCE_SUBSTEPS}_substeps_rad"] = err
    return out


def main(argv: List[str] = None) -> int:
    global SUBSTEPS, INTEGRATOR
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7, help="runs per case (default 7)")
    ap.add_argument("--baseline-python", help="another environment's python to measure in the same run")
    ap.add_argument("--substeps", type=int, default=SUBSTEPS, help="integrator steps per period (default 2)")
    ap.add_argument("--integrator", choices=["rk4", "rk5", "auto"], default=INTEGRATOR,
                    help="the plant's step (default auto: rk5 where no stop acts, else RK4; rk4; rk5: Butcher's "
                         "six-stage 5th-order step)")
    ap.add_argument("--out", type=Path, default=Path("bench_loop.json"), help="JSON output (default bench_loop.json)")
    ap.add_argument("--measure-only", action="store_true", help=argparse.SUPPRESS)  # the child process
    a = ap.parse_args(argv)
    if a.repeats < 1:
        ap.error("--repeats must be >= 1")
    SUBSTEPS, INTEGRATOR = a.substeps, a.integrator
    if a.measure_only:
        print(json.dumps(measure(a.repeats)))
        return 0
    doc: Dict[str, Any] = {
        "date": _dt.datetime.now().isoformat(timespec="seconds"),
        "machine": {"platform": platform.platform(), "processor": platform.processor()},
        "duration_s": DURATION_S, "rate_hz": RATE_HZ, "substeps": a.substeps, "integrator": a.integrator,
        "command": "python benchmarks/bench_loop.py " + " ".join(Path(x).name if Path(x).is_absolute() else x
                                                                  for x in (argv if argv is not None else sys.argv[1:])),
    }
    runs = {}
    if a.baseline_python:  # interleave: baseline, this, baseline again (drift on a shared machine shows)
        child = [a.baseline_python, str(Path(__file__).resolve()), "--measure-only", "--repeats", str(a.repeats),
                 "--substeps", str(a.substeps), "--integrator", a.integrator]
        runs["baseline"] = json.loads(subprocess.run(child, check=True, capture_output=True, text=True).stdout)
    runs["this"] = measure(a.repeats)
    doc["runs"] = runs
    print(f"real-time factor, {DURATION_S} s at {RATE_HZ:.0f} Hz, tuned controller, Pinocchio plant, {a.substeps} "
          f"{a.integrator} step(s) per tick (median of {a.repeats})")
    for name, c in runs["this"]["cases"].items():
        t = c["per_tick_us"]
        line = (f"  {name:8s} {c['real_time_factor_p50']:7.1f}x (worst {c['real_time_factor_worst']:6.1f}x)  per tick "
                f"[us]: controller {t.get('controller', t.get('ik', float('nan'))):.2f}, dynamics {t['dynamics']:.2f}, "
                f"plant {t['integration']:.2f}, other {t['other']:.2f}; max |q - q_ref| "
                f"{c[f'max_q_error_vs_rk4_{REFERENCE_SUBSTEPS}_substeps_rad']:.2g} rad")
        if "baseline" in runs:
            b = runs["baseline"]["cases"][name]["real_time_factor_p50"]
            line += f"  | baseline {b:7.1f}x, ratio {c['real_time_factor_p50'] / b:.2f}"
        print(line)
    a.out.write_text(json.dumps(doc, indent=2))
    print(f"saved {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
