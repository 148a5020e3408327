"""VSDNS: the mean of the non-zero per-cell standard deviations (metrics.md, section 1).

Two readings of the paper's L x M x N array (one layer per reading), both computed:

- the literal one (:func:`literal_vsdns_from_moments`, results column ``vsdns``):
  each cell has N entries, N the number of readings fused into the map; an entry
  is P(s_k|O) where reading k gave the cell a value other than 0.5, and 0 where it
  gave the cell nothing;
- the seen one (:func:`vsdns_from_moments`, results column ``vsdns_seen``, what
  version 0.1 called ``vsdns``): only the values that reached the cell.

Everything here works from three per-cell accumulators (count, sum and sum of
squares of ``value - shift``) because the map kernel builds them in the same pass
that builds the map; the literal variant needs N besides, never an N x cells
array. :func:`cell_moments` is the plain numpy way to build the accumulators from
a flat list of samples.
"""

from __future__ import annotations

import numbers

import numpy as np

from ..errors import ParameterError
from ._validate import MetricInputError, as_float_array, check_int

__all__ = [
    "MOMENT_RTOL",
    "UNKNOWN_VALUE",
    "cell_moments",
    "sigma_from_moments",
    "vsdns_from_moments",
    "vsdns",
    "literal_sigma_from_moments",
    "literal_vsdns_from_moments",
    "literal_vsdns",
]

#: Sensor-model value that carries no evidence; such samples are not counted.
UNKNOWN_VALUE = 0.5

#: Cancellation tolerance, per sample, relative to machine epsilon. A cell's sum of
#: squared deviations ``M2 = total_sq - total**2 / count`` is taken as exactly zero
#: when ``|M2| <= MOMENT_RTOL * eps * count * total_sq``. Sequential summation of
#: ``count`` terms has a worst-case relative error of about ``count * eps / 2`` in
#: each accumulator, so ``M2`` can be off by about ``1.5 * count * eps * total_sq``;
#: a factor of 4 leaves a margin. An ``M2`` more negative than that cannot come from
#: rounding and is reported as inconsistent input.
MOMENT_RTOL = 4.0


def cell_moments(values, cells, n_cells: int | None = None, shift: float = UNKNOWN_VALUE):
    """Accumulate per-cell count, sum and sum of squares of ``values - shift``.

    This is the numpy reference for the accumulators that the map kernel builds;
    samples equal to 0.5 (no evidence) are skipped, as in the kernel.

    Parameters
    ----------
    values : array_like of float, shape (K,)
        Sensor-model values P(s_k|O), in [0, 1].
    cells : array_like of int, shape (K,)
        Flat cell index of each value (``iy * nx + ix``), non-negative.
    n_cells : int, optional
        Length of the returned arrays (the number of cells of the grid). By default
        ``max(cells) + 1`` (0 when there are no samples).
    shift : float, optional
        Subtracted from every value before accumulating, to reduce cancellation.

    Returns
    -------
    count : ndarray of int64, shape (n_cells,)
    total : ndarray of float64, shape (n_cells,)
        Sum of ``value - shift`` per cell.
    total_sq : ndarray of float64, shape (n_cells,)
        Sum of ``(value - shift) ** 2`` per cell.
    """
    v, c = _check_samples(values, cells)
    shift = _check_shift(shift)
    if n_cells is None:
        n_cells = int(c.max()) + 1 if c.size else 0
    elif isinstance(n_cells, bool) or not isinstance(n_cells, numbers.Integral) or n_cells < 0:
        raise ParameterError(f"n_cells must be a non-negative integer, got {n_cells!r}")
    elif c.size and c.max() >= n_cells:
        raise MetricInputError(f"cells must be < n_cells = {n_cells}, got {int(c.max())}")
    keep = v != UNKNOWN_VALUE
    v, c = v[keep], c[keep]
    d = v - shift
    count = np.bincount(c, minlength=n_cells).astype(np.int64)
    total = np.bincount(c, weights=d, minlength=n_cells)
    total_sq = np.bincount(c, weights=d * d, minlength=n_cells)
    return count, total, total_sq


def sigma_from_moments(count, total, total_sq, shift: float = UNKNOWN_VALUE) -> np.ndarray:
    """Per-cell sample standard deviation (divisor n - 1) of the values that reached it.

    The MSD matrix of ``vsdns_seen``: cells with fewer than two samples, and cells
    whose squared-deviation sum is within rounding of zero (see
    :data:`MOMENT_RTOL`), get exactly 0.

    Parameters
    ----------
    count : array_like of int
        Number of samples per cell (any shape; integral floats are accepted).
    total, total_sq : array_like of float
        Sum and sum of squares of ``value - shift`` per cell, same shape as
        ``count``.
    shift : float, optional
        The shift used when accumulating. The variance does not depend on it; it
        is checked so that callers state the convention.

    Returns
    -------
    sigma : ndarray of float64
        Same shape as ``count``.

    Raises
    ------
    ValueError
        If the shapes differ, counts are negative or fractional, ``total_sq`` is
        negative, a cell without samples has a non-zero sum, or ``total ** 2 /
        count`` exceeds ``total_sq`` by more than rounding can explain.
    """
    n, s, s2 = _check_moments(count, total, total_sq)
    _check_shift(shift)
    many = n >= 2
    if not many.any():
        return np.zeros(n.shape, dtype=np.float64)
    m2 = _seen_m2(n, s, s2, _moment_eps(total, total_sq))
    return np.where(many, np.sqrt(m2 / np.maximum(n - 1.0, 1.0)), 0.0)


