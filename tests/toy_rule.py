"""A toy fusion rule registered from outside the package: one module, batched, + one registration.

The map is the per-cell mean of the P(s|O) values the readings gave it (0.5 where none
did): a plain average, not a probability calculus, which is what makes it a toy. Its own
measure, ``toy_updates``, is the number of cell updates of the whole-log map.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

from sonargrid_cli.fusion import walk
from sonargrid_cli.fusion.rules import FusionRule


@njit(cache=True, nogil=True)
def toy_update(state, part, cells, p, n):
    """One set: a reading's values into the sums of the whole log (row 0) and of its part (row 1 + part)."""
    sums, counts = state
    for i in range(n):
        for row in (0, 1 + part):
            sums[row, cells[i]] += p[i]
            counts[row, cells[i]] += 1


@njit(cache=True, nogil=True)
def toy_update_many(state, part, cells, p, n):
    """K sets: as :func:`toy_update`, the sets innermost; a value of 0.5 is no update (as the walk skips it alone)."""
    sums, counts = state
    for i in range(n):
        for row in (0, 1 + part):
            for k in range(p.shape[1]):
                if p[i, k] != 0.5:
                    sums[k, row, cells[i]] += p[i, k]
                    counts[k, row, cells[i]] += 1


def _mean(sums, counts):
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, sums / np.maximum(counts, 1), 0.5)


@dataclass(frozen=True)
class ToyMaps:
    grid: object
    sums: np.ndarray  # (K, 1 + parts, cells)
    counts: np.ndarray

    def posteriors(self):
        return _mean(self.sums[:, 0], self.counts[:, 0]).reshape(-1, *self.grid.shape)

    def part_posteriors(self, part):
        return _mean(self.sums[:, 1 + part], self.counts[:, 1 + part]).reshape(-1, *self.grid.shape)

    moments = None

    @property
    def sampled_cells(self):
        return np.count_nonzero(self.counts[:, 0], axis=1)

    def measures(self):
        return {"toy_updates": self.counts[:, 0].sum(axis=1).astype(np.float64)}


@dataclass(frozen=True)
class ToyMap:
    maps: ToyMaps

    def posterior(self):
        return self.maps.posteriors()[0]

    def part_posterior(self, part):
        return self.maps.part_posteriors(part)[0]

    moments = None

    @property
    def sampled_cells(self):
        return int(self.maps.sampled_cells[0])

    def measures(self):
        return {name: float(v[0]) for name, v in self.maps.measures().items()}


def _arrays(table, k, parts):
    return np.zeros((k, 1 + parts, table.grid.n_cells)), np.zeros((k, 1 + parts, table.grid.n_cells), np.int64)


def build(table, model, parts, moments):
    table.check_serves(model.cone_deg, model.region1_halfwidth)
    sums, counts = _arrays(table, 1, parts)
    walk.specialise(walk.walk_one, model, toy_update)(
        model.params(), float(model.cone_deg), float(model.region1_halfwidth), table.offsets, table.cell, table.r,
        table.alpha, table.s, table.free, table.cycle, parts, (sums[0], counts[0]))
    return ToyMap(ToyMaps(table.grid, sums, counts))


def build_many(table, models, parts, moments):
    kernel, passes = walk.extent_passes(table, models, parts, "toy build_many", toy_update_many)
    sums, counts = _arrays(table, len(models), parts)
    for params, cone, halfwidth, members, rows in passes:
        s, c = _arrays(table, len(members), parts)
        kernel(params, cone, halfwidth, rows.offsets, rows.cell, rows.r, rows.alpha, rows.s, rows.free,
               rows.cycle, parts, (s, c))
        sums[members], counts[members] = s, c
    return ToyMaps(table.grid, sums, counts)


RULE = FusionRule("toy-mean", "toy: mean of P(s|O)", build, build_many,
                  measures={"toy_updates": ("float64", "toy: cell updates of map a")})
