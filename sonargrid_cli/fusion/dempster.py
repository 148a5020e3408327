"""Dempster-Shafer fusion: per cell the masses m(O), m(E), m(U), combined by Dempster's rule.

The frame is {O, E}; a reading's value P = P(s|O) of a cell becomes a simple support
function: P > 0.5 gives m(O) = 2P - 1, P < 0.5 gives m(E) = 1 - 2P, the rest on
U = {O, E} (unknown); P = 0.5 says nothing and is skipped. Dempster's rule combines
a cell's masses with a reading's: K = mO1 mE2 + mE1 mO2 is the mass the two put on
contradictory hypotheses, and the agreeing products are renormalised by 1 - K.

Total conflict (K = 1: one side certain O, the other certain E, which only P = 1
against P = 0 can give): the rule is undefined; the cell keeps its masses, the update
still counts with K = 1 in the conflict sums, and the event is counted apart.

The map shown is the pignistic probability BetP(O) = m(O) + m(U) / 2 (Smets). The
conflict of a map is the sum of K over every cell update of it (a ground-free signal:
readings that disagree about the same cells), reported with its mean per update.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..geometry import GeometryTable, Grid
from ..models.evaluate import model_rows
from . import walk


@njit(cache=True, nogil=True)
def masses_from_p(p):
    """(m(O), m(E), m(U)) of a reading's value P(s|O) of one cell."""
    if p > 0.5:
        return 2.0 * p - 1.0, 0.0, 2.0 - 2.0 * p
    return 0.0, 1.0 - 2.0 * p, 2.0 * p


@njit(cache=True, nogil=True)
def combine(o1, e1, u1, o2, e2, u2):
    """Dempster's rule on {O, E}: ``(o, e, u, K)``; at K = 1 the first masses come back unchanged.

    The agreeing products are divided by their own sum, which is 1 - K for masses that
    sum to 1: dividing by a separately computed 1 - K would amplify any rounding in the
    masses' sum by 1 / (1 - K) at every step, and long runs of conflict would diverge.
    """
    o = o1 * o2 + o1 * u2 + u1 * o2
    e = e1 * e2 + e1 * u2 + u1 * e2
    u = u1 * u2
    norm = o + e + u
    if norm <= 0.0:
        return o1, e1, u1, 1.0
    return o / norm, e / norm, u / norm, o1 * e2 + e1 * o2


@njit(cache=True, nogil=True)
def _update(masses, conflict, updates, events, m, c, o2, e2, u2):
    o, e, u, k = combine(masses[m, c, 0], masses[m, c, 1], masses[m, c, 2], o2, e2, u2)
    masses[m, c, 0] = o
    masses[m, c, 1] = e
    masses[m, c, 2] = u
    conflict[m, c] += k
    updates[m, c] += 1
    if k == 1.0:
        events[m] += 1


@njit(cache=True, nogil=True)
def ds_update(state, part, cells, p, n):
    """One set: Dempster's rule on a reading's ``cells[:n]`` with its values ``p[:n]``, in order.

    ``state`` is ``(masses, conflict, updates, events, parts)``: row 0 of ``masses`` (rows,
    cells, 3), ``conflict`` and ``updates`` (rows, cells) and ``events`` (rows,) is the
    whole log; with ``parts > 1`` row ``1 + part`` also takes the reading (the interleaved
    parts). Rows start at (0, 0, 1).
    """
    masses, conflict, updates, events, parts = state
    for i in range(n):
        o2, e2, u2 = masses_from_p(p[i])
        _update(masses, conflict, updates, events, 0, cells[i], o2, e2, u2)
        if parts > 1:
            _update(masses, conflict, updates, events, 1 + part, cells[i], o2, e2, u2)


