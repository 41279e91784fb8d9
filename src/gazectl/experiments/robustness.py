"""The robustness report (``gazectl robustness``): controllers on a MuJoCo plant with a real head's
imperfections, each alone and all together, on the paper's step, its moving target and a 25 deg
gaze shift.

Every cell of the grid (scenario x imperfection x controller) is one closed-loop run of
:func:`gazectl.sim.simulate` against the MuJoCo plant built with the imperfection (the C++ one,
:func:`gazectl.sim.mujoco_cpp.make_mujoco_plant`, where it can serve; the Python plant otherwise: the
same trajectories) (the controller's model never sees it; a joint beyond 10 times its velocity
limit ends the run as diverged), measured as a sweep's run is
(:func:`gazectl.experiments.sweep.runner.measure`: time to gaze within 0.5 deg for good, final gaze error,
pursuit RMS over the moving phases after their transient, the torque's total variation per
second (chattering), position-limit and torque-limit hits, and the status ``reached`` /
``not_reached`` / ``diverged`` / ``error``). The cells run in parallel on the sweep's local
process pool.

Controllers are a registry (:data:`CONTROLLERS`, :func:`register`): a name, a factory of the
:class:`gazectl.control.ControllerConfig` (given the plant's :class:`Imperfections`, what a
calibrated robot knows of itself, e.g. its measurement delay; a factory may ignore it) and the
plant's actuator (``torque``, ``position`` or ``velocity``). Every registered entry runs in the
quick grid of the tests, so a new entry is tested by being registered.

Outputs under ``--out DIR``: ``robustness.md`` (tables per scenario, what each imperfection costs
each controller, and one generated line per losing controller naming the metric it lost on and by
how much), ``robustness.json`` (the grid and every cell's row) and ``figures/robustness-*.png``
(heatmaps, imperfection x controller, per metric). Needs the ``mujoco`` extra.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple
import numpy as np

from ..control import ControllerConfig
from ..metrics.phases import Phase
from .scenarios import Scenario, Segment, get_scenario, paper_frame
from ..sim.imperfections import Imperfections
from .sweep.runner import RunRow, describe, measure, run_guarded
from .sweep.spec import RunSpec, run_id_of
from .robustness_report import RobustnessReport

__all__ = ["ControllerEntry", "CONTROLLERS", "register", "ImperfectionCase", "IMPERFECTIONS", "REALISTIC", "SCENARIOS", "GAZE_SHIFT", "Grid", "RobustnessReport", "scenario_for", "imperfections_of", "run_cell", "run_robustness"]


ACTUATORS: Tuple[str, ...] = ("torque", "position", "velocity")


@dataclass(frozen=True)
class ControllerEntry:
    """A controller of the report.

    Attributes:
        name: its name in the tables (no commas).
        config: ``config(imperfections) -> ControllerConfig``; the imperfections are the plant's
            (what a calibrated robot knows, e.g. its delay); most factories ignore them.
        actuator: the plant's actuator the controller drives: ``"torque"`` (motor torques),
            ``"position"`` or ``"velocity"`` (servo references).
        description: one line for the report.
    """

    name: str
    config: Callable[[Imperfections], ControllerConfig]
    actuator: str
    description: str


#: The registered controllers, by name, in the order of the tables.
CONTROLLERS: Dict[str, ControllerEntry] = {}


def register(name: str, config: Callable[[Imperfections], ControllerConfig], actuator: str,
             description: str) -> ControllerEntry:
    """Adds a controller to :data:`CONTROLLERS` (see :class:`ControllerEntry`) and returns it.

    Raises:
        TypeError: ``config`` is not callable. ValueError: an empty, duplicate or comma-holding
            name, or an unknown actuator.
    """
    if not isinstance(name, str) or not name.strip() or "," in name:
        raise ValueError(f"controller name must be a non-empty string without commas, got {name!r}")
    if name in CONTROLLERS:
        raise ValueError(f"controller {name!r} is already registered")
    if actuator not in ACTUATORS:
        raise ValueError(f"controller {name!r}: actuator must be one of {list(ACTUATORS)}, got {actuator!r}")
    if not callable(config):
        raise TypeError(f"controller {name!r}: config must be callable (imperfections -> ControllerConfig)")
    entry = ControllerEntry(name, config, actuator, description)
    CONTROLLERS[name] = entry
    return entry


register("paper", lambda imp: ControllerConfig.paper(), "torque",
         "the paper's law and gains (neck lambda 3.5, k 15; eyes 7, 30), no feedforward; torque motors")


register("tuned", lambda imp: ControllerConfig.tuned(), "torque",
         "feedforward, eyes lambda 150 1/s, k 1350 rad/s^2, neck lambda 5 (ControllerConfig.tuned); torque motors")


register("tuned+delay-compensation",
         lambda imp: dataclasses.replace(ControllerConfig.tuned(), delay_compensation=imp.delay), "torque",
         "the tuned profile predicting the measured state over the plant's known delay (Imperfections.delay) "
         "from its model and the torques it sent; torque motors")


register("ctpd", lambda imp: dataclasses.replace(ControllerConfig.tuned(), law="ctpd"), "torque",
         "a computed-torque PD with the tuned profile's linear poles (kp = lambda k / eps, kd = lambda + k / eps), "
         "feedforward; torque motors")


register("observed", lambda imp: ControllerConfig.observed(delay=imp.delay), "torque",
         "the servo profile's shaped references driven by the tuned sliding mode on an observer's state (observer "
         "bandwidth 100 1/s on the measured angles, predicted over the plant's known delay; ControllerConfig.observed); "
         "torque motors")


register("minjerk-position", lambda imp: ControllerConfig.minimum_jerk(), "position",
         "iCub's baseline: minimum-jerk references (neck 0.75 s, eye saccades 0.25 s, the eyes on the measured neck), "
         "within the limits; position servos (default gains)")


def _servo(imp: Imperfections) -> ControllerConfig:
    """ControllerConfig.servo() with ``servo_lead`` = the plant's known delay (as tuned+delay-compensation
    knows it): the eyes' goal for the target of that long ago, led along its rate; and with
    ``servo_encoder`` = the encoders' count (``Imperfections.quantum``, a robot's data sheet gives it):
    the eyes' goal on the neck's references within the measured counts."""
    return dataclasses.replace(ControllerConfig.servo(), servo_lead=float(imp.delay), servo_encoder=float(imp.quantum))


register("servo-position", _servo, "position",
         "the tuned profile's references shaped for servos (ControllerConfig.servo(): the IK's goal, the neck on a "
         "rate/acceleration-limited tracker, filtered feedforward, within the limits; the eyes led over the known delay); "
         "position servos (default gains)")


register("servo-velocity", _servo, "velocity",
         "the same references as servo-position, the velocity servos given qd_cmd = qd_ref + kp (q_ref - q) "
         "(kp 40 1/s neck, 80 1/s eyes); velocity servos (default gains)")


@dataclass(frozen=True)
class ImperfectionCase:
    """A row of the grid: a label and the plant's imperfections as :meth:`Imperfections.parse`
    text (``""``: the ideal plant); with ``rotors`` the row runs on the head with its motors' rotor
    inertia (``icub(rotors=True)``: :data:`gazectl.heads.model.ICUB_ROTOR_INERTIA` as the joints'
    armature), which the plant has and the controllers' model knows, as on a real geared head whose
    integrator put the datasheet values in."""

    label: str
    text: str
    rotors: bool = False

    def head_name(self, head: str) -> str:
        """The run's head: ``head``, or ``head + "+rotors"``."""
        return head + "+rotors" if self.rotors else head

    @property
    def imperfections(self) -> Imperfections:
        return imperfections_of(self.text)


