"""The reporting path: `gazectl paper` writes every figure and data file (also in parallel worker
processes, with the same bytes as in one process), and decimated lines stay within a sub-pixel
tolerance of the full data (checked on the polylines themselves and on the SVG written)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from gazectl.report import plots  # noqa: E402

PNG_DPI = 110
#: `gazectl paper` wrote 72 files before its figures were parallelised and decimated: the summary
#: (md, json), and per run (5) the time series, the metrics and 6 figures in PNG and SVG.
PAPER_FILE_COUNT = 72


def _seg_dist(P: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Distance of each point P (n, 2) to the polyline V (m, 2), brute force over the segments."""
    A, B = V[:-1], V[1:]
    AB = B - A
    L2 = np.einsum("ij,ij->i", AB, AB)
    AP = P[:, None, :] - A[None, :, :]
    u = np.clip(np.einsum("nmj,mj->nm", AP, AB) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    D = AP - u[..., None] * AB[None]
    return np.sqrt(np.min(np.einsum("nmj,nmj->nm", D, D), axis=1))


def _signal(rng, n, noise=None):
    """A line with a sinusoid, a decay, a step and (by default a random level of) noise."""
    t = np.linspace(0.0, 4.0, n)
    y = np.sin(2 * np.pi * rng.uniform(0.2, 3) * t) + 0.3 * np.exp(-t / rng.uniform(0.05, 1.0))
    y += np.where(t > rng.uniform(1, 3), rng.uniform(-2, 2), 0.0)  # a step
    y += rng.normal(0.0, rng.choice([0.0, 1e-3, 3e-2]) if noise is None else noise, n)  # none, sub-pixel, visible
    return t, y


@pytest.mark.parametrize("seed", range(8))
def test_decimation_keeps_every_point_within_the_tolerance(seed):
    """decimate_indices on random lines [px]: every dropped point within tol of the kept polyline
    (brute-force distance), ends and non-finite points kept, order kept, fewer points on smooth
    lines."""
    rng = np.random.default_rng(seed)
    n = 3000
    t, y = _signal(rng, n)
    xy = np.column_stack([t * 200.0, y * rng.uniform(20, 300)])  # as drawn: ~800 px wide
    gap = rng.integers(100, n - 200)
    xy[gap:gap + rng.integers(1, 50)] = np.nan  # a break in the line
    tol = rng.choice([0.05, 0.1, 0.25])
    keep = plots.decimate_indices(xy, tol)
    assert np.all(np.diff(keep) > 0)
    fin = np.all(np.isfinite(xy), axis=1)
    assert set(np.flatnonzero(~fin)) <= set(keep)
    runs = np.split(np.arange(n), np.flatnonzero(np.diff(fin.astype(int))) + 1)
    for r in runs:
        if not fin[r[0]]:
            continue
        k = np.intersect1d(keep, r)
        assert k[0] == r[0] and k[-1] == r[-1]
        d = _seg_dist(xy[r], xy[k]) if k.size > 1 else np.zeros(r.size)
        assert d.max() <= tol * (1 + 1e-9), (seed, d.max(), tol)
    assert keep.size < n


def _svg_polyline(svg: str, gid: str, height_pt: float) -> np.ndarray:
    """The vertices of the path under <g id=gid> in an SVG written by matplotlib [pt], y up."""
    m = re.search(rf'<g id="{gid}">\s*<path d="([^"]*)"', svg)
    assert m, f"no path for {gid}"
    nums = np.array(re.findall(r"[-+]?\d*\.?\d+(?:e[-+]?\d+)?", m.group(1)), dtype=float).reshape(-1, 2)
    nums[:, 1] = height_pt - nums[:, 1]
    return nums


@pytest.mark.parametrize("seed", range(4))
def test_decimated_svg_lines_stay_within_a_sub_pixel_tolerance(tmp_path, seed):
    """A long line saved through the reporting path (layout, decimation, SVG): the polyline in the
    SVG file, mapped back with the axes' transform, passes within half a PNG pixel of every data
    point; a smooth line (no visible noise) with far fewer vertices than the data."""
    plt = plots._plt()
    rng = np.random.default_rng(50 + seed)
    noise = [0.0, 1e-3, 3e-2, 0.0][seed]
    t, y = _signal(rng, 4001, noise)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6))
    (line,) = a1.plot(t, y, lw=1.0)
    line.set_gid("probe")
    (logl,) = a2.semilogy(t, np.exp(3 * y), lw=1.0)
    logl.set_gid("probe_log")
    plots._tight(fig)
    to_pt = 72.0 / fig.dpi  # SVG user units are points
    full = {g: l.get_transform().transform(np.column_stack(l.get_data())) * to_pt for g, l in
            (("probe", line), ("probe_log", logl))}
    height_pt = fig.get_figheight() * 72.0
    (svg_path,) = [p for p in plots._save(fig, tmp_path, "probe", ("svg",), PNG_DPI)]
    svg = svg_path.read_text()
    half_px_pt = 0.5 * 72.0 / PNG_DPI
    for gid, P in full.items():
        V = _svg_polyline(svg, gid, height_pt)
        d = _seg_dist(P, V)
        assert d.max() < half_px_pt, (gid, d.max() / (72.0 / PNG_DPI), "px")
        if noise < 1e-2:
            assert V.shape[0] < P.shape[0] / 4, (gid, V.shape[0])


def _names(root: Path):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


def test_paper_writes_every_figure_and_data_file(tmp_path, capsys):
    """`gazectl paper` (two worker processes): the summary and, per run, the time series, the
    metrics and every figure in both formats -- the same names and count as before."""
    from gazectl.cli import main
    from gazectl.report.paper import PAPER_RUNS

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


def test_decimated_3d_line_stays_within_a_sub_pixel_tolerance(tmp_path):
    """The 3-D view's lines (which matplotlib does not simplify): the saved SVG polyline passes
    within half a PNG pixel of every projected data point, with fewer vertices."""
    from mpl_toolkits.mplot3d import proj3d

    plt = plots._plt()
    s = np.linspace(0.0, 6 * np.pi, 4000)
    x, y, z = np.cos(s), np.sin(s), 0.05 * s
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    (line,) = ax.plot(x, y, z, lw=1.0)
    line.set_gid("probe3d")
    plots._tight(fig)
    (svg_path,) = plots._save(fig, tmp_path, "probe3d", ("svg",), PNG_DPI)
    px, py, _ = proj3d.proj_transform(x, y, z, ax.M)  # the projection of the last draw (the SVG's)
    P = ax.transData.transform(np.column_stack([px, py])) * 72.0 / fig.dpi
    V = _svg_polyline(svg_path.read_text(), "probe3d", fig.get_figheight() * 72.0)
    assert _seg_dist(P, V).max() < 0.5 * 72.0 / PNG_DPI
    assert V.shape[0] < P.shape[0] / 2
