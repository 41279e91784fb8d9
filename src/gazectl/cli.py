"""The ``gazectl`` command line.

    gazectl ik X,Y,Z [X,Y,Z ...] [--targets FILE.csv|FILE.npy] [--model icub|paper|FILE] [--out FILE]
    gazectl info [--model ...] | gazectl info FILE.urdf
    gazectl bench ik [--n N] [--out FILE.json]
    gazectl simulate SCENARIO [--model ...] [--profile paper|tuned] [--gains k=v,...] [--rate HZ]
                     [--duration S] [--out DIR]
    gazectl paper [--out DIR] [--model paper|icub]

Units at this edge: targets in metres (base frame), angles out in radians unless ``--degrees``.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import re
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from . import robot_cli
from .model import DEFAULT_NECK_PASSES, JOINT_NAMES, BatchResult, HeadModel, NeckRule, Status, icub, load_model, paper_head


class CliError(Exception):
    """A user error: printed without a traceback, exit status 2."""


def _model(spec: str, eye: str) -> Any:  # a HeadModel, or a PanTiltHead from a robot file
    if spec == "icub":
        return icub(eye)
    if spec == "paper":
        return paper_head(eye)
    p = Path(spec)
    if p.suffix.lower() in (".json", ".toml"):
        return load_model(p)
    if robot_cli.is_robot_file(spec):
        return robot_cli.load(spec, eye).head
    raise CliError(f"--model must be 'icub', 'paper' or a .json/.toml DH file (or a .urdf/.xml robot file), got {spec!r}")


def _parse_point(text: str, what: str) -> List[float]:
    parts = [s for s in text.replace(";", ",").split(",") if s.strip()]
    try:
        vals = [float(s) for s in parts]
    except ValueError:
        raise CliError(f"{what} must be three numbers 'x,y,z', got {text!r}") from None
    if len(vals) != 3:
        raise CliError(f"{what} must be three numbers 'x,y,z', got {text!r}")
    return vals


def _read_targets(path: Path) -> np.ndarray:
    if not path.exists():
        raise CliError(f"targets file {str(path)!r} does not exist")
    if path.suffix.lower() == ".npy":
        try:
            a = np.load(path, allow_pickle=False)
        except Exception as e:  # noqa: BLE001 - any load failure is a user error here
            raise CliError(f"cannot read {str(path)!r} as .npy: {e}") from None
    else:
        rows: List[List[float]] = []
        with path.open(newline="") as f:
            for i, row in enumerate(csv.reader(f)):
                cells = [c.strip() for c in row if c.strip()]
                if not cells or cells[0].startswith("#"):
                    continue
                try:
                    rows.append([float(c) for c in cells[:3]])
                except ValueError:
                    if i == 0:  # a header line
                        continue
                    raise CliError(f"{str(path)!r} line {i + 1}: expected numbers x,y,z [m], got {row!r}") from None
                if len(cells) < 3:
                    raise CliError(f"{str(path)!r} line {i + 1}: expected three columns x,y,z [m], got {row!r}")
        a = np.array(rows, dtype=np.float64).reshape(-1, 3)
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3:
        raise CliError(f"targets in {str(path)!r} must be an (N, 3) array [m], got shape {a.shape}")
    return a


def _columns(degrees: bool) -> List[str]:
    unit = "deg" if degrees else "rad"
    return (
        ["x", "y", "z"]
        + [f"{n}_{unit}" for n in JOINT_NAMES]
        + ["status", "limited", f"gaze_error_{unit}", f"face_error_{unit}", f"side_tilt_{unit}"]
    )


def _rows(targets: np.ndarray, res: BatchResult, degrees: bool) -> List[list]:
    k = 180.0 / math.pi if degrees else 1.0
    rows = []
    for i in range(len(res)):
        limited = "+".join(n for j, n in enumerate(JOINT_NAMES) if int(res.limited[i]) & (1 << j))
        rows.append(
            [float(v) for v in targets[i]]
            + [float(v) * k for v in res.q[i]]
            + [Status(int(res.status[i])).label, limited]
            + [float(res.gaze_error[i]) * k, float(res.face_error[i]) * k, float(res.side_tilt[i]) * k]
        )
    return rows


def cmd_ik(args: argparse.Namespace) -> int:
    model = _model(args.model, args.eye)
    pts = [_parse_point(t, "target") for t in args.target]
    targets = np.array(pts, dtype=np.float64).reshape(-1, 3)
    if args.targets:
        targets = np.vstack([targets, _read_targets(Path(args.targets))])
    if targets.shape[0] == 0:
        raise CliError("no targets: give points 'x,y,z' [m] or --targets FILE.csv|FILE.npy")
    if not isinstance(model, HeadModel):  # a pan-tilt head from a robot file
        return robot_cli.cmd_ik_pan_tilt(args, model, targets)
    neck = None
    if args.neck is not None:
        neck = np.array(_parse_point(args.neck, "--neck"))
        if args.degrees_in:
            neck = np.radians(neck)
    roll = math.radians(args.roll) if args.degrees_in else args.roll
    try:
        res = model.solve_batch(targets, neck, rule=NeckRule.parse(args.rule), roll=roll, passes=args.passes)
    except ValueError as e:
        raise CliError(str(e)) from None
    header = {"model": model.name, "eye": model.eye_side, "rule": NeckRule.parse(args.rule).value}
    write_results(args, header, _columns(args.degrees), _rows(targets, res, args.degrees), res.counts(),
                  f"{model.name} ({model.eye_side} eye)")
    return 0


def write_results(args: argparse.Namespace, header: Dict[str, Any], cols: List[str], rows: List[list],
                  counts: Dict[str, int], what: str) -> None:
    """The ik results as CSV or JSON (``--format``, else by ``--out``'s suffix), to ``--out`` or stdout."""
    fmt = args.format or (Path(args.out).suffix.lstrip(".").lower() if args.out else "csv")
    if fmt not in ("csv", "json"):
        raise CliError(f"--format must be 'csv' or 'json', got {fmt!r}")
    if fmt == "json":
        doc = {
            **header,
            "units": {"position": "m", "angle": "deg" if args.degrees else "rad"},
            "columns": cols,
            "results": [dict(zip(cols, r)) for r in rows],
            "counts": counts,
        }
        text = json.dumps(doc, indent=2) + "\n"
    else:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([f"{v:.12g}" if isinstance(v, float) else v for v in r])
        text = buf.getvalue()
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
        summary = ", ".join(f"{k} {v}" for k, v in counts.items() if v)
        print(f"gazectl ik: {len(rows)} targets on {what}: {summary}; wrote {out}")
    else:
        sys.stdout.write(text)


def cmd_info(args: argparse.Namespace) -> int:
    if args.file or robot_cli.is_robot_file(args.model):
        return robot_cli.cmd_info_robot(args.file or args.model, args.eye)
    model = _model(args.model, args.eye)
    print(repr(model))
    print(f"provenance: {model.provenance}")
    print(f"r_f (roll/yaw intersection to face line): {model.r_f:.5f} m; head radius {model.head_radius:.3f} m")
    for i, name in enumerate(JOINT_NAMES):
        j = model.joint(i)
        est = " (estimate)" if j["inertia_estimated"] else ""
        print(
            f"  {name:11s} [{math.degrees(j['lower']):6.1f}, {math.degrees(j['upper']):6.1f}] deg, "
            f"{math.degrees(j['velocity_limit']):5.0f} deg/s, {j['effort_limit']:.2f} N m, link {j['mass']:.4f} kg{est}"
        )
    return 0


def cmd_bench_ik(args: argparse.Namespace) -> int:
    from . import bench

    baselines = tuple(b for b in args.baselines.split(",") if b) if args.baselines else ()
    result = bench.run_ik(
        n=args.n, seed=args.seed, baselines=baselines, baseline_n=args.baseline_n, out=args.out,
        batch_n=args.batch_n,
    )
    print(bench.format_table(result))
    if args.out:
        print(f"wrote {args.out}")
    return 0


def _parse_gains(text: Optional[str]) -> Dict[str, str]:
    """'neck_lambda=3.5,neck_k=15' -> {'neck_lambda': '3.5', 'neck_k': '15'} (typed later)."""
    out: Dict[str, str] = {}
    for item in (text or "").split(","):
        if not item.strip():
            continue
        key, eq, value = item.partition("=")
        if not eq or not key.strip() or not value.strip():
            raise CliError(f"--gains takes key=value pairs separated by commas, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def cmd_simulate(args: argparse.Namespace) -> int:
    from . import paper
    from .scenarios import get_scenario

    from .scenarios import torso_scenario, torso_scenario_names

    from .scenarios import stereo_scenario, stereo_scenario_names

    if args.scenario in stereo_scenario_names():  # both eyes: the 6-joint stereo head
        from .stereo import icub_stereo

        if args.model != "icub":
            raise CliError(f"the stereo scenarios {list(stereo_scenario_names())} run on --model icub only")
        if not (math.isfinite(args.rate) and args.rate > 0):
            raise CliError(f"--rate must be a positive number [Hz], got {args.rate}")
        if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
            raise CliError(f"--duration must be a positive number [s], got {args.duration}")
        if args.no_compensation or args.level != "gravity":
            raise CliError("--no-compensation and --level apply to the moving-torso scenarios only")
        try:
            controller = paper.controller_for(args.profile, _parse_gains(args.gains))
        except RuntimeError as e:
            raise CliError(str(e)) from None
        stereo = icub_stereo()
        sc = stereo_scenario(args.scenario, stereo)
        out = Path(args.out) if args.out else Path("out") / f"{sc.name}-{args.profile}"
        run = paper.run_stereo_scenario(sc, stereo, controller, profile=args.profile, rate=args.rate,
                                        duration=args.duration, out_dir=out, figures=not args.no_figures)
        print(paper.format_stereo_run(run, out))
        return 0

    model = _model(args.model, args.eye)
    torso = None
    if args.scenario in torso_scenario_names():
        ts = torso_scenario(args.scenario, model)
        scenario, torso = ts.scenario, ts.torso
    else:
        try:
            scenario = get_scenario(args.scenario, model)
        except ValueError as e:
            raise CliError(f"{e}; moving-torso scenarios: {list(torso_scenario_names())}") from None
    if not (math.isfinite(args.rate) and args.rate > 0):
        raise CliError(f"--rate must be a positive number [Hz], got {args.rate}")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise CliError(f"--duration must be a positive number [s], got {args.duration}")
    try:
        controller = paper.controller_for(args.profile, _parse_gains(args.gains))
    except RuntimeError as e:
        raise CliError(str(e)) from None
    out = Path(args.out) if args.out else Path("out") / f"{scenario.name}-{args.profile}"
    if torso is None and (args.no_compensation or args.level != "gravity"):
        raise CliError("--no-compensation and --level apply to the moving-torso scenarios only")
    run = paper.run_scenario(scenario, model, controller, profile=args.profile, rate=args.rate,
                             duration=args.duration, out_dir=out, figures=not args.no_figures, torso=torso,
                             compensate=not args.no_compensation, level=args.level)
    print(paper.format_run(run, out))
    return 0


def cmd_paper(args: argparse.Namespace) -> int:
    from . import paper

    try:
        summary = paper.run_paper(Path(args.out), model=_model(args.model, "right"), rate=args.rate,
                                  figures=not args.no_figures, progress=not args.no_progress)
    except RuntimeError as e:
        raise CliError(str(e)) from None
    print(paper.summary_markdown(summary))
    print(f"wrote {args.out}: summary.md, summary.json and one folder per run")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gazectl", description="Algebraic gaze control for humanoid robot heads.")
    sub = p.add_subparsers(dest="command", required=True)

    def model_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--model", default="icub", help="icub (default), paper, a .json/.toml DH file or a .urdf/.xml robot file")
        sp.add_argument("--eye", default="right", choices=["right", "left"], help="which eye (built-in models)")

    ik = sub.add_parser("ik", help="solve the gaze IK for targets; writes angles, statuses and errors")
    ik.add_argument(
        "--target", "-t", action="append", default=[], metavar="X,Y,Z",
        help="a target point [m], base frame; repeatable. Bare 'x,y,z' arguments are taken as targets too",
    )
    ik.add_argument("--targets", help="more targets: a CSV (x,y,z per line, optional header) or .npy (N, 3) [m]")
    model_args(ik)
    ik.add_argument("--rule", default="no_side_tilt", choices=[r.value for r in NeckRule], help="neck redundancy rule")
    ik.add_argument("--roll", type=float, default=0.0, help="held neck roll for --rule fixed_roll [rad]")
    ik.add_argument("--neck", help="measured neck angles 'pitch,roll,yaw' [rad] for Eye_IK")
    ik.add_argument(
        "--passes", type=int, default=DEFAULT_NECK_PASSES, help=f"Neck_IK closed-form passes (default {DEFAULT_NECK_PASSES})"
    )
    ik.add_argument("--degrees-in", action="store_true", help="--roll and --neck are in degrees")
    ik.add_argument("--degrees", action="store_true", help="write angles and errors in degrees")
    ik.add_argument("--format", choices=["csv", "json"], help="output format (default: from --out, else csv)")
    ik.add_argument("--out", help="output file (.csv or .json); default standard output")
    ik.set_defaults(func=cmd_ik)

    info = sub.add_parser("info", help="describe a head model (or what a URDF/MJCF file holds)")
    info.add_argument("file", nargs="?", help="a .urdf / .xml robot description: what is recognised, the conditions measured")
    model_args(info)
    info.set_defaults(func=cmd_info)

    bench = sub.add_parser("bench", help="benchmarks (see 'gazectl bench ik')")
    bsub = bench.add_subparsers(dest="bench", required=True)
    bik = bsub.add_parser("ik", help="gaze IK latency and throughput against numerical solvers")
    bik.add_argument("--n", type=int, default=2000, help="targets for the per-call latency (default 2000)")
    bik.add_argument("--batch-n", type=int, default=1_000_000, help="targets for the batch throughput")
    bik.add_argument("--baseline-n", type=int, default=300, help="targets for each numerical baseline")
    bik.add_argument("--baselines", default="ipopt,lm,trf", help="comma list of ipopt, lm, trf (empty: none)")
    bik.add_argument("--seed", type=int, default=0)
    bik.add_argument("--out", help="write the results as JSON")
    bik.set_defaults(func=cmd_bench_ik)

    sim = sub.add_parser("simulate", help="closed-loop run of a scenario: time series, metrics and figures")
    sim.add_argument("scenario",
                     help="paper-step, paper-moving, paper-circle, paper-circle-pi-hz, a moving-torso scenario "
                          "(torso-sway-yaw, torso-sway-pitch, torso-sway-roll, torso-walk), a stereo scenario "
                          "(stereo-depths, stereo-approach), or a .toml/.json file")
    model_args(sim)
    sim.add_argument("--profile", default="paper", choices=["paper", "tuned"],
                     help="controller profile: the paper's law and gains, or feedforward with tuned gains")
    sim.add_argument("--gains", help="override controller fields, e.g. neck_lambda=3.5,neck_k=15,switch=sat")
    sim.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    sim.add_argument("--duration", type=float, help="simulated time [s] (default: the scenario's)")
    sim.add_argument("--out", help="output folder (default out/<scenario>-<profile>)")
    sim.add_argument("--no-figures", action="store_true", help="skip the figures")
    sim.add_argument("--no-compensation", action="store_true",
                     help="moving-torso scenarios: the IK ignores the base motion (the plant still moves)")
    sim.add_argument("--level", default="gravity", choices=["gravity", "torso"],
                     help="moving-torso scenarios: level the eye baseline to gravity (default) or to the torso")
    sim.set_defaults(func=cmd_simulate)

    pap = sub.add_parser("paper", help="reproduce the paper's step, moving and circular scenarios; summary table")
    pap.add_argument("--out", default="out/paper", help="output folder (default out/paper)")
    pap.add_argument("--model", default="paper", choices=["paper", "icub"],
                     help="paper (default: the paper's joint limits) or icub")
    pap.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    pap.add_argument("--no-figures", action="store_true", help="skip the figures")
    pap.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    pap.set_defaults(func=cmd_paper)
    return p


_POINT = re.compile(r"^\s*[-+0-9.eEnaifNAIF]+\s*(,\s*[-+0-9.eEnaifNAIF]+\s*){2}$")


def _points_as_options(argv: Sequence[str]) -> List[str]:
    """Bare 'x,y,z' arguments become '--target=x,y,z' (so '-0.8,0.1,0.4' is not read as an option)."""
    flags = {"--degrees", "--degrees-in", "-h", "--help"}
    out: List[str] = []
    for i, a in enumerate(argv):
        prev = argv[i - 1] if i > 0 else ""
        takes_value = prev.startswith("-") and "=" not in prev and prev not in flags and not _POINT.match(prev)
        out.append(f"--target={a}" if _POINT.match(a) and not takes_value else a)
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_points_as_options(sys.argv[1:] if argv is None else list(argv)))
    try:
        return int(args.func(args))
    except CliError as e:
        print(f"gazectl: error: {e}", file=sys.stderr)
        return 2
    except ValueError as e:  # validation errors from the model layer
        print(f"gazectl: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
