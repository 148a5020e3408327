"""Shared checks and coercions for the metrics: one place for the dtype rule.

Every public metric validates its inputs here first, then coerces them to
float64 (or bool/int) copies or read-only views, so no metric can mutate a
caller's grid.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..errors import ParameterError, SonargridError

__all__ = ["MetricInputError"]


class MetricInputError(SonargridError, ValueError):
    """An array handed to a metric has the wrong shape, dtype or values."""


def _check_real_dtype(arr: np.ndarray, name: str) -> None:
    if arr.dtype == object or not (
        np.issubdtype(arr.dtype, np.number) or np.issubdtype(arr.dtype, np.bool_)
    ):
        raise MetricInputError(f"{name} must be a real numeric array, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.complexfloating):
        raise MetricInputError(f"{name} must be real, got dtype {arr.dtype}")


def as_float_array(values, name: str, ndim: int | None = None) -> np.ndarray:
    """Return ``values`` as a float64 array (a copy when a cast is needed)."""
    arr = np.asarray(values)
    _check_real_dtype(arr, name)
    if ndim is not None and arr.ndim != ndim:
        raise MetricInputError(f"{name} must be {ndim}-D, got shape {arr.shape}")
    return arr.astype(np.float64, copy=False)


def as_grid(grid, name: str = "grid", allow_nan: bool = False) -> np.ndarray:
    """Return a 2-D float64 posterior grid with values in [0, 1]."""
    arr = as_float_array(grid, name, ndim=2)
    finite = np.isfinite(arr)
    if not allow_nan and not finite.all():
        bad = np.argwhere(~finite)[0]
        raise MetricInputError(
            f"{name} must be finite, got {arr[tuple(bad)]!r} at [iy, ix] = {tuple(int(i) for i in bad)}"
        )
    vals = arr[finite]
    if vals.size and (vals.min() < 0.0 or vals.max() > 1.0):
        raise MetricInputError(
            f"{name} values must lie in [0, 1], got range [{vals.min()!r}, {vals.max()!r}]"
        )
    return arr


def check_same_shape(a: np.ndarray, b: np.ndarray, name_a: str, name_b: str) -> None:
    if a.shape != b.shape:
        raise MetricInputError(
            f"{name_a} and {name_b} must have the same shape, got {a.shape} and {b.shape}"
        )


def as_truth(truth, name: str = "truth") -> np.ndarray:
    """Return a 2-D boolean true-occupancy grid; values must be exactly 0 or 1."""
    arr = np.asarray(truth)
    _check_real_dtype(arr, name)
    if arr.ndim != 2:
        raise MetricInputError(f"{name} must be 2-D, got shape {arr.shape}")
    if arr.dtype != np.bool_:
        ok = (arr == 0) | (arr == 1)
        if not ok.all():
            bad = np.argwhere(~ok)[0]
            raise MetricInputError(
                f"{name} must hold only 0 and 1, got {arr[tuple(bad)]!r} at [iy, ix] = "
                f"{tuple(int(i) for i in bad)}"
            )
    return arr.astype(bool)


def check_threshold(threshold, name: str = "threshold") -> float:
    if isinstance(threshold, bool) or not isinstance(threshold, numbers.Real):
        raise ParameterError(f"{name} must be a real number, got {threshold!r}")
    t = float(threshold)
    if not 0.0 <= t <= 1.0:
        raise ParameterError(f"{name} must lie in [0, 1], got {threshold!r}")
    return t


def check_number(value, name: str, positive: bool = False) -> float:
    """``value`` as a float: a finite real number > 0 (``positive``) or >= 0, else a ParameterError."""
    if (isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value)
            or value < 0 or (positive and value == 0)):
        raise ParameterError(f"{name} must be a finite number {'>' if positive else '>='} 0, got {value!r}")
    return float(value)


def as_posterior_stack(maps) -> np.ndarray:
    """``maps`` as a (K, H, W) float64 stack of K >= 1 finite posteriors in [0, 1]."""
    stack = as_float_array(maps, "maps", ndim=3)
    if stack.shape[0] == 0:
        raise MetricInputError("maps must hold at least one map, got shape (0, ...)")
    if not np.isfinite(stack).all() or stack.min() < 0.0 or stack.max() > 1.0:
        raise MetricInputError("maps must be finite posteriors in [0, 1]")
    return stack


def check_int(value, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise ParameterError(f"{name} must be >= {minimum}, got {value!r}")
    return int(value)
