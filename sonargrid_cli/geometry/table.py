"""The reading/cell table: every (cell, r, alpha) that any cone of a sweep could touch, built once.

One map for one parameter set streams over it (see ``fusion.bayes.build_map``); rows of each
reading are sorted by alpha, so a cone of P5 degrees is a prefix of that reading's
rows. Saved as plain ``.npy`` files it can be memory-mapped and shared by worker
processes without pickling.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, ParameterError
from .cone import build_cone_table
from .grid import Grid
from .poses import Readings

ARRAYS = ("offsets", "cell", "r", "alpha", "s", "free", "cycle", "x", "y", "heading")
MAX_RANGE_POLICIES = ("drop", "free")


@dataclass(frozen=True)
class GeometryTable:
    """Rows of (cell, r, alpha) per reading, with each reading's range ``s`` (cells).

    ``offsets[k]:offsets[k + 1]`` are reading k's rows. ``free[k]`` marks a max-range
    reading kept as empty-space evidence (policy ``free``); ``cycle[k]`` is its firing
    cycle in the log (for the maps of even and odd cycles). ``x``, ``y`` and ``heading``
    are each reading's sensor pose (cells from the grid's lower-left corner, radians):
    a model with its own raster (MRPT's, ``models/mrpt_raster.py``) draws its cells from
    them, where the rows' cell-centre geometry cannot say which cells it fills.
    ``max_cone_deg`` and ``max_region1`` (cells) bound the models this table can serve.
    """

    grid: Grid
    max_cone_deg: float
    max_region1: float
    offsets: np.ndarray
    cell: np.ndarray
    r: np.ndarray
    alpha: np.ndarray
    s: np.ndarray
    free: np.ndarray
    cycle: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray

    @property
    def n_readings(self) -> int:
        return self.s.size

    @property
    def n_rows(self) -> int:
        return self.cell.size

    @property
    def nbytes(self) -> int:
        return sum(getattr(self, name).nbytes for name in ARRAYS)

    def check_serves(self, cone_deg: float, region1: float) -> None:
        """Refuse a model whose cone or Region 1 reaches beyond what the table holds."""
        if cone_deg > self.max_cone_deg + 1e-12:
            raise ParameterError(f"cone of {cone_deg:g} degrees is wider than the table's "
                                 f"{self.max_cone_deg:g}; rebuild the table")
        if region1 > self.max_region1 + 1e-12:
            raise ParameterError(f"Region 1 half-width {region1:g} cells exceeds the table's "
                                 f"{self.max_region1:g}; rebuild the table")

    def save(self, directory: str | Path) -> Path:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        from ..atomic import naming_output

        for name in ARRAYS:
            path = directory / f"{name}.npy"
            with naming_output(path):  # numpy's short write (a full disk, ulimit -f) names no file
                np.save(path, getattr(self, name))
        meta = {"grid": self.grid.to_dict(), "max_cone_deg": self.max_cone_deg,
                "max_region1": self.max_region1}
        with naming_output(directory / "table.json"):
            (directory / "table.json").write_text(json.dumps(meta, indent=1))
        return directory

    @classmethod
    def load(cls, directory: str | Path, mmap: bool = True) -> "GeometryTable":
        directory = Path(directory)
        from ..npyfile import load_npy

        try:
            meta = json.loads((directory / "table.json").read_text())
            arrays = {name: load_npy(directory / f"{name}.npy", mmap=mmap) for name in ARRAYS}
        except InputError as exc:  # a torn or foreign .npy (load_npy names it)
            raise InputError(directory, f"not a geometry table: {exc}") from None
        except (OSError, ValueError) as exc:
            raise InputError(directory, f"not a geometry table: {exc}") from None
        g = meta["grid"]
        grid = Grid(g["resolution"], g["size"][0], g["size"][1], g["origin"][0], g["origin"][1])
        return cls(grid, meta["max_cone_deg"], meta["max_region1"], **arrays)


def build_table(readings: Readings, grid: Grid, max_cone_deg: float, max_region1: float,
                max_range_policy: str = "drop") -> GeometryTable:
    """Build the table for a log's readings on a grid.

    Parameters
    ----------
    readings : Readings
        Sensor poses and ranges (``geometry.sensor_readings``).
    grid : Grid
    max_cone_deg : float
        The widest cone half-width (P5 or beta) any model to come will use.
    max_region1 : float
        The widest Region 1 half-width (P3 or tolerance), cells.
    max_range_policy : {'drop', 'free'}
        What a no-echo reading means: nothing (dropped), or empty space up to max range.
    """
    if max_range_policy not in MAX_RANGE_POLICIES:
        raise ParameterError(f"max_range_policy must be one of {MAX_RANGE_POLICIES} (got {max_range_policy!r})")
    if not 0 < max_cone_deg <= 180:
        raise ParameterError(f"max_cone_deg must lie in (0, 180] (got {max_cone_deg})")
    if not max_region1 > 0:
        raise ParameterError(f"max_region1 must be > 0 cells (got {max_region1})")
    keep = np.ones(len(readings), dtype=bool) if max_range_policy == "free" else ~readings.no_echo
    res = grid.resolution
    cx = (readings.x[keep] - grid.x0) / res
    cy = (readings.y[keep] - grid.y0) / res
    s = readings.range_m[keep] / res
    free = readings.no_echo[keep].copy()
    reach = np.where(free, s, s + max_region1)
    offsets, cell, r, alpha = build_cone_table(
        np.ascontiguousarray(cx), np.ascontiguousarray(cy),
        np.ascontiguousarray(readings.heading[keep]), np.ascontiguousarray(reach),
        float(max_cone_deg), grid.nx, grid.ny)
    return GeometryTable(grid, float(max_cone_deg), float(max_region1), offsets, cell, r, alpha,
                         np.ascontiguousarray(s), free, np.ascontiguousarray(readings.cycle[keep]),
                         np.ascontiguousarray(cx), np.ascontiguousarray(cy),
                         np.ascontiguousarray(readings.heading[keep], dtype=np.float64))
