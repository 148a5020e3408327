"""The sensor-model registry: one entry per model, read by the sweep, ``map``, the report and the CLI help.

An entry says everything the rest of the package needs about a model: its name, its
parameters (defaults, units, figure labels, which come from the log or grid), the
constraints a sweep checks on every point, the cone and Region-1 extent the geometry
table must serve, and its compiled per-reading and per-cell functions with the number of
coefficients they pass between them. Adding a model is one module that defines those
and calls :func:`register`, its class a dataclass of the parameters on
:class:`~.base.SensorModel` (which derives the rest from the entry); a model in another installed package names that module (or
its entry) under the ``sonargrid.models`` entry-point group, and :func:`discover` loads
it wherever ``sonargrid_cli.models`` is imported (the CLI, every worker process).

Every model declares its compiled functions as the kernels call them,
``reading(params, s, free, out)`` (``out`` 1-D, ``n_coefficients`` long) and
``cell(coefficients, k, r, alpha)`` (column ``k`` of ``coefficients``, one column per
parameter set: the batched kernel keeps K sets' values side by side); the kernels are
compiled for each model apart (:func:`sonargrid_cli.models.evaluate.specialise`):
cached on disk for the package's own models, once per process for another package's.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ..errors import ParameterError
from ..geometry.grid import MAX_CELLS, MAX_COORDINATE_M

#: Slack on non-strict cross-parameter inequalities (float round-off of ties).
EPS = 1e-12
#: Coefficients a model's reading function passes to its cell function, unless it says otherwise.
DEFAULT_COEFFICIENTS = 9
#: The entry-point group through which other packages add models.
ENTRY_POINT_GROUP = "sonargrid.models"
PACKAGE_DIR = Path(__file__).resolve().parent.parent
#: Facts a parameter can take from the log and grid when left out: ``max_range`` is the
#: log's maximum range in cells, ``resolution`` the grid's metres per cell.
LOG_FACTS = ("max_range", "resolution")
#: The longest length a model parameter may have, cells: the diagonal of the largest square
#: grid (MAX_CELLS cells, 7,071 a side), 1 km at the default 0.1 m. No cell of a map lies
#: further from a sensor, so a longer Region 1 or range means nothing (and 1e20 cells
#: overflows the cone table's arithmetic).
MAX_LENGTH_CELLS = float(round((2 * MAX_CELLS) ** 0.5))
#: The longest length a model parameter in metres may have: no pose or echo lies further.
MAX_LENGTH_M = float(MAX_COORDINATE_M)


def length_constraint(name: str, unit: str = "cells") -> "Constraint":
    """A length parameter at most :data:`MAX_LENGTH_CELLS` (or :data:`MAX_LENGTH_M`): no grid reaches further."""
    limit = MAX_LENGTH_CELLS if unit == "cells" else MAX_LENGTH_M
    return constraint(f"{name} <= {limit:g} {unit} (no grid reaches further)", name, lambda v: v[name] <= limit)


@dataclass(frozen=True)
class Constraint:
    """One invariant over a point: ``test(columns) -> bool array`` (True = valid)."""

    text: str
    names: tuple[str, ...]
    test: Callable[[Mapping[str, np.ndarray]], np.ndarray] = field(repr=False, compare=False)


def constraint(text: str, names: str, test: Callable[..., np.ndarray]) -> Constraint:
    return Constraint(text, tuple(names.split()), test)


@dataclass(frozen=True)
class Parameter:
    """One model parameter. ``default`` None: filled from the log (``from_log``) when left out.

    ``source`` says where the default comes from, so that a "default" row is not taken for
    the tool's or the authors' own when it is ours: ``"MRPT: COccupancyGridMap2D.h,
    TInsertionOptions"``, ``"authors: ..."``, ``"ours: ..."`` (the help and the report
    print it; empty for a plugin that says nothing, printed as "source not stated").
    """

    name: str
    default: float | None
    unit: str
    label: str
    doc: str
    from_log: str | None = None
    source: str = ""

    def __post_init__(self) -> None:
        if (self.default is None) != (self.from_log is not None) or (
                self.from_log is not None and self.from_log not in LOG_FACTS):
            raise ValueError(f"parameter {self.name}: give a default or one of {LOG_FACTS} as from_log")


@dataclass(frozen=True)
class ModelEntry:
    """A registered sensor model.

    ``extent(columns)`` gives, from the parameter columns (arrays), the cone half-width
    (degrees) and the Region-1 half-width (cells) each point needs the table to serve.
    ``reading``/``cell`` are the compiled functions the kernels call (module docstring);
    ``n_coefficients`` how many values ``reading`` writes for ``cell``. ``cls`` builds a
    model instance from the parameters; it has a ``name`` attribute equal to the entry's.

    ``raster``, for a model that decides its cells itself (MRPT's scan fill cannot be told
    from a cell's r and alpha): ``raster(table, model)`` returns the table the kernels walk
    for that model, one row per cell it updates, its (r, alpha) what ``cell`` reads, served
    for any cone; sets with equal ``raster_key(model)`` share one.
    """

    name: str
    cls: type
    parameter_specs: tuple[Parameter, ...]
    constraints: tuple[Constraint, ...]
    extent: Callable[[Mapping[str, np.ndarray]], tuple[Any, Any]] = field(repr=False, compare=False)
    reading: Callable = field(repr=False, compare=False)
    cell: Callable = field(repr=False, compare=False)
    title: str = ""
    cone_parameter: str = ""  # the parameter that is the cone's half-width, if one is
    n_coefficients: int = DEFAULT_COEFFICIENTS
    raster: Callable | None = field(default=None, repr=False, compare=False)
    raster_key: Callable | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if (self.raster is None) != (self.raster_key is None):
            raise ValueError(f"model {self.name}: give raster and raster_key together")
        if self.cone_parameter and self.cone_parameter not in self.parameters:
            raise ValueError(f"model {self.name}: cone_parameter {self.cone_parameter!r} is not a parameter")
        if getattr(self.cls, "name", None) != self.name:
            raise ValueError(f"model {self.name}: its class {self.cls.__name__} must have name = {self.name!r}")
        if not (isinstance(self.n_coefficients, int) and self.n_coefficients >= 1):
            raise ValueError(f"model {self.name}: n_coefficients must be a whole number >= 1")

    @property
    def builtin(self) -> bool:
        """Whether the model is the package's own: its compiled code is cached on disk (the cache
        directory is keyed on the package's compiled sources, not on another package's)."""
        return all(PACKAGE_DIR in f.parents for f in self.source_files)

    @property
    def parameters(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameter_specs)

    @property
    def defaults(self) -> dict[str, float | None]:
        return {p.name: p.default for p in self.parameter_specs}

    @property
    def labels(self) -> dict[str, str]:
        return {p.name: p.label for p in self.parameter_specs}

    @property
    def source_files(self) -> tuple[Path, ...]:
        """The files of the model's class and compiled functions (keyed by the run fingerprint)."""
        functions = (self.cls, self.reading, self.cell) + ((self.raster,) if self.raster else ())
        return tuple(sorted({Path(inspect.getsourcefile(getattr(f, "py_func", f))) for f in functions}))

    def help(self) -> str:
        """One line for CLI help: ``name: p (default unit), ... (defaults: where they come from)``."""
        parts = [f"{p.name} ({'from the log' if p.default is None else f'{p.default:g}'}"
                 f"{' ' + p.unit if p.unit else ''})" for p in self.parameter_specs]
        return f"{self.name}: {', '.join(parts)} (defaults: {self.sources()})"

    def sources(self) -> str:
        """Where the defaults come from, one clause per source: ``half_aperture, ...: MRPT: ...; ...: ours``."""
        by_source: dict[str, list[str]] = {}
        for p in self.parameter_specs:
            if p.default is not None:
                by_source.setdefault(p.source or "source not stated", []).append(p.name)
        return "; ".join(f"{', '.join(names)}: {source}" for source, names in by_source.items())


