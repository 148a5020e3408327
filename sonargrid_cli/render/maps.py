"""Draw a posterior map: red occupied, blue empty, white unknown, axes in metres."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

if "MPLBACKEND" not in os.environ:  # headless, unless a backend was chosen (a Jupyter kernel sets one)
    matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..atomic import write_atomically  # noqa: E402
from ..geometry import Grid  # noqa: E402

MAP_CMAP = "bwr"  # blue (0, empty) - white (0.5, unknown) - red (1, occupied)


def draw_map(ax, posterior: np.ndarray, grid: Grid, title: str | None = None, colorbar: bool = True):
    """Draw one map on a matplotlib axis; returns the image."""
    image = ax.imshow(posterior, origin="lower", extent=grid.extent, cmap=MAP_CMAP, vmin=0.0, vmax=1.0,
                      interpolation="nearest")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title, fontsize=9)
    if colorbar:
        ax.figure.colorbar(image, ax=ax, fraction=0.046, pad=0.04, label="P(occupied)")
    return image


def save_figure(fig, path: str | Path, tight_layout: bool = True, **savefig_kwargs) -> Path:
    """Write a figure as PNG at exactly ``path`` (whatever its suffix), whole or not at all, and free it."""
    try:
        if tight_layout:
            fig.tight_layout()
        return write_atomically(path, lambda out: fig.savefig(out, format="png", **savefig_kwargs))
    finally:
        plt.close(fig)


def save_map_png(path: str | Path, posterior: np.ndarray, grid: Grid, title: str | None = None) -> Path:
    """Save one map as a PNG at exactly ``path``."""
    fig, ax = plt.subplots(figsize=(6, 5.2), dpi=110)
    draw_map(ax, posterior, grid, title)
    return save_figure(fig, path)
