"""One compiled entry point that evaluates any sensor model by its code.

The map kernels and the public ``p_occupied`` both go through :func:`model_value`, so
each model's formula is written once (in its own module).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .proposed import PROPOSED, proposed_value
from .standard import standard_value


@njit(cache=True)
def model_value(code, params, r, alpha, s, free):
    """P(s|O) of one cell for the model with the given code and parameter vector."""
    if code == PROPOSED:
        return proposed_value(r, alpha, s, free, params[0], params[1], params[2], params[3], params[4])
    return standard_value(r, alpha, s, free, params[0], params[1], params[2], params[3])


@njit(cache=True)
def _evaluate_flat(code, params, r, alpha, s, free, out):
    for i in range(out.size):
        out[i] = model_value(code, params, r[i], alpha[i], s[i], free[i])


def evaluate(code: int, params: np.ndarray, r, alpha, s, free=False) -> np.ndarray:
    """Broadcast r, alpha, s (and free) and evaluate the model at every element."""
    r, alpha, s, free = np.broadcast_arrays(
        np.asarray(r, dtype=np.float64), np.asarray(alpha, dtype=np.float64),
        np.asarray(s, dtype=np.float64), np.asarray(free, dtype=np.bool_))
    if np.any(alpha < 0) or np.any(alpha > 180):
        raise ValueError("alpha must lie in [0, 180] degrees")
    out = np.empty(r.shape, dtype=np.float64)
    _evaluate_flat(code, params, np.ascontiguousarray(r).ravel(), np.ascontiguousarray(alpha).ravel(),
                   np.ascontiguousarray(s).ravel(), np.ascontiguousarray(free).ravel(), out.reshape(-1))
    return out
