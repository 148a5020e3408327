"""The Bayes rule's compiled (numba) cell updates and read-outs, run by ``fusion.bayes`` inside
the shared table walk (``fusion.walk``).

Bayesian fusion is summed log-odds: a reading adds logit(P(s|O)) to each cell it covers
(P = 0 gives -inf). The odds of a cell are multiplied up and folded into its log-odds
only when they leave [ODDS_FOLD_LOW, ODDS_FOLD_HIGH]: one log per ~100 updates instead of
one per update, with the same rounding as summing logs. A factor of 0 (P = 0) folds to
-inf. The sums of (P(s|O) - 0.5) that VSDNS needs are kept beside, when asked.

``cache=True`` so joblib workers load the compiled code instead of recompiling it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

ODDS_FOLD_HIGH = 1e150
ODDS_FOLD_LOW = 1e-150


@njit(cache=True, nogil=True)
def _log_odds(o):
    """log(o) with log(0) = -inf, as compiled numba gives it; Python's math.log(0) raises."""
    if o == 0.0:
        return -math.inf
    return math.log(o)


@njit(cache=True, nogil=True)
def bayes_update(state, part, cells, p, n):
    """One set: fold a reading's P(s|O) values ``p[:n]`` into its ``cells[:n]`` of ``part``.

    ``state`` is ``(odds, logodds, moments, count, total, total_sq)``: odds and log-odds
    (parts, cells), then, when ``moments``, the per-cell count, sum and sum of squares of
    P(s|O) - 0.5. A P(s|O) of 1 raises ZeroDivisionError (Python's error model)."""
    odds, logodds, moments, count, total, total_sq = state
    for i in range(n):
        c = cells[i]
        o = odds[part, c] * (p[i] / (1.0 - p[i]))
        if o > ODDS_FOLD_HIGH or o < ODDS_FOLD_LOW:
            logodds[part, c] += _log_odds(o)
            o = 1.0
        odds[part, c] = o
        if moments:
            d = p[i] - 0.5
            count[c] += 1
            total[c] += d
            total_sq[c] += d * d


@njit(cache=True, nogil=True)
def fold_odds(odds, logodds):
    """After the walk: the odds left in each cell added to its log-odds."""
    for part in range(logodds.shape[0]):
        for c in range(logodds.shape[1]):
            if odds[part, c] != 1.0:
                logodds[part, c] += _log_odds(odds[part, c])


@njit(cache=True, nogil=True, error_model="numpy")
def bayes_update_many(state, part, cells, p, n):
    """K sets: :func:`bayes_update` of each set's P(s|O) (``p[i]``, (K,)) on each of ``cells[:n]``.

    ``state`` is ``(odds, folded, parts, n_cells, moments, seen, sums, sums_sq)``, flat and
    cell-major with the K sets innermost, so each step is a short loop over the K sets that
    LLVM turns into vector code (unsigned offsets: no negative-index fix-up;
    ``error_model="numpy"``: no zero-division branch; a P(s|O) of 1 still raises, below).
    Set k gets exactly the updates, in the same order, that :func:`bayes_update` gives it
    alone: a P(s|O) of 0.5 multiplies its odds by exactly 1 and adds exactly 0, as a skip
    does there. Same rounding, same maps.
    """
    odds, folded, parts, n_cells, moments, seen, sums, sums_sq = state
    n_sets = p.shape[1]
    width = np.uint64(n_sets)
    for i in range(n):
        c = cells[i]
        base = np.uint64((part * n_cells + c) * n_sets)
        leaving = 0
        for k in range(width):
            o = odds[base + k] * (p[i, k] / (1.0 - p[i, k]))
            odds[base + k] = o
            leaving += (o > ODDS_FOLD_HIGH) | (o < ODDS_FOLD_LOW)
        if leaving:
            for k in range(width):
                o = odds[base + k]
                if o > ODDS_FOLD_HIGH or o < ODDS_FOLD_LOW:
                    if o == math.inf:
                        raise ZeroDivisionError("division by zero")  # P(s|O) = 1, as bayes_update
                    folded[base + k] += _log_odds(o)
                    odds[base + k] = 1.0
        if moments:
            at = np.uint64(c * n_sets)
            for k in range(width):
                d = p[i, k] - 0.5
                seen[at + k] += p[i, k] != 0.5
                sums[at + k] += d
                sums_sq[at + k] += d * d


@njit(cache=True, nogil=True)
def read_out_many(state, members, logodds, count, total, total_sq):
    """After the walk: set k's log-odds and moments into row ``members[k]`` of the outputs."""
    odds, folded, parts, n_cells, moments, seen, sums, sums_sq = state
    n_sets = members.size
    for part in range(parts):
        for c in range(n_cells):
            at = (part * n_cells + c) * n_sets
            for k in range(n_sets):
                value = folded[at + k]
                if odds[at + k] != 1.0:
                    value += _log_odds(odds[at + k])
                logodds[members[k], part, c] = value
    if moments:
        for c in range(n_cells):
            for k in range(n_sets):
                at = c * n_sets + k
                count[members[k], c] = np.int64(seen[at])
                total[members[k], c] = sums[at]
                total_sq[members[k], c] = sums_sq[at]