@njit(cache=True, nogil=True, error_model="numpy")
def ds_update_many(state, part, cells, p, n):
    """K sets: :func:`ds_update` of each set's values (``p[i]``, (K,)) on each of ``cells[:n]``.

    ``state`` is ``(mo, me, mu, k_sum, n_updates, n_events, parts, n_cells)``: the masses,
    conflict sums and update counts flat, row-major (rows, cells) with the K sets
    innermost, and the K = 1 events (rows, K). Each cell's K updates are one vector loop
    (unsigned offsets, no zero-division branch: a division whose result a select then
    discards, as for ``norm <= 0``, cannot raise). A P(s|O) of 0.5, skipped by
    :func:`ds_update`, leaves the set's state as it was (a select, not Dempster's rule with
    a vacuous mass, whose renormalisation could round). Each set gets :func:`ds_update`'s
    operations in its order: the same masses.
    """
    mo, me, mu, k_sum, n_updates, n_events, parts, n_cells = state
    n_sets = p.shape[1]
    width = np.uint64(n_sets)
    for i in range(n):
        for target in range(2 if parts > 1 else 1):
            m = 0 if target == 0 else 1 + part
            base = np.uint64((m * n_cells + cells[i]) * n_sets)
            ev = np.uint64(m * n_sets)
            for k in range(width):
                pk = p[i, k]
                active = pk != 0.5
                occupied = pk > 0.5
                o2 = 2.0 * pk - 1.0 if occupied else 0.0
                e2 = 0.0 if occupied else 1.0 - 2.0 * pk
                u2 = 2.0 - 2.0 * pk if occupied else 2.0 * pk
                o1, e1, u1 = mo[base + k], me[base + k], mu[base + k]
                o = o1 * o2 + o1 * u2 + u1 * o2
                e = e1 * e2 + e1 * u2 + u1 * e2
                u = u1 * u2
                norm = o + e + u
                defined = norm > 0.0
                kk = o1 * e2 + e1 * o2 if defined else 1.0
                keep = (pk == 0.5) | (norm <= 0.0)  # skipped, or total conflict: unchanged
                mo[base + k] = o1 if keep else o / norm
                me[base + k] = e1 if keep else e / norm
                mu[base + k] = u1 if keep else u / norm
                k_sum[base + k] += kk if active else 0.0
                n_updates[base + k] += active
                n_events[ev + k] += (pk != 0.5) & (kk == 1.0)


@njit(cache=True, nogil=True)
def ds_read_out_many(state, members, masses, conflict, updates, events):
    """After the walk: set k's arrays into row ``members[k]`` of the outputs."""
    mo, me, mu, k_sum, n_updates, n_events, parts, n_cells = state
    n_sets = members.size
    for m in range(masses.shape[1]):
        for c in range(n_cells):
            at = (m * n_cells + c) * n_sets
            for k in range(n_sets):
                masses[members[k], m, c, 0] = mo[at + k]
                masses[members[k], m, c, 1] = me[at + k]
                masses[members[k], m, c, 2] = mu[at + k]
                conflict[members[k], m, c] = k_sum[at + k]
                updates[members[k], m, c] = n_updates[at + k]
        for k in range(n_sets):
            events[members[k], m] = n_events[m * n_sets + k]


def pignistic(masses: np.ndarray) -> np.ndarray:
    """BetP(O) = m(O) + m(U) / 2 of masses (..., 3)."""
    return masses[..., 0] + masses[..., 2] / 2.0


@dataclass(frozen=True)
class DempsterMap:
    """A map fused by Dempster's rule: masses, and the conflict of every cell update.

    Row 0 of each array is the whole log, rows 1.. the interleaved parts (when parts > 1).
    ``conflict`` is the per-cell sum of K, ``updates`` the per-cell number of updates,
    ``total_conflict_events`` the number of K = 1 updates per row.
    """

    grid: Grid
    parts: int
    masses: np.ndarray
    conflict: np.ndarray
    updates: np.ndarray
    total_conflict_events: np.ndarray

    def _row(self, part: int) -> int:
        if not 0 <= part < self.parts:
            raise ValueError(f"part must lie in [0, {self.parts}) (got {part})")
        return 0 if self.parts == 1 else 1 + part

    def posterior(self) -> np.ndarray:
        """The pignistic map, shape (ny, nx); 0.5 where no reading said anything."""
        return pignistic(self.masses[0]).reshape(self.grid.shape)

    def part_posterior(self, part: int) -> np.ndarray:
        """The map of the readings of firing cycles ``part, part + parts, ...`` alone."""
        return pignistic(self.masses[self._row(part)]).reshape(self.grid.shape)

    def conflict_map(self) -> np.ndarray:
        """Per cell, the sum of K over its updates, shape (ny, nx)."""
        return self.conflict[0].reshape(self.grid.shape)

    @property
    def total_conflict(self) -> float:
        """Sum of K over every cell update of the whole-log map."""
        return float(self.conflict[0].sum())

    @property
    def mean_conflict(self) -> float:
        """Total conflict per cell update (NaN for a map no reading updated)."""
        n = int(self.updates[0].sum())
        return self.total_conflict / n if n else float("nan")

    @property
    def sampled_cells(self) -> int:
        """Cells of the whole-log map that took at least one update."""
        return int(np.count_nonzero(self.updates[0]))

    moments = None  # no per-cell sums of P(s|O) - 0.5 are kept: VSDNS is a Bayes measure here

    def measures(self) -> dict:
        """The rule's own ground-free measures: the whole-log map's conflict."""
        return {"ds_total_conflict": self.total_conflict, "ds_mean_conflict": self.mean_conflict,
                "ds_total_conflict_events": float(self.total_conflict_events[0])}


