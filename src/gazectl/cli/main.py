"""The ``gazectl`` command line.

    gazectl ik X,Y,Z [X,Y,Z ...] [--targets FILE.csv|FILE.npy] [--model icub|paper|FILE] [--out FILE]
    gazectl info [--model ...] | gazectl info FILE.urdf
    gazectl simulate SCENARIO [--model ...] [--profile paper|tuned] [--gains k=v,...] [--rate HZ]
                     [--duration S] [--out DIR]
    gazectl paper [--out DIR] [--model paper|icub]
    gazectl sweep SPEC.toml --out DIR [--backend local|ray] [--workers N] [--address ADDR]
    gazectl sweep --plot DIR
    gazectl export mjcf [--model icub|paper|icub-stereo] [--actuator torque|position|velocity] --out FILE
    gazectl simulate SCENARIO --plant mujoco [--actuator torque|position|velocity] [--imperfect k=v,...]
    gazectl robustness [--out DIR] [--quick] [--workers N] [--controllers a,b] [--scenarios a,b]
    gazectl adopt ROBOT.urdf|ROBOT.xml --out DIR [--force]   (then --model DIR/head.toml anywhere)
    gazectl view [RUN_DIR] [--model ...] [--stereo] [--plant pinocchio|mujoco] [--port N] [--host H] [--duration S]

Units at this edge: targets in metres (base frame), angles out in radians unless ``--degrees``.
Points may start with a minus wherever they appear (on iCub "ahead" is -x): ``gazectl ik
-1.0,0.2,0.5``, ``--neck -0.1,0,0.2``; a token that is a number or a comma list of numbers is never
read as an option.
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
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import adopt as adopt_cli, robot as robot_cli, robustness as robustness_cli
from ..descriptions.model_file import load_model
from ..descriptions.read import is_robot_file, load_robot_file
from ..descriptions.robot_config import config_gains, config_profile
from ..heads.model import DEFAULT_NECK_PASSES, JOINT_NAMES, BatchResult, NeckRule, icub, paper_head


class CliError(Exception):
    """A user error: printed without a traceback, exit status 2."""


#: One number as the command line takes it: decimal or exponent form, inf or nan, optional sign.
_NUMBER = r"[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf(?:inity)?|nan)"
#: A number or a comma (or semicolon) list of numbers: '-1.0,0.2,0.5', '-1e-3;0;.5', '-0.5'.
NUMBER_LIST = re.compile(rf"^\s*{_NUMBER}(?:\s*[,;]\s*{_NUMBER})*\s*$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` that reads any token matching :data:`NUMBER_LIST` as a value, never as
    an option: on iCub "ahead" is -x, so most targets start with a minus ('-1.0,0.2,0.5'), as
    positionals and as option values ('--neck -0.1,0,0.2'). argparse itself only takes plain
    negative numbers ('-1', '-0.5') as values, through the same ``_negative_number_matcher``
    hook, and only while no option looks like a number; none of gazectl's options does (a test
    checks it). Subparsers inherit the class."""

    def __init__(self, *args, **kwargs) -> None:  # type: ignore[no-untyped-def]
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NUMBER_LIST


def _add_points(sp: argparse.ArgumentParser, what: str) -> None:
    """The bare point arguments of a subcommand (dest ``points``); :func:`main` also collects the
    ones argparse leaves over when they come after an option."""
    sp.add_argument("points", nargs="*", default=[], metavar="X,Y,Z", help=what)


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
    return v


def _add_jobs(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--jobs", "-j", type=_positive_int, default=None,
                    help="worker processes writing the figures and time series (default: every CPU; 1: none)")


def _looks_like_point(token: str) -> bool:
    """A token meant as a point but malformed ('-1,0,abc', '1,,2'): not an option name."""
    return ("," in token or ";" in token or bool(re.match(r"^[-+]?\.?\d", token))) and not token.startswith("--")


def _model(spec: str, eye: str) -> Any:  # a HeadModel, or a PanTiltHead from a robot file
    if spec == "icub":
        return icub(eye)
    if spec == "paper":
        return paper_head(eye)
    p = Path(spec)
    if is_robot_file(spec):  # a URDF / MJCF file, or a head config (.toml with [robot] file = ...)
        return load_robot_file(spec, eye).head
    if p.suffix.lower() in (".json", ".toml"):
        return load_model(p)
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


