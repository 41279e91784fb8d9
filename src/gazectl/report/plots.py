"""Figures of a closed-loop run, after the paper's Figs. 8-15 (matplotlib, headless Agg).

Each figure is saved as PNG and SVG by :func:`save_figures`. Positions are drawn in the scenario's
display frame: the paper's (millimetres, see :class:`gazectl.scenarios.PaperFrame`) for the paper
scenarios, else the model's base frame (metres). Angles are drawn in degrees.

Gaze directions in spherical angles are taken about the robot's zero pose, so they do not depend on
the frame: azimuth about the up axis from the face direction at q = 0, positive to the robot's left;
elevation above the horizontal.

Needs matplotlib (imported lazily, the Agg backend forced).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..model import HeadModel
from ._pool import Job

__all__ = ["Display", "gaze_angles", "fig_3d", "fig_joints", "fig_gaze_point", "fig_gaze_point_error",
           "fig_spherical", "fig_torques", "save_figures", "FIGURES"]

#: The links drawn as the head's polyline (their frames' origins, from ``HeadModel.fk``).
HEAD_POLYLINE: Tuple[str, ...] = ("neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_pan", "eye")
_JOINT_LABELS = ("neck pitch", "neck roll", "neck yaw", "eye tilt", "eye pan")


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def import_in_background() -> Any:
    """Start importing matplotlib (about a second) in a thread and return it (``join()`` it):
    the simulations release the GIL, so the import overlaps with them on another core."""
    import threading

    th = threading.Thread(target=_plt, name="gazectl-import-matplotlib", daemon=True)
    th.start()
    return th


def _tight(fig: Any) -> None:
    """``tight_layout`` once (:func:`_tight_layout`), then no layout engine (matplotlib leaves a
    placeholder engine behind, and with any engine set every ``savefig`` draws the whole figure once
    more before drawing it); then the ticks the layout placed are frozen (:func:`_freeze_ticks`)."""
    _tight_layout(fig)
    fig.set_layout_engine(None)
    _freeze_ticks(fig)


def _tight_layout(fig: Any) -> None:
    """``fig.tight_layout()``, with each axis' ticks computed once instead of at every query.

    To measure an axes, matplotlib recomputes its axis' ticks (locations, labels, which are in
    view) for the axis itself, for its label's position and for each spine's extent: about four
    times per axis, 40 % of the layout's time on these figures. Nothing the ticks depend on (limits,
    scales, formatters) changes while the layout measures, so each axis' first answer is kept for
    the layout's duration (an attribute on the axis instance, removed afterwards). The result is
    the plain ``tight_layout``'s: tests/python/test_report.py compares the files. Where the axis
    has no ``_update_ticks`` (another matplotlib), the plain ``tight_layout`` runs."""
    axes = [axis for ax in fig.axes for axis in (ax.xaxis, ax.yaxis, getattr(ax, "zaxis", None))
            if axis is not None and callable(getattr(axis, "_update_ticks", None))]
    for axis in axes:
        axis._update_ticks = _once(axis._update_ticks)
    try:
        fig.tight_layout()
    finally:
        for axis in axes:
            vars(axis).pop("_update_ticks", None)


def _once(f: Callable[[], Any]) -> Callable[[], Any]:
    """``f`` called at most once; its first result is returned every time."""
    memo: List[Any] = []

    def g() -> Any:
        if not memo:
            memo.append(f())
        return memo[0]
    return g


def _freeze_ticks(fig: Any) -> None:
    """Fix every 2-D axis' tick locations, labels and offset text to the ones the layout just
    computed (``FixedLocator``/``FixedFormatter``): the limits no longer change, so each later draw
    (PNG, SVG) shows the same ticks without running the locators and formatters again. The files
    are the same (tests/python/test_report.py compares them with unfrozen figures)."""
    from matplotlib.ticker import FixedFormatter, FixedLocator

    for ax in fig.axes:
        if hasattr(ax, "get_proj"):  # 3-D axes place their ticks on every draw, after the view
            continue
        for axis in (ax.xaxis, ax.yaxis):
            # the minor locations as drawn: without those on a major tick, so that the labels'
            # positions in the fixed list are the drawn ticks'
            for ticker, locs, set_locator, set_formatter in (
                    (axis.major, axis.get_majorticklocs, axis.set_major_locator, axis.set_major_formatter),
                    (axis.minor, axis.get_minorticklocs, axis.set_minor_locator, axis.set_minor_formatter)):
                if isinstance(ticker.locator, FixedLocator) and isinstance(ticker.formatter, FixedFormatter):
                    continue  # a shared axis' ticker, frozen already
                at = np.asarray(locs(), dtype=np.float64)
                fmt = FixedFormatter(ticker.formatter.format_ticks(at))
                fmt.set_offset_string(ticker.formatter.get_offset())
                set_locator(FixedLocator(at))
                set_formatter(fmt)


_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")


def _power_of_ten_label(v: float, pos: Any = None) -> str:
    """A log axis' tick label: 10 with a Unicode superscript exponent ("10⁻⁴") at a power of ten,
    else the value (%g). matplotlib's default draws the same label with mathtext, whose parser is
    most of a log-scale figure's text cost."""
    if v > 0 and np.isfinite(v):
        k = int(round(np.log10(v)))
        if abs(v / 10.0 ** k - 1.0) < 1e-9:
            return "10" + str(k).translate(_SUPERSCRIPT)
    return f"{v:g}"


