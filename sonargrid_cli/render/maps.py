"""Draw a posterior map: red occupied, blue empty, white unknown, axes in metres."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..geometry import Grid
from .figure import new_figure, save_figure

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


def save_map_png(path: str | Path, posterior: np.ndarray, grid: Grid, title: str | None = None) -> Path:
    """Save one map as a PNG at exactly ``path``."""
    fig = new_figure(6, 5.2)
    draw_map(fig.add_subplot(), posterior, grid, title)
    return save_figure(fig, path)
