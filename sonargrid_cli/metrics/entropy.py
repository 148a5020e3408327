"""Mean cell entropy of the known cells: a cheap ground-free measure of certainty."""

from __future__ import annotations

import numpy as np

from ._validate import as_grid

__all__ = ["cell_entropy", "mean_entropy"]


def cell_entropy(grid) -> np.ndarray:
    """Binary entropy of every cell, in bits.

    Parameters
    ----------
    grid : (ny, nx) array_like of float
        Posterior grid, values in [0, 1].

    Returns
    -------
    h : ndarray of float64, same shape
        ``-p log2 p - (1 - p) log2 (1 - p)``, with ``0 log 0 = 0``: 1 at p = 0.5,
        0 at p = 0 or 1.
    """
    p = as_grid(grid)
    q = 1.0 - p
    with np.errstate(divide="ignore", invalid="ignore"):
        hp = np.where(p > 0.0, -p * np.log2(np.where(p > 0.0, p, 1.0)), 0.0)
        hq = np.where(q > 0.0, -q * np.log2(np.where(q > 0.0, q, 1.0)), 0.0)
    return hp + hq


def mean_entropy(grid) -> float:
    """Mean binary entropy (bits) of the known cells of a map.

    Parameters
    ----------
    grid : (ny, nx) array_like of float
        Posterior grid, values in [0, 1]; cells exactly 0.5 are unknown.

    Returns
    -------
    float
        Mean of :func:`cell_entropy` over the cells != 0.5; NaN when there are
        none. Lower means a more certain (not necessarily more correct) map.

    Notes
    -----
    In the style of MRPT's ``COccupancyGridMap2D::computeEntropy``, whose
    ``mean_H`` divides the entropy by the number of "effectively mapped" cells.
    Differences, chosen to make the number well defined: bits instead of nats;
    a cell is known iff it is not exactly 0.5 (MRPT: entropy below the maximum
    minus 0.001), and only known cells are summed (MRPT sums all cells); NaN
    instead of 0 for a map with no known cell.

    Examples
    --------
    >>> mean_entropy([[0.5, 0.0, 0.5]])
    0.0
    """
    g = as_grid(grid)
    known = g != 0.5
    if not known.any():
        return float("nan")
    return float(cell_entropy(g[known][np.newaxis, :]).mean())
