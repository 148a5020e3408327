"""The walk over a geometry table that every rule's map kernels share, once per shape.

A walk visits each reading's rows (cells) in table order, skips the rows beyond the
model's cone and reach, evaluates the model's P(s|O) there and hands the reading's
values to the rule at once:

- :func:`walk_one`, one parameter set: ``update_reading(state, part, cells, p, n)`` with
  the reading's ``n`` cells whose P(s|O) is not 0.5 (a value of 0.5 says nothing under
  every rule), in table order;
- :func:`walk_many`, K sets of one model and one extent (they skip the same rows):
  ``update_readings(state, part, cells, p, n)`` with ``p`` (rows, K): every row's K values
  (0.5s included, so the rule's loop over the sets stays one vector loop without a branch).

``part`` is the reading's firing cycle modulo ``parts`` (the interleaved parts of the
log: even and odd cycles for two). ``state`` is the rule's tuple of arrays (and scalars);
the rule allocates it before the walk and reads it out after. The rule is called once
per reading, not per cell: numba counts references to the arrays it unpacks from the
state at every call, which per cell made the walk 5x slower.

:func:`specialise` compiles a walk for one model (its ``reading_coefficients``,
``cell_value``, ``N_COEFFICIENTS``) and one rule's update, the way
``models.evaluate.specialise`` binds a model, so no kernel pays for a dispatch and a new
rule writes only its update (``fusion/bayes_kernels.py``, ``fusion/dempster.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..models import evaluate
from ..models.evaluate import N_COEFFICIENTS, cell_value, reading_coefficients


def update_reading(state, part, cells, p, n):
    """A rule's one-set update, as :func:`walk_one` calls it: bound by :func:`specialise`."""
    raise TypeError("a walk runs only as specialise() compiles it for one rule")


def update_readings(state, part, cells, p, n):
    """A rule's K-set update, as :func:`walk_many` calls it: bound by :func:`specialise`."""
    raise TypeError("a walk runs only as specialise() compiles it for one rule")


@njit(cache=True, nogil=True)
def _longest_reading(offsets):
    longest = 0
    for i in range(offsets.size - 1):
        longest = max(longest, offsets[i + 1] - offsets[i])
    return longest


@njit(cache=True, nogil=True)
def walk_one(params, cone_deg, region1_halfwidth, offsets, cell, r, alpha, s, free, cycle, parts, state):
    """Every row of the table under one parameter set ``params``, in log order (see the module)."""
    column = np.empty(N_COEFFICIENTS)
    coefficients = column.reshape((N_COEFFICIENTS, 1))  # the cell functions' layout: one set, column 0
    longest = _longest_reading(offsets)
    cells = np.empty(longest, dtype=np.int64)
    p = np.empty(longest)
    for i in range(offsets.size - 1):
        s_i = s[i]
        reach = s_i if free[i] else s_i + region1_halfwidth
        reading_coefficients(params, s_i, free[i], column)
        n = 0
        for j in range(offsets[i], offsets[i + 1]):
            a = alpha[j]
            if a > cone_deg:
                break  # a reading's rows are in order of alpha
            r_j = r[j]
            if r_j > reach:
                continue
            value = cell_value(coefficients, 0, r_j, a)
            if value != 0.5:
                cells[n] = cell[j]
                p[n] = value
                n += 1
        if n:
            update_reading(state, cycle[i] % parts, cells, p, n)


@njit(cache=True, nogil=True, error_model="numpy")
def walk_many(params, cone_deg, region1_halfwidth, offsets, cell, r, alpha, s, free, cycle, parts, state):
    """Every row of the table under the K parameter sets of ``params`` (K, n), sharing the cone
    ``cone_deg`` and the Region-1 half-width ``region1_halfwidth``, in log order.

    The coefficients are kept one column per set, so the K values of a row are one vector loop.
    """
    n_sets = params.shape[0]
    column = np.empty(N_COEFFICIENTS)
    coefficients = np.empty((N_COEFFICIENTS, n_sets))
    longest = _longest_reading(offsets)
    cells = np.empty(longest, dtype=np.int64)
    p = np.empty((longest, n_sets))
    for i in range(offsets.size - 1):
        s_i = s[i]
        reach = s_i if free[i] else s_i + region1_halfwidth
        for k in range(n_sets):
            reading_coefficients(params[k], s_i, free[i], column)
            for q in range(N_COEFFICIENTS):
                coefficients[q, k] = column[q]
        n = 0
        for j in range(offsets[i], offsets[i + 1]):
            a = alpha[j]
            if a > cone_deg:
                break
            r_j = r[j]
            if r_j > reach:
                continue
            for k in range(n_sets):
                p[n, k] = cell_value(coefficients, k, r_j, a)
            cells[n] = cell[j]
            n += 1
        if n:
            update_readings(state, cycle[i] % parts, cells, p, n)


def specialise(walk, model, update):
    """``walk`` (:func:`walk_one` or :func:`walk_many`) compiled for ``model`` and the rule's
    compiled ``update`` (its ``update_reading`` or ``update_readings``)."""
    name = getattr(walk, "py_func", walk).__name__  # plain Python under NUMBA_DISABLE_JIT=1 (or a test's)
    return evaluate.specialise(walk, model, **{_UPDATE[name]: update})


def extent_passes(table, models, parts: int, caller: str, update):
    """:func:`walk_many` for ``models`` (K sets of one model) and ``update``, and its passes:
    ``(walk, [(params, cone, region1_halfwidth, members), ...])`` (``models.evaluate.extent_passes``)."""
    return evaluate.extent_passes(walk_many, table, models, parts, caller, update_readings=update)


_UPDATE = {"walk_one": "update_reading", "walk_many": "update_readings"}
