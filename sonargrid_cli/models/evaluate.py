"""The compiled entry points that evaluate any sensor model by its code.

Each model splits its formula in two (its own module): what a reading's cells share
(``*_reading``, once per reading) and the value of one cell (``*_cell``). The map
kernel and the public ``p_occupied`` both go through :func:`reading_coefficients`
and :func:`cell_value`, so each formula is written once.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .proposed import PROPOSED, proposed_cell, proposed_reading
from .standard import standard_cell, standard_reading

N_COEFFICIENTS = 9


@njit(cache=True)
def reading_coefficients(code, params, s, free, out):
    """Fill ``out`` (length N_COEFFICIENTS) for one reading of range ``s`` cells."""
    if code == PROPOSED:
        proposed_reading(s, free, params[0], params[1], params[2], params[3], params[4], out)
    else:
        standard_reading(s, free, params[0], params[1], params[2], params[3], out)


@njit(cache=True)
def cell_value(code, coefficients, r, alpha):
    """P(s|O) of one cell, from its reading's coefficients."""
    if code == PROPOSED:
        return proposed_cell(r, alpha, coefficients)
    return standard_cell(r, alpha, coefficients)


@njit(cache=True)
def _evaluate_flat(code, params, r, alpha, s, free, out):
    coefficients = np.empty(N_COEFFICIENTS)
    for i in range(out.size):
        reading_coefficients(code, params, s[i], free[i], coefficients)
        out[i] = cell_value(code, coefficients, r[i], alpha[i])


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
