"""Figures: maps and models drawn as the paper draws them (red occupied, blue empty)."""

from .figure import new_figure, save_figure
from .maps import MAP_CMAP, draw_map, save_map_png

__all__ = ["MAP_CMAP", "draw_map", "new_figure", "save_figure", "save_map_png"]
