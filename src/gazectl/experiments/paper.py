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
import json
import math
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, TextIO, Tuple
import numpy as np

from .. import metrics as M
from ..heads.model import HeadModel, paper_head
from .scenarios import Scenario, builtin
from ..report._pool import Job, run_jobs
from .paper_summary import RunOutput, _after, _deg, _jsonable, _names, build_summary, summary_markdown

__all__ = ["simulator", "controller_for", "run_scenario", "RunOutput", "format_run", "run_paper", "summary_markdown", "Progress", "PAPER_RUNS"]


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
    """``ControllerConfig.paper()``, ``.tuned()``, ``.minimum_jerk()``, ``.servo()`` (servo references)
    or ``.observed()`` (torques on an observer; its known delay is ``delay_compensation``), with some
    fields replaced, validated."""
    sim = simulator()
    if profile == "paper":
        base = sim.ControllerConfig.paper()
    elif profile == "tuned":
        base = sim.ControllerConfig.tuned()
    elif profile == "minjerk":
        base = sim.ControllerConfig.minimum_jerk()
    elif profile == "servo":
        base = sim.ControllerConfig.servo()
    elif profile == "observed":
        base = sim.ControllerConfig.observed()
    else:
        raise ValueError(f"profile must be 'paper', 'tuned', 'minjerk', 'servo' or 'observed', got {profile!r}")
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


def run_scenario(scenario: Scenario, model: Any, controller: Any, *, profile: str = "custom",
                 rate: float = 1000.0, duration: Optional[float] = None, out_dir: Optional[Path] = None,
                 figures: bool = True, progress: Optional["Progress"] = None, torso: Any = None,
                 compensate: bool = True, level: str = "gravity", jobs: Optional[int] = None,
                 deferred: Optional[List[Job]] = None, plant: Any = None) -> RunOutput:
    """Simulate ``scenario`` on a head of any shape and, with ``out_dir``, write ``timeseries.csv``,
    ``metrics.json`` and the figures (``figures/*.png|svg``). The head's shape picks the metrics
    (two eyes: :func:`gazectl.metrics.evaluate_stereo`, else :func:`gazectl.metrics.evaluate`) and
    the figures (two eyes: ``stereo_*``).

    Args:
        rate: control rate [Hz]. duration: simulated time [s] (default: the scenario's).
        torso: a :class:`gazectl.heads.torso.TorsoMotion` moving the head's base (None: fixed base);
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
        from ..report.figure import import_in_background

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
    stereo = model.shape.name == "stereo"
    met = M.evaluate_stereo(result, scenario.phases) if stereo else M.evaluate(result, scenario.phases, model)
    doc = {
        "scenario": scenario.to_dict(),
        "model": model.name,
        "eye": "both" if stereo else getattr(model, "eye_side", None),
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
            from ..report.plots import figure_jobs, stereo_figure_jobs

            work += (stereo_figure_jobs(result, out / "figures", scenario) if stereo else
                     figure_jobs(result, model, out / "figures", scenario))
        if loader is not None:
            loader.join()
        files += _run_or_defer(work, jobs, deferred, progress, f"{scenario.name} ({profile}): files and figures")
    return RunOutput(scenario, model.right if stereo else model, result, met, files, profile)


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
        from ..report.plots import _plt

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


def run_paper(out_dir: Optional[Path] = None, model: Optional[HeadModel] = None, rate: float = 1000.0,
              figures: bool = True, progress: bool = True, runs: Sequence[Tuple[str, str, str]] = PAPER_RUNS,
              stream: Optional[TextIO] = None, jobs: Optional[int] = None,
              formats: Sequence[str] = ("png", "svg")) -> Dict[str, Any]:
    """Run :data:`PAPER_RUNS` on ``model`` (default ``paper_head()``) and build the summary. With
    ``out_dir``, each run goes to ``out_dir/<key>/`` and the summary to ``out_dir/summary.md`` and
    ``summary.json``. The simulations run here, one after the other; then every run's time series
    and figures (one file per figure and format of ``formats``, any matplotlib can write) are
    written by ``jobs`` worker processes at once (None: every CPU; 1: here), each 2-D figure drawn
    for every run in turn on one reused figure (:func:`plots.run_figure_jobs`)."""
    if out_dir is not None and figures and tuple(formats) != ("png", "svg"):
        from ..report.figure import check_formats

        # before anything is written (the metrics go out as each run ends); the default needs no
        # check, which would import matplotlib here instead of beside the simulations
        formats = check_formats(formats)
    model = paper_head() if model is None else model
    deferred: List[Job] = []
    outputs: Dict[str, RunOutput] = {}
    writing = out_dir is not None
    loader = None
    if writing and figures:
        from ..report.figure import import_in_background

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
        if loader is not None:
            loader.join()
        if writing and figures:
            from ..report.plots import run_figure_jobs

            deferred = run_figure_jobs([(o.result, model, o.scenario, Path(out_dir) / key / "figures")
                                        for key, o in outputs.items()], formats) + deferred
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


def run_stereo_scenario(scenario: Any, stereo: Any, controller: Any, *, profile: str = "custom",
                        rate: float = 1000.0, duration: Optional[float] = None, out_dir: Optional[Path] = None,
                        figures: bool = True, jobs: Optional[int] = None) -> RunOutput:
    """:func:`run_scenario` of a :class:`gazectl.experiments.scenarios.StereoScenario` on the 6-joint
    stereo head (the same path; kept for its name)."""
    return run_scenario(scenario, stereo, controller, profile=profile, rate=rate, duration=duration, out_dir=out_dir,
                        figures=figures, jobs=jobs)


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