def build_ds_map(table: GeometryTable, model, parts: int = 1) -> DempsterMap:
    """Fuse every reading of the table under ``model`` by Dempster's rule, in log order."""
    if parts < 1:
        raise ValueError(f"parts must be >= 1 (got {parts})")
    walked, cone, halfwidth = model_rows(table, model)
    rows = 1 if parts == 1 else parts + 1
    n = table.grid.n_cells
    masses = np.zeros((rows, n, 3))
    masses[:, :, 2] = 1.0
    conflict = np.zeros((rows, n))
    updates = np.zeros((rows, n), dtype=np.int64)
    events = np.zeros(rows, dtype=np.int64)
    walk.specialise(walk.walk_one, model, ds_update)(
        model.params(), cone, halfwidth, walked.offsets, walked.cell, walked.r, walked.alpha, walked.s,
        walked.free, walked.cycle, parts, (masses, conflict, updates, events, parts))
    return DempsterMap(table.grid, parts, masses, conflict, updates, events)


@dataclass(frozen=True)
class DempsterMaps:
    """K Dempster-Shafer maps of one model: :class:`DempsterMap`'s arrays with a leading set axis."""

    grid: Grid
    parts: int
    masses: np.ndarray  # (K, rows, cells, 3)
    conflict: np.ndarray  # (K, rows, cells)
    updates: np.ndarray  # (K, rows, cells)
    total_conflict_events: np.ndarray  # (K, rows)

    def posteriors(self) -> np.ndarray:
        """The K pignistic maps, (K, ny, nx)."""
        return pignistic(self.masses[:, 0]).reshape(-1, *self.grid.shape)

    def part_posteriors(self, part: int) -> np.ndarray:
        """The K maps of the readings of firing cycles ``part, part + parts, ...``, (K, ny, nx)."""
        if not 0 <= part < self.parts:
            raise ValueError(f"part must lie in [0, {self.parts}) (got {part})")
        row = 0 if self.parts == 1 else 1 + part
        return pignistic(self.masses[:, row]).reshape(-1, *self.grid.shape)

    @property
    def sampled_cells(self) -> np.ndarray:
        return np.count_nonzero(self.updates[:, 0], axis=1)

    moments = None  # as DempsterMap: VSDNS is a Bayes measure here

    def measures(self) -> dict[str, np.ndarray]:
        """:meth:`DempsterMap.measures` of each map, name -> (K,) values."""
        total = self.conflict[:, 0].sum(axis=1)
        n = self.updates[:, 0].sum(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            mean = np.where(n > 0, total / np.maximum(n, 1), np.nan)
        return {"ds_total_conflict": total, "ds_mean_conflict": mean,
                "ds_total_conflict_events": self.total_conflict_events[:, 0].astype(np.float64)}


def build_ds_maps(table: GeometryTable, models, parts: int = 1) -> DempsterMaps:
    """:func:`build_ds_map` of each of ``models`` (one model class), a pass per extent."""
    kernel, passes = walk.extent_passes(table, models, parts, "build_ds_maps", ds_update_many)
    rows = 1 if parts == 1 else parts + 1
    n, k = table.grid.n_cells, len(models)
    out = DempsterMaps(table.grid, parts, np.empty((k, rows, n, 3)), np.empty((k, rows, n)),
                       np.empty((k, rows, n), dtype=np.int64), np.empty((k, rows), dtype=np.int64))
    for params, cone, halfwidth, members, walked in passes:
        size = rows * n * len(members)
        state = (np.zeros(size), np.zeros(size), np.ones(size), np.zeros(size), np.zeros(size, dtype=np.int64),
                 np.zeros(rows * len(members), dtype=np.int64), parts, n)
        kernel(params, cone, halfwidth, walked.offsets, walked.cell, walked.r, walked.alpha, walked.s,
               walked.free, walked.cycle, parts, state)
        ds_read_out_many(state, members, out.masses, out.conflict, out.updates, out.total_conflict_events)
    return out