def _seen_m2(n, s, s2, eps) -> np.ndarray:
    """Per-cell sum of squared deviations of the seen values, rounding noise set to 0.

    Cells with fewer than two values get 0. Raises when ``total ** 2 / count``
    exceeds ``total_sq`` by more than rounding can explain (see :data:`MOMENT_RTOL`).
    """
    many = n >= 2
    with np.errstate(divide="ignore", invalid="ignore"):  # cells with 0 or 1 values: not used
        d = s2 - s * s / n
    tol = MOMENT_RTOL * eps * n * s2
    bad = many & (d < -tol)
    if bad.any():
        i = int(np.argmax(bad.ravel()))
        raise MetricInputError(
            "inconsistent moments: total**2 / count exceeds total_sq beyond rounding "
            f"in cell {i} (count={n.flat[i]!r}, total={s.flat[i]!r}, total_sq={s2.flat[i]!r})"
        )
    return np.where(many & (d > tol), d, 0.0)  # whole arrays, no gathers: each cell as alone


def nonzero_mean(sigma) -> float:
    """The mean of the sigmas above 0: a VSDNS. NaN when there are none (an empty map has no
    VSDNS; 0.0 would rank it as the best map)."""
    nonzero = np.asarray(sigma)[np.asarray(sigma) > 0.0]
    return float(nonzero.mean()) if nonzero.size else float("nan")


def vsdns_from_moments(count, total, total_sq, shift: float = UNKNOWN_VALUE) -> float:
    """VSDNS over the values that reached each cell (results column ``vsdns_seen``).

    Parameters
    ----------
    count, total, total_sq : array_like
        Per-cell accumulators, see :func:`sigma_from_moments`.
    shift : float, optional
        The shift used when accumulating (0.5 by default).

    Returns
    -------
    vsdns : float
        Mean of the non-zero per-cell sigmas. NaN when no cell has a non-zero
        sigma (an empty map has no VSDNS; 0.0 would rank it as the best map).

    Notes
    -----
    Lower is better according to the paper. A sigma is "non-zero" after the
    cancellation rule of :data:`MOMENT_RTOL`, so cells whose samples are all equal
    never count, however they were summed.
    """
    return nonzero_mean(sigma_from_moments(count, total, total_sq, shift))


def vsdns(values, cells) -> float:
    """VSDNS over the values that reached each cell, from samples and their cells.

    Parameters
    ----------
    values : array_like of float, shape (K,)
        Sensor-model values P(s_k|O), in [0, 1]. Values equal to 0.5 carry no
        evidence and are ignored.
    cells : array_like of int, shape (K,)
        Flat cell index of each value, non-negative.

    Returns
    -------
    vsdns : float
        Mean of the non-zero per-cell sample standard deviations; NaN when there
        are none (see :func:`vsdns_from_moments`).

    Examples
    --------
    Cell 0 has sigma 0.1414 (samples 0.9 and 0.7), cell 1 has sigma 0 and does
    not count:

    >>> vsdns([0.9, 0.7, 0.2, 0.2], [0, 0, 1, 1])  # doctest: +ELLIPSIS
    0.1414213562373...
    """
    count, total, total_sq = cell_moments(values, cells)
    return vsdns_from_moments(count, total, total_sq)


def literal_sigma_from_moments(count, total, total_sq, n_readings, shift: float = UNKNOWN_VALUE) -> np.ndarray:
    """Per-cell sample standard deviation over the paper's N layers, from the accumulators.

    Cell c has ``count[c]`` entries P(s_k|O) (the values other than 0.5 that reached
    it) and ``n_readings - count[c]`` entries 0 (the readings that gave it nothing);
    its sigma is their standard deviation with divisor N - 1. Computed without the
    entries: the seen values' squared-deviation sum (:func:`sigma_from_moments`'s,
    with its cancellation rule) plus the between-groups term
    ``mean_seen ** 2 * count * (N - count) / N`` (Chan et al.'s pairwise update),
    both non-negative, so no rounding can make the variance negative.

    Parameters
    ----------
    count, total, total_sq : array_like
        Per-cell accumulators of ``value - shift``, see :func:`sigma_from_moments`.
    n_readings : int
        N, the number of layers: every reading fused into the map (for a sweep, the
        readings of the geometry table, whether or not they reach a cell of the grid
        or give it a value other than 0.5 under this parameter set). At least
        ``max(count)``: a reading gives a cell at most one value.
    shift : float, optional
        The shift used when accumulating (0.5 by default). Unlike the seen sigma,
        the literal one depends on the values themselves (the zeros do not move),
        so it must be the right one.

    Returns
    -------
    sigma : ndarray of float64
        Same shape as ``count``; 0 where ``count`` is 0, where all N entries are
        equal, and everywhere when N < 2.
    """
    n, s, s2 = _check_moments(count, total, total_sq)
    h = _check_shift(shift)
    big_n = check_int(n_readings, "n_readings", 0)
    if n.size and n.max() > big_n:
        raise MetricInputError(
            f"n_readings = {big_n} is below the largest count {int(n.max())}: "
            "a reading gives a cell at most one value"
        )
    sigma = np.zeros(n.shape, dtype=np.float64)
    if big_n < 2:
        return sigma
    m2 = _seen_m2(n, s, s2, _moment_eps(total, total_sq))
    seen = n > 0
    mean_seen = np.where(seen, h + s / np.maximum(n, 1.0), 0.0)
    m2 = m2 + mean_seen * mean_seen * n * (big_n - n) / big_n
    return np.where(seen, np.sqrt(m2 / (big_n - 1.0)), 0.0)