def imperfections_of(text: str) -> Imperfections:
    """:meth:`Imperfections.parse` of ``text``; ``""`` and ``"ideal"`` are the ideal plant."""
    return Imperfections() if text in ("", "ideal") else Imperfections.parse(text)


_SINGLE: Tuple[ImperfectionCase, ...] = (
    ImperfectionCase("mass +30 %", "mass=1.3"),
    ImperfectionCase("friction 0.2 mN m", "friction=2e-4"),
    ImperfectionCase("damping 1e-3 N m s/rad", "damping=0.001"),
    ImperfectionCase("delay 5 ms", "delay=5ms"),
    ImperfectionCase("encoder 4096/turn", "encoder=4096"),
    ImperfectionCase("meas. noise 1e-4 rad, 0.01 rad/s", "noise=1e-4,qd_noise=0.01"),
    ImperfectionCase("torque noise 2e-3 N m", "torque_noise=0.002"),
    ImperfectionCase("jitter 100 us", "jitter=100us"),
)


#: The realistic preset: every flaw of "all together" (with the 4096-count encoders the measured velocity
#: is the driver's difference of the quantised angle, no tachometer), and the servos as a real head's
#: boards run them: a firmware PID at 1 kHz on its own encoder, the torque held per servo period, and
#: the motors' torque-speed line with a no-load speed of 1.25 x the velocity limit. For torque modes
#: the torque-speed line applies too.
REALISTIC: str = ",".join(c.text for c in _SINGLE) + ",servo_rate=1000,motor_speed=1.25"
#: ... on the head with its motors' rotor inertia (ImperfectionCase.rotors): on iCub the rotors seen
#: through the gears weigh 100-400 x an eye, so the same 2e-3 N m of torque noise moves an eye
#: 100-400 x less than on the bare rigid bodies.


