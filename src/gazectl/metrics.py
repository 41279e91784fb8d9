"""Metrics of a closed-loop run, as plain JSON-able floats and dicts.

Every function takes a :class:`gazectl.sim.SimResult` (or any object with the same fields:
``t``, ``target``, ``q``, ``qd``, ``tau``, ``gaze_point``, ``gaze_error``, ``face_error``,
``tau_saturated``, ``at_limit``) and, where the metric is per target, the phases of the scenario
(:attr:`gazectl.scenarios.Scenario.phases`; without them they are inferred from jumps of the target,
see :func:`phases_of`).

Conventions: times in s (absolute, from the start of the run, unless a key says ``latency``:
from the start of the phase), angles in rad unless a key ends in ``_deg``, lengths in m.
"Not reached" is ``None`` (JSON null), never NaN; non-finite inputs are reported as ``None`` too.

Thresholds, documented once here:

* :data:`ON_TARGET` 0.5 deg: the gaze is on the target (time to gaze, VOR window).
* :data:`NEAR_TARGET` 10 deg: the first coarse arrival (the end of the saccade-like part).
* :data:`STEADY_FRACTION` 0.1: the steady state is the mean over the last 10% of a phase.
* :data:`SETTLE_BAND` 0.5 deg: a joint group has settled once all its joints stay within this of
  their steady-state value.
* :data:`PURSUIT_TRANSIENT` 0.5 s: pursuit errors skip 0.5 s after the start and after each jump
  of the target. The slowest
  closed-loop pole of the paper's gains is the neck's lambda = 3.5 1/s (0.29 s); the gaze itself
  arrives in about 0.3 s (paper, Fig. 10).
* :data:`LIMIT_TOL` 0.5 deg: a joint this close to a position limit at steady state is at it.
* :data:`NECK_MOVING` 0.05 rad/s (2.9 deg/s): the neck counts as moving (VOR window) above this
  norm of the neck joint velocities. Well below the neck's speeds during a gaze shift (>1 rad/s),
  well above the residual drift of a settling neck.
* :data:`VOR_SETTLE_TIME_CONSTANTS` 3: the VOR window opens this many eye-loop time constants
  (1 / eye_lambda of the run's controller) after the gaze first drops below :data:`ON_TARGET`,
  so it measures the held gaze, not the end of the gaze shift; :data:`VOR_SETTLE_DEFAULT` 0.02 s
  when the run does not say its eye_lambda (3 / 150 1/s, the tuned profile's).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from .model import JOINT_NAMES, Status
from .scenarios import Phase

__all__ = [
    "ON_TARGET",
    "NEAR_TARGET",
    "STEADY_FRACTION",
    "SETTLE_BAND",
    "PURSUIT_TRANSIENT",
    "NECK_MOVING",
    "LIMIT_TOL",
    "phases_of",
    "time_to_gaze",
    "steady_state",
    "settle_times",
    "saturation",
    "pursuit",
    "peaks",
    "torque_variation",
    "vor",
    "vor_gain",
    "vor_settle",
    "gaze_rates",
    "GazeRates",
    "VorGain",
    "VOR_SETTLE_TIME_CONSTANTS",
    "VOR_SETTLE_DEFAULT",
    "near_limits",
    "evaluate",
]

ON_TARGET: float = math.radians(0.5)
NEAR_TARGET: float = math.radians(10.0)
STEADY_FRACTION: float = 0.1
SETTLE_BAND: float = math.radians(0.5)
PURSUIT_TRANSIENT: float = 0.5
NECK_MOVING: float = 0.05
LIMIT_TOL: float = math.radians(0.5)
VOR_SETTLE_TIME_CONSTANTS: float = 3.0
VOR_SETTLE_DEFAULT: float = 0.02

NECK = slice(0, 3)
EYES = slice(3, 5)


# ---- helpers ------------------------------------------------------------------------------------


def _f(x: Any) -> Optional[float]:
    """A JSON-able float, None for non-finite."""
    if x is None:
        return None
    v = float(x)
    return v if math.isfinite(v) else None


def _deg(x: Optional[float]) -> Optional[float]:
    return None if x is None else math.degrees(x)


def _arr(r: Any, name: str, ndim: int) -> np.ndarray:
    a = np.asarray(getattr(r, name))
    if a.ndim != ndim:
        raise ValueError(f"result.{name} must have {ndim} dimension(s), got shape {a.shape}")
    return a


def _span(t: np.ndarray, ph: Phase) -> slice:
    """Sample indices of a phase: start <= t < end (the last phase includes the final sample)."""
    i0 = int(np.searchsorted(t, ph.start - 1e-9, side="left"))
    i1 = int(np.searchsorted(t, ph.end - 1e-9, side="left"))
    if i1 >= len(t) - 1 and ph.end >= t[-1] - 1e-9:
        i1 = len(t)
    return slice(i0, max(i0, i1))


def _steady_span(sp: slice, fraction: float) -> slice:
    n = sp.stop - sp.start
    k = max(1, int(round(n * fraction)))
    return slice(sp.stop - k, sp.stop)


def _first_for_good(t: np.ndarray, ok: np.ndarray) -> Optional[float]:
    """The first time from which ``ok`` holds to the end of the window, None if it fails at the end."""
    if ok.size == 0 or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return _t(t[0] if bad.size == 0 else t[bad[-1] + 1])


def _first(t: np.ndarray, ok: np.ndarray) -> Optional[float]:
    idx = np.flatnonzero(ok)
    return _t(t[idx[0]]) if idx.size else None


def _t(x: Any) -> float:
    """A time [s] for the reports: k / rate without its last-bit noise (1.406, not 1.4060000000000001)."""
    return round(float(x), 9)


def _minus(a: Optional[float], b: float) -> Optional[float]:
    return None if a is None else round(a - b, 9)  # no 0.30000000000000004 in the reports


def _saccade_end(ee: np.ndarray, near: float, on_target: float) -> Optional[int]:
    """Index of the end of the first gaze shift: once the gaze error is below ``near``, the first
    sample where it is below ``on_target`` or stops falling (a local minimum: it rises next by more
    than 1e-6 rad, above numerical noise), whichever comes first; the last sample if neither."""
    fin = np.isfinite(ee)
    below = np.flatnonzero(fin & (ee < near))
    if below.size == 0:
        return None
    k0 = int(below[0])
    rest = ee[k0:]
    stops = np.flatnonzero(~(rest[1:] <= rest[:-1] + 1e-6))  # NaN counts as a stop too
    on = np.flatnonzero(np.isfinite(rest) & (rest < on_target))
    ends = [int(x[0]) for x in (stops, on) if x.size]
    return k0 + min(ends) if ends else ee.size - 1


def phases_of(result: Any, phases: Optional[Sequence[Phase]] = None) -> List[Phase]:
    """The phases of a run: the scenario's (cut to the run's time span), else one per target jump.

    A jump is a step of the target larger than 1 mm and 10 times its median step (a moving target
    moves by ~1 mm a tick at 1 kHz and 1 m/s). Inferred phases are ``fixed`` when the target does not
    move within them, else ``moving``.
    """
    t = _arr(result, "t", 1)
    if t.size == 0:
        raise ValueError("result.t is empty")
    if phases is not None:
        out = [p for p in phases if p.start < t[-1] + 1e-9]
        if not out:
            raise ValueError(f"no phase starts within the run (0 .. {t[-1]} s)")
        last = out[-1]
        if last.end < t[-1]:
            out[-1] = Phase(last.label, last.kind, last.start, _t(t[-1]))
        return out
    tgt = _arr(result, "target", 2)
    step = np.linalg.norm(np.diff(tgt, axis=0), axis=1) if t.size > 1 else np.zeros(0)
    med = float(np.median(step)) if step.size else 0.0
    jumps = np.flatnonzero(step > max(1e-3, 10.0 * med)) + 1
    bounds = [0, *jumps.tolist(), t.size]
    out = []
    for j, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
        seg = tgt[a:b]
        kind = "fixed" if np.allclose(seg, seg[0], atol=1e-9) else "moving"
        end = _t(t[b]) if b < t.size else _t(t[-1])
        out.append(Phase(f"target {j + 1}", kind, _t(t[a]), end))
    return out


# ---- metrics ------------------------------------------------------------------------------------


def time_to_gaze(result: Any, phases: Optional[Sequence[Phase]] = None, on_target: float = ON_TARGET,
                 near: float = NEAR_TARGET) -> List[Dict[str, Any]]:
    """Per phase: when the gaze error first drops below ``near`` (10 deg); when the first gaze shift
    ends (``saccade_end``, with the error then: below ``near``, the first sample on target or where
    the error stops falling); when it
    first drops below ``on_target`` (0.5 deg), and when it stays below ``on_target`` to the end of
    the phase ("for good"). Times absolute [s] and as latencies from the phase start [s]; None where
    not reached."""
    t = _arr(result, "t", 1)
    e = _arr(result, "gaze_error", 1)
    out = []
    for ph in phases_of(result, phases):
        sp = _span(t, ph)
        tt, ee = t[sp], e[sp]
        fin = np.isfinite(ee)
        good = _first_for_good(tt, fin & (ee < on_target))
        first_on = _first(tt, fin & (ee < on_target))
        first_near = _first(tt, fin & (ee < near))
        ks = _saccade_end(ee, near, on_target)
        sacc = None if ks is None else _t(tt[ks])
        out.append({
            "phase": ph.label,
            "start": ph.start,
            "initial_error_deg": _deg(_f(ee[0])) if ee.size else None,
            "below_near": first_near,
            "below_near_latency": _minus(first_near, ph.start),
            "saccade_end": sacc,
            "saccade_end_latency": _minus(sacc, ph.start),
            "saccade_end_error_deg": None if ks is None else _deg(_f(ee[ks])),
            "first_on_target": first_on,
            "on_target": good,
            "on_target_latency": _minus(good, ph.start),
            "reached": good is not None,
            "near_deg": math.degrees(near),
            "on_target_deg": math.degrees(on_target),
        })
    return out


def steady_state(result: Any, phases: Optional[Sequence[Phase]] = None,
                 fraction: float = STEADY_FRACTION) -> List[Dict[str, Any]]:
    """Per phase, the mean over its last ``fraction`` of samples of the gaze and face errors, the
    gaze-point error [m] and the joint angles (eyes separately), and the values at the phase end."""
    t = _arr(result, "t", 1)
    q = _arr(result, "q", 2)
    ge = _arr(result, "gaze_error", 1)
    fe = _arr(result, "face_error", 1)
    gp_err = np.linalg.norm(_arr(result, "gaze_point", 2) - _arr(result, "target", 2), axis=1)
    out = []
    for ph in phases_of(result, phases):
        sp = _span(t, ph)
        if sp.stop <= sp.start:
            continue
        w = _steady_span(sp, fraction)
        last = sp.stop - 1
        q_ss = q[w].mean(axis=0)
        out.append({
            "phase": ph.label,
            "window": [_t(t[w.start]), _t(t[w.stop - 1])],
            "gaze_error_deg": _deg(_f(ge[w].mean())),
            "face_error_deg": _deg(_f(fe[w].mean())),
            "gaze_point_error_m": _f(gp_err[w].mean()),
            "gaze_error_end_deg": _deg(_f(ge[last])),
            "face_error_end_deg": _deg(_f(fe[last])),
            "q_deg": {n: _deg(_f(v)) for n, v in zip(JOINT_NAMES, q_ss)},
            "eyes_deg": {n: _deg(_f(v)) for n, v in zip(JOINT_NAMES[EYES], q_ss[EYES])},
            "eyes_norm_deg": _deg(_f(np.linalg.norm(q_ss[EYES]))),
        })
    return out


def settle_times(result: Any, phases: Optional[Sequence[Phase]] = None, band: float = SETTLE_BAND,
                 fraction: float = STEADY_FRACTION) -> List[Dict[str, Any]]:
    """Per phase: when the neck joints and the eye joints settle, i.e. stay within ``band`` of their
    steady-state values (mean over the phase's last ``fraction``) to the end of the phase. Absolute
    times and latencies [s]; None where a group never settles."""
    t = _arr(result, "t", 1)
    q = _arr(result, "q", 2)
    out = []
    for ph in phases_of(result, phases):
        sp = _span(t, ph)
        if sp.stop <= sp.start:
            continue
        w = _steady_span(sp, fraction)
        row: Dict[str, Any] = {"phase": ph.label, "band_deg": math.degrees(band)}
        for name, grp in (("neck", NECK), ("eyes", EYES)):
            dev = np.abs(q[sp, grp] - q[w, grp].mean(axis=0)).max(axis=1)
            ts = _first_for_good(t[sp], np.isfinite(dev) & (dev <= band))
            row[f"{name}_settled"] = ts
            row[f"{name}_settled_latency"] = _minus(ts, ph.start)
        out.append(row)
    return out


def _bit_spans(t: np.ndarray, mask: np.ndarray) -> Dict[str, Dict[str, Any]]:
    out = {}
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    for i, n in enumerate(JOINT_NAMES):
        on = (mask.astype(np.int64) >> i) & 1 == 1
        idx = np.flatnonzero(on)
        out[n] = {
            "hit": bool(idx.size),
            "first": _t(t[idx[0]]) if idx.size else None,
            "last": _t(t[idx[-1]]) if idx.size else None,
            "time": float(idx.size * dt),
        }
    return out


def saturation(result: Any, phases: Optional[Sequence[Phase]] = None,
               fraction: float = STEADY_FRACTION) -> Dict[str, Any]:
    """Which joints sit at a position limit (``at_limit``) or saturate their torque
    (``tau_saturated``), and when: per joint ``hit``, ``first``, ``last`` [s] and the total
    ``time`` [s]; per phase the joints at a limit anywhere in it and in its steady window."""
    t = _arr(result, "t", 1)
    pos = _arr(result, "at_limit", 1)
    tau = _arr(result, "tau_saturated", 1)

    def names(mask: np.ndarray) -> List[str]:
        m = int(np.bitwise_or.reduce(mask.astype(np.int64))) if mask.size else 0
        return [n for i, n in enumerate(JOINT_NAMES) if m >> i & 1]

    per_phase = []
    for ph in phases_of(result, phases):
        sp = _span(t, ph)
        if sp.stop <= sp.start:
            continue
        w = _steady_span(sp, fraction)
        per_phase.append({
            "phase": ph.label,
            "position_limited": names(pos[sp]),
            "position_limited_steady": names(pos[w]),
            "torque_saturated": names(tau[sp]),
        })
    return {"position": _bit_spans(t, pos), "torque": _bit_spans(t, tau), "phases": per_phase}


def _rms(x: np.ndarray) -> Optional[float]:
    return _f(np.sqrt(np.mean(np.square(x)))) if x.size else None


def _max(x: np.ndarray) -> Optional[float]:
    return _f(np.max(x)) if x.size else None


def pursuit(result: Any, phases: Optional[Sequence[Phase]] = None,
            transient: float = PURSUIT_TRANSIENT) -> Dict[str, Any]:
    """Tracking errors: RMS and max of the gaze error [deg] and of the gaze-point error [m], over the
    run and per phase, skipping ``transient`` [s] after the start and after every jump of the target
    (a new gaze shift; a jump is a step > 1 mm between ticks). A change of velocity is no jump: a
    tracker has to handle it, so it stays in the window."""
    t = _arr(result, "t", 1)
    tgt = _arr(result, "target", 2)
    ge = _arr(result, "gaze_error", 1)
    gp = np.linalg.norm(_arr(result, "gaze_point", 2) - tgt, axis=1)

    def window(sel: np.ndarray) -> Dict[str, Any]:
        g, p = ge[sel], gp[sel]
        return {
            "samples": int(np.count_nonzero(sel)),
            "rms_deg": _deg(_rms(g)),
            "max_deg": _deg(_max(g)),
            "rms_point_m": _rms(p),
            "max_point_m": _max(p),
        }

    rows = []
    overall = np.zeros(t.size, dtype=bool)
    for ph in phases_of(result, phases):
        sp = _span(t, ph)
        if sp.stop <= sp.start:
            continue
        jump = sp.start == 0 or float(np.linalg.norm(tgt[sp.start] - tgt[sp.start - 1])) > 1e-3
        t_from = _t(t[sp.start] + (transient if jump else 0.0))
        sel = np.zeros(t.size, dtype=bool)
        sel[sp] = True
        sel &= t >= t_from - 1e-12
        overall |= sel
        rows.append({"phase": ph.label, "from": t_from, **window(sel)})
    return {"transient": transient, "overall": window(overall), "phases": rows}


def peaks(result: Any) -> Dict[str, Any]:
    """Per joint the peak |joint velocity| [rad/s] and |torque| [N m], with when they occur [s]."""
    t = _arr(result, "t", 1)
    qd = np.abs(_arr(result, "qd", 2))
    tau = np.abs(_arr(result, "tau", 2))
    out: Dict[str, Any] = {}
    for i, n in enumerate(JOINT_NAMES):
        v, vt = _peak(t, qd[:, i])
        m, mt = _peak(t, tau[:, i])
        out[n] = {"velocity": v, "velocity_t": vt, "torque": m, "torque_t": mt}
    return out


def _peak(t: np.ndarray, x: np.ndarray) -> "tuple[Optional[float], Optional[float]]":
    fin = np.where(np.isfinite(x), x, -np.inf)
    if fin.size == 0 or not np.isfinite(fin.max()):
        return None, None
    i = int(np.argmax(fin))
    return float(x[i]), _t(t[i])


def torque_variation(result: Any) -> Dict[str, Optional[float]]:
    """Chattering: the torque's total variation per second, TV = sum_k |tau_(k+1) - tau_k| / duration
    [N m / s], per joint and summed over the neck and over the eyes."""
    t = _arr(result, "t", 1)
    tau = _arr(result, "tau", 2)
    dur = float(t[-1] - t[0]) if t.size > 1 else 0.0
    if dur <= 0:
        return {**{n: None for n in JOINT_NAMES}, "neck": None, "eyes": None}
    tv = np.abs(np.diff(tau, axis=0)).sum(axis=0) / dur
    return {**{n: _f(v) for n, v in zip(JOINT_NAMES, tv)}, "neck": _f(tv[NECK].sum()), "eyes": _f(tv[EYES].sum())}


@dataclasses.dataclass(frozen=True)
class GazeRates:
    """Angular rates of the head and the eye at recorded samples, base frame (rows: samples).

    Attributes:
        head: the head's angular velocity in space (the ``head_center`` frame, carried by the neck)
            [rad/s], (K, 3).
        eye_in_head: the eye's angular velocity relative to the head, eye-in-space minus
            head-in-space [rad/s], (K, 3).
        line_of_sight: the angular velocity of the direction eye -> target caused by the eye's
            translation (the eye sits off the neck axes; the target is fixed) [rad/s], (K, 3).
        gaze: the gaze direction (the eye frame's +z) [unit], (K, 3).
    """

    head: np.ndarray
    eye_in_head: np.ndarray
    line_of_sight: np.ndarray
    gaze: np.ndarray


def _rotvec(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis * angle [rad]) of rotation matrices (..., 3, 3); angles < pi."""
    w = 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    s = np.linalg.norm(w, axis=-1)
    c = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    th = np.arctan2(s, c)
    scale = np.where(s > 1e-300, th / np.where(s > 1e-300, s, 1.0), 1.0)
    return w * scale[..., None]


def gaze_rates(model: Any, q: np.ndarray, qd: np.ndarray, target: np.ndarray, h: float = 1e-5) -> GazeRates:
    """:class:`GazeRates` at the states ``q`` [rad], ``qd`` [rad/s] (K, 5), targets [m] (K, 3): each
    velocity is the central difference of the forward kinematics along ``qd``, at q -/+ h qd
    (``h`` [s]; the error is O(h^2 |qd|^2), below 1e-9 relative at head speeds)."""
    q, qd, target = (np.atleast_2d(np.asarray(a, dtype=np.float64)) for a in (q, qd, target))
    k = q.shape[0]
    # the postures q - h qd, q + h qd and q, each frame's poses from one batch FK call
    Q = np.concatenate([q - h * qd, q + h * qd, q])
    Th = model.fk_batch(Q, "head_center")
    Te = model.fk_batch(Q, "eye")
    Rh = Th[:2 * k, :3, :3].reshape(2, k, 3, 3)
    Re = Te[:2 * k, :3, :3].reshape(2, k, 3, 3)
    pe = Te[:2 * k, :3, 3].reshape(2, k, 3)
    gaze, p0 = Te[2 * k:, :3, 2], Te[2 * k:, :3, 3]
    w_head = _rotvec(Rh[1] @ np.swapaxes(Rh[0], -1, -2)) / (2 * h)
    w_eye = _rotvec(Re[1] @ np.swapaxes(Re[0], -1, -2)) / (2 * h)
    v_eye = (pe[1] - pe[0]) / (2 * h)
    rel = target - p0
    r = np.linalg.norm(rel, axis=1, keepdims=True)
    u = rel / np.where(r > 0, r, 1.0)
    w_los = np.cross(u, -v_eye) / np.where(r > 0, r, np.inf)
    return GazeRates(w_head, w_eye - w_head, w_los, gaze)


@dataclasses.dataclass(frozen=True)
class VorGain:
    """The VOR gain over a window (see :func:`vor_gain`); None where the head did not turn."""

    gain: Optional[float]
    required: Optional[float]
    samples: int


def vor_gain(rates: GazeRates) -> VorGain:
    """The VOR gain: how much of the head's rotation the eyes undo, along the gaze-relevant axes.

    With P = I - d d^T the projection onto the plane normal to the gaze d (a rotation about the
    optical axis does not move the gaze), the gain is the least-squares slope, through the origin
    and over the window's samples, of the eye-in-head angular velocity on minus the head-in-space
    one: ``gain = -sum <P w_eye_in_head, P w_head> / sum |P w_head|^2``. 1: the eyes counter-rotate
    exactly (a target at infinity stays fixed); 0: the eyes are still in the head.

    A near target needs a little more or less than 1, since the eye translates as the head turns:
    ``required = 1 - sum <w_los, P w_head> / sum |P w_head|^2`` with w_los the line of sight's
    angular velocity from that translation (:attr:`GazeRates.line_of_sight`): the gain that keeps
    the gaze exactly on this target."""
    d = rates.gaze
    def perp(w: np.ndarray) -> np.ndarray:
        return w - np.sum(w * d, axis=1, keepdims=True) * d

    ph, pe, pl = perp(rates.head), perp(rates.eye_in_head), perp(rates.line_of_sight)
    den = float(np.sum(ph * ph))
    ok = math.isfinite(den) and den > 1e-18 * max(1, d.shape[0])
    if not ok:
        return VorGain(None, None, int(d.shape[0]))
    return VorGain(_f(-np.sum(pe * ph) / den), _f(1.0 - np.sum(pl * ph) / den), int(d.shape[0]))


def _eye_lambda(result: Any) -> Optional[float]:
    lam = getattr(getattr(result, "controller", None), "eye_lambda", None)
    try:
        v = float(lam)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def vor_settle(result: Any) -> "tuple[float, str]":
    """The settle time [s] of the VOR window and how it was chosen: :data:`VOR_SETTLE_TIME_CONSTANTS`
    time constants of the eye loop, 1 / eye_lambda of the run's controller (on the sliding surface
    S = de/dt + lambda e = 0 the eye error decays as exp(-lambda t), so three time constants leave
    5% of it: 20 ms on the tuned profile, 0.43 s on the paper's), else :data:`VOR_SETTLE_DEFAULT`."""
    lam = _eye_lambda(result)
    if lam is None:
        return VOR_SETTLE_DEFAULT, f"default {VOR_SETTLE_DEFAULT:g} s (no eye_lambda in the run's controller)"
    return _t(VOR_SETTLE_TIME_CONSTANTS / lam), f"{VOR_SETTLE_TIME_CONSTANTS:g} / eye_lambda = {VOR_SETTLE_TIME_CONSTANTS:g} / {lam:g} 1/s"


def vor(result: Any, phases: Optional[Sequence[Phase]] = None, on_target: float = ON_TARGET,
        neck_moving: float = NECK_MOVING, near: float = NEAR_TARGET, model: Any = None,
        settle: Optional[float] = None) -> List[Dict[str, Any]]:
    """Gaze stabilisation while the head still moves (the paper's VOR-like behaviour), per fixed
    phase, over the samples where the neck speed |qd_neck| exceeds ``neck_moving`` [rad/s]:

    * the VOR window: from ``settle`` [s] after acquisition (the first sample with the gaze error
      below ``on_target``), while the neck moves: the max and RMS gaze error [deg], how long the neck
      moved [s], how far it turned [rad] (the integral of its speed) and, with ``model``, the VOR
      gain (:func:`vor_gain`: ``vor_gain``, and ``vor_gain_required`` for the target's distance).
      The settle time skips the end of the gaze shift itself (the error still falling from 0.5 deg):
      by default three time constants of the eye loop (:func:`vor_settle`); ``settle_rule`` says
      which. ``from_acquisition_max_error_deg`` is the max from acquisition itself (the crossing
      of ``on_target`` included);
    * from the end of the first gaze shift (see :func:`time_to_gaze`), the same as ``after_saccade_*``:
      this window exists even when the gaze only reaches 0.5 deg once the neck has stopped.

    Moving phases are not applicable: there the head moves to follow the target (see
    :func:`pursuit`). On a moving base (``result.torso`` set) the gain is not computed (None): the
    head's rotation in space would need the torso's, which the window does not take in yet."""
    t = _arr(result, "t", 1)
    ge = _arr(result, "gaze_error", 1)
    qd_all = _arr(result, "qd", 2)
    speed = np.linalg.norm(qd_all[:, NECK], axis=1)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    moving_base = getattr(result, "torso", None) is not None
    if settle is None:
        settle_s, rule = vor_settle(result)
    else:
        if not (math.isfinite(settle) and settle >= 0):
            raise ValueError(f"settle must be a finite time >= 0 [s], got {settle}")
        settle_s, rule = float(settle), "given"
    out = []
    for ph in phases_of(result, phases):
        row: Dict[str, Any] = {"phase": ph.label, "neck_moving_rad_s": neck_moving}
        sp = _span(t, ph)
        if ph.kind != "fixed":
            out.append({**row, "applicable": False})
            continue
        tt, ee, ss = t[sp], ge[sp], speed[sp]
        moving = ss > neck_moving

        def select(k: Optional[int]) -> np.ndarray:
            sel = np.zeros(tt.size, dtype=bool)
            if k is not None:
                sel[k:] = True
            return sel & moving

        def window(sel: np.ndarray, prefix: str) -> Dict[str, Any]:
            return {
                f"{prefix}max_error_deg": _deg(_max(ee[sel])),
                f"{prefix}rms_error_deg": _deg(_rms(ee[sel])),
                f"{prefix}neck_moving_time": float(np.count_nonzero(sel) * dt),
                f"{prefix}neck_travel_rad": _f(ss[sel].sum() * dt) if sel.any() else 0.0,
            }

        on = np.flatnonzero(np.isfinite(ee) & (ee < on_target))
        k_on = int(on[0]) if on.size else None
        k_win = None if k_on is None else int(np.searchsorted(tt, tt[k_on] + settle_s - 1e-9))
        sel = select(k_win)
        gain = VorGain(None, None, 0)
        if model is not None and sel.any() and not moving_base:
            idx = np.flatnonzero(sel) + sp.start
            good = np.all(np.isfinite(_arr(result, "q", 2)[idx]), axis=1) & np.all(np.isfinite(qd_all[idx]), axis=1)
            if good.any():
                idx = idx[good]
                gain = vor_gain(gaze_rates(model, _arr(result, "q", 2)[idx], qd_all[idx],
                                           _arr(result, "target", 2)[idx]))
        k_sacc = _saccade_end(ee, near, on_target)
        out.append({
            **row,
            "applicable": True,
            "gaze_on_target": None if k_on is None else _t(tt[k_on]),
            "settle_s": settle_s,
            "settle_rule": rule,
            "window_start": None if k_win is None or k_win >= tt.size else _t(tt[k_win]),
            **window(sel, ""),
            "from_acquisition_max_error_deg": _deg(_max(ee[select(k_on)])),
            "vor_gain": gain.gain,
            "vor_gain_required": gain.required,
            "vor_gain_samples": gain.samples,
            "saccade_end": None if k_sacc is None else _t(tt[k_sacc]),
            **window(select(k_sacc), "after_saccade_"),
        })
    return out


def near_limits(result: Any, lower: Sequence[float], upper: Sequence[float],
                phases: Optional[Sequence[Phase]] = None, tol: float = LIMIT_TOL,
                fraction: float = STEADY_FRACTION) -> List[Dict[str, Any]]:
    """Per phase, the joints whose steady-state angle (mean over the phase's last ``fraction``) lies
    within ``tol`` of a position limit [rad], and the IK statuses seen there. A joint creeping up to
    its limit counts, where the simulator's ``at_limit`` flag (an exact contact) may not be set."""
    t = _arr(result, "t", 1)
    q = _arr(result, "q", 2)
    st = np.asarray(getattr(result, "ik_status", np.zeros(t.size, dtype=np.uint8)))
    lo, hi = np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64)
    labels = {int(s): s.label for s in Status}
    rows = []
    for ph in phases_of(result, phases):
        sp = _span(t, ph)
        if sp.stop <= sp.start:
            continue
        w = _steady_span(sp, fraction)
        qs = q[w].mean(axis=0)
        near = [n for i, n in enumerate(JOINT_NAMES) if qs[i] - lo[i] <= tol or hi[i] - qs[i] <= tol]
        codes = sorted({int(c) for c in st[w]})
        rows.append({"phase": ph.label, "near_limit": near, "tol_deg": math.degrees(tol),
                     "ik_status": [labels.get(c, str(c)) for c in codes]})
    return rows


def evaluate(result: Any, phases: Optional[Sequence[Phase]] = None, model: Any = None) -> Dict[str, Any]:
    """All metrics of a run as one JSON-able dict (``limits``, from :func:`near_limits`, needs the
    model)."""
    ph = phases_of(result, phases)
    t = _arr(result, "t", 1)
    events = list(getattr(result, "events", []) or [])
    kinds: Dict[str, int] = {}
    for ev in events:
        k = str(ev.get("kind", "?")) if isinstance(ev, dict) else "?"
        kinds[k] = kinds.get(k, 0) + 1
    return {
        "duration": _t(t[-1] - t[0]),
        "samples": int(t.size),
        "phases": [p.to_dict() for p in ph],
        "time_to_gaze": time_to_gaze(result, ph),
        "steady_state": steady_state(result, ph),
        "settle": settle_times(result, ph),
        "saturation": saturation(result, ph),
        "pursuit": pursuit(result, ph),
        "peaks": peaks(result),
        "torque_variation": torque_variation(result),
        "vor": vor(result, ph, model=model),
        "events": kinds,
        "limits": None if model is None else near_limits(result, model.lower, model.upper, ph),
    }


# ---- both eyes: the stereo runs ------------------------------------------------------------------

#: Both gaze errors below this count as "fixated" (the paper's on-target threshold) [deg].
STEREO_FIXATE_DEG: float = 0.5
#: The steady-state window at the end of each phase [s].
STEREO_STEADY_WINDOW: float = 0.2


def _t_or_none(x: float) -> Optional[float]:
    return None if x is None or not math.isfinite(x) else float(x)


def evaluate_stereo(result: Any, phases: Sequence[Any], *, fixate_deg: float = STEREO_FIXATE_DEG,
                    steady_window: float = STEREO_STEADY_WINDOW) -> Dict[str, Any]:
    """Metrics of a :class:`gazectl.sim.SimResult` of a stereo run per phase (``label``, ``start``,
    ``end`` [s]) and overall.

    Per phase: ``first_fixate_latency`` (first time both gaze errors < ``fixate_deg``, from the
    phase start [s]), ``fixate_latency`` (the same, for good: both stay below until the phase's
    end), ``first_motion_done_latency``, the steady state over the last ``steady_window`` s (mean
    gaze errors [deg], vergence error |vergence - its reference| [deg], vergence minus the
    target's geometric vergence 2 atan(b/d) [deg], fixation error [mm]), ``max_vergence_deg``.
    Overall: ``max_vergence_deg``, ``vergence_limit_deg``, ``vergence_within_limit``,
    ``too_close_first_t`` (first tick with status target_too_close [s], None if never) and the
    target's distance from the cyclopean point then [m], peak torques vs. the effort limits,
    ``real_time_factor``.
    """
    t = np.asarray(result.t)
    er = np.degrees(np.asarray(result.gaze_error_right))
    el = np.degrees(np.asarray(result.gaze_error_left))
    both = np.fmax(er, el)
    ok = both < fixate_deg
    verg = np.degrees(result.vergence)
    verg_ref = np.degrees(result.q_des[:, 5])
    verg_geo = np.degrees(result.target_vergence)
    fix_mm = 1e3 * np.asarray(result.fixation_error)
    rows = []
    for ph in phases:
        sel = (t >= ph.start - 1e-12) & (t < ph.end - 1e-12)
        idx = np.flatnonzero(sel)
        row: Dict[str, Any] = {"phase": ph.label, "start": float(ph.start), "end": float(ph.end)}
        if idx.size == 0:
            rows.append(row)
            continue
        okp = ok[idx]
        first = float(t[idx[np.argmax(okp)]] - ph.start) if okp.any() else None
        bad = np.flatnonzero(~okp)
        if bad.size == 0:
            good = 0.0
        elif bad[-1] + 1 < idx.size:
            good = float(t[idx[bad[-1] + 1]] - ph.start)
        else:
            good = None
        md = np.asarray(result.motion_done)[idx].astype(bool)
        win = idx[t[idx] >= t[idx[-1]] - steady_window]

        def mean(a: np.ndarray) -> Optional[float]:
            v = a[win]
            v = v[np.isfinite(v)]
            return float(np.mean(v)) if v.size else None

        row.update({
            "first_fixate_latency": first,
            "fixate_latency": good,
            "first_motion_done_latency": float(t[idx[np.argmax(md)]] - ph.start) if md.any() else None,
            "steady": {
                "gaze_error_right_deg": mean(er),
                "gaze_error_left_deg": mean(el),
                "vergence_error_deg": mean(np.abs(verg - verg_ref)),
                "vergence_minus_geometric_deg": mean(verg - verg_geo),
                "fixation_error_mm": mean(fix_mm),
            },
            "final": {
                "gaze_error_right_deg": _t_or_none(er[idx[-1]]),
                "gaze_error_left_deg": _t_or_none(el[idx[-1]]),
                "fixation_error_mm": _t_or_none(fix_mm[idx[-1]]),
                "vergence_deg": float(verg[idx[-1]]),
                "target_vergence_deg": float(verg_geo[idx[-1]]),
                "ik_status": Status(int(result.ik_status[idx[-1]])).label,
            },
            "max_vergence_deg": float(np.nanmax(verg[idx])),
        })
        rows.append(row)
    limit = math.degrees(float(result.upper[5]))
    tc = np.flatnonzero(np.asarray(result.ik_status) == int(Status.TARGET_TOO_CLOSE))
    tau = np.asarray(result.tau_motor)  # per motor: each pan against its own effort limit
    peak = np.nanmax(np.abs(tau), axis=0)

    return {
        "duration": float(t[-1] - t[0]),
        "fixate_threshold_deg": fixate_deg,
        "phases": rows,
        "max_vergence_deg": float(np.nanmax(verg)),
        "vergence_limit_deg": limit,
        "vergence_within_limit": bool(np.nanmax(verg) <= limit + 1e-9),
        "too_close_first_t": float(t[tc[0]]) if tc.size else None,
        "too_close_first_distance_m": (float(np.linalg.norm(result.target[tc[0]] - result.gaze_origin))
                                       if tc.size else None),
        "too_close_ticks": int(tc.size),
        "peak_torque": {n: {"torque": float(peak[i]), "limit": _t_or_none(float(result.effort_limit[i])),
                            "fraction": _t_or_none(float(peak[i] / result.effort_limit[i]))}
                        for i, n in enumerate(result.motor_names)},
        "tau_saturated_ticks": int(np.count_nonzero(result.tau_saturated)),
        "finite": bool(np.all(np.isfinite(result.q)) and np.all(np.isfinite(tau))),
        "real_time_factor": float(result.real_time_factor),
    }
