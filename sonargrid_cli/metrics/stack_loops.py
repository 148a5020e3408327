"""The compiled loops behind ``batched``: one pass over a (K, cells) stack per measure.

numpy's version of each measure makes a temporary per step (a stack of 16 maps of
10^4 cells is 1.3 MB per temporary); these make none, so a sweep's batch of maps
costs its measures in a few milliseconds. Each cell's value is computed with the
same operations, in the same order, as the per-map numpy functions; only the sums
over cells are taken in another order (sequentially here, pairwise in numpy), which
moves a result by rounding alone (tests: ``test_metrics_batched.py``, to 1e-12).

Inputs are C-contiguous float64 (K, n) stacks (``batched`` makes them so); the
callers validate them first, apart from :func:`first_outside_unit` (which is that check).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

UNKNOWN = 0.5


@njit(cache=True, nogil=True)
def any_outside_unit(maps):
    """Whether a value of ``maps`` is not finite or not in [0, 1] (a NaN fails both tests).
    No early exit: the loop is one vector pass."""
    flat = maps.reshape(-1)
    outside = False
    for i in range(flat.size):
        outside |= (flat[i] < 0.0) | (flat[i] > 1.0) | (flat[i] != flat[i])
    return outside


@njit(cache=True, nogil=True)
def pair_counts(a, b, threshold):
    """Per map pair (K, n): both known and same side of ``threshold``, both known and not, known
    in a only, in b only (``map_agreement``), occupied in both, occupied in exactly one
    (``occupied_agreement``: occupied = known and above the threshold). Shape (6, K)."""
    k_maps, n = a.shape
    out = np.zeros((6, k_maps), dtype=np.int64)
    for k in range(k_maps):
        same = differ = only_a = only_b = both_occupied = one_occupied = 0
        for c in range(n):  # no branches: one vector loop
            x, y = a[k, c], b[k, c]
            known_a, known_b = x != UNKNOWN, y != UNKNOWN
            above_a, above_b = x > threshold, y > threshold
            both = known_a & known_b
            same += both & (above_a == above_b)
            differ += both & (above_a != above_b)
            only_a += known_a & ~known_b
            only_b += known_b & ~known_a
            occupied_a, occupied_b = known_a & above_a, known_b & above_b
            both_occupied += occupied_a & occupied_b
            one_occupied += occupied_a != occupied_b
        out[0, k], out[1, k], out[2, k], out[3, k], out[4, k], out[5, k] = (
            same, differ, only_a, only_b, both_occupied, one_occupied)
    return out


@njit(cache=True, nogil=True)
def noise_sums(maps, rows, cols):
    """Per map of a (K, ny, nx) stack: the sum over full windows of the mean absolute
    difference to the centre (D_map), and the number of known cells. Shape (2, K) float."""
    k_maps, ny, nx = maps.shape
    hy, hx = rows // 2, cols // 2
    others = rows * cols - 1
    out = np.zeros((2, k_maps))
    width = max(nx - cols + 1, 0)
    row = np.empty(width)  # one output row's per-cell sums: each neighbour added as a vector
    for k in range(k_maps):
        known = 0
        for y in range(ny):
            for x in range(nx):
                known += maps[k, y, x] != UNKNOWN
        total = 0.0
        for y in range(ny - rows + 1):
            row[:] = 0.0
            for dy in range(rows):
                for dx in range(cols):
                    if dy == hy and dx == hx:
                        continue  # |G(x,y) - G(x,y)| = 0
                    for x in range(width):
                        row[x] += abs(maps[k, y + dy, x + dx] - maps[k, y + hy, x + hx])
            for x in range(width):
                total += row[x] / others
        out[0, k], out[1, k] = total, known
    return out


@njit(cache=True, nogil=True)
def _entr(p):
    """-p ln p, 0 at p = 0 (scipy.special.entr on [0, 1])."""
    return 0.0 if p == 0.0 else -p * math.log(p)


@njit(cache=True, nogil=True)
def entropy_sums(maps):
    """Per map (K, n): the binary entropy of the known cells summed, in nats, and their number. (2, K)."""
    k_maps, n = maps.shape
    out = np.zeros((2, k_maps))
    for k in range(k_maps):
        total = 0.0
        known = 0
        for c in range(n):
            p = maps[k, c]
            if p != UNKNOWN:
                total += _entr(p) + _entr(1.0 - p)
                known += 1
        out[0, k], out[1, k] = total, known
    return out


@njit(cache=True, nogil=True)
def map_score_sums(maps, truth, scored, clip):
    """Per map (K, n): the sum over the ``scored`` cells of 1 + log2 of the probability given to
    the true state, the probability clipped to [clip, 1 - clip]. (K,)."""
    k_maps, n = maps.shape
    out = np.zeros(k_maps)
    for k in range(k_maps):
        total = 0.0
        for c in range(n):
            if scored[c]:
                x = min(max(maps[k, c], clip), 1.0 - clip)
                total += 1.0 + np.log2(x if truth[c] else 1.0 - x)
        out[k] = total
    return out


@njit(cache=True, nogil=True)
def moments_fault(count, total, total_sq):
    """The first of ``vsdns._check_moments``' faults in float64 accumulators of one shape, as a
    code: 0 none, 1 not finite, 2 a count negative or fractional, 3 total_sq negative, 4 sums
    in a cell without samples (the order in which that function checks them)."""
    c, s, s2 = count.reshape(-1), total.reshape(-1), total_sq.reshape(-1)
    faults = np.zeros(5, dtype=np.bool_)
    for i in range(c.size):
        if not (math.isfinite(c[i]) and math.isfinite(s[i]) and math.isfinite(s2[i])):
            faults[1] = True
            continue
        faults[2] |= c[i] < 0 or c[i] != math.floor(c[i])
        faults[3] |= s2[i] < 0
        faults[4] |= c[i] == 0 and (s[i] != 0 or s2[i] != 0)
    for code in range(1, 5):
        if faults[code]:
            return code
    return 0


@njit(cache=True, nogil=True)
def vsdns_pair(count, total, total_sq, n_readings, shift, tol_factor):
    """Per map of (K, n) checked float64 accumulators: the literal VSDNS over ``n_readings``
    layers (``vsdns.literal_sigma_from_moments``; NaN when n_readings < 2) and the seen one
    (``sigma_from_moments``), each the mean of its non-zero sigmas (NaN without one), as
    (2, K); and the flat index of the first cell whose moments are inconsistent (-1: none).
    ``tol_factor`` is MOMENT_RTOL x eps (the cancellation rule)."""
    k_maps, n_cells = count.shape
    out = np.full((2, k_maps), np.nan)
    big_n = float(n_readings)
    for k in range(k_maps):
        seen_sum, literal_sum = 0.0, 0.0
        seen_n, literal_n = 0, 0
        for c in range(n_cells):
            n, s, s2 = count[k, c], total[k, c], total_sq[k, c]
            m2 = 0.0
            if n >= 2:
                d = s2 - s * s / n
                tol = tol_factor * n * s2
                if d < -tol:
                    return out, k * n_cells + c
                if d > tol:
                    m2 = d
                seen = math.sqrt(m2 / max(n - 1.0, 1.0))
                if seen > 0.0:
                    seen_sum += seen
                    seen_n += 1
            if n > 0 and big_n >= 2:
                mean_seen = shift + s / max(n, 1.0)
                literal = math.sqrt((m2 + mean_seen * mean_seen * n * (big_n - n) / big_n) / (big_n - 1.0))
                if literal > 0.0:
                    literal_sum += literal
                    literal_n += 1
        if seen_n:
            out[1, k] = seen_sum / seen_n
        if literal_n:
            out[0, k] = literal_sum / literal_n
    return out, -1