#: The full grid's rows: the ideal plant, each imperfection alone at a realistic level for a small
#: head (the eyes' effort limit is 0.5 N m, their inertia ~1.5e-6 kg m^2: 1e-3 N m s/rad is a
#: 1.5 ms time constant, within RK4's bound at 1 ms; torque noise 2e-3 N m is 0.4 % of the eyes'
#: effort limit, 0.04 % of the neck's), and all of them together.
#: Coulomb friction 0.2 mN m is ~10 % of the largest torque the tuned law's reaching term asks of an
#: eye (M k ~ 2 mN m); 0.02 N m, ten times that torque, holds the eyes still (the neck alone then
#: turns the gaze) and is measured beside, outside "all together".
IMPERFECTIONS: Tuple[ImperfectionCase, ...] = (
    (ImperfectionCase("ideal", ""),) + _SINGLE
    + (ImperfectionCase("friction 0.02 N m (holds the eyes)", "friction=0.02"),
       ImperfectionCase("all together", ",".join(c.text for c in _SINGLE)),
       ImperfectionCase("realistic", REALISTIC, rotors=True))
)


#: The gaze shift: from rest at the zero posture to a target 25 deg to the right of the gaze
#: frame's forward axis, 1 m from the head centre.
GAZE_SHIFT: str = "gaze-shift-25"


GAZE_SHIFT_AZIMUTH: float = math.radians(25.0)


#: The scenarios with their full and quick durations [s].
SCENARIOS: Dict[str, Tuple[float, float]] = {"paper-step": (4.0, 0.3), "paper-moving": (4.0, 0.8),
                                             GAZE_SHIFT: (1.0, 0.3)}