def _log_y(ax: Any) -> None:
    """Label the log-scale y axis of ``ax`` with :func:`_power_of_ten_label`."""
    from matplotlib.ticker import FuncFormatter

    ax.yaxis.set_major_formatter(FuncFormatter(_power_of_ten_label))


class Display:
    """How positions are drawn: ``convert`` base [m] (..., 3) -> drawn units, and the axis label."""

    def __init__(self, scenario: Any = None) -> None:
        if scenario is not None and getattr(scenario, "display_frame", "base") == "paper":
            frame = scenario.frame
            self.convert: Callable[[np.ndarray], np.ndarray] = frame.from_base
            self.vector: Callable[[np.ndarray], np.ndarray] = lambda v: (np.asarray(v) @ frame.R) / frame.unit
            self.unit, self.frame = "mm", "paper frame"
        else:
            self.convert = lambda p: np.asarray(p, dtype=np.float64)
            self.vector = lambda v: np.asarray(v, dtype=np.float64)
            self.unit, self.frame = "m", "base frame"

    def label(self, axis: str) -> str:
        return f"{axis} [{self.unit}]"


def _subplots(reuse: Any, nrows: int, ncols: int, **kw: Any) -> Tuple[Any, Any]:
    """``plt.subplots(nrows, ncols, **kw)``; or, with ``reuse`` (a figure this function made with
    the same arguments, saved since), that figure emptied back to a new one's state
    (:func:`_empty`), so that its axes, ticks and text metrics are not built again."""
    spec = (nrows, ncols, sorted(kw.items()))
    if reuse is not None:
        if getattr(reuse, "_gazectl_subplots", None) != spec:
            raise ValueError(f"the figure to reuse was not made as subplots{spec}")
        _empty(reuse)
        return reuse, reuse._gazectl_axes
    fig, axes = _plt().subplots(nrows, ncols, **kw)
    fig._gazectl_subplots, fig._gazectl_axes = spec, axes
    return fig, axes


def _empty(fig: Any) -> None:
    """Take ``fig`` (2-D axes made by :func:`_subplots`) back to the state of a new figure: every
    line, collection, patch, text and legend removed, titles and labels cleared, linear scales with
    their default locators and formatters (which also undoes the frozen ticks), the colour cycle
    restarted, the data limits forgotten and autoscaling on, the subplot parameters matplotlib's
    defaults. The axes, their tick objects and the canvas (with its text metrics) stay.
    tests/python/test_report.py compares the files of reused and new figures."""
    import matplotlib

    for ax in fig.axes:
        for a in [*ax.lines, *ax.collections, *ax.patches, *ax.texts, *ax.images, *ax.artists]:
            a.remove()
        if ax.get_legend() is not None:
            ax.get_legend().remove()
        for loc in ("left", "center", "right"):
            ax.set_title("", loc=loc)
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.set_xscale("linear")
        ax.set_yscale("linear")
        ax.set_prop_cycle(None)
        ax.ignore_existing_data_limits = True  # the next data sets the limits afresh
        ax.autoscale(True)
    for txt in list(fig.texts):
        if txt is not getattr(fig, "_suptitle", None):
            txt.remove()
    if getattr(fig, "_suptitle", None) is not None:
        fig._suptitle.set_text("")
    rc = matplotlib.rcParams
    fig.subplots_adjust(**{k: rc[f"figure.subplot.{k}"] for k in ("left", "right", "bottom", "top", "wspace", "hspace")})


def _phase_lines(ax: Any, scenario: Any) -> None:
    if scenario is None:
        return
    for ph in scenario.phases[1:]:
        ax.axvline(ph.start, color="0.6", lw=0.8, ls=":")