#: The solve fields the ik command writes, with their kind: an angle (rad, or deg with --degrees)
#: or a length [m]. Every head shape writes its own fields of this table, in its shape's order.
_IK_FIELDS: Dict[str, str] = {"gaze_error": "angle", "face_error": "angle", "side_tilt": "angle", "distance": "m"}


def _columns(head: Any, degrees: bool) -> List[str]:
    unit = "deg" if degrees else "rad"
    fields = [f for f in head.shape.fields if f in _IK_FIELDS]
    return (["x", "y", "z"] + [f"{n}_{unit}" for n in head.joint_names] + ["status", "limited"]
            + [f"{f}_{unit}" if _IK_FIELDS[f] == "angle" else f"{f}_m" for f in fields])


def _rows(head: Any, targets: np.ndarray, res: BatchResult, degrees: bool) -> List[list]:
    k = 180.0 / math.pi if degrees else 1.0
    fields = [f for f in head.shape.fields if f in _IK_FIELDS]
    rows = []
    for i in range(len(res)):
        r = res[i]
        rows.append([float(v) for v in targets[i]] + [float(v) * k for v in r.q] + [r.status.label, "+".join(r.limited)]
                    + [float(getattr(r, f)) * (k if _IK_FIELDS[f] == "angle" else 1.0) for f in fields])
    return rows


def _measured_neck(args: argparse.Namespace, n: int) -> Optional[np.ndarray]:
    """--neck: the measured neck angles (a pan-tilt head: 'pan,tilt') [rad, or deg with --degrees-in]."""
    if args.neck is None:
        return None
    if n == 3:
        vals = _parse_point(args.neck, "--neck")
    else:
        vals = [float(v) for v in args.neck.replace(";", ",").split(",") if v.strip()]
        if len(vals) != n:
            raise CliError(f"--neck for a pan-tilt head is 'pan,tilt', got {args.neck!r}")
    return np.radians(vals) if args.degrees_in else np.array(vals, dtype=np.float64)


def cmd_ik(args: argparse.Namespace) -> int:
    model = _model(args.model, args.eye)
    pts = [_parse_point(t, "target") for t in [*args.points, *args.target]]
    targets = np.array(pts, dtype=np.float64).reshape(-1, 3)
    if args.targets:
        targets = np.vstack([targets, _read_targets(Path(args.targets))])
    if targets.shape[0] == 0:
        raise CliError("no targets: give points 'x,y,z' [m] or --targets FILE.csv|FILE.npy")
    pan_tilt = model.shape.name == "pan_tilt"
    neck = _measured_neck(args, 2 if pan_tilt else 3)
    try:
        if pan_tilt:
            res = model.solve_batch(targets, neck)
            header: Dict[str, Any] = {"model": model.name, "joints": list(model.joint_names)}
            what = f"{model.name} (pan-tilt)"
        else:
            roll = math.radians(args.roll) if args.degrees_in else args.roll
            res = model.solve_batch(targets, neck, rule=NeckRule.parse(args.rule), roll=roll, passes=args.passes)
            header = {"model": model.name, "eye": model.eye_side, "rule": NeckRule.parse(args.rule).value}
            what = f"{model.name} ({model.eye_side} eye)"
    except ValueError as e:
        raise CliError(str(e)) from None
    write_results(args, header, _columns(model, args.degrees), _rows(model, targets, res, args.degrees), res.counts(),
                  what)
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
    if args.file and NUMBER_LIST.match(args.file):
        raise CliError(f"'gazectl info' takes no points, got {args.file!r}; it describes a head: "
                       f"--model icub|paper|FILE, or a robot file (.urdf, .xml)")
    if args.file or is_robot_file(args.model):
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
    if args.profile is None:  # a head config's profile; servo heads get references a servo can follow
        servo = getattr(args, "actuator", None) in ("position", "velocity")
        args.profile = config_profile(args.model) or ("servo" if servo else "paper")
    from ..experiments import paper
    from ..experiments.scenarios import get_scenario

    from ..experiments.scenarios import torso_scenario, torso_scenario_names

    from ..experiments.scenarios import stereo_scenario, stereo_scenario_names

    if args.scenario.startswith("visual-"):  # the loop closed on rendered eye images (gazectl.vision)
        from ..experiments.visual import cmd_visual

        gains = _parse_gains(args.gains)
        try:
            return cmd_visual(args, gains)
        except ValueError as e:
            raise CliError(str(e)) from None

    make_plant = robustness_cli.plant_option(args)  # --plant mujoco: checked before anything runs
    if make_plant and (args.scenario in stereo_scenario_names() or args.scenario in torso_scenario_names()):
        raise CliError("--plant mujoco runs the one-eye scenarios on a fixed base (not the stereo or moving-torso ones)")
    if args.scenario in stereo_scenario_names():  # both eyes: the 6-joint stereo head
        from ..heads.stereo import icub_stereo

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
                                        duration=args.duration, out_dir=out, figures=not args.no_figures,
                                        jobs=args.jobs)
        print(paper.format_stereo_run(run, out))
        return 0

    if is_robot_file(args.model):  # a URDF / MJCF head: with eyes, or pan-tilt
        from ..experiments.robot import cmd_simulate_robot

        return cmd_simulate_robot(args, {**config_gains(args.model), **_parse_gains(args.gains)})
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
                             compensate=not args.no_compensation, level=args.level, jobs=args.jobs,
                             plant=make_plant(model) if make_plant else None)
    print(paper.format_run(run, out))
    return 0


