"""``gazectl adopt ROBOT.urdf|.xml --out DIR``: a robot file to a checked head config in one go.

1. Read the file (:func:`gazectl.load_urdf` / :func:`gazectl.load_mjcf`), say what was recognised,
   write ``DIR/head.toml`` (:mod:`gazectl.descriptions.robot_config`) and read the head back from
   it: everything below runs on the config's head (its FK equal to the file's head, checked).
2. The IK check: seeded random targets in the head's field (ahead of the paper frame placed on the
   head, :func:`gazectl.experiments.robot.robot_paper_frame`: azimuth within +-60 deg, elevation
   within +-40 deg, 0.4-3 m from the first neck joint), each solution's gaze error recomputed by the
   head's FK (the camera's optical line to the target), the limits checked, counts by status.
3. The reachable gaze cone: directions over azimuth x elevation solved as targets 2 m away, status
   ``ok`` / limited (the neck clamped, the gaze still on target) / unreachable.
4. The closed loop, servo profile (``ControllerConfig.servo()``, or the config's profile and gains)
   on the Pinocchio plant (torque motors under the controller's law) and on MuJoCo (position servos:
   :class:`gazectl.sim.mujoco_plant.MujocoPlant` for heads with eyes,
   :class:`gazectl.sim.mujoco_pan_tilt.PanTiltMujocoPlant` for pan-tilt heads), for gaze shifts from
   the zero posture to a grid of directions 1.5 m away: time to gaze (the gaze error below
   :data:`ON_TARGET_DEG` for good), final error, peak |tau| / effort limit and peak |qd| / velocity
   limit per joint.

Units: metres, radians (degrees in the report), seconds, newton-metres.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from ..descriptions.read import load_mjcf, load_robot_config, load_urdf
from ..descriptions.robot_config import config_from_loaded
from ..heads.base import Status
from ..heads.model import HeadModel
from ..heads.pan_tilt import PanTiltHead
from .robot import ON_TARGET_DEG, robot_paper_frame

__all__ = ["AdoptError", "AdoptSettings", "adopt", "ik_residuals", "field_targets", "ON_TARGET_DEG"]

#: Gaze errors at or below this are exact [rad] (the loaders' promise on the files they take).
EXACT_RAD = 1e-9
#: A joint counts as within its limits up to this [rad].
LIMIT_SLACK = 1e-12


class AdoptError(ValueError):
    """A user error of ``gazectl adopt`` (exit status 2): the message says what to try."""


@dataclass(frozen=True)
class AdoptSettings:
    """How much ``adopt`` checks: ``n_ik`` random IK targets (``seed``), a cone grid of
    ``cone_az`` x ``cone_el`` directions, a closed-loop grid of ``shift_az`` x ``shift_el``
    directions over ``duration`` [s] at ``rate`` [Hz], on ``plants``."""

    n_ik: int = 2000
    seed: int = 0
    cone_az: int = 37
    cone_el: int = 25
    shift_az: Tuple[float, ...] = (-40.0, -20.0, 0.0, 20.0, 40.0)
    shift_el: Tuple[float, ...] = (-20.0, 0.0, 20.0)
    duration: float = 1.5
    rate: float = 1000.0
    plants: Tuple[str, ...] = ("pinocchio", "mujoco")


@dataclass
class AdoptResult:
    """What ``adopt`` found: the JSON document (``doc``), the head, the files written."""

    doc: Dict[str, Any]
    head: Any
    files: List[Path] = field(default_factory=list)
    runs: Dict[str, list] = field(default_factory=dict)  # plant -> [(az, el, SimResult)]


def _load_file(path: Path, eye: str) -> Any:
    if not path.is_file():
        raise AdoptError(f"{path}: no such file; give a robot description (.urdf, or an MJCF .xml)")
    suffix = path.suffix.lower()
    if suffix not in (".urdf", ".xml", ".mjcf"):
        raise AdoptError(f"{path}: not a robot file (.urdf, .xml or .mjcf expected, got {suffix or 'no suffix'!r})")
    loader = load_urdf if suffix == ".urdf" else load_mjcf
    try:
        return loader(path, eye=eye)
    except (ValueError, RuntimeError, OSError) as e:
        raise AdoptError(f"{path} does not load as a head: {e}\n  try: `gazectl info {path}` for what is recognised; "
                         f"if the names are not recognised, load it in Python with neck_joints=[...], eye_joints=[...], "
                         f"camera_frames=[...] (gazectl.load_urdf / load_mjcf), or write a head.toml by hand "
                         f"([robot] file, neck_joints, ...: see the README's 'Adopt a robot')") from None


def _limits(head: Any) -> Tuple[np.ndarray, np.ndarray]:
    n = len(head.joint_names)
    return (np.array([head.joint(i)["lower"] for i in range(n)]), np.array([head.joint(i)["upper"] for i in range(n)]))


def fk_max_difference(a: Any, b: Any, n: int = 50, seed: int = 0) -> float:
    """The largest entry difference of every FK frame of heads ``a`` and ``b`` at ``n`` seeded
    postures within ``a``'s limits."""
    rng = np.random.default_rng(seed)
    lo, hi = _limits(a)
    worst = 0.0
    for _ in range(n):
        q = rng.uniform(lo, hi)
        fa, fb = a.fk(q), b.fk(q)
        if set(fa) != set(fb):
            return math.inf
        worst = max(worst, max(float(np.max(np.abs(fa[k] - fb[k]))) for k in fa))
    return worst


