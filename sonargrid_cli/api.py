"""The Python API: read a log, build a map, score it, sweep, open a run, report it.

One import for a notebook or a script, so that nobody has to know which of the
subpackages (``logs``, ``mapping``, ``sweep``, ``report``, ...) holds what. Every
function here is the one the command line runs (``sonargrid sweep`` and ``sonargrid
report`` call :func:`sweep` and :func:`report`), or is built from the same pieces the
sweep uses, so a number computed here is the number a sweep writes for the same map.

Examples
--------
>>> from sonargrid_cli import api
>>> log = api.read_log("configs/data/paper-room/run-1.sonarlog")
>>> m = api.build_map(log, "proposed", {"p5": 10})
>>> truth = api.truth_for("configs/data/paper-room/world.yaml", log, m.grid, m.model.cone_deg)
>>> api.score(m, log_b=api.read_log("configs/data/paper-room/run-2.sonarlog"), truth=truth)["map_score"]

Errors are :class:`~sonargrid_cli.errors.SonargridError` (an ``InputError`` naming the
file, a ``ParameterError`` naming the value), as on the command line.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from .errors import ParameterError
from .geometry import GeometryTable, Grid
from .logs import SonarLog
from .logs import read_log as _read_log
from .mapping import grid_for_logs, map_log, model_for_log, select_readings
from .report.run import RunResults

__all__ = ["Map", "RunResults", "build_map", "grid_for", "load_sweep_config", "open_run", "plot_map",
           "read_log", "report", "score", "sweep", "truth_for"]


def read_log(path: str | Path, sonars=None) -> SonarLog:
    """Read a ``*.sonarlog`` and keep the readings a map is built from.

    Parameters
    ----------
    path : str or Path
    sonars : sequence of int, optional
        The sonars to keep (any of the header's). By default the header's
        ``used_sonars``, else all: what ``sonargrid map`` and a sweep use.

    Returns
    -------
    SonarLog
        ``header`` (dict) and ``frame`` (one row per reading).
    """
    return select_readings(_read_log(path), sonars)


def grid_for(*logs: SonarLog, resolution: float = 0.1, size=None, origin=None) -> Grid:
    """One grid for all ``logs``, fitted as the sweep fits it, so maps of two runs compare cell
    for cell.

    Parameters
    ----------
    *logs : SonarLog
    resolution : float
        Cell size, metres.
    size : (int, int), optional
        ``(nx, ny)`` cells; default fitted to the readings and their echoes.
    origin : (float, float), optional
        Lower-left corner in the logs' frame, metres; default centred.
    """
    return grid_for_logs(logs, resolution, size, origin)


@dataclass(frozen=True)
class Map:
    """One map of one log, and what it was built from (what :func:`score` needs again).

    Attributes
    ----------
    posterior : ndarray
        P(occupied), shape ``(ny, nx)``, indexed ``[iy, ix]``; 0.5 is unknown.
    grid : Grid
    log : SonarLog
    model_name : str
    params : dict
        Every parameter of the model, the ones taken from the log (e.g. ``max_range``) included.
    fusion : str
        The rule's label, e.g. ``bayes`` or ``himm+gro``.
    max_range_policy : {'drop', 'free'}
    model : object
        The sensor model instance (``model.cone_deg`` is its half-angle).
    table : GeometryTable
        Which cells each reading touches.
    """

    posterior: np.ndarray
    grid: Grid
    log: SonarLog
    model_name: str
    params: dict
    fusion: str
    max_range_policy: str
    model: object
    table: GeometryTable


def build_map(log: SonarLog, model: str = "proposed", params: Mapping[str, float] | None = None,
              fusion: str = "bayes", grid: Grid | None = None, resolution: float = 0.1,
              max_range_policy: str = "drop") -> Map:
    """Build one evidence-grid map of ``log``, as ``sonargrid map`` does.

    Parameters
    ----------
    log : SonarLog
        From :func:`read_log`.
    model : str
        A registered sensor model: ``proposed``, ``standard``, ``elfes``, ``ros``, ``mrpt``
        or one a plug-in added (``sonargrid_cli.models.MODELS``).
    params : mapping, optional
        Model parameters; those left out take the model's defaults (or the log's facts).
    fusion : str
        ``bayes``, ``dempster-shafer``, ``himm`` or ``himm+gro``.
    grid : Grid, optional
        Default :func:`grid_for` of ``log`` at ``resolution``.
    resolution : float
        Cell size in metres when ``grid`` is not given.
    max_range_policy : {'drop', 'free'}
        No-echo readings ignored, or taken as empty space up to max range.

    Returns
    -------
    Map
    """
    from .fusion import rules
    from .models import registry

    if max_range_policy not in ("drop", "free"):
        raise ParameterError(f"max_range_policy must be 'drop' or 'free' (got {max_range_policy!r})")
    grid = grid if grid is not None else grid_for(log, resolution=resolution)
    rule, options = rules.parse_label(fusion)
    model_obj = model_for_log(model, dict(params or {}), log, grid.resolution)
    run = map_log(log, model_obj, grid, max_range_policy, rule.name, **options)
    filled = dict(zip(registry.get(model).parameters, (float(v) for v in model_obj.params())))
    return Map(run.posterior, grid, log, model, filled, fusion, max_range_policy, model_obj, run.table)


def truth_for(source: str | Path, log: SonarLog, grid: Grid, cone_deg: float) -> np.ndarray:
    """The three-state true map a sweep scores against, on ``grid`` in ``log``'s frame.

    Parameters
    ----------
    source : str or Path
        A world file (``.yaml``) or a truth raster (``.npy`` with a ``.yaml`` beside it): what a
        sweep config's ``truth:`` accepts.
    log : SonarLog
        The mapped log: its header places the world, its poses decide what was observable.
    grid : Grid
    cone_deg : float
        The widest cone half-angle to count a cell observable in. A sweep uses its widest
        cone, so that every map is scored over the same cells; for one map, its model's
        ``cone_deg``.

    Returns
    -------
    ndarray of int8
        ``metrics.OCCUPIED``, ``metrics.FREE`` or ``metrics.UNOBSERVABLE`` per cell.
    """
    from .sweep.truth import observable_truth, truth_on_grid

    return observable_truth(truth_on_grid(Path(source), log.header, grid), log, grid, cone_deg)


def score(m: Map, log_b: SonarLog | None = None, truth: np.ndarray | None = None, threshold: float = 0.5,
          window=(3, 3), options=None) -> dict:
    """Every measure of a map: the columns a sweep writes for it (``sweep.evaluate.RESULT_COLUMNS``).

    The map is built again by the sweep's own per-point evaluation, so the values equal a
    sweep's row for the same log, grid, parameters and truth.

    Parameters
    ----------
    m : Map
        From :func:`build_map`.
    log_b : SonarLog, optional
        A second run from the same start: the two-run agreement, held-out prediction and
        (where it has true poses) localisation columns.
    truth : ndarray, optional
        From :func:`truth_for`: the truth scores (map score, Baron, F1, AUC, log-likelihood,
        navigation).
    threshold : float
        Occupied above this, in the binary measures.
    window : (int, int)
        The derivative measure's window.
    options : sweep.measures.MeasureOptions, optional
        The held-out, localisation and navigation options (their defaults otherwise).

    Returns
    -------
    dict
        Column name -> value; ``error`` is None.
    """
    from .geometry import build_table, sensor_readings
    from .sweep import measures
    from .sweep.evaluate import evaluate_point

    logs = {"a": m.log}
    tables = {"a": m.table}
    if log_b is not None:
        start_a, start_b = m.log.header.get("start_pose"), log_b.header.get("start_pose")
        if start_a is not None and start_b is not None and list(start_a) != list(start_b):
            raise ParameterError(f"log_b starts at {start_b}, the map's log at {start_a}: the two-run "
                                 "measures need two runs from the same start")
        logs["b"] = log_b
        tables["b"] = build_table(sensor_readings(log_b), m.grid, m.table.max_cone_deg, m.table.max_region1,
                                  m.max_range_policy)
    if truth is not None and np.shape(truth) != m.grid.shape:
        raise ParameterError(f"truth of shape {np.shape(truth)} on a grid of shape {m.grid.shape}")
    options = options or measures.MeasureOptions()
    inputs = measures.save_measure_inputs(logs, m.grid, m.max_range_policy, options, None)
    ctx = measures.context_for(m.grid, inputs, options)
    row, _ = evaluate_point(tables, m.model_name, m.params, truth, threshold, tuple(window), m.fusion, ctx)
    return row


def plot_map(posterior: np.ndarray, grid: Grid, ax=None, title: str | None = None):
    """Draw a map as the report does (red occupied, blue empty, white unknown) on ``ax``
    (a new figure's when None); returns the axis."""
    import matplotlib.pyplot as plt

    from .render.maps import draw_map

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 4.4))
    draw_map(ax, posterior, grid, title)
    return ax