PAPER_FORMATS = "png,svg"


def _formats(arg: str) -> Tuple[str, ...]:
    """A ``--formats`` argument ("png,svg"): the formats, checked (report.figure.check_formats)."""
    from ..report.figure import check_formats

    try:
        return check_formats([f.strip() for f in arg.split(",") if f.strip()])
    except ValueError as e:
        raise CliError(f"--formats {arg!r}: {e}") from None


def cmd_paper(args: argparse.Namespace) -> int:
    from ..experiments import paper

    # (the default needs no check, which would import matplotlib here instead of beside the simulations)
    formats = ("png", "svg") if args.formats == PAPER_FORMATS or args.no_figures else _formats(args.formats)
    try:
        summary = paper.run_paper(Path(args.out), model=_model(args.model, "right"), rate=args.rate,
                                  figures=not args.no_figures, progress=not args.no_progress, jobs=args.jobs,
                                  formats=formats)
    except RuntimeError as e:
        raise CliError(str(e)) from None
    print(paper.summary_markdown(summary))
    print(f"wrote {args.out}: summary.md, summary.json and one folder per run")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """``gazectl sweep SPEC.toml --out DIR`` runs a sweep; ``gazectl sweep --plot DIR`` draws it."""
    from ..experiments import sweep

    if args.plot:
        if args.spec:
            raise CliError("give either SPEC.toml (to run a sweep) or --plot DIR (to draw one), not both")
        from ..experiments.sweep.plots import plot_all

        res = sweep.open_results(Path(args.plot))
        out = Path(args.figures) if args.figures else res.out_dir / "figures"
        files = plot_all(res.table(), out, list(_formats(args.formats)))
        print(f"gazectl sweep: {res.table().num_rows} runs; wrote {len(files)} figures to {out}")
        return 0
    if not args.spec:
        raise CliError("give a spec file (gazectl sweep SPEC.toml --out DIR) or --plot DIR")
    if not args.out:
        raise CliError("--out DIR is required to run a sweep (the results folder; rerun it to resume)")
    try:
        res = sweep.run_sweep(Path(args.spec), Path(args.out), backend=args.backend, workers=args.workers,
                              address=args.address, progress=True if args.progress else None,
                              batch_size=args.batch_size)
    except (ConnectionError, TypeError, ModuleNotFoundError) as e:
        raise CliError(str(e)) from None
    except KeyboardInterrupt:
        print(f"gazectl sweep: interrupted; the finished runs are in {args.out}: rerun the same command to resume",
              file=sys.stderr)
        return 130
    counts = ", ".join(f"{k} {v}" for k, v in res.counts.items() if v)
    print(f"gazectl sweep: {res.total} runs ({res.computed} computed, {res.skipped} already done) in "
          f"{res.wall_time:.3g} s on {args.backend}: {counts}; wrote {res.out_dir}")
    return 0


