"""The figure plumbing every report shares (matplotlib, headless Agg): the lazy import, layouts
measured once and their ticks fixed, reused figures emptied between runs, the axes' common
decorations, and saving one draw as PNG and SVG (:mod:`._both`) on the worker pool (:mod:`._pool`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple
import numpy as np

from ._pool import Job

__all__ = ["Display"]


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


def _run(jobs_list: List[Job], jobs: Optional[int]) -> List[Path]:
    from ._pool import run_jobs

    _plt()  # import matplotlib once, before any worker is forked
    return [f for fs in run_jobs(jobs_list, jobs) for f in fs]


def check_formats(formats: Sequence[str]) -> Tuple[str, ...]:
    """``formats`` (file extensions, e.g. ("png", "svg")) checked against what matplotlib can write:
    at least one, no repeats, each a format of its ``savefig``; returned lower-cased. ValueError
    names the unknown ones and the formats allowed."""
    from matplotlib.backend_bases import FigureCanvasBase

    if isinstance(formats, str):
        raise TypeError(f"formats must be a sequence of names such as ('png', 'svg'), not the string {formats!r}")
    got = tuple(str(f).strip().lower().lstrip(".") for f in formats)
    allowed = sorted(FigureCanvasBase.get_supported_filetypes())
    unknown = [f for f in got if f not in allowed]
    if not got or unknown or len(set(got)) != len(got):
        why = (f"unknown figure formats {unknown}" if unknown else
               "no figure format" if not got else f"a figure format given twice in {list(got)}")
        raise ValueError(f"{why}; allowed: {', '.join(allowed)} (e.g. png,svg)")
    return got


#: zlib level of the PNGs: on the paper's 30 figures, 2 takes half the time of 3 and 40 % of
#: the default (6)'s, for files 2 % and 5 % larger; the pixels are the same.
PNG_COMPRESS_LEVEL: int = 2


def _pil_kwargs(fmt: str) -> Dict[str, Any]:
    return {"pil_kwargs": {"compress_level": PNG_COMPRESS_LEVEL}} if fmt == "png" else {}


def _metadata(fmt: str) -> Optional[Dict[str, Any]]:
    # No dates in SVGs: reruns give identical files.
    return {"Date": None} if fmt == "svg" else None


#: Each figure's time, relative (CPU time of the paper's figures, one process): the worker pool runs
#: the longest first, so that its workers finish together.
FIGURE_COST: Dict[str, float] = {"torques": 1.35, "joints": 1.1, "gaze_point_error": 1.05, "gaze_direction": 1.0,
                                 "3d": 1.0, "gaze_point": 0.75}


def _jobs(makers: Dict[str, Callable[[], Any]], out_dir: Path, formats: Sequence[str], dpi: int) -> List[Job]:
    """One job per figure maker: draw the figure into ``out_dir/<name>.<format>``; the files."""
    out = Path(out_dir)

    def job(name: str, make: Callable[[], Any]) -> Job:
        def run() -> List[Path]:
            return _draw(make, out, name, formats, dpi)[1]
        run.cost = FIGURE_COST.get(name, 1.0)  # type: ignore[attr-defined]
        return run

    return [job(n, m) for n, m in makers.items()]
