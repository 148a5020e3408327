"""VSDNS: the mean of the non-zero per-cell standard deviations (metrics.md, section 1).

The samples of a cell are the sensor-model values P(s_k|O) that went into its
Bayesian update. Everything here works from three per-cell accumulators (count,
sum and sum of squares of ``value - shift``) because the map kernel builds them in
the same pass that builds the map; :func:`cell_moments` is the plain numpy way to
build them from a flat list of samples.
"""

from __future__ import annotations

import numbers

import numpy as np

from ..errors import ParameterError
from ._validate import MetricInputError, as_float_array

__all__ = [
    "MOMENT_RTOL",
    "UNKNOWN_VALUE",
    "cell_moments",
    "sigma_from_moments",
    "vsdns_from_moments",
    "vsdns",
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
    """Per-cell sample standard deviation (divisor N - 1) from the accumulators.

    This is the paper's MSD matrix: cells with fewer than two samples, and cells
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
    eps = _moment_eps(total, total_sq)
    sigma = np.zeros(n.shape, dtype=np.float64)
    many = n >= 2
    if not many.any():
        return sigma
    nm, sm, s2m = n[many], s[many], s2[many]
    m2 = s2m - sm * sm / nm
    tol = MOMENT_RTOL * eps * nm * s2m
    if (m2 < -tol).any():
        i = np.flatnonzero(many)[np.argmax(m2 < -tol)]
        raise MetricInputError(
            "inconsistent moments: total**2 / count exceeds total_sq beyond rounding "
            f"in cell {int(i)} (count={n.flat[i]!r}, total={s.flat[i]!r}, total_sq={s2.flat[i]!r})"
        )
    m2 = np.where(m2 <= tol, 0.0, m2)
    sigma[many] = np.sqrt(m2 / (nm - 1.0))
    return sigma


def vsdns_from_moments(count, total, total_sq, shift: float = UNKNOWN_VALUE) -> float:
    """VSDNS of a map from its per-cell accumulators.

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
    sigma = sigma_from_moments(count, total, total_sq, shift)
    nonzero = sigma[sigma > 0.0]
    if nonzero.size == 0:
        return float("nan")
    return float(nonzero.mean())


def vsdns(values, cells) -> float:
    """VSDNS of a map from its samples and their cells.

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
