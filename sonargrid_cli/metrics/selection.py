"""Choosing a parameter set from a sweep, and judging how well a measure chooses.

The paper's three rules pick a set from the VSDNS of every set of the sweep
(metrics.md, section 1); :func:`spearman` and :func:`regret` say how well any
ground-free measure ranks and picks the maps the way a true-map score does.
All functions take values in sweep order and return positions (0-based) into it.
NaN values (maps that could not be scored) are ignored everywhere.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pandas as pd

from ._validate import MetricInputError, as_float_array, check_int

__all__ = [
    "DEFAULT_BINS",
    "HistogramChoice",
    "Regret",
    "histogram_choice",
    "minimum_choice",
    "mean_choice",
    "lexicographic_choice",
    "spearman",
    "regret",
]

#: The paper's number of histogram bins (Figure 7).
DEFAULT_BINS = 14


class HistogramChoice(NamedTuple):
    """Result of :func:`histogram_choice` (unpacks as a 4-tuple)."""

    bin_edges: np.ndarray
    counts: np.ndarray
    rows: pd.Index
    optimum: dict


class Regret(NamedTuple):
    """Result of :func:`regret` (unpacks as a 4-tuple)."""

    picked: int
    picked_score: float
    best_score: float
    regret: float


def _as_values(values, name: str = "values", allow_empty: bool = False) -> np.ndarray:
    v = as_float_array(values, name, ndim=1)
    if np.isinf(v).any():
        raise MetricInputError(f"{name} must not contain infinities")
    if not allow_empty and not np.isfinite(v).any():
        raise MetricInputError(f"{name} has no finite value to choose from (length {v.size})")
    return v


def histogram_choice(values, params: pd.DataFrame, bins: int = DEFAULT_BINS) -> HistogramChoice:
    """The paper's histogram rule: average the parameter sets of the lowest bin.

    Parameters
    ----------
    values : array_like of float, shape (L,)
        The measure (VSDNS) of every parameter set, lower is better; NaN ignored.
    params : DataFrame, L rows
        The parameter sets, one numeric column per parameter, in the same order
        as ``values`` (matched by position, not by index label).
    bins : int, optional
        Number of equal-width bins over [min, max] of the finite values.

    Returns
    -------
    bin_edges : ndarray of float64, shape (bins + 1,)
    counts : ndarray of int64, shape (bins,)
        As :func:`numpy.histogram`: bins are half-open ``[e_i, e_i+1)`` except the
        last, which is closed.
    rows : pandas.Index
        Index labels of ``params`` whose value falls in the lowest bin (Table 2).
    optimum : dict of str to float
        Mean of each parameter over those rows (Table 1, column 5).

    Notes
    -----
    When all finite values are equal, every edge equals that value and all sets
    fall in the lowest bin (numpy would instead centre them in a unit range).
    """
    v = _as_values(values)
    nbins = check_int(bins, "bins", 1)
    if not isinstance(params, pd.DataFrame):
        raise MetricInputError(f"params must be a pandas DataFrame, got {type(params).__name__}")
    if len(params) != v.size:
        raise MetricInputError(
            f"values and params must have the same length, got {v.size} and {len(params)}"
        )
    for col in params.columns:
        if not pd.api.types.is_numeric_dtype(params[col]):
            raise MetricInputError(
                f"params column {col!r} must be numeric, got dtype {params[col].dtype}"
            )
    finite = np.isfinite(v)
    lo, hi = float(v[finite].min()), float(v[finite].max())
    if lo == hi:
        edges = np.full(nbins + 1, lo)
        counts = np.zeros(nbins, dtype=np.int64)
        counts[0] = int(finite.sum())
        lowest = finite
    else:
        counts, edges = np.histogram(v[finite], bins=nbins, range=(lo, hi))
        counts = counts.astype(np.int64)
        # numpy's rule: bin 0 is [e0, e1), or [e0, e1] when it is the only bin.
        lowest = finite & ((v < edges[1]) if nbins > 1 else True)
    rows = params.index[lowest]
    chosen = params.iloc[np.flatnonzero(lowest)]
    optimum = {col: float(chosen[col].astype(np.float64).mean()) for col in params.columns}
    return HistogramChoice(edges.astype(np.float64), counts, rows, optimum)


def minimum_choice(values) -> int:
    """Position of the lowest value (the first one on ties), NaN ignored.

    Raises
    ------
    ValueError
        If there is no finite value.
    """
    v = _as_values(values)
    return int(np.nanargmin(v))


def mean_choice(values) -> int:
    """Position of the value nearest the mean of the values (first on ties), NaN ignored.

    The paper's "crude method" (Table 1, column 7).
    """
    v = _as_values(values)
    mean = float(np.nanmean(v))
    dist = np.abs(v - mean)
    return int(np.nanargmin(dist))


def lexicographic_choice(columns, higher_is_better) -> int:
    """Position of the best set by several keys, the first deciding, then the next.

    The paper's pick from the agreement of two runs is
    ``lexicographic_choice([agree_occupied, disagree_occupied], [True, False])``:
    the most cells occupied in both maps, then the fewest occupied in one only.

    Parameters
    ----------
    columns : sequence of array_like of float, each shape (L,)
        The keys, most important first. A set with NaN in any key is never picked.
    higher_is_better : sequence of bool
        Direction of each key.

    Returns
    -------
    int
        Position of the picked set; the first in sweep order when sets tie on
        every key.

    Raises
    ------
    ValueError
        If there are no keys, the lengths differ, or no set has every key finite.

    Examples
    --------
    >>> lexicographic_choice([[5, 7, 7], [1, 3, 2]], [True, False])
    2
    """
    if isinstance(higher_is_better, (bool, np.bool_)):
        raise MetricInputError("higher_is_better must be a sequence of bools, one per column")
    keys = [_as_values(c, f"columns[{i}]", allow_empty=True) for i, c in enumerate(columns)]
    signs = list(higher_is_better)
    if not keys:
        raise MetricInputError("lexicographic_choice needs at least one column")
    if len(signs) != len(keys) or not all(isinstance(h, (bool, np.bool_)) for h in signs):
        raise MetricInputError(
            f"higher_is_better must hold one bool per column ({len(keys)}), got {higher_is_better!r}"
        )
    if len({k.size for k in keys}) != 1:
        raise MetricInputError(f"columns must have the same length, got {[k.size for k in keys]}")
    usable = np.logical_and.reduce([np.isfinite(k) for k in keys])
    if not usable.any():
        raise MetricInputError(f"no set has every key finite (length {keys[0].size})")
    pos = np.flatnonzero(usable)
    # np.lexsort's primary key is the last one, ascending: negate the "higher is
    # better" keys, list them in reverse, and put the position first (the final tie-break).
    sort_keys = [pos] + [(-k if h else k)[pos] for k, h in reversed(list(zip(keys, signs)))]
    return int(pos[np.lexsort(sort_keys)[0]])


def average_ranks(values) -> np.ndarray:
    """1-based ranks of ``values``, ties sharing their average rank (``scipy.stats.rankdata``'s
    default): pandas' rank, as scipy.stats takes over a second to import."""
    return pd.Series(np.asarray(values, dtype=float).ravel()).rank(method="average").to_numpy()


