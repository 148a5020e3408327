"""The map grid: resolution, size and origin, and fitting one to a log."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError

MAX_CELLS = 50_000_000  # a float64 grid of this many cells is 400 MB; a sweep holds several
MAX_COORDINATE_M = 1.0e4  # |x|, |y| of a pose or an echo end point: 10 km is no room


def _check_cells(nx, ny) -> None:
    """Refuse a grid of more than MAX_CELLS cells (``nx``, ``ny`` may be huge or infinite floats)."""
    try:
        too_large = float(nx) * float(ny) > MAX_CELLS
    except OverflowError:  # an int beyond float range
        too_large = True
    if too_large:
        raise ParameterError(f"grid of {_count(nx)} x {_count(ny)} cells is too large (at most {MAX_CELLS:,}): "
                             "use a coarser resolution or a smaller size")


def _count(value) -> str:
    """A cell count for a message: ``120,000``, or ``1e+300`` when absurd."""
    try:
        value = float(value)
    except OverflowError:
        return "more than 1e308"
    return f"{value:,.0f}" if value < 1e12 else f"{value:.3g}"


@dataclass(frozen=True)
class Grid:
    """A grid of ``nx`` x ``ny`` square cells of ``resolution`` metres, lower-left corner at (x0, y0).

    Arrays are indexed ``grid[iy, ix]``; cell (ix, iy) has its centre at
    (x0 + (ix + 0.5) * resolution, y0 + (iy + 0.5) * resolution) in the log's frame.
    """

    resolution: float
    nx: int
    ny: int
    x0: float = 0.0
    y0: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise ParameterError(f"grid resolution must be > 0 metres (got {self.resolution})")
        if int(self.nx) != self.nx or int(self.ny) != self.ny or self.nx < 1 or self.ny < 1:
            raise ParameterError(f"grid size must be positive whole numbers (got {self.nx} x {self.ny})")
        _check_cells(self.nx, self.ny)
        if not (np.isfinite(self.x0) and np.isfinite(self.y0)):
            raise ParameterError("grid origin must be finite")

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ny, self.nx)

    @property
    def n_cells(self) -> int:
        return self.nx * self.ny

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(left, right, bottom, top) in metres, as matplotlib's ``imshow`` wants it."""
        return (self.x0, self.x0 + self.nx * self.resolution, self.y0, self.y0 + self.ny * self.resolution)

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """x and y of every cell centre, each of shape (ny, nx)."""
        xs = self.x0 + (np.arange(self.nx) + 0.5) * self.resolution
        ys = self.y0 + (np.arange(self.ny) + 0.5) * self.resolution
        return np.meshgrid(xs, ys)

    def to_dict(self) -> dict:
        return {"resolution": float(self.resolution), "size": [int(self.nx), int(self.ny)],
                "origin": [float(self.x0), float(self.y0)]}


def fit_grid(points_x_m: np.ndarray, points_y_m: np.ndarray, resolution: float,
             size: tuple[int, int] | None = None, origin: tuple[float, float] | None = None,
             margin_cells: int = 2) -> Grid:
    """A grid covering the given points (poses and reading end points), with a margin.

    Given ``size`` and no ``origin``, the grid is centred on the points; given both,
    they are used as they are.

    Raises
    ------
    ParameterError
        A resolution that is not > 0, points that are not finite or beyond
        ``MAX_COORDINATE_M``, or a grid of more than ``MAX_CELLS`` cells.
    """
    if resolution is None or not (np.isfinite(resolution) and resolution > 0):
        raise ParameterError(f"grid resolution must be > 0 metres (got {resolution})")
    xs = np.asarray(points_x_m, dtype=float)
    ys = np.asarray(points_y_m, dtype=float)
    if xs.size == 0:
        lo_x = hi_x = lo_y = hi_y = 0.0
    else:
        lo_x, hi_x, lo_y, hi_y = xs.min(), xs.max(), ys.min(), ys.max()
        worst = float(np.max(np.abs([lo_x, hi_x, lo_y, hi_y])))  # NaN if any is NaN
        if not np.isfinite(worst):
            raise ParameterError("a pose or echo end point is not finite")
        if worst > MAX_COORDINATE_M:
            raise ParameterError(f"a pose or echo end point is at {worst:g} m from the origin "
                                 f"(at most {MAX_COORDINATE_M:g} m)")
    if size is None:
        with np.errstate(over="ignore"):  # a tiny resolution gives inf, refused just below
            nx_f = np.ceil((hi_x - lo_x) / resolution) + 2 * margin_cells
            ny_f = np.ceil((hi_y - lo_y) / resolution) + 2 * margin_cells
        _check_cells(max(float(nx_f), 1.0), max(float(ny_f), 1.0))  # before int(): a tiny resolution overflows
        nx, ny = max(int(nx_f), 1), max(int(ny_f), 1)
    else:
        nx, ny = int(size[0]), int(size[1])
    if origin is None:
        x0 = (lo_x + hi_x) / 2 - nx * resolution / 2
        y0 = (lo_y + hi_y) / 2 - ny * resolution / 2
    else:
        x0, y0 = float(origin[0]), float(origin[1])
    return Grid(resolution, nx, ny, x0, y0)
