"""Reproduce the paper's results: ``gazectl paper``.

Runs the three scenarios of Alshakhs et al. 2023, section III (step, moving, circular target; plus
the literal "pi Hz" reading of the circle) on the paper profile -- the paper's joint limits
(:func:`gazectl.paper_head`), its sliding-mode law and gains, no feedforward -- and the step again
on the tuned profile; writes each run's time series (CSV), metrics (JSON) and figures, and a
summary table of our values beside the paper's (Markdown and JSON).

The paper's numbers are read off its text and figures (see ``shared/reference/yardsticks.md``,
section 2); the paper profile is never tuned to match them.

:func:`run_scenario` (one run -> files) also serves ``gazectl simulate``.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, TextIO, Tuple

import numpy as np

from .. import metrics as M
from ..model import JOINT_NAMES, HeadModel, paper_head
from ..scenarios import PAPER_STEP_TARGETS_MM, Scenario, builtin
from ._pool import Job, run_jobs

__all__ = ["simulator", "controller_for", "run_scenario", "RunOutput", "format_run", "run_paper", "summary_markdown",
           "Progress", "PAPER_RUNS"]

#: The runs of ``gazectl paper``: (key, scenario, profile).
PAPER_RUNS: Tuple[Tuple[str, str, str], ...] = (
    ("step", "paper-step", "paper"),
    ("moving", "paper-moving", "paper"),
    ("circle", "paper-circle", "paper"),
    ("circle_pi_hz", "paper-circle-pi-hz", "paper"),
    ("step_tuned", "paper-step", "tuned"),
)


def simulator() -> Any:
    """The controller configuration and the simulator (``gazectl.control``, ``gazectl.sim``), with a
    clear error when the simulator module is not there."""
    import types

    try:
        from .. import control, sim
    except ModuleNotFoundError as e:  # pragma: no cover - depends on the build
        raise RuntimeError(f"the closed-loop simulator (gazectl.sim) is not installed in this build: {e}") from None
    return types.SimpleNamespace(ControllerConfig=control.ControllerConfig, SimConfig=sim.SimConfig,
                                 simulate=sim.simulate)


def controller_for(profile: str, gains: Optional[Mapping[str, Any]] = None) -> Any:
    """``ControllerConfig.paper()``, ``.tuned()`` or ``.minimum_jerk()`` (servo references), with
    some fields replaced, validated."""
    sim = simulator()
    if profile == "paper":
        base = sim.ControllerConfig.paper()
    elif profile == "tuned":
        base = sim.ControllerConfig.tuned()
    elif profile == "minjerk":
        base = sim.ControllerConfig.minimum_jerk()
    else:
        raise ValueError(f"profile must be 'paper', 'tuned' or 'minjerk', got {profile!r}")
    if gains:
        allowed = [f.name for f in dataclasses.fields(base)]
        unknown = sorted(set(gains) - set(allowed))
        if unknown:
            raise ValueError(f"unknown controller fields {unknown}; allowed: {allowed}")
        base = dataclasses.replace(base, **{k: _typed(k, v, getattr(base, k)) for k, v in gains.items()})
    base.validate()
    return base


_TRUE, _FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off")


def _typed(key: str, value: Any, like: Any) -> Any:
    """``value`` (a string from the command line, or already typed) as the type of ``like``."""
    if not isinstance(value, str):
        return value
    v = value.strip()
    if isinstance(like, bool):
        if v.lower() in _TRUE + _FALSE:
            return v.lower() in _TRUE
        raise ValueError(f"{key} must be one of {list(_TRUE + _FALSE)}, got {value!r}")
    if isinstance(like, (int, float, np.integer, np.floating)):
        try:
            x = float(v)
        except ValueError:
            raise ValueError(f"{key} must be a number, got {value!r}") from None
        if not math.isfinite(x):
            raise ValueError(f"{key} must be finite, got {value!r}")
        return int(x) if isinstance(like, (int, np.integer)) and x.is_integer() else x
    return v


def _jsonable(x: Any) -> Any:
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {f.name: _jsonable(getattr(x, f.name)) for f in dataclasses.fields(x)}
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, enum.Enum):
        return _jsonable(x.value)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return v if math.isfinite(v) else None
    if x is None or isinstance(x, (bool, int, str)):
        return x
    return str(x)


@dataclasses.dataclass
class RunOutput:
    """One run: the scenario, the model, the result, its metrics and the files written."""

    scenario: Scenario
    model: HeadModel
    result: Any
    metrics: Dict[str, Any]
    files: List[Path]
    profile: str


def run_scenario(scenario: Scenario, model: HeadModel, controller: Any, *, profile: str = "custom",
                 rate: float = 1000.0, duration: Optional[float] = None, out_dir: Optional[Path] = None,
                 figures: bool = True, progress: Optional["Progress"] = None, torso: Any = None,
                 compensate: bool = True, level: str = "gravity", jobs: Optional[int] = None,
                 deferred: Optional[List[Job]] = None, plant: Any = None) -> RunOutput:
    """Simulate ``scenario`` and, with ``out_dir``, write ``timeseries.csv``, ``metrics.json`` and the
    figures (``figures/*.png|svg``).

    Args:
        rate: control rate [Hz]. duration: simulated time [s] (default: the scenario's).
        torso: a :class:`gazectl.torso.TorsoMotion` moving the head's base (None: fixed base);
            compensate: the IK uses the measured base pose; level: "gravity" or "torso".
        jobs: worker processes for the time series and the figures (None: every CPU; 1: here).
        deferred: if given, the time-series and figure jobs are appended to it instead of run
            (the caller runs them, e.g. with other runs' jobs in one pool); ``files`` then lists
            metrics.json only.
        plant: the plant (:func:`gazectl.sim.simulate`'s; None: the Pinocchio plant).
    """
    sim = simulator()
    loader = None
    if out_dir is not None and figures and deferred is None:
        from .plots import import_in_background

        loader = import_in_background()
    d = scenario.duration if duration is None else float(duration)
    extra = {} if torso is None else dict(torso=torso, compensate=bool(compensate), level=level)
    config = sim.SimConfig(rate=float(rate), duration=d, q0=scenario.q0.copy(), qd0=scenario.qd0.copy(), **extra)
    config.validate(model)  # q0 against the model's limits
    controller.validate(model)
    if progress:
        progress.step(f"{scenario.name} ({profile}): simulating")
    result = sim.simulate(model, scenario.target, controller=controller, config=config, plant=plant)
    if progress:
        progress.step(f"{scenario.name} ({profile}): metrics")
    met = M.evaluate(result, scenario.phases, model)
    doc = {
        "scenario": scenario.to_dict(),
        "model": model.name,
        "eye": model.eye_side,
        "profile": profile,
        "controller": _jsonable(getattr(result, "controller", controller)),
        "config": _jsonable(getattr(result, "config", config)),
        "wall_time": _jsonable(getattr(result, "wall_time", None)),
        "timing": _jsonable(getattr(result, "timing", {})),
        "plant": _jsonable(getattr(result, "plant", None)),
        "metrics": met,
        "events": _jsonable(list(getattr(result, "events", []) or [])[:200]),
    }
    files: List[Path] = []
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "metrics.json").write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")
        files.append(out / "metrics.json")
        work = [_csv_job(result, out / "timeseries.csv")]
        if figures:
            from .plots import figure_jobs

            work += figure_jobs(result, model, out / "figures", scenario)
        if loader is not None:
            loader.join()
        files += _run_or_defer(work, jobs, deferred, progress, f"{scenario.name} ({profile}): files and figures")
    return RunOutput(scenario, model, result, met, files, profile)


def _csv_job(result: Any, path: Path) -> Job:
    def run() -> List[Path]:
        result.to_csv(path)
        return [path]
    run.cost = 0.1  # type: ignore[attr-defined]  # a tenth of a figure: scheduled after them (see _pool.run_jobs)
    return run


def _run_or_defer(work: List[Job], jobs: Optional[int], deferred: Optional[List[Job]],
                  progress: Optional["Progress"], label: str) -> List[Path]:
    """Run the file jobs now, on ``jobs`` processes, or append them to ``deferred``."""
    if deferred is not None:
        deferred.extend(work)
        return []
    if len(work) > 1:
        from .plots import _plt

        _plt()  # import matplotlib once, before the workers are forked
    if progress:
        progress.step(label)
    return [f for fs in run_jobs(work, jobs) for f in fs]


def format_run(run: RunOutput, out_dir: Optional[Path] = None) -> str:
    """A short human summary of one run."""
    m, r, sc = run.metrics, run.result, run.scenario
    cfg = getattr(r, "config", None)
    rate = getattr(cfg, "rate", None)
    wall = getattr(r, "wall_time", None)
    head = (f"gazectl simulate: {sc.name} on {run.model.name} ({run.model.eye_side} eye), profile {run.profile}, "
            f"{m['duration']:.3g} s" + (f" at {rate:g} Hz" if rate else "") +
            (f", wall time {wall:.3g} s" if isinstance(wall, (int, float)) else ""))
    lines = [head]
    lim = {row["phase"]: row for row in (m.get("limits") or [])}
    for ttg, ss in zip(m["time_to_gaze"], m["steady_state"]):
        ph = ttg["phase"]
        e = ss["eyes_deg"]
        near = lim.get(ph, {}).get("near_limit")
        lines.append(
            f"  {ph}: gaze below 10° {_after(ttg['below_near_latency'])}, below 0.5° for good "
            f"{_after(ttg['on_target_latency'])}; steady gaze error {_deg(ss['gaze_error_deg'], 3)}, face "
            f"{_deg(ss['face_error_deg'])}, eyes tilt {_deg(e.get('eye_tilt'))} pan {_deg(e.get('eye_pan'))}"
            + ("" if near is None else f"; at a limit: {_names(near)}"))
    p = m["pursuit"]["overall"]
    lines.append(f"  tracking (skipping {m['pursuit']['transient']:g} s after each jump): gaze error RMS "
                 f"{_deg(p['rms_deg'], 3)}, max {_deg(p['max_deg'], 3)}")
    tv = m["torque_variation"]
    sat = [n for n, v in m["saturation"]["torque"].items() if v["hit"]]
    peak = max((v["torque"] or 0.0) for v in m["peaks"].values())
    lines.append(f"  peak torque {peak:.3g} N m; torque TV neck {tv['neck'] or 0:.3g}, eyes {tv['eyes'] or 0:.3g} "
                 f"N m/s; torque-saturated joints: {_names(sat)}"
                 + (f"; events: {m['events']}" if m["events"] else ""))
    if out_dir is not None:
        n_fig = sum(1 for f in run.files if f.suffix == ".png")
        figs = f", {n_fig} figures (PNG+SVG)" if n_fig else ""
        lines.append(f"  wrote {out_dir}: timeseries.csv, metrics.json{figs}")
    return "\n".join(lines)


# ---- progress -----------------------------------------------------------------------------------


class Progress:
    """A plain-text progress bar on stderr, shown once the job has taken more than ``delay`` [s]."""

    def __init__(self, total: int, stream: Optional[TextIO] = None, delay: float = 0.5, width: int = 28,
                 enabled: bool = True) -> None:
        self.total, self.done = max(1, total), 0
        self.stream = sys.stderr if stream is None else stream
        self.delay, self.width, self.enabled = delay, width, enabled
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._shown = False

    def step(self, label: str) -> None:
        """Announce the step about to run (the bar counts the steps already done)."""
        self._draw(label)
        self.done = min(self.total, self.done + 1)

    def _draw(self, label: str) -> None:
        elapsed = time.perf_counter() - self.t0
        if not self.enabled or (not self._shown and elapsed < self.delay):
            return
        self._shown = True
        n = int(round(self.width * self.done / self.total))
        line = f"[{'#' * n}{'.' * (self.width - n)}] {self.done}/{self.total} {elapsed:5.1f} s  {label}"
        if self.tty:
            self.stream.write("\r" + line[:110].ljust(110))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self._shown:
            self.done = self.total
            self._draw("done")
            if self.tty:
                self.stream.write("\n")
            self.stream.flush()


# ---- the paper job ------------------------------------------------------------------------------


def ik_check(model: HeadModel, scenario: Scenario) -> List[Dict[str, Any]]:
    """The algebraic IK alone at the step targets: status, clamped joints, eye angles, face error."""
    rows = []
    for p_mm in PAPER_STEP_TARGETS_MM:
        r = model.solve(scenario.frame.to_base(p_mm))
        rows.append({
            "target_mm": list(p_mm),
            "status": r.status.label,
            "limited": list(r.limited),
            "q_deg": {n: math.degrees(v) for n, v in zip(JOINT_NAMES, r.q)},
            "face_error_deg": math.degrees(r.face_error),
            "gaze_error_deg": math.degrees(r.gaze_error),
        })
    return rows


def run_paper(out_dir: Optional[Path] = None, model: Optional[HeadModel] = None, rate: float = 1000.0,
              figures: bool = True, progress: bool = True, runs: Sequence[Tuple[str, str, str]] = PAPER_RUNS,
              stream: Optional[TextIO] = None, jobs: Optional[int] = None) -> Dict[str, Any]:
    """Run :data:`PAPER_RUNS` on ``model`` (default ``paper_head()``) and build the summary. With
    ``out_dir``, each run goes to ``out_dir/<key>/`` and the summary to ``out_dir/summary.md`` and
    ``summary.json``. The simulations run here, one after the other; then every run's time series
    and figures are written by ``jobs`` worker processes at once (None: every CPU; 1: here), each
    2-D figure drawn for every run in turn on one reused figure (:func:`plots.run_figure_jobs`)."""
    model = paper_head() if model is None else model
    deferred: List[Job] = []
    outputs: Dict[str, RunOutput] = {}
    writing = out_dir is not None
    loader = None
    if writing and figures:
        from .plots import import_in_background

        loader = import_in_background()  # while the simulations run; joined before the workers fork
    bar = Progress(len(runs) * 2 + (len(runs) * 7 if writing else 0), stream=stream, enabled=progress)
    try:
        for key, scen_name, profile in runs:
            scen = builtin(scen_name, model)
            ctrl = controller_for(profile)
            # the time series now; the figures of all runs below, each figure drawn for every run
            # on one reused figure (plots.run_figure_jobs)
            outputs[key] = run_scenario(scen, model, ctrl, profile=profile, rate=rate,
                                        out_dir=None if out_dir is None else Path(out_dir) / key,
                                        figures=False, progress=bar, deferred=deferred)
        if writing and figures:
            from .plots import run_figure_jobs

            deferred = run_figure_jobs([(o.result, model, o.scenario, Path(out_dir) / key / "figures")
                                        for key, o in outputs.items()]) + deferred
        if loader is not None:
            loader.join()
        if deferred:
            bar.total = bar.done + len(deferred)
            written = run_jobs(deferred, jobs, on_done=lambda i: bar.step(f"files and figures ({i + 1}/{len(deferred)})"))
            folder = {Path(out_dir) / key: key for key in outputs}
            for f in (f for fs in written for f in fs):  # each file to its run (out_dir/<key>/...)
                run_key = folder.get(f.parent) or folder.get(f.parent.parent)
                if run_key is not None:
                    outputs[run_key].files.append(f)
    finally:
        bar.close()
    summary = build_summary(outputs, model)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
        (out / "summary.md").write_text(summary_markdown(summary))
    return summary


# ---- the summary table --------------------------------------------------------------------------


def _s(x: Optional[float], unit: str = "s", nd: int = 3) -> str:
    return "not reached" if x is None else f"{x:.{nd}g} {unit}".strip()


def _after(x: Optional[float]) -> str:
    return "not reached" if x is None else f"after {x:.3g} s"


def _deg(x: Optional[float], nd: int = 2) -> str:
    return "—" if x is None else f"{x:.{nd}f}°"


def _names(ns: Sequence[str]) -> str:
    return ", ".join(ns) if ns else "none"


def _minus(a: Optional[float], b: float) -> Optional[float]:
    return None if a is None else a - b


def _phase(met: Dict[str, Any], key: str, i: int) -> Dict[str, Any]:
    rows = met[key]
    return rows[i] if i < len(rows) else {}


def _vor_text(vor: Mapping[str, Any], prefix: str) -> str:
    start = vor.get("gaze_on_target" if not prefix else "saccade_end")
    if start is None:
        return "gaze never on target" if not prefix else "no gaze shift"
    lead = "" if prefix else f"from {vor['settle_s']:.3g} s after < 0.5° (at {start:.3g} s): "
    if not vor.get(f"{prefix}neck_moving_time"):
        return lead + "the neck had stopped by then"
    travel = math.degrees(vor.get(f"{prefix}neck_travel_rad") or 0.0)
    text = (f"{lead}max {_deg(vor.get(f'{prefix}max_error_deg'), 3)} over {vor[f'{prefix}neck_moving_time']:.2f} s "
            f"while the neck turned {travel:.1f}°")
    if not prefix and vor.get("vor_gain") is not None:
        text += f"; VOR gain {vor['vor_gain']:.3f} (exact for this target: {vor['vor_gain_required']:.3f})"
    return text


def _vor_value(vor: Mapping[str, Any]) -> Dict[str, Any]:
    keys = ("gaze_on_target", "settle_s", "settle_rule", "window_start", "max_error_deg", "rms_error_deg",
            "neck_moving_time", "neck_travel_rad", "vor_gain", "vor_gain_required", "from_acquisition_max_error_deg")
    return {k: vor.get(k) for k in keys}


def _step_rows(met: Dict[str, Any]) -> Dict[str, Tuple[str, Any]]:
    """The step scenario's claims: row id -> (formatted, raw value)."""
    out: Dict[str, Tuple[str, Any]] = {}
    for i, tag in ((0, "t1"), (1, "t2")):
        ttg = _phase(met, "time_to_gaze", i)
        ss = _phase(met, "steady_state", i)
        se = _phase(met, "settle", i)
        lim = _phase(met, "limits", i)
        sat = _phase(met["saturation"], "phases", i)
        vor = _phase(met, "vor", i)
        eyes = ss.get("eyes_deg", {})
        out[f"{tag}_gaze_on"] = (_s(ttg.get("on_target_latency")), ttg.get("on_target_latency"))
        first = _minus(ttg.get("first_on_target"), ttg.get("start", 0.0))
        out[f"{tag}_gaze_first"] = (_s(first), first)
        sac = ttg.get("saccade_end_latency")
        out[f"{tag}_saccade"] = ("not reached" if sac is None else
                                 f"{_s(sac)}, gaze error {_deg(ttg.get('saccade_end_error_deg'))}", sac)
        out[f"{tag}_gaze_near"] = (_s(ttg.get("below_near_latency")), ttg.get("below_near_latency"))
        out[f"{tag}_limits"] = (f"{_names(lim.get('near_limit', []))} (at_limit flag: "
                                f"{_names(sat.get('position_limited_steady', []))})", lim.get("near_limit"))
        out[f"{tag}_eyes"] = (f"tilt {_deg(eyes.get('eye_tilt'))}, pan {_deg(eyes.get('eye_pan'))}", eyes)
        out[f"{tag}_gaze_end"] = (_deg(ss.get("gaze_error_end_deg"), 3), ss.get("gaze_error_end_deg"))
        out[f"{tag}_face_end"] = (_deg(ss.get("face_error_end_deg")), ss.get("face_error_end_deg"))
        out[f"{tag}_neck_settled"] = (_s(se.get("neck_settled")), se.get("neck_settled"))
        out[f"{tag}_eyes_settled"] = (_s(se.get("eyes_settled")), se.get("eyes_settled"))
        out[f"{tag}_vor"] = (_vor_text(vor, ""), _vor_value(vor))
        out[f"{tag}_vor_saccade"] = (_vor_text(vor, "after_saccade_"), vor.get("after_saccade_max_error_deg"))
    tq = met["peaks"]
    out["peak_tau"] = (", ".join(f"{n.split('_')[-1]} {tq[n]['torque']:.3g}" for n in JOINT_NAMES
                                 if tq[n]["torque"] is not None) + " N m", {n: tq[n]["torque"] for n in JOINT_NAMES})
    tv = met["torque_variation"]
    out["tv"] = (f"neck {tv['neck']:.3g}, eyes {tv['eyes']:.3g} N m/s" if tv["neck"] is not None else "—",
                 {"neck": tv["neck"], "eyes": tv["eyes"]})
    sat_t = [n for n, v in met["saturation"]["torque"].items() if v["hit"]]
    out["tau_sat"] = (_names(sat_t), sat_t)
    stops = {n: v for n, v in met["saturation"]["position"].items() if v["hit"]}
    out["stops"] = (", ".join(f"{n} ({v['first']:.3g}-{v['last']:.3g} s)" for n, v in stops.items()) or "none",
                    sorted(stops))
    return out


def _track_rows(met: Dict[str, Any]) -> Tuple[str, Dict[str, Any]]:
    p = met["pursuit"]["overall"]
    txt = (f"RMS {_deg(p['rms_deg'], 3)}, max {_deg(p['max_deg'], 3)} "
           f"({_s(p['rms_point_m'] * 1e3 if p['rms_point_m'] is not None else None, 'mm')} RMS at the target)")
    return txt, p


#: The summary's rows: (id, quantity, the paper's value).
STEP_CLAIMS: Tuple[Tuple[str, str, str], ...] = (
    ("t1_gaze_on", "Target 1: time to gaze (< 0.5° for good)", "≈ 0.3 s (Figs. 9-10, abstract)"),
    ("t1_saccade", "Target 1: end of the gaze shift (on target, or the error stops falling)",
     "≈ 0.3 s ('the desired direction is reached')"),
    ("t1_gaze_first", "Target 1: first below 0.5°", "—"),
    ("t1_gaze_near", "Target 1: first below 10°", "—"),
    ("t1_limits", "Target 1: joints at a position limit (steady)", "NJ2, NJ3 (neck roll, yaw)"),
    ("t1_eyes", "Target 1: eyes at steady state", "non-zero"),
    ("t1_gaze_end", "Target 1: gaze error at 2 s", "≈ 0 (Figs. 11, 13)"),
    ("t1_face_end", "Target 1: face error at 2 s", "non-zero (neck at its limits)"),
    ("t1_neck_settled", "Target 1: neck settled (±0.5°)", "dynamics > 1 s (abstract)"),
    ("t1_vor_saccade", "Target 1: gaze error after the shift, neck still moving", "stabilised (VOR-like)"),
    ("t1_vor", "Target 1: VOR: gaze error from 3 eye time constants after < 0.5°, neck still moving; "
             "VOR gain", "stabilised (VOR-like)"),
    ("t2_gaze_on", "Target 2: time to gaze from the switch (< 0.5°)", "—"),
    ("t2_saccade", "Target 2: end of the gaze shift, from the switch", "—"),
    ("t2_gaze_first", "Target 2: first below 0.5° from the switch", "—"),
    ("t2_gaze_near", "Target 2: first below 10° from the switch", "—"),
    ("t2_limits", "Target 2: joints at a position limit (steady)", "none"),
    ("t2_eyes", "Target 2: eyes at steady state", "≈ 0"),
    ("t2_eyes_settled", "Target 2: eyes settled (±0.5°)", "≈ 2.5 s"),
    ("t2_face_end", "Target 2: face error at 4 s", "≈ 0 (face reached)"),
    ("t2_gaze_end", "Target 2: gaze error at 4 s", "≈ 0"),
    ("t2_vor_saccade", "Target 2: gaze error after the shift, neck still moving", "stabilised (VOR-like)"),
    ("t2_vor", "Target 2: VOR: gaze error from 3 eye time constants after < 0.5°, neck still moving; "
             "VOR gain", "stabilised (VOR-like)"),
    ("peak_tau", "Step: peak torque magnitude per joint", "—"),
    ("tv", "Step: torque total variation per second", "—"),
    ("tau_sat", "Step: joints at the torque limit", "—"),
    ("stops", "Step: joints on a position stop (simulator's at_limit), when", "—"),
)
TRACK_CLAIMS: Tuple[Tuple[str, str, str], ...] = (
    ("moving", "Moving target: gaze error after 0.5 s", "smooth pursuit (Fig. 14)"),
    ("circle", "Circle, ω = π rad/s (our reading): gaze error after 0.5 s", "tracked (Fig. 15)"),
    ("circle_pi_hz", "Circle, f = π Hz (literal reading): gaze error after 0.5 s", "tracked (Fig. 15)"),
)


def build_summary(outputs: Mapping[str, RunOutput], model: HeadModel) -> Dict[str, Any]:
    """The summary: rows of (quantity, paper, ours on the paper profile, ours on the tuned one)."""
    rows: List[Dict[str, Any]] = []
    step = _step_rows(outputs["step"].metrics) if "step" in outputs else {}
    tuned = _step_rows(outputs["step_tuned"].metrics) if "step_tuned" in outputs else {}
    for rid, what, paper in STEP_CLAIMS:
        rows.append({
            "id": rid, "quantity": what, "paper": paper,
            "paper_profile": step.get(rid, ("—", None))[0], "tuned_profile": tuned.get(rid, ("—", None))[0],
            "paper_profile_value": step.get(rid, (None, None))[1],
            "tuned_profile_value": tuned.get(rid, (None, None))[1],
        })
    for rid, what, paper in TRACK_CLAIMS:
        if rid not in outputs:
            continue
        txt, raw = _track_rows(outputs[rid].metrics)
        rows.append({"id": rid, "quantity": what, "paper": paper, "paper_profile": txt, "tuned_profile": "—",
                     "paper_profile_value": raw, "tuned_profile_value": None})
    any_out = next(iter(outputs.values()))
    return {
        "model": model.name,
        "paper_frame": {"R_base_paper": any_out.scenario.frame.R.tolist(),
                        "origin_base_m": any_out.scenario.frame.origin.tolist(),
                        "note": "paper frame: zero gaze along -y, z up, mm; origin at the neck-pitch joint"},
        "ik_at_step_targets": ik_check(model, builtin("paper-step", model)),
        "runs": {k: {"scenario": o.scenario.name, "profile": o.profile,
                     "controller": _jsonable(getattr(o.result, "controller", None)),
                     "wall_time": _jsonable(getattr(o.result, "wall_time", None))} for k, o in outputs.items()},
        "rows": _jsonable(rows),
    }


def summary_markdown(summary: Mapping[str, Any]) -> str:
    """The summary as a Markdown document (a short header, the IK check and the table)."""
    lines = [f"# gazectl paper: Alshakhs et al. 2023, section III, on the {summary['model']!r} model", ""]
    ik = summary.get("ik_at_step_targets", [])
    for i, r in enumerate(ik, 1):
        q = r["q_deg"]
        lines.append(f"- IK alone at target {i} {r['target_mm']} mm: {r['status']}"
                     f"{' (' + ', '.join(r['limited']) + ' clamped)' if r['limited'] else ''}; "
                     f"eyes tilt {q['eye_tilt']:.1f}°, pan {q['eye_pan']:.1f}°; "
                     f"face error {r['face_error_deg']:.1f}°")
    lines += ["", "| quantity | paper | ours, paper profile | ours, tuned profile |", "|---|---|---|---|"]
    for r in summary["rows"]:
        lines.append(f"| {r['quantity']} | {r['paper']} | {r['paper_profile']} | {r['tuned_profile']} |")
    lines += ["", "Times from the start of the run unless marked 'from the switch' (t = 2 s). 'At a position "
              "limit': within 0.5° of it at the phase's steady state (the last 10%); the simulator's "
              "at_limit flag in brackets. Paper profile: paper_head() limits, the paper's law and gains, "
              "no feedforward. VOR gain: the eyes' counter-rotation in the head over the head's rotation in space, "
              "both normal to the gaze (1: exact for a target at infinity; the target's own value in brackets); "
              "see gazectl.metrics.vor_gain.", ""]
    return "\n".join(lines)


# ---- both eyes: the stereo scenarios -------------------------------------------------------------


def run_stereo_scenario(scenario: Any, stereo: Any, controller: Any, *, profile: str = "custom",
                        rate: float = 1000.0, duration: Optional[float] = None, out_dir: Optional[Path] = None,
                        figures: bool = True, jobs: Optional[int] = None) -> RunOutput:
    """Simulate a :class:`gazectl.scenarios.StereoScenario` on the 6-joint stereo head
    (:func:`gazectl.sim.simulate`) and, with ``out_dir``, write ``timeseries.csv``,
    ``metrics.json`` (:func:`gazectl.metrics.evaluate_stereo`) and ``figures/stereo_*.png|svg``
    (on ``jobs`` worker processes; None: every CPU)."""
    sim = simulator()
    from ..metrics import evaluate_stereo

    d = scenario.duration if duration is None else float(duration)
    config = sim.SimConfig(rate=float(rate), duration=d, q0=scenario.q0.copy(), qd0=scenario.qd0.copy())
    result = sim.simulate(stereo, scenario.target, controller=controller, config=config)
    met = evaluate_stereo(result, scenario.phases)
    doc = {
        "scenario": scenario.to_dict(),
        "model": result.model_name,
        "eye": "both",
        "profile": profile,
        "controller": _jsonable(result.controller),
        "config": _jsonable(result.config),
        "wall_time": float(result.wall_time),
        "timing": _jsonable(result.timing),
        "metrics": met,
        "events": _jsonable(list(result.events)[:200]),
    }
    files: List[Path] = []
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "metrics.json").write_text(json.dumps(_jsonable(doc), indent=2, allow_nan=False) + "\n")
        files.append(out / "metrics.json")
        work = [_csv_job(result, out / "timeseries.csv")]
        if figures:
            from .plots import stereo_figure_jobs

            work += stereo_figure_jobs(result, out / "figures", scenario)
        files += _run_or_defer(work, jobs, None, None, "")
    return RunOutput(scenario, stereo.right, result, met, files, profile)


def format_stereo_run(run: RunOutput, out_dir: Optional[Path] = None) -> str:
    """A short human summary of one stereo run."""
    m, r = run.metrics, run.result

    def f(x: Any, unit: str, nd: int = 3) -> str:
        return "never" if x is None else f"{x:.{nd}g} {unit}"

    lines = [f"gazectl simulate: {run.scenario.name} on {r.model_name} (both eyes), profile {run.profile}, "
             f"{m['duration']:.3g} s at {r.config.rate:g} Hz, wall time {r.wall_time:.3g} s "
             f"({m['real_time_factor']:.0f}x real time)"]
    for ph in m["phases"]:
        st = ph.get("steady", {})
        lines.append(f"  {ph['phase']}: both eyes < {m['fixate_threshold_deg']:g}° after "
                     f"{f(ph.get('first_fixate_latency'), 's')}, for good after {f(ph.get('fixate_latency'), 's')}; "
                     f"steady gaze error R {f(st.get('gaze_error_right_deg'), '°')} L "
                     f"{f(st.get('gaze_error_left_deg'), '°')}, vergence error {f(st.get('vergence_error_deg'), '°')}, "
                     f"fixation error {f(st.get('fixation_error_mm'), 'mm')}")
    lines.append(f"  max vergence {m['max_vergence_deg']:.4g}° (limit {m['vergence_limit_deg']:.4g}°); "
                 f"target_too_close first at {f(m['too_close_first_t'], 's')}"
                 + ("" if m["too_close_first_distance_m"] is None else
                    f" ({m['too_close_first_distance_m']:.3f} m from the cyclopean point)"))
    if out_dir is not None:
        lines.append(f"  wrote {out_dir}: timeseries.csv, metrics.json" + (", figures/" if len(run.files) > 2 else ""))
    return "\n".join(lines)