def spearman(a, b) -> float:
    """Spearman rank correlation of two sequences, with average ranks for ties.

    Parameters
    ----------
    a, b : array_like of float, shape (L,)
        Paired values; a pair is dropped when either side is NaN.

    Returns
    -------
    float
        Pearson correlation of the ranks, in [-1, 1]. NaN when fewer than two
        pairs remain or either side is constant over them.
    """
    x = _as_values(a, "a", allow_empty=True)
    y = _as_values(b, "b", allow_empty=True)
    if x.shape != y.shape:
        raise MetricInputError(f"a and b must have the same length, got {x.size} and {y.size}")
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if x.size < 2:
        return float("nan")
    rx = average_ranks(x)
    ry = average_ranks(y)
    dx = rx - rx.mean()
    dy = ry - ry.mean()
    sxx, syy = float(dx @ dx), float(dy @ dy)
    if sxx == 0.0 or syy == 0.0:
        return float("nan")
    return float(np.clip(float(dx @ dy) / np.sqrt(sxx * syy), -1.0, 1.0))


def regret(measure_values, true_scores, higher_is_better: bool) -> Regret:
    """What picking by a ground-free measure costs in true map score.

    Parameters
    ----------
    measure_values : array_like of float, shape (L,)
        The ground-free measure of every set (NaN: not scored, never picked).
    true_scores : array_like of float, shape (L,)
        The true-map score of every set (e.g. :func:`map_score`); higher is
        better. NaN entries are left out of the best score.
    higher_is_better : bool
        Direction of the measure: False for VSDNS and noise, True for agreement.

    Returns
    -------
    picked : int
        Position of the set the measure picks (its best value, first on ties).
    picked_score : float
        True score of that set (NaN if unknown, and then so is the regret).
    best_score : float
        Highest true score over the sweep.
    regret : float
        ``best_score - picked_score``, >= 0; 0 means the measure found the best map.
    """
    if not isinstance(higher_is_better, (bool, np.bool_)):
        raise MetricInputError(f"higher_is_better must be a bool, got {higher_is_better!r}")
    m = _as_values(measure_values, "measure_values")
    s = _as_values(true_scores, "true_scores")
    if m.shape != s.shape:
        raise MetricInputError(
            f"measure_values and true_scores must have the same length, got {m.size} and {s.size}"
        )
    picked = int(np.nanargmax(m) if higher_is_better else np.nanargmin(m))
    picked_score = float(s[picked])
    best = float(np.nanmax(s))
    return Regret(picked, picked_score, best, best - picked_score)
