"""The files of ``gazectl adopt``: ``report.json`` (every number), ``report.md`` (the tables),
``ik_check.csv`` (each IK target, its solution, status and gaze error by the FK) and the figures
(``figures/cone.png``: the reachable gaze cone; ``figures/time_to_gaze.png``: time to gaze over the
grid of directions, per plant; ``figures/margins.png``: peak torque and speed over their limits, per
joint and plant; ``figures/shifts.png``: the gaze error of every closed-loop shift)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any, Dict, List

import numpy as np

from .robot import ON_TARGET_DEG

__all__ = ["write_report"]



def _save(plt, fig, title: str, path: Path) -> Path:
    """A figure's title, layout and PNG, then closed."""
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path

def _json_default(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    raise TypeError(f"not JSON-able: {type(x).__name__}")


def _fmt(v: Any, spec: str = ".3g") -> str:
    return "n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def _cone_figure(cone: Dict[str, Any], name: str, path: Path) -> Path:
    from ..report.figure import _plt
    from matplotlib.colors import ListedColormap

    plt = _plt()
    az, el, code = np.asarray(cone["azimuth_deg"]), np.asarray(cone["elevation_deg"]), np.asarray(cone["code"])
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    cmap = ListedColormap(["#2ca02c", "#ffbf00", "#d62728"])
    ax.pcolormesh(az, el, code, cmap=cmap, vmin=-0.5, vmax=2.5, shading="nearest")
    for c, (label, color) in enumerate(zip(("ok", "limited (neck clamped)", "unreachable"), cmap.colors)):
        ax.scatter([], [], marker="s", color=color, label=f"{label}: {int(np.sum(code == c))}")
    ax.legend(loc="upper right", fontsize=7)
    ax.set_xlabel("azimuth [deg] (to the robot's left +)")
    ax.set_ylabel("elevation [deg]")
    ax.set_title(f"{name}: reachable gaze cone (targets {cone['distance_m']:g} m away)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _time_figure(loops: Dict[str, Any], name: str, path: Path) -> Path:
    from ..report.figure import _plt

    plt = _plt()
    fig, axes = plt.subplots(1, len(loops), figsize=(4.2 * len(loops), 3.4), squeeze=False)
    for ax, (plant, doc) in zip(axes[0], loops.items()):
        az = sorted({s["azimuth_deg"] for s in doc["shifts"]})
        el = sorted({s["elevation_deg"] for s in doc["shifts"]})
        T = np.full((len(el), len(az)), np.nan)
        for s in doc["shifts"]:
            if s["time_to_gaze_s"] is not None:
                T[el.index(s["elevation_deg"]), az.index(s["azimuth_deg"])] = s["time_to_gaze_s"]
        im = ax.pcolormesh(az, el, T, shading="nearest", cmap="viridis")
        for i, e in enumerate(el):
            for j, a in enumerate(az):
                ax.text(a, e, "never" if np.isnan(T[i, j]) else f"{T[i, j]:.2f}", ha="center", va="center",
                        fontsize=7, color="w" if np.isnan(T[i, j]) or T[i, j] < np.nanmean(T) else "k")
        fig.colorbar(im, ax=ax, label="time to gaze [s]")
        ax.set_title(f"{plant}", fontsize=9)
        ax.set_xlabel("azimuth [deg]")
        ax.set_ylabel("elevation [deg]")
    return _save(plt, fig, f"{name}: time to gaze (< {ON_TARGET_DEG} deg for good), from the zero posture", path)


def _margin_figure(loops: Dict[str, Any], name: str, path: Path) -> Path:
    from ..report.figure import _plt

    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.4))
    for ax, key, what in ((axes[0], "torque_margin", "peak |tau| / effort limit"),
                          (axes[1], "speed_margin", "peak |qd| / velocity limit")):
        plants = list(loops)
        joints = list(next(iter(loops.values()))[key])
        x = np.arange(len(joints))
        w = 0.8 / max(1, len(plants))
        for k, plant in enumerate(plants):
            ax.bar(x + (k - (len(plants) - 1) / 2) * w, [loops[plant][key][j] for j in joints], w, label=plant)
        ax.axhline(1.0, color="k", lw=0.8, ls=":")
        ax.set_xticks(x)
        ax.set_xticklabels(joints, rotation=30, ha="right", fontsize=7)
        ax.set_ylabel(what)
        ax.legend(fontsize=7)
    return _save(plt, fig, f"{name}: torque and speed margins over the closed-loop shifts", path)


def _shifts_figure(runs: Dict[str, list], name: str, path: Path) -> Path:
    from ..report.figure import _plt

    plt = _plt()
    fig, axes = plt.subplots(1, len(runs), figsize=(4.5 * len(runs), 3.2), squeeze=False, sharey=True)
    for ax, (plant, rs) in zip(axes[0], runs.items()):
        for _, _, r, _ in rs:
            ax.semilogy(r.t, np.maximum(np.degrees(np.asarray(r.gaze_errors)[:, 0]), 1e-9), lw=0.7)
        ax.axhline(ON_TARGET_DEG, color="k", lw=0.6, ls=":")
        ax.set_title(plant, fontsize=9)
        ax.set_xlabel("t [s]")
    axes[0][0].set_ylabel("gaze error [deg]")
    return _save(plt, fig, f"{name}: every gaze shift", path)


