"""Held-out prediction: a map is good if it predicts sonar readings it was not built from.

spec/metrics.md, "Held-out prediction". Two kinds of score of a map ``p`` (posterior
grid) on a set of readings it was not built from (log b's, in map a's frame; or, with
one log, the odd firing cycles' for the even cycles' map and back):

Axis samples (:func:`axis_samples`): along each reading's acoustic axis, in cell units
(sensor at ``(cx, cy)``, cell (ix, iy) the square [ix, ix + 1) x [iy, iy + 1)), the
cells the axis passes through between distance 0 and ``s - 1`` (one cell short of the
echo at range ``s``) are *free* samples, and the cell holding the point at distance ``s``
is an *occupied* one (never also a free sample of that reading). A no-echo reading
gives free samples from 0 to the maximum range under ``max_range_policy: free`` and
none under ``drop``. Cells outside the grid are no samples. A cell crossed by several
readings is a sample of each.

- ``heldout_auc``: ROC AUC of the map's probabilities, occupied samples against free
  ones, ties counted half (the Mann-Whitney statistic; :func:`roc_auc`).
- ``heldout_ll``: the class-balanced mean log-likelihood: (mean over occupied samples of
  ln p + mean over free samples of ln(1 - p)) / 2, p clipped to [1e-6, 1 - 1e-6]
  (:data:`LL_CLIP`, the map score's clip), natural log (:func:`balanced_ll`).

Forward model (Thrun 2003, "Learning occupancy grid maps with forward sensor models";
:func:`forward_bins`, :func:`forward_ll`): the cone of half-angle ``cone_deg`` is cut
into range bins one cell deep, bin k holding the grid cells whose centre lies at a
distance in [k, k + 1) from the sensor and within the cone. Per bin, ``q_k`` is the
probability that it returns the sound:

- ``independent`` (default): the cells are independent, as the map itself assumes,
  and any occupied one returns the sound: ``q_k = 1 - prod (1 - p)``;
- ``max``: the most likely cell: ``q_k = max p``;
- ``mean``: ``q_k = mean p``.

A bin with no grid cell has ``q_k = 0``. P(echo in bin k) = q_k prod_{j<k} (1 - q_j);
P(no echo) = prod over the ``ceil(R)`` bins (R the maximum range in cells) of (1 - q_j).
The reading's outcome (its echo's bin ``floor(s)``, or no echo) gets
``(1 - floor) P + floor / (ceil(R) + 1)``: a uniform floor over the ``ceil(R) + 1``
outcomes. ``forward_ll`` is the mean natural log of that per reading, over every reading
of the set (no-echo readings included whatever the max-range policy: the model predicts
them). The rule is a setting (``metrics.heldout.bin_rule``) chosen before any result,
not tuned to them.

The sample cells and the bins' cells of a set of readings depend on the geometry only,
not on the map: :class:`PredictionSet` holds them (built once per sweep, saved as
``.npy`` files and memory-mapped by the workers), so scoring a map is a gather and a
compiled pass (:func:`heldout_many`, :func:`forward_ll_many` over K maps at once).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np
from numba import njit

from ..errors import ParameterError
from ..geometry.cone import _cone_cells
from ._validate import MetricInputError, as_grid
from .ranking import LL_CLIP, balanced_ll, balanced_ll_many, roc_auc, weighted_auc_many

__all__ = [
    "BIN_RULES",
    "LL_CLIP",
    "HeldoutOptions",
    "PredictionSet",
    "axis_samples",
    "forward_bins",
    "roc_auc",
    "balanced_ll",
    "heldout_scores",
    "forward_ll",
    "heldout_many",
    "forward_ll_many",
    "weighted_auc_many",
    "balanced_ll_many",
]

#: How a forward-model bin's return probability comes from its cells' (module docstring).
BIN_RULES = ("independent", "max", "mean")
_RULE_CODE = {name: i for i, name in enumerate(BIN_RULES)}


@dataclass(frozen=True)
class HeldoutOptions:
    """The held-out measures' options (``metrics.heldout`` in a sweep config): the one place
    of their defaults.

    ``cone_deg``: the forward model's cone half-angle, degrees, in (0, 90]; ``floor``: the
    weight of the uniform floor, in (0, 1); ``bin_rule``: one of :data:`BIN_RULES`.
    """

    cone_deg: float = 12.5
    floor: float = 0.05
    bin_rule: str = "independent"

    def __post_init__(self) -> None:
        why = self.problem_of(self.cone_deg, self.floor, self.bin_rule)
        if why is not None:
            raise ParameterError(f"metrics.heldout.{why[0]}: {why[1]}")

    @staticmethod
    def problem_of(cone_deg, floor, bin_rule) -> tuple[str, str] | None:
        """The first bad option of these values as ``(key, reason)``, or None."""
        if isinstance(cone_deg, bool) or not (isinstance(cone_deg, (int, float)) and 0 < cone_deg <= 90):
            return "cone_deg", f"must be in (0, 90] degrees (got {cone_deg!r})"
        if isinstance(floor, bool) or not (isinstance(floor, (int, float)) and 0 < floor < 1):
            return "floor", f"must be in (0, 1) (got {floor!r})"
        if bin_rule not in BIN_RULES:
            return "bin_rule", f"must be one of {', '.join(BIN_RULES)} (got {bin_rule!r})"
        return None

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


# ------------------------------------------------------------------ geometry (once per sweep)

@njit(cache=True, nogil=True)
def _traverse(cx, cy, ux, uy, t_end, nx, ny, out, start):
    """The cells (flat ``iy * nx + ix``) the ray (cx, cy) + t (ux, uy), 0 <= t <= t_end, passes
    through inside the grid, in order (Amanatides and Woo), written from ``start``; their number.
    The grid is convex: the ray is followed from its entry to its exit."""
    # clip the segment to the grid box [0, nx] x [0, ny]
    t0, t1 = 0.0, t_end
    if ux == 0.0:
        if cx < 0.0 or cx >= nx:
            return 0
    else:
        a, b = (0.0 - cx) / ux, (nx - cx) / ux
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    if uy == 0.0:
        if cy < 0.0 or cy >= ny:
            return 0
    else:
        a, b = (0.0 - cy) / uy, (ny - cy) / uy
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    if t0 > t1:
        return 0
    x, y = cx + t0 * ux, cy + t0 * uy
    ix = min(max(int(math.floor(x)), 0), nx - 1)
    iy = min(max(int(math.floor(y)), 0), ny - 1)
    step_x = 1 if ux > 0 else -1
    step_y = 1 if uy > 0 else -1
    inf = math.inf
    t_max_x = ((ix + (1 if ux > 0 else 0)) - cx) / ux if ux != 0.0 else inf
    t_max_y = ((iy + (1 if uy > 0 else 0)) - cy) / uy if uy != 0.0 else inf
    dt_x = abs(1.0 / ux) if ux != 0.0 else inf
    dt_y = abs(1.0 / uy) if uy != 0.0 else inf
    n_out = 0
    while True:
        out[start + n_out] = iy * nx + ix
        n_out += 1
        if t_max_x <= t_max_y:
            if t_max_x > t1:
                break
            ix += step_x
            t_max_x += dt_x
        else:
            if t_max_y > t1:
                break
            iy += step_y
            t_max_y += dt_y
        if ix < 0 or ix >= nx or iy < 0 or iy >= ny:
            break
    return n_out


@njit(cache=True, nogil=True)
def _axis_samples(cx, cy, heading, s, no_echo, free_no_echo, max_range, nx, ny):
    n = cx.size
    offsets = np.zeros(n + 1, dtype=np.int64)
    capacity = 16
    for k in range(n):
        capacity += int(2.0 * (max_range + 2.0)) + 4
    cell = np.empty(capacity, dtype=np.int32)
    occupied = np.zeros(capacity, dtype=np.bool_)
    for k in range(n):
        a = offsets[k]
        ux, uy = math.cos(heading[k]), math.sin(heading[k])
        m = 0
        echo_cell = -1
        if no_echo[k]:
            if free_no_echo:
                m = _traverse(cx[k], cy[k], ux, uy, max_range, nx, ny, cell, a)
        else:
            ex, ey = cx[k] + s[k] * ux, cy[k] + s[k] * uy
            jx, jy = int(math.floor(ex)), int(math.floor(ey))
            if 0 <= jx < nx and 0 <= jy < ny:
                echo_cell = jy * nx + jx
            if s[k] - 1.0 > 0.0:
                m = _traverse(cx[k], cy[k], ux, uy, s[k] - 1.0, nx, ny, cell, a)
        kept = 0
        for i in range(m):  # the echo's cell is its occupied sample, not a free one
            if cell[a + i] != echo_cell:
                cell[a + kept] = cell[a + i]
                occupied[a + kept] = False
                kept += 1
        if echo_cell >= 0:
            cell[a + kept] = echo_cell
            occupied[a + kept] = True
            kept += 1
        offsets[k + 1] = a + kept
    total = offsets[n]
    return offsets, cell[:total].copy(), occupied[:total].copy()


def axis_samples(cx, cy, heading, s, no_echo, max_range: float, nx: int, ny: int,
                 max_range_policy: str = "drop") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every reading's axis samples (module docstring): ``(offsets, cell, occupied)``, reading
    k's samples being ``cell[offsets[k]:offsets[k + 1]]`` (flat ``iy * nx + ix``), its free
    ones first, in order along the axis, then its occupied one (if any).

    ``cx, cy`` sensor positions in cells from the grid's corner, ``heading`` radians, ``s``
    ranges in cells, ``no_echo`` flags, ``max_range`` in cells.
    """
    if max_range_policy not in ("drop", "free"):
        raise ParameterError(f"max_range_policy must be drop or free (got {max_range_policy!r})")
    arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in (cx, cy, heading, s)]
    return _axis_samples(*arrays, np.ascontiguousarray(no_echo, dtype=np.bool_), max_range_policy == "free",
                         float(max_range), int(nx), int(ny))


