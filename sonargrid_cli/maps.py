"""One map for one parameter set: stream the geometry table through a model and fuse."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fusion import posterior
from .geometry import GeometryTable, Grid
from .kernels import accumulate_map


@dataclass(frozen=True)
class EvidenceMap:
    """A built map: the posterior grid and the per-cell sample moments VSDNS needs.

    ``count``, ``total`` and ``total_sq`` are the number, sum and sum of squares of
    (P(s|O) - 0.5) over the values other than 0.5 that reached each cell.
    """

    grid: Grid
    logodds: np.ndarray
    count: np.ndarray
    total: np.ndarray
    total_sq: np.ndarray

    def posterior(self, prior: float = 0.5, clamp=None) -> np.ndarray:
        """The map, shape (ny, nx), ``map[iy, ix]``."""
        return posterior(self.logodds, prior, clamp).reshape(self.grid.shape)


def build_map(table: GeometryTable, model, first: int = 0, step: int = 1) -> EvidenceMap:
    """Fuse the table's readings ``first, first + step, ...`` under ``model`` (a ``models`` instance).

    The defaults take every reading; ``(0, 2)`` and ``(1, 2)`` give the even and odd halves.
    """
    if first < 0 or step < 1:
        raise ValueError(f"need first >= 0 and step >= 1 (got {first}, {step})")
    table.check_serves(model.cone_deg, model.region1_halfwidth)
    n = table.grid.n_cells
    logodds = np.zeros(n)
    count = np.zeros(n, dtype=np.int64)
    total = np.zeros(n)
    total_sq = np.zeros(n)
    accumulate_map(model.code, model.params(), float(model.cone_deg), float(model.region1_halfwidth),
                   table.offsets, table.cell, table.r, table.alpha, table.s, table.free,
                   first, step, logodds, count, total, total_sq)
    return EvidenceMap(table.grid, logodds, count, total, total_sq)