def _directions(head: Any, az_deg: np.ndarray, el_deg: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """(origin, unit directions (N, 3)) of azimuths (to the robot's left positive) and elevations
    [deg] in the paper frame placed on the head (forward = its -y)."""
    fr = robot_paper_frame(head)
    az, el = np.radians(az_deg), np.radians(el_deg)
    local = np.stack([np.sin(az) * np.cos(el), -np.cos(az) * np.cos(el), np.sin(el)], axis=-1)
    return np.asarray(fr.origin), local @ np.asarray(fr.R).T


def field_targets(head: Any, n: int, seed: int) -> np.ndarray:
    """``n`` seeded targets in the head's field [m, base frame]: azimuth within +-60 deg, elevation
    within +-40 deg, 0.4-3 m from the first neck joint."""
    rng = np.random.default_rng(seed)
    o, d = _directions(head, rng.uniform(-60, 60, n), rng.uniform(-40, 40, n))
    return o + d * rng.uniform(0.4, 3.0, n)[:, None]


def ik_residuals(head: Any, targets: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The angle [rad] between the camera's optical axis at posture q (the head's FK:
    ``gaze_ray``) and the line from the camera to each target."""
    out = np.empty(len(targets))
    for i, (t, qi) in enumerate(zip(targets, q)):
        o, d = head.gaze_ray(qi)
        v = np.asarray(t) - o
        c = float(np.dot(d, v) / (np.linalg.norm(d) * np.linalg.norm(v)))
        s = float(np.linalg.norm(np.cross(d, v)) / (np.linalg.norm(d) * np.linalg.norm(v)))
        out[i] = math.atan2(s, c)
    return out


def _ik_check(head: Any, s: AdoptSettings) -> Tuple[Dict[str, Any], List[list]]:
    targets = field_targets(head, s.n_ik, s.seed)
    res = head.solve_batch(targets)
    q = np.asarray(res.q)
    status = np.asarray(res.status)
    resid = ik_residuals(head, targets, q)
    lo, hi = _limits(head)
    within = np.all((q >= lo - LIMIT_SLACK) & (q <= hi + LIMIT_SLACK), axis=1)
    on = (status == int(Status.OK)) | (status == int(Status.NECK_LIMITED))
    doc = {
        "targets": int(len(targets)), "seed": s.seed,
        "field": "azimuth +-60 deg, elevation +-40 deg, 0.4-3 m from the first neck joint (paper frame on the head)",
        "counts": {k: int(v) for k, v in res.counts().items()},
        "max_residual_rad_ok": float(np.max(resid[on])) if np.any(on) else None,
        "median_residual_rad_ok": float(np.median(resid[on])) if np.any(on) else None,
        "exact": bool(np.all(resid[on] <= EXACT_RAD)),
        "exact_tolerance_rad": EXACT_RAD,
        "all_within_limits": bool(np.all(within)),
        "outside_limits": int(np.count_nonzero(~within)),
    }
    rows = [[*map(float, targets[i]), *map(float, q[i]), Status(int(status[i])).label, float(resid[i])]
            for i in range(len(targets))]
    return doc, rows


def _cone(head: Any, s: AdoptSettings) -> Dict[str, Any]:
    az = np.linspace(-90.0, 90.0, s.cone_az)
    el = np.linspace(-60.0, 60.0, s.cone_el)
    A, E = np.meshgrid(az, el)
    o, d = _directions(head, A.ravel(), E.ravel())
    res = head.solve_batch(o + 2.0 * d)
    st = np.asarray(res.status).reshape(A.shape)
    code = np.where(st == int(Status.OK), 0, np.where(st == int(Status.NECK_LIMITED), 1, 2))
    return {"azimuth_deg": az.tolist(), "elevation_deg": el.tolist(), "distance_m": 2.0,
            "code": code.tolist(), "legend": {"0": "ok", "1": "limited (neck clamped, gaze on target)",
                                               "2": "unreachable (closest gaze within the limits)"},
            "counts": {"ok": int(np.sum(code == 0)), "limited": int(np.sum(code == 1)), "unreachable": int(np.sum(code == 2))}}


class _Recorder:
    """A MuJoCo plant with the torques it really applies (``qfrc_actuator``) and the true speeds
    recorded after each period; everything else is the plant's."""

    def __init__(self, plant: Any) -> None:
        self._p = plant
        self.tau: List[np.ndarray] = []
        self.command_mode = plant.command_mode

    def __getattr__(self, name: str) -> Any:
        return getattr(self._p, name)

    def advance(self, dt: float) -> None:
        self._p.advance(dt)
        self.tau.append(np.array(self._p.data.qfrc_actuator, dtype=np.float64))


def _mujoco_plant(head: Any) -> Any:
    if isinstance(head, PanTiltHead):
        from ..sim.mujoco_pan_tilt import PanTiltMujocoPlant

        return PanTiltMujocoPlant(head, "position")
    from ..sim.mujoco_plant import DIVERGENCE_SPEED, MujocoPlant

    return MujocoPlant(head, "position", divergence_speed=DIVERGENCE_SPEED)


def time_to_gaze(t: np.ndarray, err_deg: np.ndarray, threshold: float = ON_TARGET_DEG) -> Optional[float]:
    """The time [s] after which the gaze error stays below ``threshold`` [deg]; None if it does not
    end below it."""
    ok = np.isfinite(err_deg) & (err_deg < threshold)
    if ok.size == 0 or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(t[0] if bad.size == 0 else t[bad[-1] + 1]) - float(t[0])


def _closed_loop(head: Any, controller: Any, s: AdoptSettings, plant: str) -> Tuple[Dict[str, Any], list]:
    from ..sim import SimConfig, simulate

    A, E = np.meshgrid(np.asarray(s.shift_az), np.asarray(s.shift_el))
    o, d = _directions(head, A.ravel(), E.ravel())
    targets = o + 1.5 * d
    lo, hi = _limits(head)
    q0 = np.clip(0.0, lo, hi)
    n = len(head.joint_names)
    effort = np.array([head.joint(i)["effort_limit"] for i in range(n)])
    vel = np.array([head.joint(i)["velocity_limit"] for i in range(n)])
    peak_tau, peak_qd = np.zeros(n), np.zeros(n)
    shifts, runs = [], []
    for k, tgt in enumerate(targets):
        config = SimConfig(duration=s.duration, rate=s.rate, q0=q0.copy())
        rec = _Recorder(_mujoco_plant(head)) if plant == "mujoco" else None
        r = simulate(head, tgt, controller, config, plant=rec)
        tau = np.asarray(rec.tau) if rec is not None else np.asarray(r.tau_motor)
        if tau.size:
            peak_tau = np.maximum(peak_tau, np.nanmax(np.abs(tau), axis=0))
        peak_qd = np.maximum(peak_qd, np.nanmax(np.abs(np.asarray(r.qd)), axis=0))
        err = np.degrees(np.asarray(r.gaze_errors)[:, 0])
        ttg = time_to_gaze(np.asarray(r.t), err)
        shifts.append({"azimuth_deg": float(A.ravel()[k]), "elevation_deg": float(E.ravel()[k]),
                       "target_m": tgt.tolist(), "time_to_gaze_s": ttg,
                       "final_error_deg": float(err[-1]) if np.isfinite(err[-1]) else None,
                       "ik_status_end": Status(int(np.asarray(r.ik_status)[-1])).label,
                       "events": sorted({str(e["kind"]) for e in r.events})})
        runs.append((float(A.ravel()[k]), float(E.ravel()[k]), r, tau))
    times = [x["time_to_gaze_s"] for x in shifts if x["time_to_gaze_s"] is not None]
    finals = [x["final_error_deg"] for x in shifts if x["final_error_deg"] is not None]
    names = list(head.joint_names)
    doc = {
        "plant": plant,
        "actuator": "position servos (MuJoCo)" if plant == "mujoco" else "torque motors under the controller's law (Pinocchio)",
        "shifts": shifts,
        "reached": len(times), "runs": len(shifts),
        "median_time_to_gaze_s": float(np.median(times)) if times else None,
        "max_time_to_gaze_s": float(np.max(times)) if times else None,
        "max_final_error_deg": float(np.max(finals)) if finals else None,
        "peak_torque_Nm": dict(zip(names, peak_tau.tolist())),
        "torque_margin": dict(zip(names, (peak_tau / effort).tolist())),
        "peak_speed_rad_s": dict(zip(names, peak_qd.tolist())),
        "speed_margin": dict(zip(names, (peak_qd / vel).tolist())),
        "effort_limit_Nm": dict(zip(names, effort.tolist())),
        "velocity_limit_rad_s": dict(zip(names, vel.tolist())),
    }
    return doc, runs


def _prepare_out(out: Path, force: bool) -> None:
    if out.exists() and not out.is_dir():
        raise AdoptError(f"--out {out} is a file; give a folder")
    if out.is_dir() and any(out.iterdir()):
        if not force:
            raise AdoptError(f"--out {out} exists and is not empty: give a new folder, or --force to write into it "
                             f"(head.toml, report.md, report.json and the figures are replaced)")
    out.mkdir(parents=True, exist_ok=True)
    (out / "figures").mkdir(exist_ok=True)


def adopt(robot_file: Any, out_dir: Any, *, force: bool = False, eye: str = "right",
          settings: AdoptSettings = AdoptSettings(), figures: bool = True,
          say: Callable[[str], None] = print) -> AdoptResult:
    """The whole adoption (see the module docstring); returns the JSON document and the files.

    Raises:
        AdoptError: the file does not load (the loader's message and what to try), --out is not empty
            without ``force``, a head shape the closed loop does not run (a stereo head: use ``eye``).
    """
    from . import paper
    from .adopt_report import write_report

    path, out = Path(robot_file), Path(out_dir)
    loaded = _load_file(path, eye)
    if not isinstance(loaded.head, (HeadModel, PanTiltHead)):
        raise AdoptError(f"{path}: a {type(loaded.head).__name__} is not adopted here (one-eye heads and pan-tilt heads are)")
    _prepare_out(out, force)
    say(loaded.recognition.describe())
    cfg = config_from_loaded(loaded, path, out, eye=eye)
    placeholders = {n: note for n in loaded.head.joint_names for note in loaded.recognition.notes
                    if f"joint {n!r}" in note and "placeholder" in note}
    comments = {name: f"lower = ..., upper = ..., velocity = ..., effort = ...  ({note})"
                for name, note in placeholders.items()}
    config_path = cfg.write(out / "head.toml", comments)
    again, cfg = load_robot_config(config_path)
    head = again.head
    fk_diff = fk_max_difference(loaded.head, head)
    if fk_diff > 1e-12:
        raise AdoptError(f"internal: the written config gives another head (FK differs by {fk_diff:.3g}); please report it")
    say(f"wrote {config_path}: the head config (--model {config_path}); its FK equals the file's head to {fk_diff:.3g}")
    controller = paper.controller_for(cfg.profile, {k: str(v) for k, v in cfg.gains.items()})
    ik, rows = _ik_check(head, settings)
    say(f"IK check: {ik['targets']} targets: " + ", ".join(f"{k} {v}" for k, v in ik["counts"].items() if v)
        + f"; largest gaze error where on target {ik['max_residual_rad_ok']:.3g} rad by the FK; "
        + ("every solution within the limits" if ik["all_within_limits"] else f"{ik['outside_limits']} outside the limits"))
    cone = _cone(head, settings)
    loops: Dict[str, Any] = {}
    result = AdoptResult(doc={}, head=head)
    for plant in settings.plants:
        doc, runs = _closed_loop(head, controller, settings, plant)
        loops[plant] = doc
        result.runs[plant] = runs
        med = doc["median_time_to_gaze_s"]
        say(f"closed loop ({cfg.profile}) on {plant}: {doc['reached']}/{doc['runs']} shifts on target, median time to "
            f"gaze {'n/a' if med is None else f'{med:.3f} s'}, final error <= {doc['max_final_error_deg']:.3g} deg; "
            f"peak torque / effort {max(doc['torque_margin'].values()):.3g}, peak speed / limit "
            f"{max(doc['speed_margin'].values()):.3g}")
    result.doc = {
        "robot_file": str(path), "config": "head.toml", "head": head.name, "kind": again.recognition.kind,
        "joints": list(head.joint_names), "recognition": again.recognition.describe().splitlines(),
        "config_fk_max_difference": fk_diff, "profile": cfg.profile,
        "controller": dataclasses.asdict(controller), "settings": dataclasses.asdict(settings),
        "ik": ik, "cone": cone, "closed_loop": loops, "placeholder_limits": placeholders,
    }
    result.files = [config_path, *write_report(result, rows, out, figures=figures)]
    say(f"wrote {out}: " + ", ".join(str(f.relative_to(out)) for f in result.files))
    return result

