"""The compiled entry points that evaluate any sensor model by its code.

Each model splits its formula in two (its own module): what a reading's cells share
(``*_reading``, once per reading) and the value of one cell (``*_cell``, reading column
``k`` of the coefficients, so the batched kernel keeps K sets' values in adjacent
memory and evaluates them as one vector). The map
kernels and the public ``evaluate`` are written against :func:`reading_coefficients`
and :func:`cell_value` (a dispatch by code over the built-in models), and run as
:func:`specialise` compiles them for one model, so each formula is written once and
no kernel pays for the other models. An unknown code raises, never falls back to
another model.
"""

from __future__ import annotations

import threading
import types

import numpy as np
from numba import njit

from . import registry
from .elfes import ELFES, elfes_cell, elfes_reading
from .mrpt import MRPT, mrpt_cell, mrpt_reading
from .proposed import PROPOSED, proposed_cell, proposed_reading
from .ros import ROS, ros_cell, ros_reading
from .standard import STANDARD, standard_cell, standard_reading

N_COEFFICIENTS = 9


@njit(cache=True)
def reading_coefficients(code, params, s, free, out):
    """Fill ``out`` (length N_COEFFICIENTS) for one reading of range ``s`` cells."""
    if code == PROPOSED:
        proposed_reading(s, free, params[0], params[1], params[2], params[3], params[4], out)
    elif code == STANDARD:
        standard_reading(s, free, params[0], params[1], params[2], params[3], out)
    elif code == ELFES:
        elfes_reading(s, free, params[0], params[1], params[2], params[3], params[4], out)
    elif code == ROS:
        ros_reading(s, free, params[0], params[1], params[2], params[3], out)
    elif code == MRPT:
        mrpt_reading(s, free, params[0], params[1], params[2], params[3], out)
    else:  # unreachable: callers go through ``specialise``, which refuses an unknown code
        out[:] = np.nan


@njit(cache=True)
def cell_value(code, coefficients, k, r, alpha):
    """P(s|O) of one cell, from column ``k`` of its reading's coefficients (N_COEFFICIENTS, K)."""
    if code == PROPOSED:
        return proposed_cell(r, alpha, coefficients, k)
    if code == STANDARD:
        return standard_cell(r, alpha, coefficients, k)
    if code == ELFES:
        return elfes_cell(r, alpha, coefficients, k)
    if code == ROS:
        return ros_cell(r, alpha, coefficients, k)
    if code == MRPT:
        return mrpt_cell(r, alpha, coefficients, k)
    return np.nan  # unreachable (see ``specialise``); no raise: it would slow every cell's call


_SPECIALISED: dict[tuple, object] = {}
_SPECIALISING = threading.Lock()


def specialise(kernel, code: int):
    """``kernel`` (a compiled function calling the dispatch) compiled for the model of ``code`` alone.

    The kernel's own Python source is compiled again under its own name
    (``accumulate_map__proposed``) with ``reading_coefficients`` and ``cell_value`` bound
    to the model's registered functions: no per-cell dispatch on the code (a chain of
    five models per cell made the map kernel twice as slow as two). Built-in models'
    copies are cached on disk like the kernel (the cache directory is keyed on every
    compiled source); a model registered from outside is compiled once per process.
    An unknown code is a ParameterError, never another model.
    """
    entry = registry.by_code(code)
    key = (kernel, code)
    with _SPECIALISING:  # one copy per process, whichever worker thread asks first
        if key not in _SPECIALISED:
            _SPECIALISED[key] = _specialised_copy(kernel, entry)
    return _SPECIALISED[key]


def _specialised_copy(kernel, entry):
    """A new function of ``kernel``'s code with the model's formulas bound in (see :func:`specialise`)."""
    fn = getattr(kernel, "py_func", kernel)  # plain Python under NUMBA_DISABLE_JIT=1: stays so
    name = f"{fn.__name__}__{entry.name}"
    env = {**fn.__globals__, "reading_coefficients": entry.reading, "cell_value": entry.cell}
    copy = types.FunctionType(fn.__code__.replace(co_name=name, co_qualname=name), env, name,
                              fn.__defaults__, fn.__closure__)
    copy.__qualname__ = name
    copy.__module__ = fn.__module__
    if fn is kernel:
        return copy
    options = {k: v for k, v in kernel.targetoptions.items() if k != "nopython"}
    return njit(**{**options, "cache": entry.builtin})(copy)


def extent_passes(kernel, table, models, parts: int, caller: str):
    """What a batched build runs: ``(code, kernel for the model, passes)``, one pass per extent.

    ``models`` are K parameter sets of one model; each pass is ``(params (k, n_params), cone,
    region1_halfwidth, members)`` for the sets sharing that cone and Region-1 half-width
    (they skip the same rows), ``members`` their indices in ``models``. Refuses parts < 1,
    mixed models and a set the table cannot serve, naming ``caller``.
    """
    if parts < 1:
        raise ValueError(f"parts must be >= 1 (got {parts})")
    codes = {m.code for m in models}
    if len(codes) != 1:
        raise ValueError(f"{caller} fuses sets of one model (got codes {sorted(codes)})")
    groups: dict[tuple[float, float], list[int]] = {}
    for i, m in enumerate(models):
        table.check_serves(m.cone_deg, m.region1_halfwidth)
        groups.setdefault((float(m.cone_deg), float(m.region1_halfwidth)), []).append(i)
    code = codes.pop()
    passes = [(np.array([models[i].params() for i in members], dtype=np.float64), cone, halfwidth,
               np.array(members, dtype=np.int64)) for (cone, halfwidth), members in groups.items()]
    return code, specialise(kernel, code), passes


@njit(cache=True, nogil=True)
def _evaluate_flat(code, params, r, alpha, s, free, out):
    column = np.empty(N_COEFFICIENTS)
    coefficients = column.reshape((N_COEFFICIENTS, 1))
    for i in range(out.size):
        reading_coefficients(code, params, s[i], free[i], column)
        out[i] = cell_value(code, coefficients, 0, r[i], alpha[i])


def evaluate(code: int, params: np.ndarray, r, alpha, s, free=False) -> np.ndarray:
    """Broadcast r, alpha, s (and free) and evaluate the model at every element."""
    r, alpha, s, free = np.broadcast_arrays(
        np.asarray(r, dtype=np.float64), np.asarray(alpha, dtype=np.float64),
        np.asarray(s, dtype=np.float64), np.asarray(free, dtype=np.bool_))
    if np.any(alpha < 0) or np.any(alpha > 180):
        raise ValueError("alpha must lie in [0, 180] degrees")
    out = np.empty(r.shape, dtype=np.float64)
    specialise(_evaluate_flat, code)(
        code, np.asarray(params, dtype=np.float64), np.ascontiguousarray(r).ravel(),
        np.ascontiguousarray(alpha).ravel(), np.ascontiguousarray(s).ravel(),
        np.ascontiguousarray(free).ravel(), out.reshape(-1))
    return out
