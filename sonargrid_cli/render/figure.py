"""New figures and their PNGs: matplotlib's object-oriented ``Figure`` on the Agg canvas.

Not pyplot: no global figure manager to import (about half a second at start-up), to
register each figure with or to close, and no GUI backend to choose; the pixels are
Agg's either way. A fixed layout (:func:`place_axes`, in inches) instead of
``tight_layout`` or ``bbox_inches="tight"`` spares the extra layout passes, each about
as costly as drawing the figure.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from ..atomic import write_atomically

DPI = 110


def new_figure(width: float, height: float, dpi: float = DPI) -> Figure:
    """An empty ``width`` x ``height`` inch figure drawn by Agg."""
    fig = Figure(figsize=(width, height), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def place_axes(fig: Figure, left: float, right: float, bottom: float, top: float,
               wspace: float = 0.0, hspace: float = 0.0) -> None:
    """Fix the margins of ``fig``'s grid of subplots and the gaps between them, all in inches
    (``right`` and ``top`` are the margins on those sides)."""
    width, height = fig.get_size_inches()
    nrows, ncols = next(ax.get_subplotspec().get_gridspec().get_geometry() for ax in fig.axes
                        if ax.get_subplotspec() is not None)
    cell_w = (width - left - right - wspace * (ncols - 1)) / ncols
    cell_h = (height - bottom - top - hspace * (nrows - 1)) / nrows
    fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                        top=1 - top / height, wspace=wspace / cell_w, hspace=hspace / cell_h)


def save_figure(fig: Figure, path: str | Path, tight_layout: bool = True) -> Path:
    """Write a figure as PNG at exactly ``path`` (whatever its suffix), whole or not at all.

    ``tight_layout`` lays the figure out first (one more pass over its text): for figures
    whose layout is not fixed. The PNG is RGB at zlib level 3: the figures are opaque, so
    the alpha channel matplotlib writes carries nothing, and without it the file is no
    larger at level 3 than RGBA at level 6, in half the time.
    """
    if tight_layout:
        fig.tight_layout()
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    image = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    return write_atomically(path, lambda out: image.convert("RGB").save(out, format="png", compress_level=3))
