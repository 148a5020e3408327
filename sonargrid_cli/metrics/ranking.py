"""Ranking and likelihood scores of a map's probabilities at labelled samples.

Shared by the truth scores (``truth_auc``, ``truth_ll``: the cells of a true map) and the
held-out ones (``heldout_auc``, ``heldout_ll``: axis samples of unseen readings). The
readable per-map definitions (:func:`roc_auc`, :func:`balanced_ll`) and the compiled
passes over K maps with per-cell sample weights (:func:`weighted_auc_many`,
:func:`balanced_ll_many`), which equal them map by map.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["LL_CLIP", "roc_auc", "balanced_ll", "weighted_auc_many", "balanced_ll_many"]

#: Probabilities are clipped to [LL_CLIP, 1 - LL_CLIP] before a log (as the map score clips).
LL_CLIP = 1e-6  # truth.MAP_SCORE_CLIP, the same number (tested)


def roc_auc(positive, negative) -> float:
    """ROC AUC of scores ``positive`` against ``negative``: the share of (positive, negative)
    pairs the positive one scores higher, ties counted half (Mann-Whitney U / (n_pos n_neg)).
    NaN when either is empty. Computed from ranks (average ranks for ties)."""
    pos = np.asarray(positive, dtype=np.float64).ravel()
    neg = np.asarray(negative, dtype=np.float64).ravel()
    if pos.size == 0 or neg.size == 0:
        return float("nan")
    values = np.concatenate([pos, neg])
    order = np.argsort(values, kind="mergesort")
    ranks = np.empty(values.size)
    sorted_values = values[order]
    starts = np.flatnonzero(np.r_[True, sorted_values[1:] != sorted_values[:-1]])
    ends = np.r_[starts[1:], values.size]
    average = (starts + ends + 1) / 2.0  # ranks from 1; a tie group shares its mean rank
    ranks[order] = np.repeat(average, ends - starts)
    u = ranks[:pos.size].sum() - pos.size * (pos.size + 1) / 2.0
    return float(u / (pos.size * neg.size))


def balanced_ll(p_occupied, p_free) -> float:
    """Class-balanced mean log-likelihood: (mean ln p over occupied samples + mean ln(1 - p) over
    free samples) / 2, p clipped to [LL_CLIP, 1 - LL_CLIP]; NaN when either class is empty."""
    occ = np.clip(np.asarray(p_occupied, dtype=np.float64).ravel(), LL_CLIP, 1.0 - LL_CLIP)
    free = np.clip(np.asarray(p_free, dtype=np.float64).ravel(), LL_CLIP, 1.0 - LL_CLIP)
    if occ.size == 0 or free.size == 0:
        return float("nan")
    return float((np.log(occ).mean() + np.log(1.0 - free).mean()) / 2.0)


@njit(cache=True, nogil=True)
def weighted_auc_many(maps, cells, w_pos, w_neg):
    """Per map of a (K, n_cells) stack: the ROC AUC of its values at ``cells`` with per-cell
    weights of positive and negative samples (a cell of weight w counts as w samples of
    that value), ties counted half. NaN when either weight sums to 0. (K,)."""
    k_maps = maps.shape[0]
    n = cells.size
    out = np.full(k_maps, np.nan)
    total_pos, total_neg = 0.0, 0.0
    for i in range(n):
        total_pos += w_pos[i]
        total_neg += w_neg[i]
    if total_pos == 0.0 or total_neg == 0.0:
        return out
    values = np.empty(n)
    for k in range(k_maps):
        for i in range(n):
            values[i] = maps[k, cells[i]]
        order = np.argsort(values)
        below_neg = 0.0  # negative weight of the smaller values
        u = 0.0
        i = 0
        while i < n:
            j = i
            group_pos, group_neg = 0.0, 0.0
            v = values[order[i]]
            while j < n and values[order[j]] == v:
                group_pos += w_pos[order[j]]
                group_neg += w_neg[order[j]]
                j += 1
            u += group_pos * (below_neg + 0.5 * group_neg)
            below_neg += group_neg
            i = j
        out[k] = u / (total_pos * total_neg)
    return out


@njit(cache=True, nogil=True)
def balanced_ll_many(maps, cells, w_pos, w_neg, clip):
    """Per map (K, n_cells): the class-balanced mean log-likelihood of weighted samples at
    ``cells`` (see :func:`balanced_ll`); NaN when either weight sums to 0. (K,)."""
    k_maps = maps.shape[0]
    out = np.full(k_maps, np.nan)
    total_pos, total_neg = 0.0, 0.0
    for i in range(cells.size):
        total_pos += w_pos[i]
        total_neg += w_neg[i]
    if total_pos == 0.0 or total_neg == 0.0:
        return out
    for k in range(k_maps):
        s_pos, s_neg = 0.0, 0.0
        for i in range(cells.size):
            x = min(max(maps[k, cells[i]], clip), 1.0 - clip)
            s_pos += w_pos[i] * math.log(x)
            s_neg += w_neg[i] * math.log(1.0 - x)
        out[k] = (s_pos / total_pos + s_neg / total_neg) / 2.0
    return out