def scenario_for(name: str, head: Any) -> Scenario:
    """A scenario of the grid (:data:`SCENARIOS`) for ``head``."""
    if name == GAZE_SHIFT:
        from .sweep.targets import gaze_frame

        d = SCENARIOS[GAZE_SHIFT][0]
        p = gaze_frame(head).point(GAZE_SHIFT_AZIMUTH, 0.0, 1.0)
        return Scenario(GAZE_SHIFT, "From rest at the zero posture to a target 25 deg to the right, 1 m away.", d,
                        (Segment("fixed", 0.0, d, p),), ("shift",), np.zeros(5), np.zeros(5), "base", paper_frame(head))
    if name not in SCENARIOS:
        raise ValueError(f"unknown robustness scenario {name!r}; allowed: {list(SCENARIOS)}")
    return get_scenario(name, head)


def _phases(sc: Scenario, duration: float) -> List[Phase]:
    """The scenario's phases cut to ``duration`` [s]."""
    return [Phase(p.label, p.kind, p.start, min(p.end, duration)) for p in sc.phases if p.start < duration]


@dataclass(frozen=True)
class Grid:
    """What the report runs.

    Attributes:
        controllers: names in :data:`CONTROLLERS`.
        imperfections: the rows (:class:`ImperfectionCase`).
        scenarios: names in :data:`SCENARIOS`, with their durations [s] in ``durations``.
        head: ``"icub"`` or ``"paper"`` (the built-in heads).
        rate: control rate [Hz]. seed: the plant's noise and jitter seed (the same in every cell:
            controllers meet the same noise).
    """

    controllers: Tuple[str, ...]
    imperfections: Tuple[ImperfectionCase, ...]
    scenarios: Tuple[str, ...]
    durations: Dict[str, float]
    head: str = "icub"
    rate: float = 1000.0
    seed: int = 0
    quick: bool = False

    @classmethod
    def full(cls, controllers: Optional[Sequence[str]] = None, scenarios: Optional[Sequence[str]] = None,
             **kw: Any) -> "Grid":
        """Every registered controller (or ``controllers``), every imperfection, the scenarios'
        full durations."""
        sc = tuple(scenarios or SCENARIOS)
        return cls(tuple(controllers or CONTROLLERS), IMPERFECTIONS, sc, {s: SCENARIOS[s][0] for s in sc if s in SCENARIOS},
                   **kw).checked()

    @classmethod
    def quick_grid(cls, controllers: Optional[Sequence[str]] = None, scenarios: Optional[Sequence[str]] = None,
                   **kw: Any) -> "Grid":
        """For tests: every registered controller (or ``controllers``), the ideal plant, the 5 ms
        delay and all imperfections together, short runs."""
        sc = tuple(scenarios or SCENARIOS)
        rows = tuple(c for c in IMPERFECTIONS if c.label in ("ideal", "delay 5 ms", "all together", "realistic"))
        return cls(tuple(controllers or CONTROLLERS), rows, sc, {s: SCENARIOS[s][1] for s in sc if s in SCENARIOS},
                   quick=True, **kw).checked()

    @staticmethod
    def controller(name: str) -> ControllerEntry:
        """The registered controller of that name (see :data:`CONTROLLERS`)."""
        return CONTROLLERS[name]

    def checked(self) -> "Grid":
        """Raises ValueError for an unknown controller, scenario or head, a bad rate or seed, or
        an imperfection out of range (naming it); returns self."""
        for c in self.controllers:
            if c not in CONTROLLERS:
                raise ValueError(f"unknown controller {c!r}; registered: {list(CONTROLLERS)}")
        for s in self.scenarios:
            if s not in SCENARIOS:
                raise ValueError(f"unknown robustness scenario {s!r}; allowed: {list(SCENARIOS)}")
        if not self.controllers or not self.scenarios or not self.imperfections:
            raise ValueError("the grid needs at least one controller, scenario and imperfection row")
        if self.head not in ("icub", "paper"):
            raise ValueError(f"head must be 'icub' or 'paper', got {self.head!r}")
        if not (isinstance(self.rate, (int, float)) and math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"rate must be a positive number [Hz], got {self.rate!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        for case in self.imperfections:
            case.imperfections  # noqa: B018 - parses: an out-of-range value raises, naming it
        return self

    def runs(self) -> List[RunSpec]:
        """One :class:`RunSpec` per cell (``model`` = ``mujoco-<actuator>``, ``imperfections`` =
        the case's text, ``profile`` = the controller's name)."""
        out: List[RunSpec] = []
        for s in self.scenarios:
            for case in self.imperfections:
                for c in self.controllers:
                    head = case.head_name(self.head)
                    params = dict(head=head, model=f"mujoco-{CONTROLLERS[c].actuator}",
                                  imperfections=case.text or "ideal", profile=c, scenario=s, azimuth=None,
                                  elevation=None, distance=None, gains={}, duration=self.durations[s], rate=self.rate)
                    out.append(RunSpec(run_id_of(params), self.seed, len(out), head, params["model"],
                                       params["imperfections"], c, s, None, None, None, (), self.durations[s],
                                       float(self.rate)))
        return out

    def to_dict(self) -> Dict[str, Any]:
        return {
            "controllers": [{"name": c, "actuator": CONTROLLERS[c].actuator, "description": CONTROLLERS[c].description}
                            for c in self.controllers],
            "imperfections": [{"label": c.label, "text": c.text or "ideal", "rotors": c.rotors} for c in self.imperfections],
            "scenarios": [{"name": s, "duration_s": self.durations[s]} for s in self.scenarios],
            "head": self.head, "rate_hz": float(self.rate), "seed": self.seed, "quick": self.quick,
        }


def run_cell(run: RunSpec) -> RunRow:
    """One cell: the controller against the MuJoCo plant with the imperfections, measured like a
    sweep's run. Never raises for a failing run (status ``error``); a diverged run's reason is in
    ``row.warning``."""
    return run_guarded(run, _fill_cell)


def _fill_cell(row: RunRow, run: RunSpec) -> None:
    from ..sim import SimConfig, simulate
    from ..sim.mujoco_cpp import make_mujoco_plant
    from ..sim.mujoco_plant import DIVERGENCE_SPEED
    from .sweep.runner import _head

    head = _head(run.head)
    entry = CONTROLLERS[run.profile]
    imp = imperfections_of(run.imperfections)
    controller = entry.config(imp)
    sc = scenario_for(run.scenario, head)
    d = float(run.duration) if run.duration is not None else sc.duration
    config = SimConfig(duration=d, rate=run.rate, q0=sc.q0.copy(), qd0=sc.qd0.copy())
    describe(row, head, controller, config, sc.target(np.zeros(1))[0])
    plant = make_mujoco_plant(head, entry.actuator, imp, seed=run.seed, divergence_speed=DIVERGENCE_SPEED)
    result = simulate(head, sc.target, controller, config, plant=plant)
    measure(row, result, _phases(sc, d))
    if plant.divergence:
        warnings.warn(f"diverged: {plant.divergence}", RuntimeWarning)


def run_robustness(grid: Grid, out_dir: Optional[Path] = None, workers: int = 1,
                   progress: Optional[Callable[[int, int], None]] = None) -> RobustnessReport:
    """Runs every cell of ``grid`` on ``workers`` local processes (1: in this process), then, with
    ``out_dir``, writes the report's files.

    Raises:
        ValueError: an invalid grid or worker count (before anything runs).
    """
    from .sweep.backends import execute

    grid.checked()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    runs = grid.runs()
    workers = min(workers, len(runs))
    t0 = time.perf_counter()
    rows: List[RunRow] = []
    # longest runs first: the workers finish close together
    order = sorted(runs, key=lambda r: -(r.duration or 0.0))
    for batch in execute(run_cell, [[r] for r in order], "local", workers):
        rows.extend(batch)
        if progress:
            progress(len(rows), len(runs))
    rows.sort(key=lambda r: r.run_index)
    report = RobustnessReport(grid, rows, time.perf_counter() - t0, workers)
    if out_dir is not None:
        report.write(Path(out_dir))
    return report