def _markdown(doc: Dict[str, Any], figures: bool) -> str:
    ik, cone = doc["ik"], doc["cone"]
    L = [f"# Adopting {doc['head']}", "",
         f"Robot file `{Path(doc['robot_file']).name}`, structure **{doc['kind']}**, joints "
         + ", ".join(f"`{j}`" for j in doc["joints"]) + f". Config: `{doc['config']}` (its FK equals the file's head "
         f"to {doc['config_fk_max_difference']:.3g}). Controller profile `{doc['profile']}`.", "",
         "## What was recognised", "", "```", *doc["recognition"], "```", ""]
    if doc["placeholder_limits"]:
        L += ["**Placeholder limits** (set them in `head.toml`'s `[limits.JOINT]`):", ""]
        L += [f"- `{j}`: {n}" for j, n in doc["placeholder_limits"].items()] + [""]
    L += ["## IK check", "",
          f"{ik['targets']} seeded targets (seed {ik['seed']}) in the head's field: {ik['field']}.", "",
          "| status | targets |", "|---|---|"]
    L += [f"| {k} | {v} |" for k, v in ik["counts"].items()]
    L += ["", f"Gaze error by the head's FK where the status is ok or neck_limited: max "
          f"{_fmt(ik['max_residual_rad_ok'])} rad, median {_fmt(ik['median_residual_rad_ok'])} rad "
          f"({'all' if ik['exact'] else 'NOT all'} within {ik['exact_tolerance_rad']:g} rad). "
          + ("Every solution is within the joint limits." if ik["all_within_limits"]
             else f"**{ik['outside_limits']} solutions outside the limits.**"), "",
          "## Reachable gaze cone", "",
          f"{len(cone['azimuth_deg'])} x {len(cone['elevation_deg'])} directions, azimuth "
          f"{cone['azimuth_deg'][0]:g}..{cone['azimuth_deg'][-1]:g} deg, elevation {cone['elevation_deg'][0]:g}.."
          f"{cone['elevation_deg'][-1]:g} deg, targets {cone['distance_m']:g} m away: ok {cone['counts']['ok']}, "
          f"limited {cone['counts']['limited']}, unreachable {cone['counts']['unreachable']}.", ""]
    if figures:
        L += ["![cone](figures/cone.png)", ""]
    L += ["## Closed loop", "",
          "Gaze shifts from the zero posture to targets 1.5 m away; time to gaze = the gaze error below "
          f"{ON_TARGET_DEG} deg for good.", "",
          "| plant | actuator | on target | median time to gaze [s] | max time to gaze [s] | max final error [deg] "
          "| runs with a fault |", "|---|---|---|---|---|---|---|"]
    for plant, d in doc["closed_loop"].items():
        L.append(f"| {plant} | {d['actuator']} | {d['reached']}/{d['runs']} | {_fmt(d['median_time_to_gaze_s'])} | "
                 f"{_fmt(d['max_time_to_gaze_s'])} | {_fmt(d['max_final_error_deg'])} | "
                 f"{sum(1 for x in d['shifts'] if {'fault', 'diverged'} & set(x['events']))} |")
    L += ["", "A fault (the controller's runaway guard: a joint beyond `runaway_speed` x its velocity limit) on the "
          "Pinocchio plant means the servo profile's references outrun what the torque law holds on this head; try "
          "`profile = \"tuned\"` in `head.toml`, or set the file's placeholder velocity limits.",
          "", "### Torque and speed margins (peak over every shift / the file's limit)", "",
          "| joint | " + " | ".join(f"{p} tau/effort | {p} qd/limit" for p in doc["closed_loop"]) + " |",
          "|---|" + "---|---|" * len(doc["closed_loop"])]
    for j in doc["joints"]:
        L.append(f"| {j} | " + " | ".join(f"{_fmt(d['torque_margin'][j])} | {_fmt(d['speed_margin'][j])}"
                                          for d in doc["closed_loop"].values()) + " |")
    if figures:
        L += ["", "![time to gaze](figures/time_to_gaze.png)", "", "![margins](figures/margins.png)", "",
              "![shifts](figures/shifts.png)"]
    L += ["", "Every number is in `report.json`; each IK target in `ik_check.csv`.", ""]
    return "\n".join(L)


def write_report(result: Any, ik_rows: List[list], out: Path, figures: bool = True) -> List[Path]:
    """Write report.json, report.md, ik_check.csv and (``figures``) the PNGs into ``out``."""
    doc, head = result.doc, result.head
    files: List[Path] = []
    p = out / "ik_check.csv"
    with p.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["x", "y", "z", *[f"{n}_rad" for n in head.joint_names], "status", "gaze_error_rad"])
        for r in ik_rows:
            w.writerow([repr(v) if isinstance(v, float) else v for v in r])
    files.append(p)
    if figures:
        fig = out / "figures"
        fig.mkdir(exist_ok=True)
        files += [_cone_figure(doc["cone"], head.name, fig / "cone.png"),
                  _time_figure(doc["closed_loop"], head.name, fig / "time_to_gaze.png"),
                  _margin_figure(doc["closed_loop"], head.name, fig / "margins.png"),
                  _shifts_figure(result.runs, head.name, fig / "shifts.png")]
    p = out / "report.json"
    p.write_text(json.dumps(doc, indent=2, allow_nan=False, default=_json_default) + "\n")
    files.append(p)
    p = out / "report.md"
    p.write_text(_markdown(doc, figures))
    files.append(p)
    return files
