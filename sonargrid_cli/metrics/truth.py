"""Scores against a known true map: the yardstick for the ground-free measures.

``truth`` is a boolean (or 0/1) grid of the same shape as the map, True where the
world is occupied. ``observable`` (optional, same shape) is True where some sonar of
the run could have seen the cell (``geometry.visibility``): every score counts those
cells only, so painting cells behind walls or inside objects earns nothing
(spec/metrics.md). Without it every cell counts, as in version 0.1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import MetricInputError, as_grid, as_truth, check_int, check_same_shape, check_threshold
from .ranking import balanced_ll, roc_auc

__all__ = [
    "FREE",
    "MAP_SCORE_CLIP",
    "OCCUPIED",
    "UNOBSERVABLE",
    "split_truth",
    "OccupiedScores",
    "map_score_cells",
    "map_score",
    "baron_correlation",
    "occupied_scores",
    "occupied_f1",
    "truth_auc",
    "truth_ll",
]

#: The three states of a true map as a sweep stores it (``truth.npy`` of a run, int8).
OCCUPIED, FREE, UNOBSERVABLE = 1, 0, -1


def split_truth(truth) -> tuple[np.ndarray, np.ndarray]:
    """A true map as (occupied, observable) boolean grids.

    ``truth`` holds ``OCCUPIED`` (1), ``FREE`` (0) or ``UNOBSERVABLE`` (-1); a 0/1 map
    (as version 0.1 stored it) has every cell observable.
    """
    t = np.asarray(truth)
    if t.ndim != 2:
        raise MetricInputError(f"truth must be 2-D, got shape {t.shape}")
    ok = (t == OCCUPIED) | (t == FREE) | (t == UNOBSERVABLE)
    if not ok.all():
        bad = np.argwhere(~ok)[0]
        raise MetricInputError(f"truth must hold only 1, 0 and -1, got {t[tuple(bad)]!r} at [iy, ix] = "
                               f"{tuple(int(i) for i in bad)}")
    return t == OCCUPIED, t != UNOBSERVABLE


#: Map-score probabilities are clipped to [MAP_SCORE_CLIP, 1 - MAP_SCORE_CLIP], so
#: a confident wrong cell costs about log2(1e-6) = -19.9 bits instead of -inf.
MAP_SCORE_CLIP = 1e-6


def _pair(p, truth):
    g = as_grid(p, "p")
    t = as_truth(truth)
    check_same_shape(g, t, "p", "truth")
    return g, t


def _mask(observable, shape) -> np.ndarray:
    """The cells scored: ``observable`` as a boolean grid, or every cell."""
    if observable is None:
        return np.ones(shape, dtype=bool)
    m = as_truth(observable, "observable")
    if m.shape != shape:
        raise MetricInputError(f"observable must have the map's shape {shape}, got {m.shape}")
    return m


def map_score_cells(p, truth) -> np.ndarray:
    """Martin and Moravec's map score of every cell.

    Parameters
    ----------
    p : (ny, nx) array_like of float
        Posterior grid, values in [0, 1].
    truth : (ny, nx) array_like of bool or {0, 1}
        True occupancy.

    Returns
    -------
    score : ndarray of float64, same shape
        ``1 + log2(p t + (1 - p)(1 - t))`` with ``p`` clipped to
        [MAP_SCORE_CLIP, 1 - MAP_SCORE_CLIP]: about 1 for a right, certain cell, 0
        for an unknown one (0.5), negative for a wrong one.
    """
    g, t = _pair(p, truth)
    pc = np.clip(g, MAP_SCORE_CLIP, 1.0 - MAP_SCORE_CLIP)
    return 1.0 + np.log2(np.where(t, pc, 1.0 - pc))


def map_score(p, truth, observable=None) -> float:
    """Martin and Moravec's map score: the sum of :func:`map_score_cells` over the observable cells.

    Higher is better; the best possible is just under the number of cells.

    References
    ----------
    M. C. Martin and H. P. Moravec, "Robot evidence grids", CMU-RI-TR-96-06, 1996.

    Examples
    --------
    >>> map_score([[0.5, 0.5]], [[1, 0]])
    0.0
    """
    cells = map_score_cells(p, truth)
    return float(cells[_mask(observable, cells.shape)].sum())


def baron_correlation(p, truth, observable=None) -> float:
    """Baron's cross-correlation: Pearson's r of the map and the truth over the observable cells.

    Parameters
    ----------
    p : (ny, nx) array_like of float
    truth : (ny, nx) array_like of bool or {0, 1}

    Returns
    -------
    float
        In [-1, 1], higher is better. NaN when either grid is constant (including
        grids of fewer than two cells), where the correlation is undefined.
    """
    g, t = _pair(p, truth)
    m = _mask(observable, g.shape)
    x = g[m]
    y = t[m].astype(np.float64)
    if x.size < 2 or np.ptp(x) == 0.0 or np.ptp(y) == 0.0:  # constant: the mean's rounding is no variance
        return float("nan")
    dx = x - x.mean()
    dy = y - y.mean()
    sxx = float(dx @ dx)
    syy = float(dy @ dy)
    if sxx == 0.0 or syy == 0.0:
        return float("nan")
    r = float(dx @ dy) / np.sqrt(sxx * syy)
    return float(np.clip(r, -1.0, 1.0))


def truth_auc(p, truth, observable=None) -> float:
    """ROC AUC of the map's probabilities against the true occupancy over the observable cells:
    the share of (occupied, free) cell pairs in which the occupied cell has the higher
    probability, ties counted half (the Mann-Whitney statistic, ``ranking.roc_auc``).

    0.5 for an uninformative map, 1 for one that ranks every wall above every free cell
    (whatever its calibration). NaN when the observable cells hold no occupied or no free one.

    Examples
    --------
    >>> truth_auc([[0.9, 0.5, 0.5]], [[1, 0, 0]])
    1.0
    >>> truth_auc([[0.5, 0.5, 0.2]], [[1, 0, 0]])  # one tie (half), one win
    0.75
    """
    g, t = _pair(p, truth)
    m = _mask(observable, g.shape)
    return roc_auc(g[t & m], g[~t & m])


def truth_ll(p, truth, observable=None) -> float:
    """Class-balanced mean log-likelihood of the truth under the map, over the observable cells:
    (mean over occupied cells of ln p + mean over free cells of ln(1 - p)) / 2, p clipped to
    [MAP_SCORE_CLIP, 1 - MAP_SCORE_CLIP], natural log (``ranking.balanced_ll``).

    Class-balanced, as ``heldout_ll`` is: the plain mean over the observable cells would be
    ``(map_score / n - 1) ln 2``, the map score again (and dominated by free cells, about
    20 to 1). 0 is perfect, ln 0.5 = -0.693 an all-unknown map. NaN when either class is empty.

    Examples
    --------
    >>> round(truth_ll([[0.5, 0.5]], [[1, 0]]), 6)
    -0.693147
    """
    g, t = _pair(p, truth)
    m = _mask(observable, g.shape)
    return balanced_ll(g[t & m], g[~t & m])


@dataclass(frozen=True)
class OccupiedScores:
    """Occupied-cell precision, recall and F1 with a distance tolerance.

    Attributes
    ----------
    precision : float
        Share of predicted occupied cells with a true occupied cell within the
        tolerance (NaN when nothing is predicted occupied).
    recall : float
        Share of true occupied cells with a predicted occupied cell within the
        tolerance (NaN when nothing is truly occupied).
    f1 : float
        Harmonic mean of the two; see :func:`occupied_scores` for the edge cases.
    n_predicted, n_true : int
        Number of predicted and of true occupied cells.
    """

    precision: float
    recall: float
    f1: float
    n_predicted: int
    n_true: int


def occupied_scores(p, truth, threshold: float = 0.5, tolerance: int = 1, observable=None) -> OccupiedScores:
    """Precision, recall and F1 of the occupied cells, forgiving small offsets.

    Parameters
    ----------
    p : (ny, nx) array_like of float
        Posterior grid; a cell is predicted occupied when ``p > threshold``
        (strictly, so unknown cells at 0.5 are not occupied).
    truth : (ny, nx) array_like of bool or {0, 1}
    threshold : float, optional
    tolerance : int, optional
        k >= 0: a match may be up to k cells away in Chebyshev distance (the
        (2k + 1) x (2k + 1) neighbourhood, clipped at the map border). 0 demands
        the same cell.
    observable : (ny, nx) array_like of bool, optional
        Only predicted and true cells in it are counted (a match may lie outside it).

    Returns
    -------
    OccupiedScores

    Notes
    -----
    precision = |{predicted cells with a true cell within k}| / |predicted|,
    recall = |{true cells with a predicted cell within k}| / |true|,
    F1 = 2 precision recall / (precision + recall), and 0 when both are 0.
    With k > 0 the two numerators can differ (one wall cell can match several
    predicted cells), so F1 is computed from precision and recall, not from a
    single TP count. Edge cases: nothing predicted and nothing true gives F1 NaN
    (nothing to score); exactly one of them empty gives F1 0.
    """
    g, t = _pair(p, truth)
    thr = check_threshold(threshold)
    k = check_int(tolerance, "tolerance", 0)
    m = _mask(observable, g.shape)
    pred = g > thr
    near_true = dilate(t, k)
    near_pred = dilate(pred, k)
    pred, t = pred & m, t & m
    n_pred = int(np.count_nonzero(pred))
    n_true = int(np.count_nonzero(t))
    precision = np.count_nonzero(pred & near_true) / n_pred if n_pred else float("nan")
    recall = np.count_nonzero(t & near_pred) / n_true if n_true else float("nan")
    if n_pred == 0 and n_true == 0:
        f1 = float("nan")
    elif n_pred == 0 or n_true == 0:
        f1 = 0.0
    elif precision + recall == 0.0:
        f1 = 0.0
    else:
        f1 = 2.0 * precision * recall / (precision + recall)
    return OccupiedScores(float(precision), float(recall), float(f1), n_pred, n_true)


def occupied_f1(p, truth, threshold: float = 0.5, tolerance: int = 1, observable=None) -> float:
    """Occupied-cell F1 with a tolerance of ``tolerance`` cells; see :func:`occupied_scores`.

    Examples
    --------
    >>> occupied_f1([[0.9, 0.1, 0.1]], [[0, 1, 0]], tolerance=1)  # one cell off
    1.0
    >>> occupied_f1([[0.9, 0.1, 0.1]], [[0, 1, 0]], tolerance=0)
    0.0
    """
    return occupied_scores(p, truth, threshold, tolerance, observable).f1


def dilate(masks: np.ndarray, k: int) -> np.ndarray:
    """Boolean masks (..., ny, nx) dilated by a (2k + 1)-square, nothing outside the grid.

    Separable: an OR of the shifts along y, then along x (scipy's ``maximum_filter`` gives
    the same; not used, so that sweep workers need not import scipy).
    """
    out = np.asarray(masks, dtype=bool).copy()
    for axis in (-2, -1):
        src, n = out.copy(), out.shape[axis]
        for d in range(1, min(k, n - 1) + 1):
            ahead = [slice(None)] * out.ndim
            behind = [slice(None)] * out.ndim
            ahead[axis], behind[axis] = slice(d, None), slice(None, n - d)
            out[tuple(ahead)] |= src[tuple(behind)]
            out[tuple(behind)] |= src[tuple(ahead)]
    return out
