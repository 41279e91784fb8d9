"""The command line's MuJoCo parts: ``gazectl simulate ... --plant mujoco [--actuator A]
[--imperfect k=v,...]`` and ``gazectl robustness``.

Kept apart from :mod:`gazectl.cli` so that its ``simulate`` gains the options with a few lines;
MuJoCo and the report are imported only when used.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, Callable, Optional

PLANTS = ("pinocchio", "mujoco")
ENGINES = ("auto", "cpp", "python")  # gazectl.sim.mujoco_cpp.ENGINES (MuJoCo imported only when used)
ACTUATORS = ("torque", "position", "velocity")


def add_plant_arguments(sp: argparse.ArgumentParser) -> None:
    """``--plant``, ``--actuator``, ``--imperfect`` of ``gazectl simulate``."""
    sp.add_argument("--plant", default="pinocchio", choices=PLANTS,
                    help="the simulated head: Pinocchio's rigid bodies (default) or MuJoCo (pip install 'gazectl[mujoco]')")
    sp.add_argument("--actuator", choices=ACTUATORS,
                    help="--plant mujoco: torque motors (default), or position / velocity servos driven by references")
    sp.add_argument("--imperfect", metavar="K=V,...",
                    help="--plant mujoco: the plant's imperfections, e.g. mass=1.3,friction=0.02,delay=5ms,encoder=4096 "
                         "(keys: mass, inertia, com, friction, damping, armature, gear, encoder, delay, q_noise/noise, "
                         "qd_noise, torque_noise, jitter)")
    sp.add_argument("--plant-seed", type=int, default=0, help="--plant mujoco: seed of the noise and the jitter")
    sp.add_argument("--engine", choices=ENGINES,
                    help="--plant mujoco: the plant's implementation: auto (default: the C++ plant where it can serve, "
                         "else the Python one), cpp, or python (the same trajectories, slower)")


def plant_option(args: argparse.Namespace) -> Optional[Callable[[Any], Any]]:
    """Checks the plant options before anything is built or run and returns ``make(head) ->
    MujocoPlant`` (None: the default Pinocchio plant).

    Raises:
        ValueError: an option without ``--plant mujoco``, an unknown or out-of-range imperfection
            (naming the parameter and its range), a negative seed.
    """
    if args.plant != "mujoco":
        for opt, value in (("--actuator", args.actuator), ("--imperfect", args.imperfect),
                           ("--engine", getattr(args, "engine", None))):
            if value is not None:
                raise ValueError(f"{opt} applies to --plant mujoco only (got --plant {args.plant})")
        return None
    from ..sim.imperfections import Imperfections

    imp = Imperfections.parse(args.imperfect) if args.imperfect else Imperfections()
    if args.plant_seed < 0:
        raise ValueError(f"--plant-seed must be an integer >= 0, got {args.plant_seed}")
    actuator = args.actuator or "torque"

    engine = getattr(args, "engine", None) or "auto"

    def make(head: Any) -> Any:
        from ..sim.mujoco_cpp import make_mujoco_plant
        from ..sim.mujoco_plant import DIVERGENCE_SPEED

        return make_mujoco_plant(head, actuator, imp, seed=args.plant_seed, divergence_speed=DIVERGENCE_SPEED,
                                 engine=engine)

    return make


def add_robustness_parser(sub: Any) -> None:
    """``gazectl robustness``."""
    rb = sub.add_parser("robustness", help="controllers x imperfections on a MuJoCo plant: tables, heatmaps, losers")
    rb.add_argument("--out", default="out/robustness", help="output folder (default out/robustness)")
    rb.add_argument("--quick", action="store_true", help="a small grid of short runs (ideal, 5 ms delay, all together)")
    rb.add_argument("--workers", type=int, default=None, help="worker processes (default: every CPU)")
    rb.add_argument("--controllers", help="comma-separated registered controllers (default: all)")
    rb.add_argument("--scenarios", help="comma-separated: paper-step, paper-moving, gaze-shift-25 (default: all)")
    rb.add_argument("--model", default="icub", choices=["icub", "paper"], help="the head (default icub)")
    rb.add_argument("--seed", type=int, default=0, help="the plant's noise and jitter seed (default 0)")
    rb.set_defaults(func=cmd_robustness)


def _names(text: Optional[str]) -> Optional[list]:
    return None if text is None else [s.strip() for s in text.split(",") if s.strip()]


def cmd_robustness(args: argparse.Namespace) -> int:
    from ..experiments import robustness as R
    from ..report._pool import available_cpus

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be an integer >= 1, got {args.workers}")
    make = R.Grid.quick_grid if args.quick else R.Grid.full
    grid = make(_names(args.controllers), _names(args.scenarios), head=args.model, seed=args.seed)
    workers = args.workers or available_cpus()
    n = len(grid.runs())

    def progress(done: int, total: int) -> None:
        print(f"\rgazectl robustness: {done}/{total} runs", end="", file=sys.stderr, flush=True)

    report = R.run_robustness(grid, Path(args.out), workers=workers, progress=progress)
    print(file=sys.stderr)
    counts = {s: sum(r.status == s for r in report.rows) for s in ("reached", "not_reached", "diverged", "error")}
    print(f"gazectl robustness: {n} runs in {report.wall_time:.1f} s on {report.workers} worker(s): "
          + ", ".join(f"{k} {v}" for k, v in counts.items() if v) + f"; wrote {args.out}")
    for line in report.losers():
        print(f"  {line['scenario']}, {line['imperfection']}: {line['line']}".replace("**", ""))
    return 0