def _title(fig: Any, what: str, result: Any, scenario: Any) -> None:
    name = getattr(scenario, "name", None) or "run"
    ctrl = getattr(result, "controller", None)
    prof = ""
    if ctrl is not None:
        ff = "on" if getattr(ctrl, "feedforward", False) else "off"
        prof = f", switch {getattr(ctrl, 'switch', '?')}, feedforward {ff}"
    fig.suptitle(f"{what} — {name} ({getattr(result, 'model_name', '?')}{prof})", fontsize=10)


def _robot_axes(model: HeadModel) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward, left, up) unit vectors of the zero pose, base frame."""
    up = np.asarray(model.up, dtype=np.float64)
    fwd = model.fk(np.zeros(5))["head_center"][:3, 2]
    fwd = fwd - (fwd @ up) * up
    fwd = fwd / np.linalg.norm(fwd)
    return fwd, np.cross(up, fwd), up


def _eye_rays(model: HeadModel, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """The eye's origin and optical axis (N, 3) at each posture, one batch FK call."""
    T = model.fk_batch(np.asarray(q, dtype=np.float64).reshape(-1, 5), "eye")
    return T[:, :3, 3], T[:, :3, 2]


def gaze_angles(model: HeadModel, result: Any) -> Dict[str, np.ndarray]:
    """Azimuth and elevation [rad] (N,) of the gaze ray and of the eye -> target direction, about the
    zero pose (see the module doc)."""
    fwd, left, up = _robot_axes(model)
    pos, d = _eye_rays(model, np.asarray(result.q))
    v = np.asarray(result.target) - pos

    def az_el(x: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        return np.arctan2(x @ left, x @ fwd), np.arctan2(x @ up, np.hypot(x @ left, x @ fwd))

    ga, ge = az_el(d)
    ta, te = az_el(v)
    return {"gaze_azimuth": ga, "gaze_elevation": ge, "target_azimuth": ta, "target_elevation": te}


def _break_jumps(p: np.ndarray, jump: float) -> np.ndarray:
    """A path with NaN rows inserted where consecutive points are more than ``jump`` apart, so a
    step of the target is not drawn as a motion."""
    if p.shape[0] < 2:
        return p
    cut = np.flatnonzero(np.linalg.norm(np.diff(p, axis=0), axis=1) > jump) + 1
    return np.insert(p, cut, np.nan, axis=0) if cut.size else p


def _snapshot_indices(t: np.ndarray, scenario: Any, snapshots: Optional[Sequence[float]]) -> List[int]:
    """Sample indices of the head snapshots: the given times, else t = 0, the last sample before
    each phase change and the final sample."""
    if snapshots is not None:
        return sorted({min(int(np.searchsorted(t, s - 1e-9)), t.size - 1) for s in snapshots})
    changes = [p.start for p in scenario.phases[1:] if p.start < t[-1]] if scenario is not None else []
    return sorted({0, t.size - 1, *(max(0, int(np.searchsorted(t, c - 1e-9)) - 1) for c in changes)})


def _scaled_axes(ax: Any, pts: np.ndarray, min_share: float = 0.35) -> None:
    """Equal scales on the three axes, except that no axis gets less than ``min_share`` of the
    longest one (a flat scene, such as a circle seen from the side, would be unreadable)."""
    from matplotlib.ticker import MaxNLocator

    good = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = good.min(axis=0), good.max(axis=0)
    span = hi - lo
    span = np.maximum(span, min_share * max(float(span.max()), 1e-9))
    mid = 0.5 * (lo + hi)
    half = 0.55 * span
    ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
    ax.set_ylim(mid[1] - half[1], mid[1] + half[1])
    ax.set_zlim(mid[2] - half[2], mid[2] + half[2])
    ax.set_box_aspect(span)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))


