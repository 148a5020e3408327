"""The Bayes rule's compiled (numba) map kernels, called only by ``fusion.bayes`` (through
``models.evaluate.specialise``).

The cone-table kernel is geometry's own (``geometry/cone.py``).

``cache=True`` so joblib workers load the compiled code instead of recompiling it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..models.evaluate import N_COEFFICIENTS, cell_value, reading_coefficients


# The odds of a cell are multiplied up and folded into its log-odds only when they
# leave [ODDS_FOLD_LOW, ODDS_FOLD_HIGH]: one log per ~100 updates instead of one per
# update, with the same rounding as summing logs. A factor of 0 (P = 0) folds to -inf.
ODDS_FOLD_HIGH = 1e150
ODDS_FOLD_LOW = 1e-150


@njit(cache=True, nogil=True)
def _log_odds(o):
    """log(o) with log(0) = -inf, as compiled numba gives it; Python's math.log(0) raises."""
    if o == 0.0:
        return -math.inf
    return math.log(o)


@njit(cache=True, nogil=True)
def accumulate_map(params, cone_deg, region1_halfwidth, offsets, cell, r, alpha, s, free, cycle,
                   logodds, moments, count, total, total_sq):
    """Add every reading's evidence to the per-cell sums, for one parameter set.

    ``logodds`` has one row per part: reading k adds to row ``cycle[k] % parts`` the
    logit(P(s|O)) of each cell it covers (Bayesian fusion as summed log-odds; P = 0
    gives -inf), so one pass gives the whole log's map (the rows' sum) and the maps
    of its interleaved parts (even and odd firing cycles for two). ``count``, ``total``
    and ``total_sq`` get the number, sum and sum of squares of (P(s|O) - 0.5) of the
    values other than 0.5, for VSDNS, when ``moments`` is true.
    """
    parts = logodds.shape[0]
    odds = np.ones(logodds.shape)
    column = np.empty(N_COEFFICIENTS)
    coefficients = column.reshape((N_COEFFICIENTS, 1))  # the cell functions' layout: one set, column 0
    for k in range(offsets.size - 1):
        s_k = s[k]
        part = cycle[k] % parts
        reach = s_k if free[k] else s_k + region1_halfwidth
        reading_coefficients(params, s_k, free[k], column)
        for j in range(offsets[k], offsets[k + 1]):
            a = alpha[j]
            if a > cone_deg:
                break
            r_j = r[j]
            if r_j > reach:
                continue
            p = cell_value(coefficients, 0, r_j, a)
            if p == 0.5:
                continue
            c = cell[j]
            o = odds[part, c] * (p / (1.0 - p))
            if o > ODDS_FOLD_HIGH or o < ODDS_FOLD_LOW:
                logodds[part, c] += _log_odds(o)
                o = 1.0
            odds[part, c] = o
            if moments:
                d = p - 0.5
                count[c] += 1
                total[c] += d
                total_sq[c] += d * d
    for part in range(parts):
        for c in range(logodds.shape[1]):
            if odds[part, c] != 1.0:
                logodds[part, c] += _log_odds(odds[part, c])


@njit(cache=True, nogil=True, error_model="numpy")
def accumulate_maps(params, cone_deg, region1_halfwidth, offsets, cell, r, alpha, s, free, cycle,
                    members, logodds, moments, count, total, total_sq):
    """:func:`accumulate_map` for K parameter sets of one model and one extent in one pass over the table.

    The K sets (rows of ``params``) share the cone ``cone_deg`` and the Region-1
    half-width ``region1_halfwidth``, so they skip the same rows. Set k's results go to
    row ``members[k]`` of ``logodds`` (sets, parts, n_cells) and of ``count``, ``total``
    and ``total_sq`` (sets, n_cells).

    While the pass runs, the sums are cell-major with the K sets innermost, and each row
    is three short loops over the K sets: their P(s|O) (the coefficients are kept one
    column per set), their odds, their moments. The loops index with unsigned offsets,
    so numba adds no negative-index fix-up and LLVM turns each into vector code
    (``error_model="numpy"``: no zero-division branch; a P(s|O) of 1, which makes the
    per-set kernel raise, raises here too). Set k gets exactly the updates, in the same
    order, that :func:`accumulate_map` gives it alone: a P(s|O) of 0.5 multiplies its
    odds by exactly 1 and adds exactly 0, as a skip does there. Same rounding, same maps.
    """
    parts = logodds.shape[1]
    n_cells = logodds.shape[2]
    n_sets = params.shape[0]
    width = np.uint64(n_sets)
    odds = np.ones(parts * n_cells * n_sets)
    folded = np.zeros(parts * n_cells * n_sets)  # the log-odds folded out of the odds so far
    size = n_cells * n_sets if moments else 0
    seen, sums, sums_sq = np.zeros(size, dtype=np.int32), np.zeros(size), np.zeros(size)
    column = np.empty(N_COEFFICIENTS)
    coefficients = np.empty((N_COEFFICIENTS, n_sets))
    p = np.empty(n_sets)
    for i in range(offsets.size - 1):
        s_i = s[i]
        part = cycle[i] % parts
        reach = s_i if free[i] else s_i + region1_halfwidth
        for k in range(n_sets):
            reading_coefficients(params[k], s_i, free[i], column)
            for q in range(N_COEFFICIENTS):
                coefficients[q, k] = column[q]
        for j in range(offsets[i], offsets[i + 1]):
            a = alpha[j]
            if a > cone_deg:
                break
            r_j = r[j]
            if r_j > reach:
                continue
            for k in range(n_sets):
                p[k] = cell_value(coefficients, k, r_j, a)
            base = np.uint64((part * n_cells + cell[j]) * n_sets)
            leaving = 0
            for k in range(width):
                o = odds[base + k] * (p[k] / (1.0 - p[k]))
                odds[base + k] = o
                leaving += (o > ODDS_FOLD_HIGH) | (o < ODDS_FOLD_LOW)
            if leaving:
                for k in range(width):
                    o = odds[base + k]
                    if o > ODDS_FOLD_HIGH or o < ODDS_FOLD_LOW:
                        if o == math.inf:
                            raise ZeroDivisionError("division by zero")  # P(s|O) = 1, as accumulate_map
                        folded[base + k] += _log_odds(o)
                        odds[base + k] = 1.0
            if moments:
                at = np.uint64(cell[j] * n_sets)
                for k in range(width):
                    d = p[k] - 0.5
                    seen[at + k] += p[k] != 0.5
                    sums[at + k] += d
                    sums_sq[at + k] += d * d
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
