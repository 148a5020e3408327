"""From a log to one map: the log-to-map pipeline behind ``sonargrid map`` and the sweep (no I/O here).

Reading selection, the default grid, the model with its log facts filled in, the table
and one fusion rule's map; evidence accumulation itself is in ``maps`` and ``fusion``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError, ParameterError
from .geometry import Grid, GeometryTable, build_table, fit_grid, sensor_readings
from .logs import SonarLog
from .fusion import rules
from .models import fill_log_facts, make_model


def header_used_sonars(log: SonarLog) -> tuple[int, ...] | None:
    """The header's ``used_sonars`` (checked against its ``sonars``), or None when it has none."""
    used = log.header.get("used_sonars")
    if used is None:
        return None
    n = len(log.mounts)
    if (not isinstance(used, list) or not used
            or not all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < n for s in used)
            or len(set(used)) != len(used)):
        raise InputError(log.path, f"header 'used_sonars' must be a list of distinct sonar numbers "
                         f"0-{n - 1} (got {used!r})")
    return tuple(used)


def select_readings(log: SonarLog, sonars=None) -> SonarLog:
    """The readings a map is built from: those of ``sonars`` when given (any sonar in the
    header), else those of the header's ``used_sonars``, else all.

    A log may hold readings of transducers that are not in use (an imported partial
    ring, a rear pair the experiment leaves out); ``used_sonars`` says which count.
    """
    if sonars is None:
        sonars = header_used_sonars(log)
        if sonars is None:
            return log
    return log.select_sonars(sonars)


def grid_for_logs(logs, resolution: float, size=None, origin=None) -> Grid:
    """One grid for all ``logs``: their sensor positions plus the end points of their echoes
    (so maps of two runs compare cell for cell)."""
    xs, ys = [], []
    for log in logs:
        readings = sensor_readings(log)
        ex, ey = readings.end_points()
        echo = ~readings.no_echo
        xs += [readings.x, ex[echo]]
        ys += [readings.y, ey[echo]]
    return fit_grid(np.concatenate(xs), np.concatenate(ys), resolution, size, origin)


def grid_for_log(log: SonarLog, resolution: float, size=None, origin=None) -> Grid:
    """The default grid of one log (``sonargrid map``): :func:`grid_for_logs` of it alone."""
    return grid_for_logs([log], resolution, size, origin)


@dataclass(frozen=True)
class MapRun:
    model: object
    table: GeometryTable
    evidence: object  # the fusion rule's map (``fusion.rules``)

    @property
    def posterior(self) -> np.ndarray:
        return self.evidence.posterior()


def max_range_cells(log: SonarLog, resolution: float) -> float:
    """The log's maximum range in cells of ``resolution`` metres."""
    return log.max_range_mm / 1000.0 / resolution


def model_for_log(name: str, params: dict, log: SonarLog, resolution: float):
    """Build the named model with what it takes from the log and grid filled in where left out
    (e.g. max_range in cells, the grid's resolution): the same filling as the sweep's."""
    filled = fill_log_facts(name, params, max_range_cells(log, resolution), resolution)
    try:
        return make_model(name, **filled)
    except ParameterError as exc:  # a value the user did not give: say where it came from
        taken = [k for k in filled if k not in params and str(exc).startswith((f"{k}:", f"{k} must"))]
        if taken:
            raise ParameterError(f"{exc}, taken from the log and the grid's resolution {resolution:g} m: "
                                 f"set {taken[0]} or use a coarser resolution") from None
        raise


def map_extent(model, fusion: str = "bayes") -> tuple[float, float]:
    """The cone and Region-1 half-width the table of a map of ``model`` under ``fusion`` covers."""
    rule = rules.get(fusion)
    return max(model.cone_deg, rule.extent[0]), max(model.region1_halfwidth, rule.extent[1])


def map_log(log: SonarLog, model, grid: Grid, max_range_policy: str = "drop", fusion: str = "bayes",
            **options) -> MapRun:
    """Build one map of a log under one model and one fusion rule (with its options)."""
    table = build_table(sensor_readings(log), grid, *map_extent(model, fusion), max_range_policy)
    return MapRun(model, table, rules.get(fusion).build(table, model, **options))


def serves(table: GeometryTable, model, fusion: str = "bayes") -> bool:
    """Whether ``table`` holds every row a map of ``model`` under ``fusion`` walks (its
    :func:`map_extent` or wider)."""
    cone, region1 = map_extent(model, fusion)
    return cone <= table.max_cone_deg and region1 <= table.max_region1


def map_table(table: GeometryTable, model, fusion: str = "bayes", **options) -> MapRun:
    """The map :func:`map_log` builds of ``table``'s log under ``model``, from ``table``, which may be
    wider than ``model`` needs (a sweep's): each reading's rows are in order of alpha and the walk
    stops at the model's cone and reach, so it walks the rows of a table of the model's own extent,
    in their order, and gives the same map to the bit. A table that does not :func:`serve <serves>`
    ``model`` is refused."""
    if not serves(table, model, fusion):
        raise ValueError(f"{model} needs a table of extent {map_extent(model, fusion)}, wider than "
                         f"({table.max_cone_deg:g}, {table.max_region1:g})")
    return MapRun(model, table, rules.get(fusion).build(table, model, **options))
