"""Save a figure as PNG and SVG from one draw.

``savefig`` draws the whole figure once per file: every artist computes its transforms, ticks, text
layout and paths twice, once at the PNG's dpi and once at the SVG's 72 dpi, although the two
drawings differ only by a scale. :func:`save_png_svg` draws the figure once, at the PNG's dpi, into
:class:`_Both`, which passes every primitive (path, markers, path collection, text, group) to the
Agg renderer as it is and to matplotlib's SVG renderer scaled by 72/dpi. Each file is still written
by matplotlib's own renderer for its format.

* The PNG is byte for byte the one ``savefig`` writes: the Agg renderer receives exactly the calls
  of a plain draw, and its pixels go through the same ``matplotlib.image.imsave``.
* The SVG has the elements, styles and ids of ``savefig``'s, and its coordinates are the PNG's in
  points. One thing differs: a plain SVG draw lays text out with its own unhinted 72-dpi metrics,
  while this one uses the PNG's (hinted, at the PNG's dpi). Text anchors and boxes sized by text
  (legends) can differ from a plain SVG's by a fraction of a point per label. So the two files
  agree with each other; a legend placed at ``loc="best"`` is placed once, for both, where two
  plain draws may choose differently. tests/python/test_report.py bounds the differences.

What the single draw does not forward (images, rasterized or filtered artists, TeX, Gouraud
shading, quad meshes, sketched lines) raises :class:`Unsupported` as soon as it is met; the caller
then saves the figure with ``savefig``, as before.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, Optional

class Unsupported(Exception):
    """The figure needs a renderer feature the single draw does not forward."""


class _Both:
    """The renderer the figure draws into: the Agg renderer answers every query (dpi, text
    metrics, canvas size), both renderers draw. The methods below are all it forwards; any other
    ``draw_*``, and rasterizing or filtering, raises :class:`Unsupported`."""

    def __init__(self, agg: Any, svg: Any, scale: float) -> None:
        from matplotlib.transforms import Affine2D

        self._agg, self._svg, self._s = agg, svg, float(scale)
        self._S = Affine2D().scale(self._s)
        self._h_agg = float(agg.get_canvas_width_height()[1])
        self._h_svg = float(svg.height)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("draw_") or name in ("start_rasterizing", "stop_rasterizing", "start_filter",
                                                 "stop_filter"):
            raise Unsupported(f"the renderer's {name}")
        return getattr(self._agg, name)

    def _gc(self, gc: Any) -> Any:
        """A copy of ``gc`` with its clip rectangle and clip path in the SVG's points."""
        from matplotlib.backend_bases import GraphicsContextBase
        from matplotlib.transforms import Bbox, TransformedPath

        if gc.get_sketch_params() is not None:  # the jitter is drawn in device units
            raise Unsupported("sketched lines")
        g = GraphicsContextBase()
        g.copy_properties(gc)
        rect = gc.get_clip_rectangle()
        if rect is not None:
            g.set_clip_rectangle(Bbox(rect.get_points() * self._s))
        path, trans = gc.get_clip_path()
        if path is not None:
            g.set_clip_path(TransformedPath(path, trans + self._S))
        return g

    def draw_path(self, gc: Any, path: Any, transform: Any, rgbFace: Any = None) -> None:
        g = self._gc(gc)
        self._agg.draw_path(gc, path, transform, rgbFace)
        self._svg.draw_path(g, path, transform + self._S, rgbFace)

    def draw_markers(self, gc: Any, marker_path: Any, marker_trans: Any, path: Any, trans: Any,
                     rgbFace: Any = None) -> None:
        g = self._gc(gc)
        self._agg.draw_markers(gc, marker_path, marker_trans, path, trans, rgbFace)
        # the marker's size is in device units too
        self._svg.draw_markers(g, marker_path, marker_trans + self._S, path, trans + self._S, rgbFace)

    def draw_path_collection(self, gc: Any, master_transform: Any, paths: Any, all_transforms: Any,
                             offsets: Any, offset_trans: Any, facecolors: Any, edgecolors: Any,
                             linewidths: Any, linestyles: Any, antialiaseds: Any, urls: Any,
                             offset_position: Any, **kw: Any) -> None:
        g = self._gc(gc)
        self._agg.draw_path_collection(gc, master_transform, paths, all_transforms, offsets, offset_trans,
                                       facecolors, edgecolors, linewidths, linestyles, antialiaseds, urls,
                                       offset_position, **kw)
        # a path is drawn through all_transforms[i], then master_transform, then moved to its
        # offset (through offset_trans): the scale follows the last two
        self._svg.draw_path_collection(g, master_transform + self._S, paths, all_transforms, offsets,
                                       offset_trans + self._S, facecolors, edgecolors, linewidths,
                                       linestyles, antialiaseds, urls, offset_position, **kw)

    def draw_text(self, gc: Any, x: float, y: float, s: str, prop: Any, angle: float, ismath: Any = False,
                  mtext: Any = None) -> None:
        if ismath == "TeX":
            raise Unsupported("TeX text")
        g = self._gc(gc)
        self._agg.draw_text(gc, x, y, s, prop, angle, ismath=ismath, mtext=mtext)
        # both renderers take y downwards from their top edge
        self._svg.draw_text(g, x * self._s, self._h_svg - (self._h_agg - y) * self._s, s, prop, angle,
                            ismath=ismath, mtext=mtext)

    def open_group(self, s: str, gid: Optional[str] = None) -> None:
        self._svg.open_group(s, gid)

    def close_group(self, s: str) -> None:
        self._svg.close_group(s)


def save_png_svg(fig: Any, png: Path, svg: Path, png_metadata: Optional[Dict[str, Any]] = None,
                 svg_metadata: Optional[Dict[str, Any]] = None,
                 pil_kwargs: Optional[Dict[str, Any]] = None) -> bool:
    """Write ``fig`` to ``png`` (at the figure's dpi) and to ``svg`` from one draw; the arguments are
    ``savefig``'s for each file. Returns False, having written neither file, if the figure needs what
    the single draw does not forward, or has a layout engine (which ``savefig`` would run first), or
    TeX text: the caller then saves it with ``savefig``."""
    import matplotlib as mpl
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.backends.backend_svg import RendererSVG

    if mpl.rcParams["text.usetex"] or fig.get_layout_engine() is not None:
        return False
    canvas = fig.canvas
    if not isinstance(canvas, FigureCanvasAgg):
        return False
    agg = canvas.get_renderer()
    w_in, h_in = fig.get_size_inches()
    saving = getattr(canvas, "_is_saving", False)
    try:
        canvas._is_saving = True  # as during savefig: animated artists are not drawn
        agg.clear()
        with open(svg, "w", encoding="utf-8") as fh:
            r_svg = RendererSVG(w_in * 72.0, h_in * 72.0, fh, image_dpi=fig.dpi, metadata=svg_metadata)
            fig.draw(_Both(agg, r_svg, 72.0 / float(fig.dpi)))
            r_svg.finalize()
    except Unsupported:
        Path(svg).unlink(missing_ok=True)
        return False
    finally:
        canvas._is_saving = saving
    mpl.image.imsave(png, canvas.buffer_rgba(), format="png", origin="upper", dpi=fig.dpi,
                     metadata=png_metadata, pil_kwargs=pil_kwargs)
    return True