def literal_vsdns_from_moments(count, total, total_sq, n_readings, shift: float = UNKNOWN_VALUE) -> float:
    """The paper's VSDNS, read literally (results column ``vsdns``).

    Parameters
    ----------
    count, total, total_sq : array_like
        Per-cell accumulators, see :func:`sigma_from_moments`.
    n_readings : int
        N, the number of readings fused into the map; see
        :func:`literal_sigma_from_moments`.
    shift : float, optional
        The shift used when accumulating (0.5 by default).

    Returns
    -------
    vsdns : float
        Mean of the non-zero sigmas of :func:`literal_sigma_from_moments`; NaN
        when there are none. Lower is better according to the paper.
    """
    return nonzero_mean(literal_sigma_from_moments(count, total, total_sq, n_readings, shift))


def literal_vsdns(values, cells, n_readings) -> float:
    """The paper's literal VSDNS from a map's samples, their cells and N.

    Parameters
    ----------
    values, cells : array_like, shape (K,)
        As for :func:`vsdns`; values equal to 0.5 are no entry (they count as 0).
    n_readings : int
        N, the number of readings fused into the map.

    Examples
    --------
    Two readings: cell 0 got 0.9 from both (entries 0.9, 0.9: sigma 0, does not
    count), cell 1 got 0.2 from one (entries 0.2, 0: sigma 0.1414):

    >>> literal_vsdns([0.9, 0.9, 0.2], [0, 0, 1], n_readings=2)  # doctest: +ELLIPSIS
    0.1414213562373...
    """
    count, total, total_sq = cell_moments(values, cells)
    return literal_vsdns_from_moments(count, total, total_sq, n_readings)


def _check_samples(values, cells):
    v = as_float_array(values, "values", ndim=1)
    c = np.asarray(cells)
    if c.ndim != 1:
        raise MetricInputError(f"cells must be 1-D, got shape {c.shape}")
    if c.size and not np.issubdtype(c.dtype, np.integer):
        raise MetricInputError(f"cells must hold integers, got dtype {c.dtype}")
    if v.shape != c.shape:
        raise MetricInputError(
            f"values and cells must have the same length, got {v.size} and {c.size}"
        )
    c = c.astype(np.intp, copy=False)
    if c.size and c.min() < 0:
        raise MetricInputError(f"cells must be non-negative, got {int(c.min())}")
    if v.size and not np.isfinite(v).all():
        raise MetricInputError("values must be finite")
    if v.size and (v.min() < 0.0 or v.max() > 1.0):
        raise MetricInputError(
            f"values must lie in [0, 1], got range [{v.min()!r}, {v.max()!r}]"
        )
    return v, c


def _check_shift(shift) -> float:
    if isinstance(shift, bool) or not isinstance(shift, numbers.Real) or not np.isfinite(shift):
        raise ParameterError(f"shift must be a finite real number, got {shift!r}")
    return float(shift)


def _check_moments(count, total, total_sq):
    n = as_float_array(count, "count")
    s = as_float_array(total, "total")
    s2 = as_float_array(total_sq, "total_sq")
    if not (n.shape == s.shape == s2.shape):
        raise MetricInputError(
            f"count, total and total_sq must have the same shape, got {n.shape}, {s.shape}, {s2.shape}"
        )
    for arr, name in ((n, "count"), (s, "total"), (s2, "total_sq")):
        if not np.isfinite(arr).all():
            raise MetricInputError(f"{name} must be finite")
    if (n < 0).any() or (n != np.round(n)).any():
        raise MetricInputError("count must hold non-negative integers")
    if (s2 < 0).any():
        raise MetricInputError(f"total_sq must be non-negative, got {s2.min()!r}")
    if ((n == 0) & ((s != 0) | (s2 != 0))).any():
        raise MetricInputError("a cell with count 0 must have total and total_sq 0")
    return n, s, s2


def _moment_eps(total, total_sq) -> float:
    """Machine epsilon of the accumulators' float type (float64 if not floating)."""
    dts = [np.asarray(a).dtype for a in (total, total_sq)]
    floats = [dt for dt in dts if np.issubdtype(dt, np.floating)]
    if not floats:
        return float(np.finfo(np.float64).eps)
    return float(max(np.finfo(dt).eps for dt in floats))
