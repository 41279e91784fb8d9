"""Figures of a closed-loop run, after the paper's Figs. 8-15 (matplotlib, headless Agg).

Each figure is saved as PNG and SVG by :func:`save_figures`. Positions are drawn in the scenario's
display frame: the paper's (millimetres, see :class:`gazectl.experiments.scenarios.PaperFrame`) for the paper
scenarios, else the model's base frame (metres). Angles are drawn in degrees.

Gaze directions in spherical angles are taken about the robot's zero pose, so they do not depend on
the frame: azimuth about the up axis from the face direction at q = 0, positive to the robot's right
(as the controller's ``look_at_angles`` and the sweeps);
elevation above the horizontal.

Needs matplotlib (imported lazily, the Agg backend forced).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..heads.model import HeadModel
from ._pool import Job
from .figure import FIGURE_COST, Display, _draw, _jobs, check_formats, _log_y, _phase_lines, _plt, _run, _subplots, _tight, _title
from .stereo_plots import (STEREO_FIGURES, fig_stereo_fixation_error, fig_stereo_gaze_errors, fig_stereo_joints,
                           fig_stereo_vergence, save_stereo_figures, stereo_figure_jobs)

__all__ = ["Display", "gaze_angles", "fig_3d", "fig_joints", "fig_gaze_point", "fig_gaze_point_error", "fig_spherical", "fig_torques", "save_figures", "FIGURES", "figure_jobs", "stereo_figure_jobs", "STEREO_FIGURES", "save_stereo_figures", "fig_stereo_joints", "fig_stereo_gaze_errors", "fig_stereo_vergence", "fig_stereo_fixation_error"]



#: The links drawn as the head's polyline (their frames' origins, from ``HeadModel.fk``).
HEAD_POLYLINE: Tuple[str, ...] = ("neck_pitch", "neck_roll", "neck_yaw", "eye_tilt", "eye_pan", "eye")


_JOINT_LABELS = ("neck pitch", "neck roll", "neck yaw", "eye tilt", "eye pan")


def _robot_axes(model: HeadModel) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(forward, right, up) unit vectors of the zero pose, base frame."""
    up = np.asarray(model.up, dtype=np.float64)
    fwd = model.fk(np.zeros(5))["head_center"][:3, 2]
    fwd = fwd - (fwd @ up) * up
    fwd = fwd / np.linalg.norm(fwd)
    return fwd, np.cross(fwd, up), up


def _eye_rays(model: HeadModel, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """The eye's origin and optical axis (N, 3) at each posture, one batch FK call."""
    T = model.fk_batch(np.asarray(q, dtype=np.float64).reshape(-1, 5), "eye")
    return T[:, :3, 3], T[:, :3, 2]


def gaze_angles(model: HeadModel, result: Any) -> Dict[str, np.ndarray]:
    """Azimuth and elevation [rad] (N,) of the gaze ray and of the eye -> target direction, about the
    zero pose (see the module doc)."""
    fwd, right, up = _robot_axes(model)
    pos, d = _eye_rays(model, np.asarray(result.q))
    v = np.asarray(result.target) - pos

    def az_el(x: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        return np.arctan2(x @ right, x @ fwd), np.arctan2(x @ up, np.hypot(x @ right, x @ fwd))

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
    _title(fig, "Gaze direction (azimuth: + to the robot's right; elevation: + up)", result, scenario)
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


def _chosen(names: Optional[Sequence[str]]) -> List[str]:
    """The figure names asked for (None: all of :data:`FIGURES`), checked."""
    chosen = list(FIGURES) if names is None else list(names)
    unknown = [n for n in chosen if n not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figures {unknown}; available: {list(FIGURES)}")
    return chosen


def figure_jobs(result: Any, model: HeadModel, out_dir: Path, scenario: Any = None,
                formats: Sequence[str] = ("png", "svg"), names: Optional[Sequence[str]] = None,
                dpi: int = 110) -> List[Job]:
    """One job per figure (default: all of :data:`FIGURES`): a callable that draws it into
    ``out_dir`` as ``<name>.<format>`` and returns the files written."""
    formats = check_formats(formats)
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
    formats = check_formats(formats)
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

