"""The cheap measures of K maps at once, over a (K, ny, nx) block.

Each function equals its per-map namesake (``noise``, ``agreement``, ``entropy``,
``truth``, ``vsdns``) map by map, to rounding (the sums may group terms
differently), with no Python loop per map: the noise, agreement, entropy, map-score
and VSDNS measures (and the stack's check) are one compiled pass each
(``stack_loops``), with no temporaries; Baron's correlation and the F1 stay numpy
array operations over the whole stack.

Memory. The maps themselves are the caller's (K, ny, nx) float64 block, K x cells x
8 bytes. The numpy functions' temporaries are bounded apart from K: the stack is
processed in slabs of at most :data:`BLOCK_CELLS` cells (``max(1, BLOCK_CELLS //
(ny * nx))`` maps per slab), each slab needing a few arrays of its own size (about 4
float64 and 4 bool arrays of the slab in :func:`baron_correlation_many`). With the
default 2**21 cells that is about 90 MiB whatever K is; a 400 x 400 grid gets 13 maps
per slab. The compiled passes need no temporaries beyond a C-contiguous copy of an
input that is not one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import ranking, stack_loops
from ._validate import MetricInputError, as_float_array, as_truth, check_int, check_same_shape, check_threshold
from .noise import _check_window
from .truth import MAP_SCORE_CLIP, dilate
from .vsdns import MOMENT_RTOL, _check_shift, _moment_eps, literal_sigma_from_moments, sigma_from_moments
from .vsdns import UNKNOWN_VALUE as UNKNOWN

__all__ = [
    "BLOCK_CELLS",
    "Agreements",
    "OccupiedAgreements",
    "NoiseMeasures",
    "as_maps",
    "derivative_noise_many",
    "map_agreement_many",
    "occupied_agreement_many",
    "mean_entropy_many",
    "map_score_many",
    "baron_correlation_many",
    "vsdns_many",
    "literal_vsdns_many",
    "vsdns_pair_many",
    "both_agreements_many",
    "warm_up",
    "occupied_f1_many",
    "truth_auc_many",
    "truth_ll_many",
]

#: Cells per slab of maps: bounds every function's temporaries (module docstring).
BLOCK_CELLS = 2**21


def as_maps(maps, name: str = "maps") -> np.ndarray:
    """A (K, ny, nx) float64 stack of posterior grids, finite, values in [0, 1]."""
    arr = np.ascontiguousarray(as_float_array(maps, name, ndim=3))
    if not stack_loops.any_outside_unit(arr):
        return arr
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise MetricInputError(f"{name} must be finite, got {arr[tuple(bad)]!r} at [k, iy, ix] = "
                               f"{tuple(int(i) for i in bad)}")
    if arr.size and (arr.min() < 0.0 or arr.max() > 1.0):
        raise MetricInputError(f"{name} values must lie in [0, 1], got range [{arr.min()!r}, {arr.max()!r}]")
    return arr


def _slabs(k: int, cells: int):
    """Slices of the map axis, each of at most BLOCK_CELLS cells (at least one map)."""
    step = max(1, BLOCK_CELLS // max(cells, 1))
    return [slice(i, min(i + step, k)) for i in range(0, k, step)]


def _pair(a, b) -> tuple[np.ndarray, np.ndarray]:
    ga, gb = as_maps(a, "a"), as_maps(b, "b")
    check_same_shape(ga, gb, "a", "b")
    return ga, gb


def _grid_mask(mask, shape: tuple[int, int], name: str) -> np.ndarray:
    m = as_truth(mask, name)
    if m.shape != shape:
        raise MetricInputError(f"{name} must have the maps' grid shape {shape}, got {m.shape}")
    return m


def _scored(maps, truth, observable) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    g = as_maps(maps)
    shape = g.shape[1:]
    t = _grid_mask(truth, shape, "truth")
    m = np.ones(shape, dtype=bool) if observable is None else _grid_mask(observable, shape, "observable")
    return g, t, m


@dataclass(frozen=True)
class NoiseMeasures:
    """Per map, the derivative noise (see ``noise.derivative_noise`` / ``derivative_noise_known``).

    ``total`` (K,) is D_map, ``mean`` D_map per cell with a full window (NaN when
    none has one), ``known`` D_map per known cell (NaN when none is known).
    """

    total: np.ndarray
    mean: np.ndarray
    known: np.ndarray


def derivative_noise_many(maps, window=(3, 3)) -> NoiseMeasures:
    """Derivative noise of every map of a (K, ny, nx) stack; see ``noise.derivative_noise``.

    Examples
    --------
    >>> derivative_noise_many([[[0, 0, 0], [0, 1, 0], [0, 0, 0]]]).total
    array([1.])
    """
    g = as_maps(maps)
    rows, cols = _check_window(window)
    k, ny, nx = g.shape
    total, known = stack_loops.noise_sums(g, rows, cols)
    full = max(ny - rows + 1, 0) * max(nx - cols + 1, 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        mean = total / full if full else np.full(k, np.nan)
        per_known = np.where(known > 0, total / np.maximum(known, 1), np.nan)
    return NoiseMeasures(total=total, mean=mean, known=per_known)


def _flat(maps: np.ndarray) -> np.ndarray:
    """A validated (K, ny, nx) stack as the compiled passes take it: (K, cells), C-contiguous."""
    return maps.reshape(maps.shape[0], maps.shape[1] * maps.shape[2])  # K = 0 too


def _count(mask: np.ndarray) -> np.ndarray:
    """Per map, the number of True cells of a (K, ny, nx) mask, int64."""
    return np.count_nonzero(mask.reshape(mask.shape[0], -1), axis=1).astype(np.int64)


@dataclass(frozen=True)
class Agreements:
    """Per map pair, the fields of ``agreement.Agreement`` as (K,) arrays."""

    positive: np.ndarray
    negative: np.ndarray
    agreement: np.ndarray
    only_a: np.ndarray
    only_b: np.ndarray


def map_agreement_many(a, b, threshold: float = 0.5) -> Agreements:
    """Two-run agreement of map ``a[k]`` with ``b[k]`` for every k; see ``agreement.map_agreement``."""
    return both_agreements_many(a, b, threshold)[0]


@dataclass(frozen=True)
class OccupiedAgreements:
    """Per map pair, the fields of ``agreement.OccupiedAgreement`` as (K,) arrays."""

    agreement_all: np.ndarray
    agree_occupied: np.ndarray
    disagree_occupied: np.ndarray


def occupied_agreement_many(a, b, threshold: float = 0.5) -> OccupiedAgreements:
    """Whole-grid agreement of ``a[k]`` with ``b[k]``; see ``agreement.occupied_agreement``."""
    return both_agreements_many(a, b, threshold)[1]


def both_agreements_many(a, b, threshold: float = 0.5) -> tuple[Agreements, OccupiedAgreements]:
    """:func:`map_agreement_many` and :func:`occupied_agreement_many` of ``a`` and ``b`` from one
    pass over the pair (both count the same cells)."""
    ga, gb = _pair(a, b)
    t = check_threshold(threshold)
    positive, negative, only_a, only_b, both, differ = stack_loops.pair_counts(_flat(ga), _flat(gb), t)
    n = positive + negative
    cells = ga.shape[1] * ga.shape[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        agreement = np.where(n > 0, positive / np.maximum(n, 1), np.nan)
    agreement_all = (cells - differ) / cells if cells else np.full(ga.shape[0], np.nan)
    return (Agreements(positive, negative, agreement, only_a, only_b),
            OccupiedAgreements(np.asarray(agreement_all, dtype=np.float64), both, differ))


def mean_entropy_many(maps) -> np.ndarray:
    """Mean binary entropy (bits) of each map's known cells; see ``entropy.mean_entropy``.

    NaN for a map with no known cell.
    """
    nats, known = stack_loops.entropy_sums(_flat(as_maps(maps)))
    total = nats / np.log(2.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(known > 0, total / np.maximum(known, 1), np.nan)


def map_score_many(maps, truth, observable=None) -> np.ndarray:
    """Martin-Moravec map score of every map over the observable cells; see ``truth.map_score``.

    ``truth`` and ``observable`` are one (ny, nx) grid each, shared by the K maps.
    """
    g, t, m = _scored(maps, truth, observable)
    return stack_loops.map_score_sums(_flat(g), t.reshape(-1), m.reshape(-1), MAP_SCORE_CLIP)


def baron_correlation_many(maps, truth, observable=None) -> np.ndarray:
    """Baron's correlation of every map with the truth over the observable cells.

    See ``truth.baron_correlation``: NaN for a map (or truth) constant over those
    cells, or fewer than two of them.
    """
    g, t, m = _scored(maps, truth, observable)
    k = g.shape[0]
    out = np.full(k, np.nan)
    y = t[m].astype(np.float64)
    if y.size < 2 or np.ptp(y) == 0.0:
        return out
    dy = y - y.mean()
    syy = float(dy @ dy)
    if syy == 0.0:
        return out
    for part in _slabs(k, y.size):
        x = g[part][:, m]
        dx = x - x.mean(axis=1, keepdims=True)
        sxx = np.einsum("kn,kn->k", dx, dx)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.clip((dx @ dy) / np.sqrt(sxx * syy), -1.0, 1.0)
        constant = (np.ptp(x, axis=1) == 0.0) | (sxx == 0.0)
        out[part] = np.where(constant, np.nan, r)
    return out


def _truth_weights(truth, observable, shape):
    t = _grid_mask(truth, shape, "truth")
    m = np.ones(shape, dtype=bool) if observable is None else _grid_mask(observable, shape, "observable")
    cells = np.flatnonzero(m.reshape(-1)).astype(np.int64)
    pos = t.reshape(-1)[cells].astype(np.float64)
    return cells, pos, 1.0 - pos


def truth_auc_many(maps, truth, observable=None) -> np.ndarray:
    """``truth.truth_auc`` of every map of a (K, ny, nx) stack (one compiled pass, a sort per map)."""
    g = as_maps(maps)
    cells, pos, neg = _truth_weights(truth, observable, g.shape[1:])
    return ranking.weighted_auc_many(_flat(g), cells, pos, neg)


def truth_ll_many(maps, truth, observable=None) -> np.ndarray:
    """``truth.truth_ll`` of every map of a (K, ny, nx) stack (one compiled pass)."""
    g = as_maps(maps)
    cells, pos, neg = _truth_weights(truth, observable, g.shape[1:])
    return ranking.balanced_ll_many(_flat(g), cells, pos, neg, ranking.LL_CLIP)


def occupied_f1_many(maps, truth, threshold: float = 0.5, tolerance: int = 1, observable=None) -> np.ndarray:
    """Occupied-cell F1 of every map with a tolerance in cells; see ``truth.occupied_scores``.

    NaN where a map predicts nothing and nothing is truly occupied (in the
    observable cells), 0 where exactly one of the two is empty.
    """
    g, t, m = _scored(maps, truth, observable)
    thr = check_threshold(threshold)
    tol = check_int(tolerance, "tolerance", 0)
    k = g.shape[0]
    f1 = np.full(k, np.nan)
    near_true = dilate(t, tol)
    t_obs = t & m
    n_true = int(np.count_nonzero(t_obs))
    for part in _slabs(k, g.shape[1] * g.shape[2]):
        pred = g[part] > thr
        near_pred = dilate(pred, tol)
        pred &= m
        n_pred = _count(pred)
        hit_pred = _count(pred & near_true)
        hit_true = _count(near_pred & t_obs)
        with np.errstate(divide="ignore", invalid="ignore"):
            precision = hit_pred / np.maximum(n_pred, 1)
            recall = hit_true / max(n_true, 1)
            both = 2.0 * precision * recall / (precision + recall)
        scored = np.where(precision + recall == 0.0, 0.0, both)
        one_empty = (n_pred == 0) != (n_true == 0)
        f1[part] = np.where(one_empty, 0.0, np.where((n_pred == 0) & (n_true == 0), np.nan, scored))
    return f1


def vsdns_many(count, total, total_sq) -> np.ndarray:
    """``vsdns.vsdns_from_moments`` of each row of (K, cells) accumulators (column ``vsdns_seen``)."""
    return vsdns_pair_many(count, total, total_sq, None)[1]


def literal_vsdns_many(count, total, total_sq, n_readings) -> np.ndarray:
    """``vsdns.literal_vsdns_from_moments`` of each row of (K, cells) accumulators (column ``vsdns``)."""
    return _vsdns_pair(count, total, total_sq, n_readings, UNKNOWN, literal=True)[0]


def vsdns_pair_many(count, total, total_sq, n_readings, shift: float = UNKNOWN) -> tuple[np.ndarray, np.ndarray]:
    """The literal VSDNS over ``n_readings`` layers (all NaN for None) and the seen one of each
    map of (K, ...) accumulators (a map per leading index, as the per-map functions take one
    map's), from one pass: ``(literal, seen)``, each (K,).

    The inputs are checked as ``vsdns``' functions check them, in their order (the moments,
    the shift, N); an input they refuse is refused here with their message (the numpy
    function is run for it).
    """
    return _vsdns_pair(count, total, total_sq, n_readings, shift, literal=n_readings is not None)


def _vsdns_pair(count, total, total_sq, n_readings, shift, literal: bool) -> tuple[np.ndarray, np.ndarray]:
    n, s, s2 = (np.asarray(as_float_array(a, name), order="C")  # 0-d stays 0-d
                for a, name in ((count, "count"), (total, "total"), (total_sq, "total_sq")))
    if not (n.shape == s.shape == s2.shape) or stack_loops.moments_fault(n, s, s2):
        sigma_from_moments(count, total, total_sq)  # raises, saying what is wrong
    h = _check_shift(shift)
    big_n = check_int(n_readings, "n_readings", 0) if literal else 0
    if literal and n.size and n.max() > big_n:
        literal_sigma_from_moments(count, total, total_sq, big_n)  # raises: N below the largest count
    if n.ndim == 0:
        raise MetricInputError(f"count, total and total_sq must be (maps, cells) accumulators, got shape {n.shape}")
    rows = (n.shape[0], int(np.prod(n.shape[1:])))
    values, bad = stack_loops.vsdns_pair(n.reshape(rows), s.reshape(rows), s2.reshape(rows), big_n, h,
                                         MOMENT_RTOL * _moment_eps(total, total_sq))
    if bad >= 0:
        sigma_from_moments(count, total, total_sq)  # raises, naming the cell
    return values[0], values[1]


def warm_up() -> None:
    """Compile (or load from numba's cache) the compiled passes for the argument types a
    sweep gives them, so a worker does it before its first batch, not during it."""
    maps = np.full((1, 3, 3), 0.5)
    truth = np.zeros((3, 3), dtype=bool)
    derivative_noise_many(maps)
    both_agreements_many(maps, maps)
    mean_entropy_many(maps)
    map_score_many(maps, truth, ~truth)
    truth[0, 0] = True
    truth_auc_many(maps, truth, None)
    truth_ll_many(maps, truth, None)
    from . import heldout

    heldout.warm_up()
    vsdns_pair_many(np.zeros((1, 9), dtype=np.int64), np.zeros((1, 9)), np.zeros((1, 9)), 1)
