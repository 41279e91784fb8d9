"""The reporting path: `gazectl paper` writes every figure and data file (also in parallel worker
processes, with the same bytes as in one process); the layout with ticks computed once and the
frozen ticks give the same files as matplotlib's plain tight_layout; long lines, simplified by
matplotlib as it draws them, stay within a sub-pixel tolerance of the full data in the SVG."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from helpers import seg_dist  # noqa: E402

from gazectl.report import figure, plots  # noqa: E402

PNG_DPI = 110
#: `gazectl paper` wrote 72 files before its figures were parallelised: the summary
#: (md, json), and per run (5) the time series, the metrics and 6 figures in PNG and SVG.
PAPER_FILE_COUNT = 72


def _signal(rng, n, noise=None):
    """A line with a sinusoid, a decay, a step and (by default a random level of) noise."""
    t = np.linspace(0.0, 4.0, n)
    y = np.sin(2 * np.pi * rng.uniform(0.2, 3) * t) + 0.3 * np.exp(-t / rng.uniform(0.05, 1.0))
    y += np.where(t > rng.uniform(1, 3), rng.uniform(-2, 2), 0.0)  # a step
    y += rng.normal(0.0, rng.choice([0.0, 1e-3, 3e-2]) if noise is None else noise, n)  # none, sub-pixel, visible
    return t, y


def _svg_polyline(svg: str, gid: str, height_pt: float) -> np.ndarray:
    """The vertices of the path under <g id=gid> in an SVG written by matplotlib [pt], y up."""
    m = re.search(rf'<g id="{gid}">\s*<path d="([^"]*)"', svg)
    assert m, f"no path for {gid}"
    nums = np.array(re.findall(r"[-+]?\d*\.?\d+(?:e[-+]?\d+)?", m.group(1)), dtype=float).reshape(-1, 2)
    nums[:, 1] = height_pt - nums[:, 1]
    return nums


@pytest.mark.parametrize("seed", range(4))
def test_simplified_svg_lines_stay_within_a_sub_pixel_tolerance(tmp_path, seed):
    """A long line saved through the reporting path (layout, matplotlib's simplification, SVG): the polyline in the
    SVG file, mapped back with the axes' transform, passes within half a PNG pixel of every data
    point; a smooth line (no visible noise) with far fewer vertices than the data."""
    plt = figure._plt()
    rng = np.random.default_rng(50 + seed)
    noise = [0.0, 1e-3, 3e-2, 0.0][seed]
    t, y = _signal(rng, 4001, noise)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6))
    (line,) = a1.plot(t, y, lw=1.0)
    line.set_gid("probe")
    (logl,) = a2.semilogy(t, np.exp(3 * y), lw=1.0)
    logl.set_gid("probe_log")
    figure._tight(fig)
    to_pt = 72.0 / fig.dpi  # SVG user units are points
    full = {g: l.get_transform().transform(np.column_stack(l.get_data())) * to_pt for g, l in
            (("probe", line), ("probe_log", logl))}
    height_pt = fig.get_figheight() * 72.0
    (svg_path,) = [p for p in figure._save(fig, tmp_path, "probe", ("svg",), PNG_DPI)]
    svg = svg_path.read_text()
    half_px_pt = 0.5 * 72.0 / PNG_DPI
    for gid, P in full.items():
        V = _svg_polyline(svg, gid, height_pt)
        d = seg_dist(P, V)
        assert d.max() < half_px_pt, (gid, d.max() / (72.0 / PNG_DPI), "px")
        if noise < 1e-2:
            assert V.shape[0] < P.shape[0] / 4, (gid, V.shape[0])


def _names(root: Path):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


def test_paper_writes_every_figure_and_data_file(tmp_path, capsys):
    """`gazectl paper` (two worker processes): the summary and, per run, the time series, the
    metrics and every figure in both formats -- the same names and count as before."""
    from gazectl.cli import main
    from gazectl.experiments.paper import PAPER_RUNS

    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--no-progress", "--jobs", "2"]) == 0
    expected = {"summary.md", "summary.json"}
    for key, _, _ in PAPER_RUNS:
        expected |= {f"{key}/timeseries.csv", f"{key}/metrics.json"}
        expected |= {f"{key}/figures/{n}.{fmt}" for n in plots.FIGURES for fmt in ("png", "svg")}
    assert set(_names(out)) == expected
    assert len(expected) == PAPER_FILE_COUNT
    for f in out.rglob("*"):
        if f.is_file():
            assert f.stat().st_size > 500, f
    for f in out.rglob("*.png"):
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f
    for f in out.rglob("*.svg"):
        assert f.read_text().rstrip().endswith("</svg>"), f
    assert "VOR gain" in (out / "summary.md").read_text()


def test_paper_formats(tmp_path, capsys):
    """`gazectl paper --formats`: only the formats asked for, the PNGs byte for byte those of the
    default PNG + SVG run (its single draw writes savefig's PNG), any matplotlib format (PDF); an
    unknown, empty or repeated format is refused before anything runs, with what is allowed."""
    from gazectl.cli import main
    from gazectl.experiments.paper import PAPER_RUNS, run_paper

    runs = PAPER_RUNS[:2]  # two runs: the reused figures' path as well as the one-run 3-D figure
    outs = {f: tmp_path / f.replace(",", "_") for f in ("png", "png,svg", "pdf")}
    for f, out in outs.items():
        run_paper(out, runs=runs, progress=False, jobs=1, formats=tuple(f.split(",")))
    figs = {f: [n for n in _names(out) if "/figures/" in n] for f, out in outs.items()}
    for f in outs:
        want = {f"{key}/figures/{n}.{fmt}" for key, _, _ in runs for n in plots.FIGURES for fmt in f.split(",")}
        assert set(figs[f]) == want, f
    for n in figs["png"]:
        assert (outs["png"] / n).read_bytes() == (outs["png,svg"] / n).read_bytes(), n
    for n in figs["pdf"]:
        assert (outs["pdf"] / n).read_bytes()[:5] == b"%PDF-", n
    for bad, why in (("png,bmpx", "unknown figure formats ['bmpx']"), (" , ", "no figure format"),
                     ("svg,SVG", "a figure format given twice")):
        out = tmp_path / "bad"
        assert main(["paper", "--out", str(out), "--no-progress", "--formats", bad]) == 2
        err = capsys.readouterr().err
        assert why in err and "allowed: " in err and "png" in err and "svg" in err, err
        assert not out.exists()
    with pytest.raises(ValueError, match=r"unknown figure formats \['nope'\]"):
        run_paper(tmp_path / "api", runs=runs[:1], progress=False, formats=("png", "nope"))
    assert not any((tmp_path / "api").rglob("*.*"))
    with pytest.raises(TypeError, match="not the string"):
        figure.check_formats("png")


def test_simulate_in_parallel_writes_the_same_bytes(tmp_path):
    """`gazectl simulate` with one and with two worker processes: the same files, the same CSV and
    SVG bytes (SVG ids are salted by name) and the same PNG pixels."""
    from PIL import Image

    from gazectl.cli import main

    outs = {}
    for jobs in ("1", "2"):
        outs[jobs] = tmp_path / f"j{jobs}"
        assert main(["simulate", "paper-step", "--profile", "tuned", "--duration", "1.0", "--jobs", jobs,
                     "--out", str(outs[jobs])]) == 0
    a, b = outs["1"], outs["2"]
    assert _names(a) == _names(b) and len(_names(a)) == 2 + 2 * len(plots.FIGURES)
    for name in _names(a):
        fa, fb = a / name, b / name
        if name.endswith((".csv", ".svg")):
            assert fa.read_bytes() == fb.read_bytes(), name
        elif name.endswith(".png"):
            assert np.array_equal(np.asarray(Image.open(fa)), np.asarray(Image.open(fb))), name


def test_jobs_must_be_positive(capsys):
    from gazectl.cli import main
    from gazectl.report._pool import workers_for

    with pytest.raises(SystemExit):
        main(["paper", "--jobs", "0"])
    assert "must be a whole number >= 1, got '0'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="jobs must be >= 1"):
        workers_for(0, 3)
    with pytest.raises(TypeError, match="jobs must be an int or None"):
        workers_for(1.5, 3)  # type: ignore[arg-type]
    assert workers_for(8, 3) == 3 and workers_for(None, 1) == 1


def test_simplified_3d_line_stays_within_a_sub_pixel_tolerance(tmp_path):
    """The 3-D view's lines (simplified by matplotlib after the projection): the saved SVG polyline passes
    within half a PNG pixel of every projected data point, with fewer vertices."""
    from mpl_toolkits.mplot3d import proj3d

    plt = figure._plt()
    s = np.linspace(0.0, 6 * np.pi, 4000)
    x, y, z = np.cos(s), np.sin(s), 0.05 * s
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    (line,) = ax.plot(x, y, z, lw=1.0)
    line.set_gid("probe3d")
    figure._tight(fig)
    (svg_path,) = figure._save(fig, tmp_path, "probe3d", ("svg",), PNG_DPI)
    px, py, _ = proj3d.proj_transform(x, y, z, ax.M)  # the projection of the last draw (the SVG's)
    P = ax.transData.transform(np.column_stack([px, py])) * 72.0 / fig.dpi
    V = _svg_polyline(svg_path.read_text(), "probe3d", fig.get_figheight() * 72.0)
    assert seg_dist(P, V).max() < 0.5 * 72.0 / PNG_DPI
    assert V.shape[0] < P.shape[0] / 2


def _random_figure(plt, rng):
    """A figure with what the layout measures, drawn at random: a grid of shared or independent
    axes, linear or log scales, values from 1e-6 to 1e4 (some with an offset text), long and short
    labels, titles, legends, a suptitle."""
    rows, cols = int(rng.integers(1, 4)), int(rng.integers(1, 3))
    fig, axes = plt.subplots(rows, cols, figsize=(rng.uniform(5, 10), rng.uniform(4, 8)),
                             sharex=bool(rng.integers(0, 2)), squeeze=False)
    t = np.linspace(0.0, rng.uniform(0.5, 10.0), 600)
    for ax in axes.ravel():
        scale = 10.0 ** rng.uniform(-6, 4)
        y = scale * (np.sin(rng.uniform(1, 9) * t) + rng.uniform(-2, 2)) + rng.choice([0.0, 1e3 * scale])
        if rng.random() < 0.3:
            ax.semilogy(t, np.abs(y) + 1e-3 * scale, label="log")
            if rng.random() < 0.5:
                figure._log_y(ax)
        else:
            ax.plot(t, y, label="line")
        ax.plot(t, y[::-1], ls="--", label="reversed")
        ax.set_ylabel(rng.choice(["y [m]", "angle\n[deg]", "a much longer label [rad/s]"]))
        if rng.random() < 0.5:
            ax.set_title(rng.choice(["neck", "eyes: torque"]), fontsize=9)
        ax.legend(loc=rng.choice(["best", "upper right"]), fontsize=7)
        ax.grid(alpha=0.3, which="both")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    if rng.random() < 0.7:
        fig.suptitle("a figure title", fontsize=10)
    return fig


def _saved(fig, folder: Path, layout) -> dict:
    """``fig`` laid out by ``layout`` and saved as PNG and SVG; {format: (pixels or bytes)}."""
    from PIL import Image

    layout(fig)
    folder.mkdir(parents=True, exist_ok=True)
    files = figure._save(fig, folder, "fig", ("png", "svg"), PNG_DPI)
    return {p.suffix: (np.asarray(Image.open(p)) if p.suffix == ".png" else p.read_bytes()) for p in files}


def _plain(fig):
    """matplotlib's own layout, ticks left to their locators (the reference)."""
    fig.tight_layout()
    fig.set_layout_engine(None)


@pytest.mark.parametrize("seed", range(12))
def test_layout_and_frozen_ticks_give_the_same_files_as_tight_layout(tmp_path, seed):
    """On random figures: the layout with each axis' ticks computed once, then the frozen ticks
    (figure._tight), give the same PNG pixels and SVG bytes as a plain tight_layout with the
    locators running at every draw; and the subplot parameters are the same."""
    plt = figure._plt()
    out = {}
    pars = {}
    for name, layout in (("plain", _plain), ("fast", figure._tight)):
        fig = _random_figure(plt, np.random.default_rng(1000 + seed))
        sp = fig.subplotpars
        out[name] = _saved(fig, tmp_path / name, lambda f: (layout(f), pars.__setitem__(
            name, (sp.left, sp.right, sp.bottom, sp.top, sp.wspace, sp.hspace))))
    assert pars["fast"] == pars["plain"]
    assert np.array_equal(out["fast"][".png"], out["plain"][".png"])
    assert out["fast"][".svg"] == out["plain"][".svg"]


def test_paper_figures_are_the_same_with_the_fast_layout(tmp_path, monkeypatch):
    """Every figure of a paper run (the step: 2-D grids, shared axes, log scale, 3-D view) is the
    same, pixel for pixel and byte for byte, with figure._tight as with a plain tight_layout."""
    from PIL import Image

    from gazectl.experiments.paper import controller_for, paper_head, run_scenario
    from gazectl.experiments.scenarios import builtin

    model = paper_head()
    scen = builtin("paper-step", model)
    run = run_scenario(scen, model, controller_for("tuned"), profile="tuned", duration=2.5, figures=False)
    dirs = {}
    for name in ("fast", "plain"):
        if name == "plain":
            monkeypatch.setattr(plots, "_tight", _plain)
        dirs[name] = tmp_path / name
        plots.save_figures(run.result, model, dirs[name], scen, jobs=1)
    names = _names(dirs["fast"])
    assert names == _names(dirs["plain"]) and len(names) == 2 * len(plots.FIGURES)
    for n in names:
        a, b = dirs["fast"] / n, dirs["plain"] / n
        if n.endswith(".png"):
            assert np.array_equal(np.asarray(Image.open(a)), np.asarray(Image.open(b))), n
        else:
            assert a.read_bytes() == b.read_bytes(), n


@pytest.mark.parametrize("order", [(0, 1, 2), (2, 0, 1)])
def test_reused_figures_are_the_same_files_as_new_ones(tmp_path, order):
    """Each 2-D figure drawn for three runs in turn on one reused figure (plots.run_figure_jobs, as
    `gazectl paper` draws them) gives the same PNG and SVG bytes as a new figure per run
    (plots.save_figures), whatever the runs' order: runs with other scenarios, phases, profiles
    and limits (log scale, fixed limits, colour cycle, legends, titles all drawn anew)."""
    from gazectl.experiments.paper import controller_for, paper_head, run_scenario
    from gazectl.experiments.scenarios import builtin

    model = paper_head()
    runs = []
    for k, (scen_name, profile, duration) in enumerate((("paper-step", "tuned", 2.5), ("paper-moving", "paper", 3.0),
                                                       ("paper-circle", "paper", 1.5))):
        scen = builtin(scen_name, model)
        run = run_scenario(scen, model, controller_for(profile), profile=profile, duration=duration, figures=False)
        runs.append((run.result, model, scen, tmp_path / "reused" / f"run{k}"))
    runs = [runs[i] for i in order]
    names = list(plots.REUSABLE)
    written = [f for job in plots.run_figure_jobs(runs, names=names) for f in job()]
    assert len(written) == 2 * len(names) * len(runs)
    for result, m, scen, out in runs:
        fresh = tmp_path / "new" / out.name
        plots.save_figures(result, m, fresh, scen, names=names, jobs=1)
        assert _names(out) == _names(fresh) and len(_names(out)) == 2 * len(names)
        for n in _names(out):
            assert (out / n).read_bytes() == (fresh / n).read_bytes(), (out.name, n)


def test_a_figure_is_reused_only_by_the_maker_that_made_it():
    """_subplots refuses a figure made with other arguments (another maker's grid)."""
    fig, _ = figure._subplots(None, 2, 1, figsize=(8, 6), sharex=True)
    with pytest.raises(ValueError, match="not made as subplots"):
        figure._subplots(fig, 3, 1, figsize=(8, 6.5), sharex=True)
    figure._plt().close(fig)


def test_power_of_ten_labels():
    """The log axes' labels: 10 with the exponent in superscript at every power of ten from 1e-15
    to 1e15 (read back to the value), the value itself elsewhere."""
    back = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")
    for k in range(-15, 16):
        s = figure._power_of_ten_label(10.0 ** k)
        assert s.startswith("10") and float(f"1e{s[2:].translate(back)}") == 10.0 ** k, (k, s)
    rng = np.random.default_rng(3)
    for v in 10.0 ** rng.uniform(-8, 8, 50) * rng.uniform(1.5, 9.5, 50):
        assert figure._power_of_ten_label(v) == f"{v:g}"
    assert figure._power_of_ten_label(0.0) == "0" and figure._power_of_ten_label(-10.0) == "-10"
