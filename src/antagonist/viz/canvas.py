"""Making figures without pyplot, and saving them atomically with the same bytes on every run.

:func:`subplots` makes a figure with pyplot when pyplot is loaded, so that it shows as
usual (``plt.show()``, a notebook); otherwise, as in the command line, as a bare
``matplotlib.figure.Figure`` on the Agg canvas: no pyplot to import, no GUI, no figure
manager that keeps it alive until it is closed. :func:`save_figure` writes each format
atomically (a figure on the Agg canvas is drawn once per format). Matplotlib is imported
when a figure is made, not with this module. Everything here is importable from
:mod:`antagonist.viz.plotting`, its earlier home, too.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from antagonist.outputs import atomic_path

__all__ = ["LAYOUT_DECIMALS", "PNG_COMPRESS_LEVEL", "SAVE_STYLE", "VECTOR_FORMATS", "pyplot", "save_figure", "subplots"]


def pyplot():
    """matplotlib.pyplot, on the Agg backend if none was selected."""
    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


_GRID_KEYS = ("sharex", "sharey", "squeeze", "width_ratios", "height_ratios", "subplot_kw", "gridspec_kw")


def subplots(nrows: int = 1, ncols: int = 1, **kwargs):
    """``(figure, axes)`` as ``pyplot.subplots`` gives them (same arguments); pyplot's figure
    if pyplot is loaded, else a ``matplotlib.figure.Figure`` on an Agg canvas (module doc)."""
    grid = {key: kwargs.pop(key) for key in _GRID_KEYS if key in kwargs}
    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        fig = plt.figure(**kwargs)
    else:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(**kwargs)
        FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols, **grid)


#: rcParams in force while a figure is saved. ``svg.hashsalt``: matplotlib names the clip
#: paths and other shared elements of an SVG by hashing a salt, random by default, so two
#: saves of one figure would differ; a fixed salt makes them byte-identical.
#: ``svg.fonttype = "none"``: text is written as ``<text>`` elements, not as glyph paths,
#: so that labels stay editable (and searchable) in an SVG handed to a journal or an editor.
SAVE_STYLE = {"svg.hashsalt": "antagonist", "svg.fonttype": "none"}


#: Decimals (of the figure's width and height) the axes' positions are rounded to for the
#: vector formats: a ten-millionth of a pixel, far below the 6 decimals of a point an SVG shows.
LAYOUT_DECIMALS = 10

#: Formats saved with the layout rounded (see :func:`_freeze_layout`).
VECTOR_FORMATS = frozenset({"svg", "svgz", "pdf", "eps", "ps"})

#: zlib level of the PNG files (Pillow's default is 6): the same pixels; on the
#: reproduction's 27 figures level 3 encoded in 1.14 s against 1.67 s, the files 0.2 %
#: larger (level 1: 1.12 s, 4 % larger).
PNG_COMPRESS_LEVEL = 3


def _freeze_layout(fig, dpi: float, *, solved: bool = False):
    """Round the axes' positions the figure's layout engine solved at ``dpi``, and switch it off.

    The constrained layout solves for the axes' positions anew at every draw, and its
    solution varies in the last bits from process to process (with the memory layout,
    hence with ``PYTHONHASHSEED``). Those bits reach an SVG through its clip-path ids
    (hashes of the full-precision clip rectangles) and, near a rounding boundary, its
    printed coordinates; rounded and fixed, the positions are the same in every run.
    Raster images are saved before this, with the layout as solved: they do not show
    the last bits, and the rounding could move a few anti-aliased pixels of dense curves.
    ``solved``: a raster image was just saved at ``dpi``, so its draw left the solution in
    place; otherwise the layout is run here once (a draw without rendering), a sixth of
    the time of saving a figure as PNG and SVG.
    """
    if fig.get_layout_engine() is None:
        return
    if not solved:
        screen_dpi = fig.dpi
        fig.set_dpi(dpi)  # text extents, hence the layout, depend on the resolution
        try:
            fig.draw_without_rendering()
        finally:
            fig.set_dpi(screen_dpi)
    for ax in fig.axes:
        for which in ("original", "active"):
            bounds = np.round(ax.get_position(original=which == "original").bounds, LAYOUT_DECIMALS)
            ax.set_position(bounds.tolist(), which=which)
    # No layout engine at all, not "none": matplotlib's placeholder for "none" still makes
    # savefig draw the whole figure once before printing it (as it must for a live layout
    # engine): one of the four draws of a figure saved as PNG and SVG, for nothing.
    import matplotlib

    with matplotlib.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        fig.set_layout_engine(None)  # None falls back to these rcParams


_SAVE_DEFAULTS = {"savefig.facecolor": "auto", "savefig.edgecolor": "auto", "savefig.transparent": False}


def _print_png(fig, target, dpi: float, metadata: dict, pil_kwargs: dict) -> bool:
    """Write ``fig`` as PNG in one draw, as ``savefig`` would write it; False (nothing written) where it might differ.

    ``savefig`` draws a figure that has a layout engine twice: once without rendering, to
    solve the layout, and once to render it with the layout switched off. Agg's own print
    method solves the layout in the draw that renders, at the same resolution, with the
    same text extents, so the file is the same (checked byte for byte on every figure of
    the reproduction), for one draw less (of the three a figure saved as PNG and SVG
    then takes). Taken only for a figure on a bare Agg canvas (no pyplot window, no animated
    artist: ``savefig`` also draws those) with matplotlib's defaults for what ``savefig``
    adds (face and edge colour, transparency, cropping).
    """
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = fig.canvas
    plain = type(canvas) is FigureCanvasAgg and canvas.manager is None and canvas.device_pixel_ratio == 1
    rc = matplotlib.rcParams
    if not plain or rc["savefig.bbox"] is not None or any(rc[k] != v for k, v in _SAVE_DEFAULTS.items()):
        return False
    if any(artist.get_animated() for artist in fig.findobj()):
        return False
    screen_dpi = fig.dpi
    fig.dpi = dpi
    try:
        canvas.print_png(target, metadata=metadata, pil_kwargs=pil_kwargs)
    finally:
        fig.dpi = screen_dpi
    return True


def save_figure(fig, path: str | Path, *, formats=("png",), dpi: int = 150) -> list[Path]:
    """Save ``fig`` as ``path`` with each suffix in ``formats``, atomically, then close it.

    Each file is written to a temporary name and renamed into place
    (:mod:`antagonist.outputs`): a failed save (a full disk, Ctrl-C) leaves the previous
    file, if any, and no temporary file; the figure is closed either way. Metadata that
    would change between runs (creation date, software version) is left out, vector
    formats are saved after the raster ones with the layout their draw solved, rounded
    (:func:`_freeze_layout`), and :data:`SAVE_STYLE` fixes the salt of the SVG ids, so that repeated runs
    give identical files.
    """
    import matplotlib

    base = Path(path)
    written: dict[str, Path] = {}
    raster = [fmt for fmt in formats if fmt not in VECTOR_FORMATS]
    vector = [fmt for fmt in formats if fmt in VECTOR_FORMATS]
    try:
        with matplotlib.rc_context(SAVE_STYLE):
            for fmt in [*raster, *vector]:
                if vector and fmt == vector[0]:
                    _freeze_layout(fig, dpi, solved=bool(raster))
                target = base.with_suffix("." + fmt)
                meta = {"Software": None} if fmt == "png" else {"Date": None, "Creator": None} if fmt == "svg" else {}
                png = {"compress_level": PNG_COMPRESS_LEVEL}
                extra = {"pil_kwargs": png} if fmt == "png" else {}
                with atomic_path(target) as tmp:
                    if not (fmt == "png" and _print_png(fig, tmp, dpi, meta, png)):
                        fig.savefig(tmp, format=fmt, dpi=dpi, metadata=meta, **extra)
                written[fmt] = target
    finally:
        if "matplotlib.pyplot" in sys.modules:  # a figure pyplot made: let it go
            sys.modules["matplotlib.pyplot"].close(fig)
    return [written[fmt] for fmt in dict.fromkeys(formats)]
