"""The Bayes rule (the paper's eqs. 5-6): stream the geometry table through a model, sum log-odds per cell.

``build_map`` fuses one parameter set; ``build_maps`` fuses K sets of one model in one
pass over the table (the sweep's), equal to K ``build_map`` calls; ``posterior`` reads a
map out of the summed log-odds, and ``sequential_update`` (recursive Bayes) is the
tests' oracle. The other rules have their own cell states in ``dempster.py`` and
``himm.py``; all three sit behind ``rules``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import GeometryTable, Grid
from ..models.evaluate import model_rows
from . import walk
from .bayes_kernels import bayes_update, bayes_update_many, fold_odds, read_out_many


def logit(p) -> np.ndarray:
    """log(p / (1 - p)); exactly -inf at p = 0 and +inf at p = 1, never NaN for p in [0, 1]."""
    p = np.asarray(p, dtype=np.float64)
    with np.errstate(divide="ignore"):
        return np.log(p) - np.log1p(-p)


def posterior(logodds, prior: float = 0.5, clamp: tuple[float, float] | None = None) -> np.ndarray:
    """P(O | all readings) from the summed log-odds of the readings.

    ``clamp`` (low, high) bounds the result, as OctoMap and Cartographer do; off by default.
    A log-odds of -inf gives exactly 0. Each step writes into one new array: the same
    values as ``1 / (1 + exp(-total))``, without its four temporaries (a third of the time
    on a sweep's stacks of maps).
    """
    total = np.asarray(logodds, dtype=np.float64)
    result = np.add(total, logit(prior), out=np.empty(total.shape))
    np.negative(result, out=result)
    with np.errstate(over="ignore"):
        np.exp(result, out=result)
    result += 1.0
    np.divide(1.0, result, out=result)
    if clamp is not None:
        np.clip(result, clamp[0], clamp[1], out=result)
    return result


def sequential_update(prior, p_s_occupied) -> np.ndarray:
    """One step of recursive Bayes (eq. 6 in its standard form): the test oracle."""
    prior = np.asarray(prior, dtype=np.float64)
    p = np.asarray(p_s_occupied, dtype=np.float64)
    numerator = p * prior
    denominator = numerator + (1.0 - p) * (1.0 - prior)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denominator > 0, numerator / np.where(denominator > 0, denominator, 1.0), prior)


@dataclass(frozen=True)
class EvidenceMap:
    """A built map: the posterior grid and the per-cell sample moments VSDNS needs.

    ``count``, ``total`` and ``total_sq`` are the number, sum and sum of squares of
    (P(s|O) - 0.5) over the values other than 0.5 that reached each cell.
    """

    grid: Grid
    part_logodds: np.ndarray  # (parts, n_cells): the summed log-odds of each interleaved part
    count: np.ndarray
    total: np.ndarray
    total_sq: np.ndarray

    @property
    def logodds(self) -> np.ndarray:
        """Summed log-odds of all readings, flat."""
        return self.part_logodds.sum(axis=0)

    def posterior(self, prior: float = 0.5, clamp=None) -> np.ndarray:
        """The map, shape (ny, nx), ``map[iy, ix]``."""
        return posterior(self.logodds, prior, clamp).reshape(self.grid.shape)

    def part_posterior(self, part: int, prior: float = 0.5, clamp=None) -> np.ndarray:
        """The map of the readings of firing cycles ``part, part + parts, ...`` alone."""
        return posterior(self.part_logodds[part], prior, clamp).reshape(self.grid.shape)

    @property
    def sampled_cells(self) -> int:
        """Cells that got at least one value other than 0.5."""
        return int(np.count_nonzero(self.count))

    @property
    def moments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.count, self.total, self.total_sq

    def measures(self) -> dict:
        """The rule's own measures: Bayes has none."""
        return {}


def build_map(table: GeometryTable, model, parts: int = 1, moments: bool = True) -> EvidenceMap:
    """Fuse every reading of the table under ``model`` (a ``models`` instance).

    With ``parts = 2`` the same pass also keeps the maps of the even and the odd
    firing cycles apart (two halves of the log, each with every transducer).
    ``moments=False`` skips the VSDNS sums (left zero) where they are not needed.
    """
    if parts < 1:
        raise ValueError(f"parts must be >= 1 (got {parts})")
    walked, cone, halfwidth = model_rows(table, model)
    n = table.grid.n_cells
    odds, logodds = np.ones((parts, n)), np.zeros((parts, n))
    count = np.zeros(n, dtype=np.int64)
    total = np.zeros(n)
    total_sq = np.zeros(n)
    walk.specialise(walk.walk_one, model, bayes_update)(
        model.params(), cone, halfwidth, walked.offsets, walked.cell, walked.r, walked.alpha, walked.s,
        walked.free, walked.cycle, parts, (odds, logodds, moments, count, total, total_sq))
    fold_odds(odds, logodds)
    return EvidenceMap(table.grid, logodds, count, total, total_sq)


#: Cells x sets of one batch of :func:`build_maps`: bounds its memory, whatever the grid
#: (12 float64 per cell and set: the kernel's odds and folded log-odds of two parts and
#: three moments, and the results' two parts and three moments), 96 MiB: K <= 104 sets
#: at 100 x 100 cells, 26 at 200 x 200, 6 at 400 x 400.
BATCH_CELLS = 2**20


def batch_size(n_cells: int) -> int:
    """Sets per batch on a grid of ``n_cells``: at least 1, at most BATCH_CELLS / n_cells."""
    return max(1, BATCH_CELLS // max(n_cells, 1))


@dataclass(frozen=True)
class EvidenceMaps:
    """K built maps of one model: ``EvidenceMap``'s arrays with a leading set axis."""

    grid: Grid
    part_logodds: np.ndarray  # (K, parts, n_cells)
    count: np.ndarray  # (K, n_cells), as the three below
    total: np.ndarray
    total_sq: np.ndarray

    def posteriors(self) -> np.ndarray:
        """The K maps, shape (K, ny, nx)."""
        return posterior(self.part_logodds.sum(axis=1)).reshape(-1, *self.grid.shape)

    def part_posteriors(self, part: int) -> np.ndarray:
        """The K maps of the readings of firing cycles ``part, part + parts, ...``, (K, ny, nx)."""
        return posterior(self.part_logodds[:, part]).reshape(-1, *self.grid.shape)

    @property
    def moments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The (K, cells) count, sum and sum of squares VSDNS needs."""
        return self.count, self.total, self.total_sq

    @property
    def sampled_cells(self) -> np.ndarray:
        """Per map, the cells that got at least one value other than 0.5, (K,)."""
        return np.count_nonzero(self.count, axis=1)

    def measures(self) -> dict:
        """The rule's own measures: Bayes has none."""
        return {}


def build_maps(table: GeometryTable, models, parts: int = 1, moments: bool = True) -> EvidenceMaps:
    """:func:`build_map` of each of ``models`` (one model class, any parameters), a pass per extent.

    Sets sharing a cone and a Region-1 half-width skip the same rows, so they share a
    pass over the table; the maps come back in the order of ``models``. The caller
    bounds len(models) (:func:`batch_size`): the state is len(models) x cells.
    """
    kernel, passes = walk.extent_passes(table, models, parts, "build_maps", bayes_update_many)
    n, k = table.grid.n_cells, len(models)
    out = EvidenceMaps(table.grid, np.empty((k, parts, n)), np.zeros((k, n), dtype=np.int64),
                       np.zeros((k, n)), np.zeros((k, n)))
    for params, cone, halfwidth, members, walked in passes:
        sets = len(members) * n
        kept = sets if moments else 0
        state = (np.ones(parts * sets), np.zeros(parts * sets), parts, n, moments,
                 np.zeros(kept, dtype=np.int32), np.zeros(kept), np.zeros(kept))
        kernel(params, cone, halfwidth, walked.offsets, walked.cell, walked.r, walked.alpha, walked.s,
               walked.free, walked.cycle, parts, state)
        read_out_many(state, members, out.part_logodds, out.count, out.total, out.total_sq)
    return out
