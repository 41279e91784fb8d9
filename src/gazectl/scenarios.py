"""Target scenarios for the closed-loop simulator: the paper's three, and user files.

A :class:`Scenario` is a vectorised target law ``t (N,) [s] -> (N, 3) [m]`` in the model's base
frame, split into :class:`Phase` s (one per segment: a fixed target, a linear motion or a circle),
with an initial state and a duration.

The paper's frame (Alshakhs et al. 2023, section III: "the zero configuration of gaze and face
directions has a direction towards the negative y-axis", z up, millimetres) is mapped to the base
frame in one place, :class:`PaperFrame` / :func:`paper_frame`:

* axes: the paper's -y is the robot's forward, its z is up and, the frame being right-handed, its
  +x is the robot's LEFT. On iCub (x backward, y right, z up) that is
  ``p_base = PAPER_TO_BASE_R @ p_paper``, a -90 deg turn about z.
* origin: the paper's base B is where its chain (eq. 1) starts, ``B -> N_J1``: the mount of the
  neck, since the paper models the neck-eye system alone. We put it at the neck-pitch joint's origin
  (the first neck joint, on its axis; fixed for every q): on iCub (-0.0055, 0, 0.2553) m in the
  root frame. The head centre is then at (0, -50.9, 91.5) mm in the paper's frame.
* unit: millimetres (x 1e-3 to metres).

Checked with the algebraic IK on ``paper_head()`` (``HeadModel.solve``, rule no_side_tilt):
step target 1, [1200, -100, 1700] mm, gives ``neck_limited`` with neck roll at +40 deg and neck
yaw at +55 deg (the paper's NJ2 and NJ3), eyes at (13.7, -27.8) deg and a face error of 30 deg;
target 2, [1200, -1000, 1100] mm, gives ``ok``, face on target, eyes (0, -1.1) deg (a single eye
34 mm beside the head centre keeps this vergence-like pan). The same holds with the origin at the
root, the head centre or the eye (roll and yaw limited, then ok): the claims do not hinge on the
origin. On ``icub()`` (roll limits -70..60 deg) only the yaw is limited at target 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from .model import HeadModel, icub, read_table_file

__all__ = [
    "PAPER_TO_BASE_R",
    "PAPER_UNIT",
    "PaperFrame",
    "paper_frame",
    "Phase",
    "Segment",
    "Scenario",
    "BUILTIN",
    "builtin",
    "builtin_names",
    "load_scenario",
    "scenario_from_dict",
    "get_scenario",
    "PAPER_STEP_TARGETS_MM",
    "PAPER_TRACK_START_MM",
]

#: Rotation base <- paper: its columns are the paper's x (robot's left), y (backward), z (up) axes in
#: iCub's base frame (x backward, y right, z up).
PAPER_TO_BASE_R: np.ndarray = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
PAPER_TO_BASE_R.setflags(write=False)
#: The paper's length unit [m].
PAPER_UNIT: float = 1e-3

#: The paper's step targets [mm], paper frame (section III, Fig. 8).
PAPER_STEP_TARGETS_MM: Tuple[Tuple[float, float, float], ...] = ((1200.0, -100.0, 1700.0), (1200.0, -1000.0, 1100.0))
#: Our start of the moving target and centre of the circle [mm], paper frame: about 1 m straight in
#: front of the head centre (which is at (0, -50.9, 91.5) mm) at eye height. The paper gives neither.
PAPER_TRACK_START_MM: Tuple[float, float, float] = (0.0, -1000.0, 100.0)

ArrayLike = Union[Sequence[float], np.ndarray]


@dataclass(frozen=True)
class PaperFrame:
    """The paper's frame, placed in a model's base frame.

    Attributes:
        R: rotation base <- paper (3, 3).
        origin: the paper's base B [m], base frame (3,).
        unit: the paper's length unit [m] (1e-3: millimetres).
    """

    R: np.ndarray
    origin: np.ndarray
    unit: float = PAPER_UNIT

    def to_base(self, p_paper: ArrayLike) -> np.ndarray:
        """Points [paper unit], (..., 3) -> base frame [m]."""
        p = np.asarray(p_paper, dtype=np.float64)
        return (p * self.unit) @ self.R.T + self.origin

    def from_base(self, p_base: ArrayLike) -> np.ndarray:
        """Points [m], base frame (..., 3) -> paper frame [paper unit]."""
        p = np.asarray(p_base, dtype=np.float64)
        return ((p - self.origin) @ self.R) / self.unit

    def vector_to_base(self, v_paper: ArrayLike) -> np.ndarray:
        """Free vectors (velocities, normals) [paper unit(/s)] -> base frame [m(/s)]."""
        return (np.asarray(v_paper, dtype=np.float64) * self.unit) @ self.R.T


def paper_frame(model: Optional[HeadModel] = None) -> PaperFrame:
    """The paper's frame for ``model`` (default: the iCub geometry, shared by ``icub()`` and
    ``paper_head()``): origin at the neck-pitch joint, axes :data:`PAPER_TO_BASE_R`, millimetres."""
    m = icub() if model is None else model
    origin = m.fk(np.zeros(5))["neck_pitch"][:3, 3].copy()
    origin.setflags(write=False)
    return PaperFrame(R=PAPER_TO_BASE_R, origin=origin)


# ---- segments ---------------------------------------------------------------------------------

SEGMENT_KINDS = ("fixed", "linear", "circle")


@dataclass(frozen=True)
class Segment:
    """One piece of a target law, in the base frame [m], active for start <= t < end [s].

    kind ``fixed``: ``point``. ``linear``: ``point`` at ``start`` moving at ``velocity`` [m/s].
    ``circle``: centre ``point``, ``radius`` [m], unit ``axis0`` (where the target is at
    ``start``) and unit ``axis1`` (a quarter turn later), ``omega`` [rad/s].
    """

    kind: str
    start: float
    end: float
    point: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    radius: float = 0.0
    axis0: np.ndarray = field(default_factory=lambda: np.zeros(3))
    axis1: np.ndarray = field(default_factory=lambda: np.zeros(3))
    omega: float = 0.0

    def at(self, t: np.ndarray) -> np.ndarray:
        """Positions [m] at times t (N,) [s] -> (N, 3)."""
        s = (np.asarray(t, dtype=np.float64) - self.start)[:, None]
        if self.kind == "fixed":
            return np.broadcast_to(self.point, (s.shape[0], 3)).copy()
        if self.kind == "linear":
            return self.point + s * self.velocity
        a = self.omega * s
        return self.point + self.radius * (np.cos(a) * self.axis0 + np.sin(a) * self.axis1)


@dataclass(frozen=True)
class Phase:
    """A time span with one target law: ``label``, ``kind`` (fixed/linear/circle), [start, end) [s]."""

    label: str
    kind: str
    start: float
    end: float

    def to_dict(self) -> Dict[str, Any]:
        return {"label": self.label, "kind": self.kind, "start": self.start, "end": self.end}


@dataclass(frozen=True)
class Scenario:
    """A target scenario.

    Attributes:
        name, description: for humans.
        duration: simulated time [s].
        segments: the target law, contiguous from t = 0 (see :class:`Segment`).
        labels: one label per segment.
        q0, qd0: initial joint angles [rad] and velocities [rad/s], (5,).
        display_frame: ``"paper"`` (plots in the paper's frame, mm) or ``"base"`` (m).
        frame: the paper frame used (for plots and reports).
    """

    name: str
    description: str
    duration: float
    segments: Tuple[Segment, ...]
    labels: Tuple[str, ...]
    q0: np.ndarray
    qd0: np.ndarray
    display_frame: str
    frame: PaperFrame

    @property
    def phases(self) -> Tuple[Phase, ...]:
        return tuple(Phase(lab, s.kind, s.start, s.end) for lab, s in zip(self.labels, self.segments))

    def target(self, t: ArrayLike) -> np.ndarray:
        """Target positions [m], base frame, (N, 3), at times t (N,) [s]. Before 0 the first
        segment's start holds; after the last segment's end its final position holds."""
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if tt.ndim != 1:
            raise ValueError(f"t must be a 1-D array of times [s], got shape {tt.shape}")
        if not np.all(np.isfinite(tt)):
            raise ValueError("t must be finite")
        last = self.segments[-1]
        tc = np.clip(tt, 0.0, last.end)
        out = np.empty((tt.shape[0], 3))
        idx = np.searchsorted([s.end for s in self.segments[:-1]], tc, side="right")
        for i, seg in enumerate(self.segments):
            sel = idx == i
            if np.any(sel):
                out[sel] = seg.at(tc[sel])
        return out

    def __call__(self, t: ArrayLike) -> np.ndarray:
        return self.target(t)

    def times(self, rate: float, duration: Optional[float] = None) -> np.ndarray:
        """The simulator's ticks t_k = k / rate, k = 0 .. round(duration * rate) [s]."""
        d = self.duration if duration is None else float(duration)
        return np.arange(int(round(d * rate)) + 1) / float(rate)

    def to_dict(self) -> Dict[str, Any]:
        """A JSON-able description (phases, initial state, frame)."""
        return {
            "name": self.name,
            "description": self.description,
            "duration": self.duration,
            "phases": [p.to_dict() for p in self.phases],
            "q0": self.q0.tolist(),
            "qd0": self.qd0.tolist(),
            "display_frame": self.display_frame,
            "paper_frame": {"R_base_paper": self.frame.R.tolist(), "origin_base_m": self.frame.origin.tolist(),
                            "unit_m": self.frame.unit},
        }


def _scenario(name: str, description: str, segments: Sequence[Segment], labels: Sequence[str], frame: PaperFrame,
              display_frame: str, duration: Optional[float] = None,
              q0: Optional[np.ndarray] = None, qd0: Optional[np.ndarray] = None) -> Scenario:
    return Scenario(
        name=name,
        description=description,
        duration=float(segments[-1].end if duration is None else duration),
        segments=tuple(segments),
        labels=tuple(labels),
        q0=np.zeros(5) if q0 is None else np.asarray(q0, dtype=np.float64),
        qd0=np.zeros(5) if qd0 is None else np.asarray(qd0, dtype=np.float64),
        display_frame=display_frame,
        frame=frame,
    )


# ---- the paper's scenarios ----------------------------------------------------------------------


def _paper_step(frame: PaperFrame) -> Scenario:
    p1, p2 = (frame.to_base(p) for p in PAPER_STEP_TARGETS_MM)
    return _scenario(
        "paper-step",
        "Fig. 8-13: target [1200, -100, 1700] mm (paper frame) for 0-2 s, then [1200, -1000, 1100] mm "
        "for 2-4 s; start at rest in the zero pose.",
        [Segment("fixed", 0.0, 2.0, p1), Segment("fixed", 2.0, 4.0, p2)],
        ["target 1", "target 2"],
        frame,
        "paper",
    )


def _paper_moving(frame: PaperFrame) -> Scenario:
    start = frame.to_base(PAPER_TRACK_START_MM)
    v1 = frame.vector_to_base([300.0, -100.0, 100.0])
    v2 = frame.vector_to_base([-600.0, -100.0, -100.0])
    return _scenario(
        "paper-moving",
        "Fig. 14: from [0, -1000, 100] mm (paper frame; about 1 m in front of the head, our choice) at "
        "[300, -100, 100] mm/s for 2 s, then [-600, -100, -100] mm/s for 2 s.",
        [Segment("linear", 0.0, 2.0, start, velocity=v1), Segment("linear", 2.0, 4.0, start + 2.0 * v1, velocity=v2)],
        ["moving 1", "moving 2"],
        frame,
        "paper",
    )


def _paper_circle(frame: PaperFrame, omega: float, name: str, reading: str) -> Scenario:
    centre = frame.to_base(PAPER_TRACK_START_MM)
    return _scenario(
        name,
        f"Fig. 15: a circle of radius 75 mm, {reading}, centred at [0, -1000, 100] mm (paper frame; our "
        "choice) in the vertical plane facing the robot (paper x-z), starting 75 mm to the robot's left "
        "and turning up first; 4 s.",
        [Segment("circle", 0.0, 4.0, centre, radius=0.075, axis0=PAPER_TO_BASE_R[:, 0].copy(),
                 axis1=PAPER_TO_BASE_R[:, 2].copy(), omega=omega)],
        ["circle"],
        frame,
        "paper",
    )


#: Built-in scenarios: name -> builder from a PaperFrame.
BUILTIN: Dict[str, Callable[[PaperFrame], Scenario]] = {
    "paper-step": _paper_step,
    "paper-moving": _paper_moving,
    # "a frequency of pi Hz": read as omega = pi rad/s (0.5 Hz, 2 s a turn), the reading of a
    # sin(pi t) in a Simulink source; the literal pi Hz is kept as paper-circle-pi-hz.
    "paper-circle": lambda f: _paper_circle(f, math.pi, "paper-circle", "omega = pi rad/s (0.5 Hz: our reading)"),
    "paper-circle-pi-hz": lambda f: _paper_circle(
        f, 2.0 * math.pi * math.pi, "paper-circle-pi-hz", "f = pi Hz (omega = 2 pi^2 rad/s: the literal reading)"),
}


def builtin_names() -> Tuple[str, ...]:
    return tuple(BUILTIN)


def builtin(name: str, model: Optional[HeadModel] = None) -> Scenario:
    """A built-in scenario by name (see :func:`builtin_names`), for ``model``'s paper frame."""
    if name not in BUILTIN:
        raise ValueError(f"unknown scenario {name!r}; built-in: {list(BUILTIN)} (or a .toml/.json file)")
    return BUILTIN[name](paper_frame(model))


def get_scenario(spec: str, model: Optional[HeadModel] = None) -> Scenario:
    """A built-in name, or a path to a .toml/.json scenario file."""
    if spec in BUILTIN:
        return builtin(spec, model)
    if Path(spec).suffix.lower() in (".toml", ".json"):
        return load_scenario(spec, model)
    raise ValueError(f"unknown scenario {spec!r}; built-in: {list(BUILTIN)}, or a .toml/.json file")


# ---- scenario files -----------------------------------------------------------------------------

_TOP_KEYS = ("name", "description", "frame", "unit", "angle_unit", "duration", "q0", "qd0", "segments")
_SEG_KEYS = {
    "fixed": ("kind", "label", "t_start", "t_end", "target"),
    "linear": ("kind", "label", "t_start", "t_end", "start", "velocity", "end"),
    "circle": ("kind", "label", "t_start", "t_end", "center", "radius", "normal", "frequency", "start_direction"),
}
_TIME_TOL = 1e-9


def load_scenario(path: Union[str, Path], model: Optional[HeadModel] = None) -> Scenario:
    """A scenario from a TOML or JSON file.

    Format (TOML shown; JSON has the same keys)::

        name = "look-around"          # optional (default: the file name)
        description = "..."           # optional
        frame = "paper"               # "base" (the model's base frame) or "paper" (see PaperFrame)
        unit = "mm"                   # "m" or "mm": points, radii, velocities (unit/s)
        angle_unit = "deg"            # "rad" (default) or "deg": q0, qd0 (unit/s)
        duration = 6.0                # [s], optional (default: the last segment's t_end)
        q0 = [0, 0, 0, 0, 0]          # optional initial angles; qd0 likewise

        [[segments]]                  # a fixed target
        kind = "fixed"
        t_end = 2.0                   # [s]; t_start is optional (default: previous t_end, or 0)
        target = [1200, -100, 1700]

        [[segments]]                  # linear motion: start (default: where the previous segment
        kind = "linear"               # ends) and exactly one of velocity or end
        t_end = 4.0
        velocity = [300, -100, 100]

        [[segments]]                  # a circle: center, radius, normal of its plane, frequency
        kind = "circle"               # [Hz]; optional start_direction (from the centre, default:
        t_end = 8.0                   # the horizontal direction in the plane, else any)
        center = [0, -1000, 100]
        radius = 75
        normal = [0, 1, 0]
        frequency = 0.5

    Segments must be contiguous from t = 0 (no gaps, no overlaps). Raises ValueError naming the key
    or segment and what is allowed.
    """
    p = Path(path)
    kind = p.suffix.lower().lstrip(".")
    if kind not in ("toml", "json"):
        raise ValueError(f"scenario file {str(p)!r}: the suffix must be .toml or .json")
    data = read_table_file(p, "scenario file")
    return scenario_from_dict(data, model=model, source=str(p), default_name=p.stem)


def _num(x: Any, where: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ValueError(f"{where} must be a number, got {x!r}")
    if not math.isfinite(x):
        raise ValueError(f"{where} must be finite, got {x!r}")
    return float(x)


def _vec(x: Any, n: int, where: str) -> np.ndarray:
    if not isinstance(x, (list, tuple)) or len(x) != n:
        raise ValueError(f"{where} must be a list of {n} numbers, got {x!r}")
    return np.array([_num(v, f"{where}[{i}]") for i, v in enumerate(x)])


def _choice(x: Any, allowed: Sequence[str], where: str) -> str:
    if x not in allowed:
        raise ValueError(f"{where} must be one of {list(allowed)}, got {x!r}")
    return str(x)


def _unit_vector(v: np.ndarray, where: str) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ValueError(f"{where} must be a non-zero vector, got {v.tolist()}")
    return v / n


def scenario_from_dict(data: Mapping[str, Any], model: Optional[HeadModel] = None, source: str = "scenario",
                       default_name: str = "scenario") -> Scenario:
    """A scenario from a dict in the format of :func:`load_scenario`."""
    if not isinstance(data, Mapping):
        raise ValueError(f"{source}: the scenario must be a table/object with keys {list(_TOP_KEYS)}")
    unknown = sorted(set(data) - set(_TOP_KEYS))
    if unknown:
        raise ValueError(f"{source}: unknown keys {unknown}; allowed: {list(_TOP_KEYS)}")
    frame_name = _choice(data.get("frame"), ("base", "paper"), f"{source}: frame")
    unit_name = _choice(data.get("unit"), ("m", "mm"), f"{source}: unit")
    angle_unit = _choice(data.get("angle_unit", "rad"), ("rad", "deg"), f"{source}: angle_unit")
    scale = 1e-3 if unit_name == "mm" else 1.0
    ak = math.pi / 180.0 if angle_unit == "deg" else 1.0
    frame = paper_frame(model)

    def point(v: Any, where: str) -> np.ndarray:
        p = _vec(v, 3, where) * scale
        return frame.R @ p + frame.origin if frame_name == "paper" else p

    def vector(v: Any, where: str) -> np.ndarray:
        w = _vec(v, 3, where) * scale
        return frame.R @ w if frame_name == "paper" else w

    segs_in = data.get("segments")
    if not isinstance(segs_in, list) or not segs_in:
        raise ValueError(f"{source}: segments must be a non-empty list of tables, each with kind in "
                         f"{list(SEGMENT_KINDS)}")
    segments: List[Segment] = []
    labels: List[str] = []
    prev_end = 0.0
    for i, s in enumerate(segs_in):
        where = f"{source}: segments[{i}]"
        if not isinstance(s, Mapping):
            raise ValueError(f"{where} must be a table with a kind in {list(SEGMENT_KINDS)}")
        kind = _choice(s.get("kind"), SEGMENT_KINDS, f"{where}.kind")
        where = f"{where} ({kind})"
        bad = sorted(set(s) - set(_SEG_KEYS[kind]))
        if bad:
            raise ValueError(f"{where}: unknown keys {bad}; allowed for kind {kind!r}: {list(_SEG_KEYS[kind])}")
        if "t_end" not in s:
            raise ValueError(f"{where}: t_end [s] is required")
        t0 = _num(s["t_start"], f"{where}.t_start") if "t_start" in s else prev_end
        t1 = _num(s["t_end"], f"{where}.t_end")
        if t0 > prev_end + _TIME_TOL:
            raise ValueError(f"{where}: gap in time: t_start = {t0} s but the previous segment ends at {prev_end} s; "
                             "segments must be contiguous from t = 0")
        if t0 < prev_end - _TIME_TOL:
            raise ValueError(f"{where}: overlap in time: t_start = {t0} s but the previous segment ends at "
                             f"{prev_end} s; "
                             "segments must be contiguous from t = 0")
        if not t1 > t0:
            raise ValueError(f"{where}: t_end = {t1} s must be after t_start = {t0} s")
        t0 = prev_end
        if kind == "fixed":
            if "target" not in s:
                raise ValueError(f"{where}: target is required")
            seg = Segment("fixed", t0, t1, point(s["target"], f"{where}.target"))
        elif kind == "linear":
            if "start" in s:
                p0 = point(s["start"], f"{where}.start")
            elif segments:
                p0 = segments[-1].at(np.array([segments[-1].end]))[0]
            else:
                raise ValueError(f"{where}: start is required for the first segment")
            if ("velocity" in s) == ("end" in s):
                raise ValueError(f"{where}: give exactly one of velocity [{unit_name}/s] or end [{unit_name}]")
            if "velocity" in s:
                v = vector(s["velocity"], f"{where}.velocity")
            else:
                v = (point(s["end"], f"{where}.end") - p0) / (t1 - t0)
            seg = Segment("linear", t0, t1, p0, velocity=v)
        else:
            for key in ("center", "radius", "normal", "frequency"):
                if key not in s:
                    raise ValueError(f"{where}: {key} is required (circle needs center, radius, normal, frequency)")
            c = point(s["center"], f"{where}.center")
            r = _num(s["radius"], f"{where}.radius") * scale
            if not r > 0:
                raise ValueError(f"{where}.radius must be > 0, got {s['radius']!r}")
            n = _unit_vector(vector(s["normal"], f"{where}.normal"), f"{where}.normal")
            f = _num(s["frequency"], f"{where}.frequency")
            if f == 0:
                raise ValueError(f"{where}.frequency must be non-zero [Hz] (negative turns the other way)")
            if "start_direction" in s:
                a0 = vector(s["start_direction"], f"{where}.start_direction")
                a0 = a0 - (a0 @ n) * n
                if np.linalg.norm(a0) < 1e-9 * max(1.0, float(np.linalg.norm(a0 + n))):
                    raise ValueError(f"{where}.start_direction must not be parallel to the normal")
                a0 = _unit_vector(a0, f"{where}.start_direction")
            else:
                up = np.array([0.0, 0.0, 1.0]) if model is None else model.up
                a0 = np.cross(up, n)  # horizontal in the plane (unless the plane is horizontal)
                if np.linalg.norm(a0) < 1e-9:
                    a0 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
                a0 = _unit_vector(a0, f"{where}.start_direction")
            seg = Segment("circle", t0, t1, c, radius=r, axis0=a0, axis1=np.cross(n, a0), omega=2.0 * math.pi * f)
        label = s.get("label", f"segment {i}")
        if not isinstance(label, str):
            raise ValueError(f"{where}.label must be a string, got {label!r}")
        segments.append(seg)
        labels.append(label)
        prev_end = t1
    duration = _num(data["duration"], f"{source}: duration") if "duration" in data else prev_end
    if not duration > 0:
        raise ValueError(f"{source}: duration must be > 0 s, got {duration}")
    q0 = _vec(data["q0"], 5, f"{source}: q0") * ak if "q0" in data else np.zeros(5)
    qd0 = _vec(data["qd0"], 5, f"{source}: qd0") * ak if "qd0" in data else np.zeros(5)
    name = data.get("name", default_name)
    desc = data.get("description", "")
    if not isinstance(name, str) or not isinstance(desc, str):
        raise ValueError(f"{source}: name and description must be strings")
    return _scenario(name, desc, segments, labels, frame, frame_name, duration=duration, q0=q0, qd0=qd0)


# ---- moving-torso scenarios ---------------------------------------------------------------------
# A fixed WORLD target while iCub's torso sways (gazectl.torso): run with
# SimConfig(duration=s.scenario.duration, q0=s.scenario.q0, torso=s.torso). Kept apart from BUILTIN
# (whose scenarios run on a fixed base).

from .torso import TorsoMotion  # noqa: E402


@dataclass(frozen=True)
class TorsoScenario:
    """A target scenario (targets in the world, iCub's root frame) with a prescribed torso motion."""

    scenario: Scenario
    torso: TorsoMotion

    @property
    def name(self) -> str:
        return self.scenario.name

    def to_dict(self) -> Dict[str, Any]:
        d = self.scenario.to_dict()
        d["torso"] = self.torso.to_dict()
        return d


def _ahead_target(model: Optional[HeadModel], distance: float = 1.0) -> np.ndarray:
    """``distance`` [m] straight ahead of the eye at the zero pose (world = base at zero torso): the
    gaze starts on the target, so the gaze error measures the rejection of the torso alone."""
    m = icub() if model is None else model
    e = m.fk(np.zeros(5))["eye"]
    return e[:3, 3] + distance * e[:3, 2]


def _torso_scenario(name: str, description: str, torso: TorsoMotion, model: Optional[HeadModel],
                    duration: float = 4.0) -> TorsoScenario:
    p = _ahead_target(model)
    sc = _scenario(name, description + " Fixed world target 1 m straight ahead of the eye (zero pose); "
                   f"{duration:g} s from rest in the zero pose.",
                   [Segment("fixed", 0.0, duration, p)], ["fixed target"], paper_frame(model), "base")
    return TorsoScenario(sc, torso)


_D = math.radians
#: Built-in moving-torso scenarios: name -> builder from a model (None: icub()).
TORSO_SCENARIOS: Dict[str, Callable[[Optional[HeadModel]], TorsoScenario]] = {
    "torso-sway-yaw": lambda m: _torso_scenario(
        "torso-sway-yaw", "Torso yaw sways +-10 deg at 1 Hz.", TorsoMotion.sway("yaw", _D(10), 1.0, name="yaw"), m),
    "torso-sway-pitch": lambda m: _torso_scenario(
        "torso-sway-pitch", "Torso pitch sways +-10 deg at 1 Hz.",
        TorsoMotion.sway("pitch", _D(10), 1.0, name="pitch"), m),
    "torso-sway-roll": lambda m: _torso_scenario(
        "torso-sway-roll", "Torso roll sways +-10 deg at 1 Hz.", TorsoMotion.sway("roll", _D(10), 1.0, name="roll"), m),
    "torso-walk": lambda m: _torso_scenario(
        "torso-walk", "A walking-like torso: yaw +-8 deg at 0.9 Hz, roll +-5 deg at 0.9 Hz (a quarter period "
        "later), pitch +-3 deg at 1.8 Hz (two steps a stride).",
        TorsoMotion.sum([TorsoMotion.sway("yaw", _D(8), 0.9), TorsoMotion.sway("roll", _D(5), 0.9, phase=math.pi / 2),
                         TorsoMotion.sway("pitch", _D(3), 1.8)], name="walk"), m),
}


def torso_scenario_names() -> Tuple[str, ...]:
    return tuple(TORSO_SCENARIOS)


def torso_scenario(name: str, model: Optional[HeadModel] = None) -> TorsoScenario:
    """A built-in moving-torso scenario by name (see :func:`torso_scenario_names`)."""
    if name not in TORSO_SCENARIOS:
        raise ValueError(f"unknown torso scenario {name!r}; built-in: {list(TORSO_SCENARIOS)}")
    return TORSO_SCENARIOS[name](model)


__all__ += ["TorsoScenario", "TORSO_SCENARIOS", "torso_scenario", "torso_scenario_names"]


# ---- both eyes: the stereo scenarios ------------------------------------------------------------


@dataclass(frozen=True)
class StereoScenario:
    """A target scenario for the 6-joint stereo head (:func:`gazectl.sim.simulate`):
    the target law (a :class:`Scenario`, base frame [m]; its q0 is the one-eye one and unused) and
    the stereo initial state q0, qd0 (6,) [rad, rad/s]. Targets are placed in the controller's
    gaze frame A (origin: the cyclopean point at the zero posture; z ahead, x toward the right eye,
    y down): distance d [m], azimuth (> 0 toward the right eye) and elevation (> 0 up) [deg]."""

    scenario: Scenario
    q0: np.ndarray
    qd0: np.ndarray
    too_close_distance: float  # [m] from o_A straight ahead: the vergence limit's distance b / tan(v_max / 2)

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def duration(self) -> float:
        return self.scenario.duration

    @property
    def phases(self) -> Tuple[Phase, ...]:
        return self.scenario.phases

    def target(self, t: ArrayLike) -> np.ndarray:
        return self.scenario.target(t)

    def __call__(self, t: ArrayLike) -> np.ndarray:
        return self.scenario.target(t)

    def to_dict(self) -> Dict[str, Any]:
        d = self.scenario.to_dict()
        d["q0"] = self.q0.tolist()
        d["qd0"] = self.qd0.tolist()
        d["joints"] = ["neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_version", "eye_vergence"]
        d["too_close_distance_m"] = self.too_close_distance
        return d


def _gaze_frame(stereo: Any) -> Tuple[np.ndarray, np.ndarray, float, float]:
    """(o_A, R_A, b, max vergence) of a stereo head (the GazeController's gaze frame)."""
    from .control import GazeController
    from .stereo import icub_stereo

    s = icub_stereo() if stereo is None else stereo
    c = GazeController(s)
    return np.asarray(c.gaze_origin), np.asarray(c.gaze_frame), float(c.half_baseline), float(s.upper[5])


def _stereo_point(o: np.ndarray, R: np.ndarray, d: float, az_deg: float, el_deg: float) -> np.ndarray:
    az, el = math.radians(az_deg), math.radians(el_deg)
    v = np.array([math.cos(el) * math.sin(az), -math.sin(el), math.cos(el) * math.cos(az)])
    return o + d * (R @ v)


#: stereo-depths: (distance [m], azimuth [deg], elevation [deg]) held for 2 s each.
STEREO_DEPTHS: Tuple[Tuple[float, float, float], ...] = (
    (2.0, 0.0, 0.0), (0.5, 0.0, 0.0), (0.25, 0.0, 0.0), (1.0, 0.0, 0.0),
    (0.5, 20.0, 10.0), (0.25, -15.0, -10.0), (1.0, -25.0, 5.0),
)


def _stereo_depths(stereo: Any) -> StereoScenario:
    o, R, b, vmax = _gaze_frame(stereo)
    segs, labels = [], []
    for i, (d, az, el) in enumerate(STEREO_DEPTHS):
        segs.append(Segment("fixed", 2.0 * i, 2.0 * (i + 1), _stereo_point(o, R, d, az, el)))
        labels.append(f"{d:g} m" + ("" if az == 0 and el == 0 else f" az {az:+g} el {el:+g}"))
    sc = _scenario("stereo-depths", "Both eyes fixate targets at several depths (2, 0.5, 0.25, 1 m straight ahead of "
                   "the cyclopean point, then off-axis at 0.5, 0.25 and 1 m), 2 s each, from rest at the zero "
                   "posture.", segs, labels, paper_frame(None), "base")
    return StereoScenario(sc, np.zeros(6), np.zeros(6), b / math.tan(0.5 * vmax))


def _stereo_approach(stereo: Any) -> StereoScenario:
    o, R, b, vmax = _gaze_frame(stereo)
    d0, d1, speed = 1.0, 0.06, 0.25  # [m], [m], [m/s]
    p0, p1 = _stereo_point(o, R, d0, 0.0, 0.0), _stereo_point(o, R, d1, 0.0, 0.0)
    t1 = 1.0 + (d0 - d1) / speed
    v = (p1 - p0) / (t1 - 1.0)
    segs = [Segment("fixed", 0.0, 1.0, p0), Segment("linear", 1.0, t1, p0, velocity=v),
            Segment("fixed", t1, t1 + 1.5, p1)]
    d_lim = b / math.tan(0.5 * vmax)
    sc = _scenario("stereo-approach", f"A target 1 m straight ahead (1 s), then approaching the face at {speed:g} m/s "
                   f"to {d1:g} m from the cyclopean point, held 1.5 s. Below {d_lim:.3f} m the vergence needed "
                   f"exceeds its {math.degrees(vmax):g} deg limit: the IK reports target_too_close and keeps the "
                   "vergence at its limit.", segs, ["1 m", "approach", f"{d1:g} m (too close)"], paper_frame(None),
                   "base")
    return StereoScenario(sc, np.zeros(6), np.zeros(6), d_lim)


#: Built-in stereo scenarios: name -> builder from a StereoHead (None: icub_stereo()).
STEREO_SCENARIOS: Dict[str, Callable[[Any], StereoScenario]] = {
    "stereo-depths": _stereo_depths,
    "stereo-approach": _stereo_approach,
}


def stereo_scenario_names() -> Tuple[str, ...]:
    return tuple(STEREO_SCENARIOS)


def stereo_scenario(name: str, stereo: Any = None) -> StereoScenario:
    """A built-in stereo scenario by name (see :func:`stereo_scenario_names`)."""
    if name not in STEREO_SCENARIOS:
        raise ValueError(f"unknown stereo scenario {name!r}; built-in: {list(STEREO_SCENARIOS)}")
    return STEREO_SCENARIOS[name](stereo)


__all__ += ["StereoScenario", "STEREO_SCENARIOS", "STEREO_DEPTHS", "stereo_scenario", "stereo_scenario_names"]
