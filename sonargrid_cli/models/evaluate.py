"""Compiling the map kernels for one sensor model, and evaluating a model anywhere.

Each model splits its formula in two (its own module): what a reading's cells share
(the entry's ``reading(params, s, free, out)``, once per reading) and the value of one
cell (``cell(coefficients, k, r, alpha)``, reading column ``k`` of the coefficients, so
the batched kernel keeps K sets' values in adjacent memory and evaluates them as one
vector). The map kernels (``fusion/``) and :func:`evaluate` are written against the
names :func:`reading_coefficients`, :func:`cell_value` and ``N_COEFFICIENTS``, which
:func:`specialise` binds to one model's functions and coefficient count when it compiles
them for that model: each formula is written once, and no kernel pays for a dispatch.
"""

from __future__ import annotations

import math
import threading
import types

import numpy as np
from numba import njit

from . import registry

#: The coefficients a reading's cells share, as the unspecialised kernels are written
#: (each model's own count, ``ModelEntry.n_coefficients``, replaces it in a specialised copy).
N_COEFFICIENTS = registry.DEFAULT_COEFFICIENTS


def reading_coefficients(params, s, free, out):
    """A model's per-reading function, as the kernels call it: bound by :func:`specialise`."""
    raise TypeError("a map kernel runs only as specialise() compiles it for one model")


def cell_value(coefficients, k, r, alpha):
    """A model's per-cell function, as the kernels call it: bound by :func:`specialise`."""
    raise TypeError("a map kernel runs only as specialise() compiles it for one model")


_SPECIALISED: dict[tuple, object] = {}
_SPECIALISING = threading.Lock()


def specialise(kernel, model, **bind):
    """``kernel`` (a compiled function calling :func:`reading_coefficients` and :func:`cell_value`)
    compiled for ``model`` alone (a model instance, an entry or a model's name).

    The kernel's own Python source is compiled again under its own name
    (``walk_one__proposed``) with ``reading_coefficients``, ``cell_value`` and
    ``N_COEFFICIENTS`` bound to the model's registered functions and coefficient count,
    and each of ``bind``'s names to its compiled function (a fusion rule's cell update,
    ``fusion.walk``; its name joins the copy's: ``walk_one__proposed__bayes_update``).
    The package's own models' copies are cached on disk like the kernel (the cache
    directory is keyed on every compiled source); a model from another package is
    compiled once per process. An unknown model is a ParameterError, never another model.
    """
    entry = registry.entry_for(model)
    key = (kernel, entry.name, entry.reading, entry.cell, *sorted(bind.items()))
    with _SPECIALISING:  # one copy per process, whichever worker thread asks first
        if key not in _SPECIALISED:
            _SPECIALISED[key] = _specialised_copy(kernel, entry, bind)
    return _SPECIALISED[key]


def _specialised_copy(kernel, entry, bind):
    """A new function of ``kernel``'s code with the model's formulas bound in (see :func:`specialise`)."""
    fn = getattr(kernel, "py_func", kernel)  # plain Python under NUMBA_DISABLE_JIT=1: stays so
    name = "__".join([fn.__name__, entry.name, *(getattr(f, "__name__", k) for k, f in sorted(bind.items()))])
    env = {**fn.__globals__, "reading_coefficients": entry.reading, "cell_value": entry.cell,
           "N_COEFFICIENTS": entry.n_coefficients, **bind}
    copy = types.FunctionType(fn.__code__.replace(co_name=name, co_qualname=name), env, name,
                              fn.__defaults__, fn.__closure__)
    copy.__qualname__ = name
    copy.__module__ = fn.__module__
    if fn is kernel:
        return copy
    options = {k: v for k, v in kernel.targetoptions.items() if k != "nopython"}
    # on disk only what the package's sources key (compiled_cache): a model or rule from outside is compiled per process
    ours = entry.builtin and all(getattr(f, "__module__", "").startswith(__package__.split(".")[0] + ".")
                                 for f in bind.values())
    return njit(**{**options, "cache": ours})(copy)


def model_rows(table, model):
    """``(rows, cone, region1_halfwidth)``: the table a kernel walks for ``model`` and what bounds it.

    For most models the geometry table itself, cut by the model's cone and Region 1 (refused
    if the table cannot serve them). A model with its own raster (``ModelEntry.raster``)
    walks its raster's rows, every one of them: cone and reach are unbounded.
    """
    entry = registry.entry_for(model)
    if entry.raster is not None:
        return entry.raster(table, model), math.inf, math.inf
    table.check_serves(model.cone_deg, model.region1_halfwidth)
    return table, float(model.cone_deg), float(model.region1_halfwidth)


def extent_passes(kernel, table, models, parts: int, caller: str, **bind):
    """What a batched build runs: ``(kernel for the model (and ``bind``, see :func:`specialise`), passes)``,
    one pass per extent.

    ``models`` are K parameter sets of one model; each pass is ``(params (k, n_params), cone,
    region1_halfwidth, members, rows)`` for the sets sharing that cone and Region-1
    half-width (they skip the same rows) or, for a model with its own raster, that raster
    (:func:`model_rows`); ``members`` are their indices in ``models``, ``rows`` the table the
    pass walks. Refuses parts < 1, mixed models and a set the table cannot serve, naming ``caller``.
    """
    if parts < 1:
        raise ValueError(f"parts must be >= 1 (got {parts})")
    names = {m.name for m in models}
    if len(names) != 1:
        raise ValueError(f"{caller} fuses sets of one model (got {sorted(names)})")
    entry = registry.entry_for(models[0])
    groups: dict[tuple, list[int]] = {}
    for i, m in enumerate(models):
        key = entry.raster_key(m) if entry.raster is not None else (float(m.cone_deg), float(m.region1_halfwidth))
        groups.setdefault(key, []).append(i)
    passes = []
    for members in groups.values():
        rows, cone, halfwidth = model_rows(table, models[members[0]])
        passes.append((np.array([models[i].params() for i in members], dtype=np.float64), cone, halfwidth,
                       np.array(members, dtype=np.int64), rows))
    return specialise(kernel, models[0], **bind), passes


@njit(cache=True, nogil=True)
def _evaluate_flat(params, r, alpha, s, free, out):
    column = np.empty(N_COEFFICIENTS)
    coefficients = column.reshape((N_COEFFICIENTS, 1))
    for i in range(out.size):
        reading_coefficients(params, s[i], free[i], column)
        out[i] = cell_value(coefficients, 0, r[i], alpha[i])


def evaluate(model, params: np.ndarray, r, alpha, s, free=False) -> np.ndarray:
    """P(s|O) of ``model`` (a name, entry or instance) with ``params``: broadcast r, alpha, s
    (and free) and evaluate the model at every element."""
    r, alpha, s, free = np.broadcast_arrays(
        np.asarray(r, dtype=np.float64), np.asarray(alpha, dtype=np.float64),
        np.asarray(s, dtype=np.float64), np.asarray(free, dtype=np.bool_))
    if np.any(alpha < 0) or np.any(alpha > 180):
        raise ValueError("alpha must lie in [0, 180] degrees")
    out = np.empty(r.shape, dtype=np.float64)
    specialise(_evaluate_flat, model)(
        np.asarray(params, dtype=np.float64), np.ascontiguousarray(r).ravel(),
        np.ascontiguousarray(alpha).ravel(), np.ascontiguousarray(s).ravel(),
        np.ascontiguousarray(free).ravel(), out.reshape(-1))
    return out