# ------------------------------------------------------------------ sweeps and runs

def load_sweep_config(config: str | Path):
    """A checked sweep config from a path or a bundled name (``paper``, ``smoke``, ``standard``).

    Returns
    -------
    sweep.SweepConfig
        ``points()`` are its parameter sets; :func:`sweep` runs it.
    """
    from .resources import find_config
    from .sweep import load_config

    return load_config(find_config(config, "config"))


def sweep(config, out: str | Path | None = None, jobs: int | None = None, backend: str | None = None,
          scheduler: str | None = None, save_maps: bool = False, new: bool = False, progress: bool = False,
          task_size: int | None = None):
    """Run or resume a sweep: what ``sonargrid sweep`` does.

    Parameters
    ----------
    config : SweepConfig, str or Path
        From :func:`load_sweep_config`, or a path or bundled name for it.
    out : str or Path, optional
        The run directory (default ``runs/<name>``).
    jobs, backend, scheduler, task_size
        As the command's options (default: the config's).
    save_maps : bool
        Keep every map in ``maps.npy`` (:meth:`RunResults.maps` then reads them, not rebuilds).
    new : bool
        Start over, deleting the run's earlier results.
    progress : bool
        A progress bar on stderr.

    Returns
    -------
    sweep.SweepOutcome
        ``run_dir``, ``n_points``, ``n_done``, ``n_failed``, ``n_missing``, ``interrupted``...
    """
    from .sweep import run_sweep

    if isinstance(config, (str, Path)):
        config = load_sweep_config(config)
    return run_sweep(config, out, jobs, backend, scheduler, save_maps, new, progress=progress, task_size=task_size)


def open_run(run_dir: str | Path) -> RunResults:
    """Open a run directory made by :func:`sweep` (or ``sonargrid sweep``).

    Raises
    ------
    InputError
        When it is not a run, or its results are not a sweep's (one line naming the file).
    """
    from .report.run import open_run as _open

    return RunResults(_open(run_dir))


def report(run_dir: str | Path, out: str | Path | None = None, bins: int | None = None, force: bool = False):
    """Write the report of a run directory: what ``sonargrid report`` does.

    Parameters
    ----------
    run_dir : str or Path
    out : str or Path, optional
        Default ``run_dir/report``; an existing directory that is not a report is refused unless ``force``.
    bins : int, optional
        VSDNS histogram bins (default the config's).

    Returns
    -------
    report.ReportOutcome
        ``index`` (the page), ``figures``, ``summary`` (the numbers), ``warnings``.
    """
    from .report import build_report

    return build_report(run_dir, out, bins, force=force)
