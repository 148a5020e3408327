"""Bayesian fusion (the paper's eqs. 5-6) as summed log-odds, with the sequential form as oracle."""

from __future__ import annotations

import numpy as np


def logit(p) -> np.ndarray:
    """log(p / (1 - p)); exactly -inf at p = 0 and +inf at p = 1, never NaN for p in [0, 1]."""
    p = np.asarray(p, dtype=np.float64)
    with np.errstate(divide="ignore"):
        return np.log(p) - np.log1p(-p)


def posterior(logodds, prior: float = 0.5, clamp: tuple[float, float] | None = None) -> np.ndarray:
    """P(O | all readings) from the summed log-odds of the readings.

    ``clamp`` (low, high) bounds the result, as OctoMap and Cartographer do; off by default.
    A log-odds of -inf gives exactly 0. Each step writes into one new array: the same
    values as ``1 / (1 + exp(-total))``, without its four temporaries (a third of the time
    on a sweep's stacks of maps).
    """
    total = np.asarray(logodds, dtype=np.float64)
    result = np.add(total, logit(prior), out=np.empty(total.shape))
    np.negative(result, out=result)
    with np.errstate(over="ignore"):
        np.exp(result, out=result)
    result += 1.0
    np.divide(1.0, result, out=result)
    if clamp is not None:
        np.clip(result, clamp[0], clamp[1], out=result)
    return result


def sequential_update(prior, p_s_occupied) -> np.ndarray:
    """One step of recursive Bayes (eq. 6 in its standard form): the test oracle."""
    prior = np.asarray(prior, dtype=np.float64)
    p = np.asarray(p_s_occupied, dtype=np.float64)
    numerator = p * prior
    denominator = numerator + (1.0 - p) * (1.0 - prior)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(denominator > 0, numerator / np.where(denominator > 0, denominator, 1.0), prior)