def cmd_export_mjcf(args: argparse.Namespace) -> int:
    from ..descriptions.mjcf_export import write_mjcf
    from ..sim.imperfections import Imperfections

    if args.model == "icub-stereo":
        from ..heads.stereo import icub_stereo

        head = icub_stereo()
    else:
        try:
            head = _model(args.model, args.eye)
        except CliError:
            raise CliError(f"--model must be 'icub', 'paper', 'icub-stereo' or a .json/.toml DH file, got {args.model!r}") from None
    imp = Imperfections.parse(args.imperfect) if args.imperfect else None
    path = write_mjcf(head, Path(args.out), args.actuator, imp)
    print(f"wrote {path} (open it with `python -m mujoco.viewer --mjcf {path}`)")
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    from ..view.app import ViewError, view_from_args

    try:
        return view_from_args(args, _model, _parse_point)
    except ViewError as e:
        raise CliError(str(e)) from None


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="gazectl", description="Algebraic gaze control for humanoid robot heads.")
    sub = p.add_subparsers(dest="command", required=True)

    def model_args(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--model", default="icub", help="icub (default), paper, a .json/.toml DH file or a .urdf/.xml robot file")
        sp.add_argument("--eye", default="right", choices=["right", "left"], help="which eye (built-in models)")

    ik = sub.add_parser("ik", help="solve the gaze IK for targets; writes angles, statuses and errors")
    _add_points(ik, "target points [m], base frame, e.g. -1.0,0.2,0.5 (on iCub ahead is -x)")
    ik.add_argument(
        "--target", "-t", action="append", default=[], metavar="X,Y,Z",
        help="one more target point [m], base frame; repeatable (solved after the bare points)",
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

    sim = sub.add_parser("simulate", help="closed-loop run of a scenario: time series, metrics and figures")
    sim.add_argument("scenario",
                     help="paper-step, paper-moving, paper-circle, paper-circle-pi-hz, a moving-torso scenario "
                          "(torso-sway-yaw, torso-sway-pitch, torso-sway-roll, torso-walk), a stereo scenario "
                          "(stereo-depths, stereo-approach), a visual one (visual-saccade, visual-pursuit, "
                          "visual-approach), or a .toml/.json file")
    model_args(sim)
    sim.add_argument("--profile", default=None, choices=["paper", "tuned", "minjerk", "servo", "observed"],
                     help="controller profile: the paper's law and gains, feedforward with tuned gains, "
                          "minimum-jerk references for servo heads (with --actuator position), or the tuned "
                          "profile's references shaped for servos (ControllerConfig.servo(); the default with "
                          "--actuator position|velocity, else paper), or those references in torque mode on an "
                          "observer's state (ControllerConfig.observed(); a known delay via --gains "
                          "delay_compensation=0.005); reference "
                          "generators, the PD law and delay compensation via --gains reference=closed_loop,"
                          "law=ctpd,delay_compensation=0.005")
    sim.add_argument("--gains", help="override controller fields, e.g. neck_lambda=3.5,neck_k=15,switch=sat")
    sim.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    sim.add_argument("--duration", type=float, help="simulated time [s] (default: the scenario's)")
    sim.add_argument("--out", help="output folder (default out/<scenario>-<profile>)")
    sim.add_argument("--no-figures", action="store_true", help="skip the figures")
    _add_jobs(sim)
    sim.add_argument("--no-compensation", action="store_true",
                     help="moving-torso scenarios: the IK ignores the base motion (the plant still moves)")
    sim.add_argument("--level", default="gravity", choices=["gravity", "torso"],
                     help="moving-torso scenarios: level the eye baseline to gravity (default) or to the torso")
    robustness_cli.add_plant_arguments(sim)
    sim.add_argument("--vision", help="visual scenarios: e.g. latency=0.05,camera_rate=30,predictor=kalman|none|pixel,"
                                      "clutter=5,width=320,height=240,depth=size,search=true")
    sim.set_defaults(func=cmd_simulate)

    exp = sub.add_parser("export", help="write the head model in another format (see 'gazectl export mjcf')")
    esub = exp.add_subparsers(dest="export", required=True)
    emj = esub.add_parser("mjcf", help="the head as a MuJoCo MJCF: bodies, inertias, joints, eye cameras")
    emj.add_argument("--model", default="icub", help="icub (default), paper, icub-stereo, or a .json/.toml DH file")
    emj.add_argument("--eye", default="right", choices=["right", "left"], help="which eye (one-eye built-in models)")
    emj.add_argument("--actuator", default="torque", choices=["torque", "position", "velocity"])
    emj.add_argument("--imperfect", help="physical imperfections, e.g. mass=1.3,friction=0.02")
    emj.add_argument("--out", required=True, help="output .xml file")
    emj.set_defaults(func=cmd_export_mjcf)

    pap = sub.add_parser("paper", help="reproduce the paper's step, moving and circular scenarios; summary table")
    pap.add_argument("--out", default="out/paper", help="output folder (default out/paper)")
    pap.add_argument("--model", default="paper", choices=["paper", "icub"],
                     help="paper (default: the paper's joint limits) or icub")
    pap.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz] (default 1000)")
    pap.add_argument("--no-figures", action="store_true", help="skip the figures")
    pap.add_argument("--formats", default=PAPER_FORMATS,
                     help="figure formats, comma-separated: any matplotlib writes (png, svg, pdf, ...; default png,svg)")
    pap.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    _add_jobs(pap)
    pap.set_defaults(func=cmd_paper)

    sw = sub.add_parser("sweep", help="many closed-loop runs from a spec (Parquet results), or --plot their maps")
    sw.add_argument("spec", nargs="?", help="the sweep's spec, a .toml (or .json) file")
    sw.add_argument("--out", help="results folder (rerun with the same spec to resume)")
    sw.add_argument("--backend", default="local", choices=["local", "ray"], help="local processes (default) or Ray")
    sw.add_argument("--workers", type=int, default=1, help="local processes, or CPUs of a local Ray (default 1)")
    sw.add_argument("--address", help="a Ray cluster, host:port or ray://host:port (--backend ray)")
    sw.add_argument("--batch-size", type=int, help="runs per batch (one Parquet part each; default ~8 per worker)")
    sw.add_argument("--progress", action="store_true", help="a progress bar even when stderr is not a terminal")
    sw.add_argument("--plot", metavar="DIR", help="draw the figures of the sweep results in DIR")
    sw.add_argument("--figures", metavar="DIR", help="where --plot writes (default DIR/figures)")
    sw.add_argument("--formats", default="png,svg", help="figure formats for --plot (default png,svg)")
    sw.set_defaults(func=cmd_sweep)
    robustness_cli.add_robustness_parser(sub)
    from .serve import add_serve_parsers  # gazectl serve, gazectl sim-robot (middleware imported when they run)

    add_serve_parsers(sub)
    adopt_cli.add_adopt_parser(sub)  # gazectl adopt ROBOT.urdf --out DIR

    from ..view.app import add_view_parser  # gazectl view (viser imported only when it runs)

    add_view_parser(sub, model_args, cmd_view)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(sys.argv[1:] if argv is None else list(argv))
    try:
        _collect_points(args, extra, parser)
        return int(args.func(args))
    except CliError as e:
        print(f"gazectl: error: {e}", file=sys.stderr)
        return 2
    except ValueError as e:  # validation errors from the model layer
        print(f"gazectl: error: {e}", file=sys.stderr)
        return 2


def _collect_points(args: argparse.Namespace, extra: List[str], parser: argparse.ArgumentParser) -> None:
    """Bare points that argparse left over (after an option, ``ik --model paper -1,0,0.4``) join
    ``args.points`` in their order; anything else left over is an error naming the token."""
    takes_points = hasattr(args, "points")
    rest = []
    for tok in extra:
        if takes_points and NUMBER_LIST.match(tok):
            args.points = [*args.points, tok]
        else:
            rest.append(tok)
    bad = [t for t in rest if _looks_like_point(t)]
    if bad:
        raise CliError(f"{bad[0]!r} is neither an option nor a point: a point is three numbers 'x,y,z' [m], "
                       f"e.g. -1.0,0.2,0.5" + ("" if takes_points else f"; 'gazectl {args.command}' takes no points"))
    if rest:
        parser.error(f"unrecognized arguments: {' '.join(rest)}")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
