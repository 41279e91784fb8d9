"""One run of a sweep: :func:`run_one` is the ONLY place the sweep calls the simulator.

Everything else in :mod:`gazectl.experiments.sweep` (specs, backends, storage, plots) sees a
:class:`~gazectl.experiments.sweep.spec.RunSpec` going in and a :class:`RunRow` (flat columns) coming out, so a
new simulator API is adapted here alone.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
import traceback
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from ...heads.base import angle_between
from .spec import STEP, RunSpec

__all__ = ["RunRow", "run_one", "run_guarded", "describe", "measure", "STATUSES", "TIMING_COLUMNS"]

#: A run's outcome: the gaze within 0.5 deg to the end of its last phase; not; a diverged
#: simulation (non-finite state); an exception inside the run (its text in ``error``).
STATUSES: Tuple[str, ...] = ("reached", "not_reached", "diverged", "error")
#: Columns that measure the machine, not the run: left out when comparing results.
TIMING_COLUMNS: Tuple[str, ...] = ("wall_time_s",)


@dataclass
class RunRow:
    """The result of one run: its parameters and its metrics, flat (one Parquet row).

    Times are latencies from the start of the run's first phase [s] (None: not reached);
    angles [rad]; lengths [m]; torque variation [N m / s] (:func:`gazectl.metrics.torque_variation`).

    Attributes:
        run_id, run_index, run_seed: see :class:`~gazectl.experiments.sweep.spec.RunSpec`.
        head, model, imperfections, profile, scenario: what ran.
        azimuth_rad, elevation_rad, distance_m: the target in the gaze frame (``step`` only).
        target_x_m, target_y_m, target_z_m: the target at t = 0 [m, base frame].
        amplitude_rad: the gaze shift's size: the angle between the initial gaze and the direction
            from the eye to the target at t = 0.
        neck_lambda .. eye_eps, feedforward: the controller that ran (profile plus overrides).
        duration_s, rate_hz: the simulation.
        status: one of :data:`STATUSES`. ik_status: the IK's status at the last tick
            (``ok``, ``neck_limited``, ``gaze_unreachable``, ``target_too_close``, ...).
        time_to_gaze_05_s: the gaze within 0.5 deg from then to the end of the first phase.
        first_on_target_s: the gaze first within 0.5 deg. time_to_gaze_10_s: first within 10 deg.
        final_gaze_error_rad, final_face_error_rad: at the last tick.
        pursuit_rms_rad: RMS gaze error over the moving phases after their transient (None
            without a moving target).
        torque_tv_neck_Nm_s, torque_tv_eyes_Nm_s: the torque's total variation per second.
        at_limit_mask, tau_saturated_mask: bit i: joint i touched a position limit / saturated its
            torque at some tick; at_limit_ticks, tau_saturated_ticks: how many ticks.
        limit_hits: the joints that touched a position limit, "+"-joined ("" for none).
        warning: warnings the run raised (e.g. gains too fast for the rate), None for none.
        error: the exception's text when the run failed (status ``error``), else None.
        wall_time_s: the run's wall-clock time (machine-dependent: see :data:`TIMING_COLUMNS`).
    """

    run_id: str
    run_index: int
    run_seed: int
    head: str
    model: str
    imperfections: str
    profile: str
    scenario: str
    azimuth_rad: Optional[float]
    elevation_rad: Optional[float]
    distance_m: Optional[float]
    target_x_m: Optional[float] = None
    target_y_m: Optional[float] = None
    target_z_m: Optional[float] = None
    amplitude_rad: Optional[float] = None
    neck_lambda: Optional[float] = None
    neck_k: Optional[float] = None
    neck_eps: Optional[float] = None
    eye_lambda: Optional[float] = None
    eye_k: Optional[float] = None
    eye_eps: Optional[float] = None
    feedforward: Optional[bool] = None
    duration_s: Optional[float] = None
    rate_hz: Optional[float] = None
    status: str = "error"
    ik_status: Optional[str] = None
    time_to_gaze_05_s: Optional[float] = None
    first_on_target_s: Optional[float] = None
    time_to_gaze_10_s: Optional[float] = None
    final_gaze_error_rad: Optional[float] = None
    final_face_error_rad: Optional[float] = None
    pursuit_rms_rad: Optional[float] = None
    torque_tv_neck_Nm_s: Optional[float] = None
    torque_tv_eyes_Nm_s: Optional[float] = None
    at_limit_mask: Optional[int] = None
    tau_saturated_mask: Optional[int] = None
    at_limit_ticks: Optional[int] = None
    tau_saturated_ticks: Optional[int] = None
    limit_hits: Optional[str] = None
    warning: Optional[str] = None
    error: Optional[str] = None
    wall_time_s: float = 0.0

    def to_dict(self) -> Dict[str, Any]:
        return dataclasses.asdict(self)


@functools.lru_cache(maxsize=None)
def _head(name: str) -> Any:
    """A built-in head: ``icub`` or ``paper``, with ``+rotors`` its motors' rotor inertia
    (:data:`gazectl.heads.model.ICUB_ROTOR_INERTIA` as the joints' armature)."""
    from ...heads.model import ICUB_ROTOR_INERTIA, icub, paper_head, with_changes

    base, _, extra = name.partition("+")
    if base not in ("icub", "paper") or extra not in ("", "rotors"):
        raise ValueError(f"head must be 'icub' or 'paper', optionally with '+rotors', got {name!r}")
    head = {"icub": icub, "paper": paper_head}[base]()
    return with_changes(head, armature=ICUB_ROTOR_INERTIA) if extra else head


def _controller(run: RunSpec) -> Any:
    from ...control import ControllerConfig

    base = ControllerConfig.paper() if run.profile == "paper" else ControllerConfig.tuned()
    return dataclasses.replace(base, **dict(run.gains))


def _plan(run: RunSpec, head: Any) -> Tuple[Any, Any, List[Any], Optional[Any]]:
    """(target input, SimConfig, phases, torso) of a run."""
    from ...metrics.phases import Phase
    from ..scenarios import get_scenario, torso_scenario, torso_scenario_names
    from ...sim import SimConfig
    from .targets import gaze_frame

    if run.scenario == STEP:
        assert run.azimuth is not None and run.elevation is not None and run.distance is not None
        target = gaze_frame(head).point(run.azimuth, run.elevation, run.distance)
        d = float(run.duration)  # type: ignore[arg-type]
        return target, SimConfig(duration=d, rate=run.rate), [Phase("step", "fixed", 0.0, d)], None
    torso = None
    if run.scenario in torso_scenario_names():
        ts = torso_scenario(run.scenario, head)
        sc, torso = ts.scenario, ts.torso
    else:
        sc = get_scenario(run.scenario, head)
    d = sc.duration if run.duration is None else float(run.duration)
    extra = {} if torso is None else {"torso": torso}
    cfg = SimConfig(duration=d, rate=run.rate, q0=sc.q0.copy(), qd0=sc.qd0.copy(), **extra)
    return sc.target, cfg, list(sc.phases), torso


def _opt(x: Any) -> Optional[float]:
    if x is None:
        return None
    v = float(x)
    return v if math.isfinite(v) else None


def _joint_names(mask: int) -> str:
    from ...heads.model import JOINT_NAMES

    return "+".join(n for i, n in enumerate(JOINT_NAMES) if mask >> i & 1)


def run_one(run: RunSpec) -> RunRow:
    """Runs one closed-loop simulation and its metrics; never raises for a failing run (the row
    then has status ``error`` and the exception's text), only for an interruption
    (KeyboardInterrupt, SystemExit)."""
    return run_guarded(run, _fill)


def run_guarded(run: RunSpec, fill: Callable[[RunRow, RunSpec], None]) -> RunRow:
    """A row for ``run`` filled by ``fill(row, run)`` (which simulates and measures): the warnings
    it raised collected in ``row.warning``, an exception turned into status ``error`` with its text
    (only an interruption propagates), the wall time measured."""
    t0 = time.perf_counter()
    row = RunRow(run.run_id, run.index, run.seed, run.head, run.model, run.imperfections, run.profile,
                 run.scenario, run.azimuth, run.elevation, run.distance, duration_s=run.duration, rate_hz=run.rate)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            fill(row, run)
        msgs = sorted({str(w.message) for w in caught})
        row.warning = "; ".join(msgs) if msgs else None
    except Exception as e:  # noqa: BLE001 - a failing run is a result of the sweep, not its end
        row.status = "error"
        last = traceback.extract_tb(e.__traceback__)[-1:] if e.__traceback__ else []
        where = f" (at {last[0].name}, {last[0].filename.rsplit('/', 1)[-1]}:{last[0].lineno})" if last else ""
        row.error = f"{type(e).__name__}: {e}{where}"
    row.wall_time_s = time.perf_counter() - t0
    return row


def _fill(row: RunRow, run: RunSpec) -> None:
    from ...sim import simulate

    head = _head(run.head)
    controller = _controller(run)
    target, config, phases, _ = _plan(run, head)
    describe(row, head, controller, config, target(np.zeros(1))[0] if callable(target) else target)
    measure(row, simulate(head, target, controller, config), phases)


def describe(row: RunRow, head: Any, controller: Any, config: Any, target0: Any) -> None:
    """Fills ``row``'s controller (a ControllerConfig), duration (from the SimConfig), target at
    t = 0 [m] and the gaze shift's amplitude from ``head``'s initial gaze."""
    for name in ("neck_lambda", "neck_k", "neck_eps", "eye_lambda", "eye_k", "eye_eps"):
        setattr(row, name, float(getattr(controller, name)))
    row.feedforward = bool(controller.feedforward)
    row.duration_s = float(config.duration)
    p0 = np.asarray(target0, dtype=np.float64)
    row.target_x_m, row.target_y_m, row.target_z_m = (float(v) for v in p0)
    origin, direction = head.gaze_ray(np.asarray(config.q0, dtype=np.float64))
    row.amplitude_rad = angle_between(np.asarray(direction), p0 - np.asarray(origin))


def measure(row: RunRow, result: Any, phases: List[Any]) -> None:
    """Fills ``row``'s metrics and status from a finished run (a :class:`gazectl.sim.SimResult`)
    and its phases: the sweep's runs and any other closed-loop run measured the same way."""
    from ... import metrics as M
    from ...heads.model import Status

    ttg = M.time_to_gaze(result, phases)
    first = ttg[0]
    row.time_to_gaze_05_s = _opt(first["on_target_latency"])
    row.time_to_gaze_10_s = _opt(first["below_near_latency"])
    row.first_on_target_s = _opt(None if first["first_on_target"] is None else first["first_on_target"] - first["start"])
    row.final_gaze_error_rad = _opt(result.gaze_error[-1])
    row.final_face_error_rad = _opt(result.face_error[-1])
    if any(p.kind != "fixed" for p in phases):
        moving = {ph.label for ph in phases if ph.kind != "fixed"}
        windows = [w for w in M.pursuit(result, phases)["phases"]
                   if w["phase"] in moving and w["rms_deg"] is not None and w["samples"] > 0]
        n = sum(w["samples"] for w in windows)  # the RMS over all their samples together
        row.pursuit_rms_rad = (math.radians(math.sqrt(sum(w["rms_deg"] ** 2 * w["samples"] for w in windows) / n))
                               if n else None)
    tv = M.torque_variation(result)
    row.torque_tv_neck_Nm_s, row.torque_tv_eyes_Nm_s = _opt(tv["neck"]), _opt(tv["eyes"])
    lim = int(np.bitwise_or.reduce(result.at_limit.astype(np.int64))) if len(result) else 0
    sat = int(np.bitwise_or.reduce(result.tau_saturated.astype(np.int64))) if len(result) else 0
    row.at_limit_mask, row.tau_saturated_mask = lim, sat
    row.at_limit_ticks = int(np.count_nonzero(result.at_limit))
    row.tau_saturated_ticks = int(np.count_nonzero(result.tau_saturated))
    row.limit_hits = _joint_names(lim)
    row.ik_status = Status(int(result.ik_status[-1])).label
    diverged = any(e.get("kind") == "diverged" for e in result.events) or not (
        np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.tau)))
    for e in result.events:
        if e.get("kind") == "fault":  # the controller's fault: in the row's warning, with when
            warnings.warn(f"{e['message']} at t = {e['t']:.3f} s", RuntimeWarning)
    if diverged:
        row.status = "diverged"
    else:
        row.status = "reached" if ttg[-1]["reached"] else "not_reached"