def fig_3d(result: Any, model: HeadModel, scenario: Any = None, snapshots: Optional[Sequence[float]] = None) -> Any:
    """3D view (paper Figs. 8, 14, 15). Left: the scene, with the target path, the gaze-point path and
    the gaze rays; right: a zoom on the head, drawn as the polyline of its link frames' origins (neck
    pitch, roll, yaw, eye tilt, eye pan, eye) with the face direction, at t = 0 and at the end of each
    phase, colour-coded in time."""
    plt = _plt()
    disp = Display(scenario)
    t = np.asarray(result.t)
    idx = _snapshot_indices(t, scenario, snapshots)
    tgt = disp.convert(np.asarray(result.target))
    gp = disp.convert(np.asarray(result.gaze_point))
    jump = 0.01 / (1e-3 if disp.unit == "mm" else 1.0)  # 10 mm between ticks: a step, not a motion
    cmap = plt.get_cmap("viridis")
    heads, faces, gazes = [], [], []
    for i in idx:
        f = model.fk(np.asarray(result.q[i]))
        heads.append(disp.convert(np.array([f[n][:3, 3] for n in HEAD_POLYLINE])))
        hc, eye = f["head_center"], f["eye"]
        faces.append(disp.convert(np.array([hc[:3, 3], hc[:3, 3] + 0.08 * hc[:3, 2]])))
        gazes.append(disp.convert(np.array([eye[:3, 3], eye[:3, 3] + 0.08 * eye[:3, 2]])))
    fig = plt.figure(figsize=(12, 6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    zoom = fig.add_subplot(1, 2, 2, projection="3d")
    ax.plot(*_break_jumps(tgt, jump).T, color="tab:red", lw=1.8, label="target")
    ax.plot(*_break_jumps(gp, jump).T, color="tab:blue", lw=1.0, ls="--", label="gaze point")
    starts = [0] if scenario is None else [min(int(np.searchsorted(t, p.start - 1e-9)), t.size - 1)
                                           for p in scenario.phases if p.start <= t[-1]]
    ax.scatter(*tgt[starts].T, color="tab:red", s=22, depthshade=False)
    for j, (i, h, fc, gz) in enumerate(zip(idx, heads, faces, gazes)):
        c = cmap(j / max(1, len(idx) - 1))
        lab = f"t = {t[i]:.3f} s"
        ax.plot(*np.vstack([h[-1], gp[i]]).T, color=c, lw=0.9, label=f"gaze ray, {lab}")
        ax.plot(*h.T, "-", color=c, lw=2.0)
        zoom.plot(*h.T, "-o", color=c, ms=3, lw=2.0, label=f"head, {lab}")
        zoom.plot(*fc.T, color=c, lw=3.0, alpha=0.45)
        zoom.plot(*gz.T, color=c, lw=1.0, ls="--")
    zoom.scatter(*heads[0][0], color="k", s=12, depthshade=False)
    _scaled_axes(ax, np.vstack([tgt, gp, *heads]))
    _scaled_axes(zoom, np.vstack([*heads, *faces, *gazes]))
    for a, title in ((ax, f"scene ({disp.frame})"),
                     (zoom, "head: link-frame origins from the neck base (black);\n"
                            "thick: face direction, dashed: gaze direction (80 mm)")):
        a.set_xlabel(disp.label("x"))
        a.set_ylabel(disp.label("y"))
        a.set_zlabel(disp.label("z"))
        a.set_title(title, fontsize=9)
        a.legend(loc="upper left", fontsize=7)
    _title(fig, "3D view", result, scenario)
    _tight(fig)
    return fig


def fig_joints(result: Any, model: HeadModel, scenario: Any = None, reuse: Any = None) -> Any:
    """Joint angles vs time (solid), the IK's desired angles (dotted) and the position limits (dashed)."""
    t = np.asarray(result.t)
    q = np.degrees(np.asarray(result.q))
    qd = np.degrees(np.asarray(result.q_des))
    lo, hi = np.degrees(model.lower), np.degrees(model.upper)
    fig, axes = _subplots(reuse, 5, 1, figsize=(8, 9), sharex=True)
    for i, ax in enumerate(axes):
        c = f"C{i}"
        ax.plot(t, q[:, i], color=c, lw=1.5, label="q")
        ax.plot(t, qd[:, i], color=c, lw=1.0, ls=":", label="q desired (IK)")
        ax.axhline(lo[i], color=c, ls="--", lw=0.8)
        ax.axhline(hi[i], color=c, ls="--", lw=0.8, label="limits")
        ax.set_ylabel(f"{_JOINT_LABELS[i]}\n[deg]", fontsize=8)
        ax.grid(alpha=0.3)
        _phase_lines(ax, scenario)
    axes[0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1].set_xlabel("t [s]")
    _title(fig, "Joint angles", result, scenario)
    _tight(fig)
    return fig


def fig_gaze_point(result: Any, scenario: Any = None, reuse: Any = None) -> Any:
    """Gaze point vs target, per coordinate (paper Fig. 10)."""
    disp = Display(scenario)
    t = np.asarray(result.t)
    tgt = disp.convert(np.asarray(result.target))
    gp = disp.convert(np.asarray(result.gaze_point))
    fig, axes = _subplots(reuse, 3, 1, figsize=(8, 6.5), sharex=True)
    for k, ax in enumerate(axes):
        ax.plot(t, tgt[:, k], color="tab:red", lw=1.6, label="target")
        ax.plot(t, gp[:, k], color="tab:blue", lw=1.0, ls="--", label="gaze point")
        ax.set_ylabel(disp.label("xyz"[k]))
        ax.grid(alpha=0.3)
        _phase_lines(ax, scenario)
    axes[0].legend(loc="best", fontsize=7)
    axes[-1].set_xlabel("t [s]")
    _title(fig, f"Gaze point and target ({disp.frame})", result, scenario)
    _tight(fig)
    return fig


def fig_gaze_point_error(result: Any, scenario: Any = None, reuse: Any = None) -> Any:
    """Gaze point minus target per coordinate and its norm (paper Fig. 11), and the gaze error angle
    on a log scale (to show the steady state)."""
    disp = Display(scenario)
    t = np.asarray(result.t)
    err = disp.vector(np.asarray(result.gaze_point) - np.asarray(result.target))
    fig, (a1, a2) = _subplots(reuse, 2, 1, figsize=(8, 6), sharex=True)
    for k in range(3):
        a1.plot(t, err[:, k], lw=1.0, label="xyz"[k])
    a1.plot(t, np.linalg.norm(err, axis=1), color="k", lw=1.4, label="norm")
    a1.set_ylabel(f"gaze point − target [{disp.unit}]")
    a1.legend(loc="best", fontsize=7, ncol=4)
    a1.grid(alpha=0.3)
    ge = np.degrees(np.asarray(result.gaze_error))
    a2.semilogy(t, np.maximum(ge, 1e-6), color="k", lw=1.2, label="gaze error")
    a2.semilogy(t, np.maximum(np.degrees(np.asarray(result.face_error)), 1e-6), color="tab:gray", lw=1.0,
                ls="--", label="face error")
    a2.axhline(0.5, color="tab:green", lw=0.8, ls="--", label="0.5°")
    a2.axhline(10.0, color="tab:orange", lw=0.8, ls="--", label="10°")
    a2.set_ylim(1e-4, 200)
    _log_y(a2)
    a2.set_ylabel("angle to target [deg]")
    a2.set_xlabel("t [s]")
    a2.legend(loc="best", fontsize=7, ncol=4)
    a2.grid(alpha=0.3, which="both")
    for ax in (a1, a2):
        _phase_lines(ax, scenario)
    _title(fig, "Gaze error", result, scenario)
    _tight(fig)
    return fig


def fig_spherical(result: Any, model: HeadModel, scenario: Any = None, reuse: Any = None) -> Any:
    """Gaze direction in spherical angles vs the target's, from the eye (paper Figs. 12-13)."""
    t = np.asarray(result.t)
    a = {k: np.degrees(v) for k, v in gaze_angles(model, result).items()}
    fig, axes = _subplots(reuse, 2, 2, figsize=(10, 6), sharex=True)
    for col, name in enumerate(("azimuth", "elevation")):
        ax = axes[0, col]
        ax.plot(t, a[f"target_{name}"], color="tab:red", lw=1.6, label="target")
        ax.plot(t, a[f"gaze_{name}"], color="tab:blue", lw=1.0, ls="--", label="gaze")
        ax.set_ylabel(f"{name} [deg]")
        ax.legend(loc="best", fontsize=7)
        d = a[f"gaze_{name}"] - a[f"target_{name}"]
        if name == "azimuth":
            d = (d + 180.0) % 360.0 - 180.0
        axes[1, col].plot(t, d, color="k", lw=1.0)
        axes[1, col].set_ylabel(f"{name} error [deg]")
        axes[1, col].set_xlabel("t [s]")
        for ax_ in (ax, axes[1, col]):
            ax_.grid(alpha=0.3)
            _phase_lines(ax_, scenario)
    _title(fig, "Gaze direction (azimuth: + to the robot's left; elevation: + up)", result, scenario)
    _tight(fig)
    return fig


def fig_torques(result: Any, model: HeadModel, scenario: Any = None, reuse: Any = None) -> Any:
    """Joint torques with their limits (dashed), and the sliding variables S."""
    t = np.asarray(result.t)
    tau = np.asarray(result.tau)
    S = np.asarray(result.S)
    lim = np.asarray(model.effort_limit)
    fig, axes = _subplots(reuse, 2, 2, figsize=(10, 6), sharex=True)
    for col, (grp, title) in enumerate(((range(0, 3), "neck"), (range(3, 5), "eyes"))):
        for i in grp:
            axes[0, col].plot(t, tau[:, i], color=f"C{i}", lw=1.0, label=_JOINT_LABELS[i])
            axes[1, col].plot(t, S[:, i], color=f"C{i}", lw=1.0, label=_JOINT_LABELS[i])
        top = max(lim[i] for i in grp)
        peak = float(np.nanmax(np.abs(tau[:, list(grp)]))) if tau.size else 0.0
        if peak > 0.3 * top:
            for s in (-1, 1):
                axes[0, col].axhline(s * top, color="0.4", ls="--", lw=0.8)
        axes[0, col].set_title(f"{title}: torque" + ("" if peak > 0.3 * top else f" (limit ±{top:g} N m off scale)"),
                               fontsize=9)
        axes[0, col].set_ylabel("τ [N m]")
        axes[1, col].set_title(f"{title}: sliding variable S", fontsize=9)
        axes[1, col].set_ylabel("S [rad/s]")
        axes[1, col].set_xlabel("t [s]")
        for r in range(2):
            axes[r, col].legend(loc="best", fontsize=7)
            axes[r, col].grid(alpha=0.3)
            _phase_lines(axes[r, col], scenario)
    _title(fig, "Torques and sliding variables", result, scenario)
    _tight(fig)
    return fig


#: The figures whose maker can draw again on a figure it made before (the 2-D grids): name ->
#: maker(result, model, scenario, reuse=None). The 3-D view is made anew each time: a drawn 3-D
#: axes keeps where its last draw put its tick labels, and tight_layout measures those, so a reused
#: one would be laid out otherwise than a new one (tried; the files differed).
REUSABLE: Dict[str, Callable[..., Any]] = {
    "joints": fig_joints,
    "gaze_point": lambda r, m, s, reuse=None: fig_gaze_point(r, s, reuse),
    "gaze_point_error": lambda r, m, s, reuse=None: fig_gaze_point_error(r, s, reuse),
    "gaze_direction": fig_spherical,
    "torques": fig_torques,
}

#: Figure name -> builder(result, model, scenario).
FIGURES: Dict[str, Callable[[Any, HeadModel, Any], Any]] = {"3d": lambda r, m, s: fig_3d(r, m, s), **REUSABLE}


def _save(fig: Any, out: Path, name: str, formats: Sequence[str], dpi: int, close: bool = True) -> List[Path]:
    """Save ``fig`` as ``out/name.<format>`` for each format, close it (unless ``close`` is False,
    and then only on an error); the files.

    PNG and SVG together come from one draw (:func:`gazectl.report._both.save_png_svg`) where the
    figure allows it, else from one ``savefig`` each. Long lines are saved as they are: matplotlib
    simplifies every path of 128 vertices or more as it draws it (``path.simplify``, 1/9 px), 2-D
    and 3-D; tests/python/test_report.py bounds the saved SVG's deviation from the data."""
    import matplotlib

    from ._both import save_png_svg

    plt = _plt()
    paths = {fmt: out / f"{name}.{fmt}" for fmt in formats}
    try:
        # a fixed salt: the SVG's element ids, hence the files, are the same on every rerun
        with matplotlib.rc_context({"svg.hashsalt": f"gazectl-{name}"}):
            rest = list(paths)
            if "png" in paths and "svg" in paths and abs(float(fig.dpi) - dpi) < 1e-9 and save_png_svg(
                    fig, paths["png"], paths["svg"], _metadata("png"), _metadata("svg"),
                    _pil_kwargs("png")["pil_kwargs"]):
                rest = [f for f in rest if f not in ("png", "svg")]
            for fmt in rest:
                fig.savefig(paths[fmt], dpi=dpi, metadata=_metadata(fmt), **_pil_kwargs(fmt))
    except BaseException:
        plt.close(fig)
        raise
    if close:
        plt.close(fig)
    return list(paths.values())


#: Each figure's time, relative (CPU time of the paper's figures, one process): the worker pool runs
#: the longest first, so that its workers finish together.
FIGURE_COST: Dict[str, float] = {"torques": 1.35, "joints": 1.1, "gaze_point_error": 1.05, "gaze_direction": 1.0,
                                 "3d": 1.0, "gaze_point": 0.75}


def _draw(make: Callable[[], Any], out: Path, name: str, formats: Sequence[str], dpi: int,
          close: bool = True) -> Tuple[Any, List[Path]]:
    """Make a figure with ``make()`` and save it into ``out`` (see :func:`_save`); the figure (closed
    unless ``close`` is False) and the files."""
    import matplotlib

    out.mkdir(parents=True, exist_ok=True)
    # The figure at the PNG's dpi: the layout and the PNG then use one Agg renderer, whose text
    # metrics (most of a figure's cost) are measured once instead of twice.
    with matplotlib.rc_context({"figure.dpi": dpi}):
        fig = make()
    return fig, _save(fig, out, name, formats, dpi, close)


def _jobs(makers: Dict[str, Callable[[], Any]], out_dir: Path, formats: Sequence[str], dpi: int) -> List[Job]:
    """One job per figure maker: draw the figure into ``out_dir/<name>.<format>``; the files."""
    out = Path(out_dir)

    def job(name: str, make: Callable[[], Any]) -> Job:
        def run() -> List[Path]:
            return _draw(make, out, name, formats, dpi)[1]
        run.cost = FIGURE_COST.get(name, 1.0)  # type: ignore[attr-defined]
        return run

    return [job(n, m) for n, m in makers.items()]


def _chosen(names: Optional[Sequence[str]]) -> List[str]:
    """The figure names asked for (None: all of :data:`FIGURES`), checked."""
    chosen = list(FIGURES) if names is None else list(names)
    unknown = [n for n in chosen if n not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figures {unknown}; available: {list(FIGURES)}")
    return chosen

def _run(jobs_list: List[Job], jobs: Optional[int]) -> List[Path]:
    from ._pool import run_jobs

    _plt()  # import matplotlib once, before any worker is forked
    return [f for fs in run_jobs(jobs_list, jobs) for f in fs]


def figure_jobs(result: Any, model: HeadModel, out_dir: Path, scenario: Any = None,
                formats: Sequence[str] = ("png", "svg"), names: Optional[Sequence[str]] = None,
                dpi: int = 110) -> List[Job]:
    """One job per figure (default: all of :data:`FIGURES`): a callable that draws it into
    ``out_dir`` as ``<name>.<format>`` and returns the files written."""
    return _jobs({n: (lambda n=n: FIGURES[n](result, model, scenario)) for n in _chosen(names)}, out_dir, formats, dpi)


#: A figure drawn again on a reused one takes about this fraction of a new one's time (the paper's
#: runs, one process); it weighs the jobs of :func:`run_figure_jobs` for the pool's ordering.
REUSED_COST: float = 0.7


def run_figure_jobs(runs: Sequence[Tuple[Any, HeadModel, Any, Path]], formats: Sequence[str] = ("png", "svg"),
                    names: Optional[Sequence[str]] = None, dpi: int = 110) -> List[Job]:
    """The figures of several runs, each given as (result, model, scenario, figure folder), as jobs:
    one job per figure of :data:`REUSABLE`, which draws it for every run in turn on one figure
    (emptied between runs by :func:`_empty`), and one job per run and other figure. They write
    the files :func:`figure_jobs` writes for each run; a job returns the files it wrote."""
    jobs: List[Job] = []
    for name in _chosen(names):
        if name not in REUSABLE or len(runs) < 2:
            for result, model, scenario, out in runs:
                jobs += figure_jobs(result, model, out, scenario, formats, [name], dpi)
            continue

        def run(name: str = name) -> List[Path]:
            fig, files = None, []
            try:
                for result, model, scenario, out in runs:
                    fig, written = _draw(lambda: REUSABLE[name](result, model, scenario, reuse=fig), Path(out),
                                         name, formats, dpi, close=False)
                    files += written
            finally:
                if fig is not None:
                    _plt().close(fig)
            return files
        run.cost = FIGURE_COST.get(name, 1.0) * (1.0 + REUSED_COST * (len(runs) - 1))  # type: ignore[attr-defined]
        jobs.append(run)
    return jobs


def save_figures(result: Any, model: HeadModel, out_dir: Path, scenario: Any = None,
                 formats: Sequence[str] = ("png", "svg"), names: Optional[Sequence[str]] = None,
                 dpi: int = 110, jobs: Optional[int] = 1) -> List[Path]:
    """Draw the figures (default: all of :data:`FIGURES`) into ``out_dir`` as ``<name>.<format>``,
    on ``jobs`` worker processes (None: every CPU; see :mod:`gazectl.report._pool`). Returns the
    files written."""
    return _run(figure_jobs(result, model, out_dir, scenario, formats, names, dpi), jobs)


#: zlib level of the PNGs: on the paper's 30 figures, 2 takes half the time of 3 and 40 % of
#: the default (6)'s, for files 2 % and 5 % larger; the pixels are the same.
PNG_COMPRESS_LEVEL: int = 2


def _pil_kwargs(fmt: str) -> Dict[str, Any]:
    return {"pil_kwargs": {"compress_level": PNG_COMPRESS_LEVEL}} if fmt == "png" else {}


def _metadata(fmt: str) -> Optional[Dict[str, Any]]:
    # No dates in SVGs: reruns give identical files.
    return {"Date": None} if fmt == "svg" else None


# ---- both eyes: the stereo runs ------------------------------------------------------------------

_STEREO_LABELS = ("neck pitch", "neck roll", "neck yaw", "eye tilt", "version", "vergence")


def fig_stereo_joints(result: Any, scenario: Any = None) -> Any:
    """The 6 stereo joints vs time [deg]: measured, reference and the limits."""
    plt = _plt()
    fig, axes = plt.subplots(3, 2, figsize=(10, 8), sharex=True)
    for i, ax in enumerate(axes.T.ravel()):
        ax.plot(result.t, np.degrees(result.q[:, i]), label="measured")
        ax.plot(result.t, np.degrees(result.q_des[:, i]), "--", lw=1, label="reference")
        for lim in (result.lower[i], result.upper[i]):
            ax.axhline(np.degrees(lim), color="r", lw=0.8, ls="-.")
        _phase_lines(ax, scenario)
        ax.set_ylabel(f"{_STEREO_LABELS[i]} [deg]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("Stereo joints (red: limits)")
    _tight(fig)
    return fig


def fig_stereo_gaze_errors(result: Any, scenario: Any = None) -> Any:
    """Both eyes' gaze errors [deg], log scale."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 4))
    tiny = 1e-9
    ax.semilogy(result.t, np.maximum(np.degrees(result.gaze_error_right), tiny), label="right eye")
    ax.semilogy(result.t, np.maximum(np.degrees(result.gaze_error_left), tiny), "--", label="left eye")
    _log_y(ax)
    ax.axhline(0.5, color="k", lw=0.8, ls=":", label="0.5 deg")
    _phase_lines(ax, scenario)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("gaze error [deg]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="best", fontsize=8)
    _tight(fig)
    return fig


def fig_stereo_vergence(result: Any, scenario: Any = None) -> Any:
    """The vergence joint vs the target's geometric vergence 2 atan(b/d) [deg]."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(result.t, np.degrees(result.vergence), label="vergence (measured)")
    ax.plot(result.t, np.degrees(result.q_des[:, 5]), "--", lw=1, label="vergence reference")
    ax.plot(result.t, np.degrees(result.target_vergence), ":", label="target 2 atan(b/d)")
    ax.axhline(np.degrees(result.upper[5]), color="r", lw=0.8, ls="-.", label="vergence limit")
    _phase_lines(ax, scenario)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("vergence [deg]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    _tight(fig)
    return fig


def fig_stereo_fixation_error(result: Any, scenario: Any = None) -> Any:
    """|fixation point - target| [mm], log scale, with the too-close ticks marked."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.semilogy(result.t, np.maximum(1e3 * np.asarray(result.fixation_error), 1e-9), label="fixation error")
    _log_y(ax)
    tc = np.asarray(result.ik_status) == 3
    if tc.any():
        ax.fill_between(result.t, 1e-9, 1e4, where=tc, color="orange", alpha=0.2, label="target_too_close")
    _phase_lines(ax, scenario)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("fixation error [mm]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="best", fontsize=8)
    _tight(fig)
    return fig


STEREO_FIGURES: Dict[str, Callable[..., Any]] = {
    "stereo_joints": fig_stereo_joints,
    "stereo_gaze_errors": fig_stereo_gaze_errors,
    "stereo_vergence": fig_stereo_vergence,
    "stereo_fixation_error": fig_stereo_fixation_error,
}


def stereo_figure_jobs(result: Any, out_dir: Path, scenario: Any = None, formats: Sequence[str] = ("png", "svg"),
                       dpi: int = 110) -> List[Job]:
    """One job per figure of :data:`STEREO_FIGURES` (see :func:`figure_jobs`)."""
    return _jobs({n: (lambda f=f: f(result, scenario)) for n, f in STEREO_FIGURES.items()}, out_dir, formats, dpi)


def save_stereo_figures(result: Any, out_dir: Path, scenario: Any = None, formats: Sequence[str] = ("png", "svg"),
                        dpi: int = 110, jobs: Optional[int] = 1) -> List[Path]:
    """Draw :data:`STEREO_FIGURES` into ``out_dir`` as ``<name>.<format>`` on ``jobs`` worker
    processes (None: every CPU); returns the files."""
    return _run(stereo_figure_jobs(result, out_dir, scenario, formats, dpi), jobs)


__all__ += ["figure_jobs", "stereo_figure_jobs", "STEREO_FIGURES", "save_stereo_figures", "fig_stereo_joints", "fig_stereo_gaze_errors",
            "fig_stereo_vergence", "fig_stereo_fixation_error"]