def n_range_bins(max_range: float) -> int:
    """The forward model's bins per cone: ``ceil(R)``, R the maximum range in cells (at least 1)."""
    return max(int(math.ceil(max_range - 1e-9)), 1)


@njit(cache=True, nogil=True)
def _forward_rows(cx, cy, heading, n_bins, cone_deg, nx, ny):
    """Per reading, the cone's cells with centre distance r < n_bins[k], counting-sorted by bin
    floor(r) (cells of one bin in the cone kernel's row order): offsets, cell, bin."""
    from_cone = _cone_cells  # geometry.cone's kernel: the cells whose centres lie within the reach and cone
    n = cx.size
    widest = 16
    for k in range(n):
        side = 2 * n_bins[k] + 3
        widest = max(widest, side * side)
    scratch_cell = np.empty(widest, dtype=np.int32)
    scratch_r = np.empty(widest)
    scratch_alpha = np.empty(widest)
    counts = np.zeros(int(n_bins.max()) + 2 if n else 2, dtype=np.int64)
    offsets = np.zeros(n + 1, dtype=np.int64)
    capacity = 1024
    for k in range(n):
        capacity += int(math.radians(cone_deg) * n_bins[k] * n_bins[k] + 4.0 * n_bins[k]) + 8
    cell = np.empty(capacity, dtype=np.int32)
    bins = np.empty(capacity, dtype=np.int32)
    for k in range(n):
        m = from_cone(cx[k], cy[k], heading[k], float(n_bins[k]), cone_deg, nx, ny, scratch_cell, scratch_r,
                      scratch_alpha, 0)
        nb = n_bins[k]
        counts[:nb + 1] = 0
        kept = 0
        for i in range(m):
            b = int(math.floor(scratch_r[i]))
            if b < nb:
                counts[b + 1] += 1
                kept += 1
        a = offsets[k]
        if a + kept > cell.size:
            size = max(a + kept, cell.size + cell.size // 2)
            grown_cell = np.empty(size, dtype=np.int32)
            grown_bins = np.empty(size, dtype=np.int32)
            grown_cell[:a] = cell[:a]
            grown_bins[:a] = bins[:a]
            cell, bins = grown_cell, grown_bins
        for b in range(nb):
            counts[b + 1] += counts[b]
        for i in range(m):
            b = int(math.floor(scratch_r[i]))
            if b < nb:
                j = a + counts[b]
                cell[j] = scratch_cell[i]
                bins[j] = b
                counts[b] += 1
        offsets[k + 1] = a + kept
    total = offsets[n]
    return offsets, cell[:total].copy(), bins[:total].copy()


def forward_bins(cx, cy, heading, s, no_echo, max_range: float, cone_deg: float, nx: int, ny: int):
    """The forward model's bins of every reading: ``(offsets, cell, bin, n_bins, echo)``.

    Reading k's rows ``offsets[k]:offsets[k + 1]`` are its cone's cells (centre within
    ``cone_deg`` of the axis, as ``geometry.cone`` decides it) with their bin ``floor(r)``,
    in ascending bin order; only the bins the reading's likelihood needs are kept:
    ``n_bins[k] = floor(s) + 1`` for an echo (its bin is the last), all
    :func:`n_range_bins` for a no-echo reading (``echo[k]`` False).
    """
    total_bins = n_range_bins(max_range)
    s = np.asarray(s, dtype=np.float64)
    echo = ~np.asarray(no_echo, dtype=bool)
    n_bins = np.where(echo, np.minimum(np.floor(s).astype(np.int64) + 1, total_bins), total_bins).astype(np.int32)
    offsets, cell, bins = _forward_rows(
        np.ascontiguousarray(cx, dtype=np.float64), np.ascontiguousarray(cy, dtype=np.float64),
        np.ascontiguousarray(heading, dtype=np.float64), n_bins, float(cone_deg), int(nx), int(ny))
    return offsets, cell, bins, n_bins, echo


# ------------------------------------------------------------------ the prepared sets of readings

_SET_ARRAYS = ("sample_offsets", "sample_cell", "sample_occupied", "part", "bin_offsets", "bin_cell", "bin",
               "n_bins", "echo", "weight_cells", "weights")


@dataclass(frozen=True)
class PredictionSet:
    """The readings a map is scored on, as geometry: axis samples and forward-model bins.

    Per reading k: ``part[k]`` (0 for all of log b's readings; the firing cycle's parity
    for a log's own halves), samples ``sample_offsets[k]:sample_offsets[k + 1]`` of
    ``sample_cell`` / ``sample_occupied``, forward rows ``bin_offsets[k]:bin_offsets[k + 1]``
    of ``bin_cell`` / ``bin``, ``n_bins[k]``, ``echo[k]``. ``weight_cells`` (n,) are the
    cells with a sample and ``weights`` (parts, 2, n) their occupied and free sample counts
    per part: all the AUC and log-likelihood need (:func:`heldout_many`).
    ``total_bins`` = :func:`n_range_bins`; ``cone_deg`` the bins' cone.
    """

    n_cells: int
    parts: int
    total_bins: int
    cone_deg: float
    sample_offsets: np.ndarray
    sample_cell: np.ndarray
    sample_occupied: np.ndarray
    part: np.ndarray
    bin_offsets: np.ndarray
    bin_cell: np.ndarray
    bin: np.ndarray
    n_bins: np.ndarray
    echo: np.ndarray
    weight_cells: np.ndarray
    weights: np.ndarray

    @classmethod
    def build(cls, cx, cy, heading, s, no_echo, part, parts: int, max_range: float, nx: int, ny: int,
              max_range_policy: str, cone_deg: float) -> "PredictionSet":
        """The set of readings given in cells of a grid of ``nx`` x ``ny`` (see :func:`axis_samples`)."""
        part = np.ascontiguousarray(part, dtype=np.int64)
        so, sc, occ = axis_samples(cx, cy, heading, s, no_echo, max_range, nx, ny, max_range_policy)
        bo, bc, b, nb, echo = forward_bins(cx, cy, heading, s, no_echo, max_range, cone_deg, nx, ny)
        n_cells = int(nx) * int(ny)
        sample_part = np.repeat(part, np.diff(so))
        flat = (sample_part * 2 + np.where(occ, 0, 1)) * n_cells + sc
        counts = np.bincount(flat, minlength=parts * 2 * n_cells).astype(np.float64).reshape(parts, 2, n_cells)
        used = np.flatnonzero(counts.sum(axis=(0, 1)) > 0).astype(np.int32)
        return cls(n_cells, int(parts), n_range_bins(max_range), float(cone_deg), so, sc, occ, part, bo, bc, b,
                   nb, echo, used, np.ascontiguousarray(counts[:, :, used]))

    @property
    def n_readings(self) -> int:
        return self.part.size

    def save(self, directory: str | Path) -> Path:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        for name in _SET_ARRAYS:
            np.save(directory / f"{name}.npy", getattr(self, name))
        meta = {"n_cells": self.n_cells, "parts": self.parts, "total_bins": self.total_bins,
                "cone_deg": self.cone_deg}
        (directory / "prediction.json").write_text(json.dumps(meta, indent=1))
        return directory

    @classmethod
    def load(cls, directory: str | Path, mmap: bool = True) -> "PredictionSet":
        directory = Path(directory)
        meta = json.loads((directory / "prediction.json").read_text())
        arrays = {name: np.load(directory / f"{name}.npy", mmap_mode="r" if mmap else None) for name in _SET_ARRAYS}
        return cls(meta["n_cells"], meta["parts"], meta["total_bins"], meta["cone_deg"], **arrays)

    def readings_of(self, part: int | None) -> np.ndarray:
        """Indices of the readings of ``part`` (None: all), int64."""
        return np.arange(self.n_readings) if part is None else np.flatnonzero(np.asarray(self.part) == part)


# ------------------------------------------------------------------ per map: the readable definitions

def _rows_of(offsets, readings: np.ndarray) -> np.ndarray:
    """The row indices ``offsets[k]:offsets[k + 1]`` of every reading k of ``readings``, in order."""
    offsets = np.asarray(offsets)
    starts, lengths = offsets[readings], offsets[readings + 1] - offsets[readings]
    first = np.cumsum(lengths) - lengths  # each reading's first position in the output
    return (np.repeat(starts - first, lengths) + np.arange(int(lengths.sum()))).astype(np.int64)


def _samples_of(pset: PredictionSet, readings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    idx = _rows_of(pset.sample_offsets, np.asarray(readings, dtype=np.int64))
    return np.asarray(pset.sample_cell)[idx], np.asarray(pset.sample_occupied)[idx]


def heldout_scores(p, pset: PredictionSet, part: int | None = None) -> tuple[float, float]:
    """``(heldout_auc, heldout_ll)`` of one map on the readings of ``pset`` (of ``part`` only,
    or all): :func:`roc_auc` and :func:`balanced_ll` of the map at the axis samples."""
    g = as_grid(p, "p").ravel()
    if g.size != pset.n_cells:
        raise MetricInputError(f"p has {g.size} cells, the readings were prepared for {pset.n_cells}")
    cells, occupied = _samples_of(pset, pset.readings_of(part))
    values = g[cells]
    return roc_auc(values[occupied], values[~occupied]), balanced_ll(values[occupied], values[~occupied])


def bin_probability(p_cells, rule: str) -> float:
    """q_k of a bin from its cells' probabilities under ``rule`` (module docstring); 0 for no cell."""
    p_cells = np.asarray(p_cells, dtype=np.float64)
    if p_cells.size == 0:
        return 0.0
    if rule == "independent":
        return float(1.0 - np.prod(1.0 - p_cells))
    if rule == "max":
        return float(p_cells.max())
    if rule == "mean":
        return float(p_cells.mean())
    raise ParameterError(f"bin_rule must be one of {', '.join(BIN_RULES)} (got {rule!r})")


def forward_ll(p, pset: PredictionSet, options: HeldoutOptions = HeldoutOptions(), part: int | None = None) -> float:
    """Mean log-likelihood per reading of ``pset``'s ranges (of ``part`` only, or all) under the
    cone forward model on map ``p`` (module docstring); NaN without readings."""
    g = as_grid(p, "p").ravel()
    if g.size != pset.n_cells:
        raise MetricInputError(f"p has {g.size} cells, the readings were prepared for {pset.n_cells}")
    readings = pset.readings_of(part)
    if len(readings) == 0:
        return float("nan")
    offsets, cells, bins = np.asarray(pset.bin_offsets), np.asarray(pset.bin_cell), np.asarray(pset.bin)
    uniform = 1.0 / (pset.total_bins + 1)
    total = 0.0
    for k in readings:
        rows = slice(offsets[k], offsets[k + 1])
        c, b = cells[rows], bins[rows]
        q = [bin_probability(g[c[b == j]], options.bin_rule) for j in range(int(pset.n_bins[k]))]
        survive = 1.0
        for j in range(len(q) - (1 if pset.echo[k] else 0)):
            survive *= 1.0 - q[j]
        likelihood = survive * q[-1] if pset.echo[k] else survive
        total += math.log((1.0 - options.floor) * likelihood + options.floor * uniform)
    return total / len(readings)


# ------------------------------------------------------------------ K maps at once (the sweep's)

def heldout_many(maps, pset: PredictionSet, part: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``(heldout_auc, heldout_ll)`` of each map of a (K, ny, nx) (or (K, cells)) stack on the
    readings of ``part`` of ``pset`` (log b's: part 0); equals :func:`heldout_scores` map by map."""
    flat = _flat(maps, pset)
    cells = np.ascontiguousarray(pset.weight_cells)
    w = np.asarray(pset.weights[part])
    w_pos, w_neg = np.ascontiguousarray(w[0]), np.ascontiguousarray(w[1])
    return (weighted_auc_many(flat, cells, w_pos, w_neg),
            balanced_ll_many(flat, cells, w_pos, w_neg, LL_CLIP))


@njit(cache=True, nogil=True)
def _forward_ll_many(maps_t, readings, offsets, cells, bins, n_bins, echo, rule, floor, uniform):
    """The forward model's mean log-likelihood per reading of ``readings`` for each of K maps
    given as a (n_cells, K) array (one cell's K values contiguous: the inner loops run over K).

    A cell's values are read as ``maps_t[c, m]``, not through a row view ``maps_t[c]``: a view
    per row costs its reference counting, and made the pass 2.2x slower."""
    k_maps = maps_t.shape[1]
    survive = np.empty(k_maps)
    q = np.empty(k_maps)
    total = np.zeros(k_maps)
    for reading in readings:
        for m in range(k_maps):
            survive[m] = 1.0
        row = offsets[reading]
        end = offsets[reading + 1]
        last = n_bins[reading] - 1
        for b in range(n_bins[reading]):
            n_in = 0
            if rule == 0:
                for m in range(k_maps):
                    q[m] = 1.0  # the product of (1 - p) over the bin's cells
            else:
                for m in range(k_maps):
                    q[m] = 0.0
            while row < end and bins[row] == b:
                c = cells[row]  # the cell's K values are contiguous: each loop over K is a vector loop
                if rule == 0:
                    for m in range(k_maps):
                        q[m] *= 1.0 - maps_t[c, m]
                elif rule == 1:
                    for m in range(k_maps):
                        q[m] = max(q[m], maps_t[c, m])
                else:
                    for m in range(k_maps):
                        q[m] += maps_t[c, m]
                n_in += 1
                row += 1
            if n_in == 0:
                for m in range(k_maps):
                    q[m] = 0.0
            elif rule == 0:
                for m in range(k_maps):
                    q[m] = 1.0 - q[m]
            elif rule == 2:
                for m in range(k_maps):
                    q[m] /= n_in
            if b == last and echo[reading]:
                for m in range(k_maps):
                    survive[m] *= q[m]  # P(echo in this bin) = q_k prod_{j<k} (1 - q_j)
            else:
                for m in range(k_maps):
                    survive[m] *= 1.0 - q[m]
        for m in range(k_maps):
            total[m] += math.log((1.0 - floor) * survive[m] + floor * uniform)
    if readings.size == 0:
        return np.full(k_maps, np.nan)
    return total / readings.size


def forward_ll_many(maps, pset: PredictionSet, options: HeldoutOptions = HeldoutOptions(),
                    part: int | None = None) -> np.ndarray:
    """:func:`forward_ll` of each map of a (K, ny, nx) stack on ``pset``'s readings (of ``part``), (K,)."""
    flat = _flat(maps, pset)
    maps_t = np.ascontiguousarray(flat.T)
    readings = pset.readings_of(part).astype(np.int64)
    return _forward_ll_many(maps_t, readings, np.asarray(pset.bin_offsets), np.asarray(pset.bin_cell),
                            np.asarray(pset.bin), np.asarray(pset.n_bins), np.asarray(pset.echo),
                            _RULE_CODE[options.bin_rule], float(options.floor), 1.0 / (pset.total_bins + 1))


def _flat(maps, pset: PredictionSet) -> np.ndarray:
    arr = np.asarray(maps, dtype=np.float64)
    flat = np.ascontiguousarray(arr.reshape(arr.shape[0], -1))
    if flat.shape[1] != pset.n_cells:
        raise MetricInputError(f"maps have {flat.shape[1]} cells, the readings were prepared for {pset.n_cells}")
    return flat


def warm_up() -> None:
    """Compile (or load) the compiled passes for the types a sweep gives them."""
    pset = PredictionSet.build([0.5], [0.5], [0.0], [2.0], [False], [0], 1, 3.0, 3, 3, "drop", 12.5)
    views = {}
    for name in _SET_ARRAYS:  # read-only, as the workers' memory maps are (numba types them apart)
        views[name] = getattr(pset, name).view()
        views[name].flags.writeable = False
    pset = replace(pset, **views)
    maps = np.full((1, 3, 3), 0.5)
    heldout_many(maps, pset)
    for rule in BIN_RULES:
        forward_ll_many(maps, pset, HeldoutOptions(bin_rule=rule))