MODELS: dict[str, ModelEntry] = {}


def register(entry: ModelEntry) -> ModelEntry:
    """Add a model; its name must be new."""
    if entry.name in MODELS:
        raise ValueError(f"model {entry.name!r} is already registered")
    MODELS[entry.name] = entry
    return entry


def unregister(name: str) -> None:
    """Remove a model (tests that register a toy model clean up with this)."""
    MODELS.pop(name, None)


def get(name: str) -> ModelEntry:
    """The entry called ``name``; an unknown name is a ParameterError listing the models."""
    try:
        return MODELS[name]
    except KeyError:
        raise ParameterError(f"unknown model {name!r} (choose from {', '.join(MODELS)})") from None


def entry_for(model) -> ModelEntry:
    """The entry of ``model``: a model instance (by its ``name``), an entry, or a name."""
    if isinstance(model, ModelEntry):
        return model
    return get(model if isinstance(model, str) else model.name)


def check_parameters(model) -> None:
    """Refuse ``model`` (an instance) unless its entry's constraints hold: the invariants stated
    once, for the class (its ``__post_init__`` calls this) and for a sweep (which checks the same
    constraints on every point). ParameterError naming the first that fails, with the values."""
    entry = entry_for(model)
    values = {n: getattr(model, n) for n in entry.parameters if getattr(model, n, None) is not None}
    for name, value in values.items():
        if not np.isfinite(value):
            raise ParameterError(f"{name} must be a finite number (got {value!r})")
    columns = {n: np.asarray(float(v)) for n, v in values.items()}
    for c in entry.constraints:
        if all(n in columns for n in c.names) and not bool(c.test(columns)):
            got = ", ".join(f"{n}={values[n]:g}" for n in c.names)
            raise ParameterError(f"{c.names[0]}: {c.text} must hold (got {got})")


def discover() -> tuple[str, ...]:
    """Load the models other installed packages declare under :data:`ENTRY_POINT_GROUP`
    (``plugins.discover``): a module that registers its model on import, or a
    :class:`ModelEntry`. Returns the names of the models added."""
    from ..plugins import discover as load

    return load(ENTRY_POINT_GROUP, "model", MODELS, ModelEntry, register)


def label(name: str) -> str:
    """A parameter's label for figures, from whichever model has it (else the name)."""
    for entry in MODELS.values():
        for p in entry.parameter_specs:
            if p.name == name:
                return p.label
    return name


def fill_log_facts(name: str, params: Mapping[str, Any], max_range_cells: float, resolution: float) -> dict:
    """``params`` with every parameter the model takes from the log filled in where left out."""
    facts = {"max_range": max_range_cells, "resolution": resolution}
    out = dict(params)
    for p in get(name).parameter_specs:
        if p.from_log is not None and p.name not in out:
            out[p.name] = facts[p.from_log]
    return out


def make_model(name: str, **params):
    """Build a model by name, naming an unknown model or parameter in the error."""
    entry = get(name)
    unknown = sorted(set(params) - set(entry.parameters))
    if unknown:
        raise ParameterError(f"unknown parameter {unknown[0]!r} for the {name} model "
                             f"(its parameters: {', '.join(entry.parameters)})")
    return entry.cls(**{k: float(v) for k, v in params.items()})
