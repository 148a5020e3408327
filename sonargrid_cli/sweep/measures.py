"""Measure families that need more than the maps: what they prepare once, how they score.

A *family* is a set of results columns computed from a batch's maps and inputs the sweep
prepares once, before the workers run, and saves beside the geometry tables (``RUN/tables/``)
as ``.npy`` files the workers memory-map. Two hooks:

Preparation (the sweep's process, :func:`save_measure_inputs`, called by ``prepare.prepare``):
    ``tables/heldout_b/``      log b's readings as map a's held-out readings
                               (``metrics.heldout.PredictionSet``: axis samples, forward bins)
    ``tables/heldout_halves/`` log a's own readings, part = firing cycle's parity
    ``tables/task_b/``         log b per reading, in map a's frame (:func:`task_inputs`):
                               ``odometry.npy`` (n, 3) [x_mm, y_mm, th_deg], ``true_poses.npy``
                               (n, 3) (the odometry again when the log has no truth; see
                               ``task.json``'s ``from_truth``), ``sonar.npy`` (n,) int,
                               ``range_mm.npy`` (n,), ``t_s.npy`` (n,), ``mounts.npy`` (sonars, 3)
                               [x_mm, y_mm, th_deg], ``task.json`` (``max_range_mm``,
                               ``from_truth``, the two ``start_pose``s)

Scoring (the workers, :data:`FAMILIES`): each :class:`Family` has ``needs`` (as a results
column's: ``""``, ``"b"``, ``"truth"``), its ``columns`` (names in ``evaluate.RESULT_COLUMNS``),
``many(ctx, maps, parts) -> {name: (K,) array}`` run by ``evaluate._batch_measures`` on a
batch's stack (a point alone is a batch of one; the readable per-map definitions are
``metrics``' public functions, the tests' references). ``ctx`` is a :class:`MeasureContext`: the grid,
the truth split into ``occupied`` / ``observable``, the loaded inputs by directory name
(``ctx.inputs["task_b"]`` is a dict of the arrays above, memory-mapped), and the families'
options (``ctx.options["heldout"]`` a ``HeldoutOptions``).

To add a family (localisation, navigation): its columns in ``RESULT_COLUMNS`` (with their
``needs``), its arrays in :func:`save_measure_inputs` and :data:`INPUT_DIRS` if it needs new
ones (the two below need none: ``task_b`` and the truth are there), its options (defaults in
its own module) as a field of :class:`MeasureOptions` (and a key of the config's ``metrics``
section), and a ``Family`` in :data:`FAMILIES`. E.g. localisation: ``needs="b"``,
``many = lambda ctx, maps, parts: localisation_scores(maps, ctx.grid, t["odometry"],
t["true_poses"], t["sonar"], t["range_mm"], t["mounts"], ctx.task_meta["max_range_mm"],
ctx.options["localisation"])`` with ``t = ctx.inputs["task_b"]``; navigation: ``needs="truth"``,
``navigation_scores(maps, ctx.occupied, ctx.observable, ctx.grid.resolution, options)``.
"""

from __future__ import annotations

import json
import math
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..geometry import Grid
from ..se2 import in_frame, out_of_frame, wrap_deg_array
from ..metrics import heldout
from ..metrics.heldout import HeldoutOptions, PredictionSet
from ..metrics.localisation import LOCALISATION_COLUMNS, LocalisationOptions
from ..metrics.navigation import NAVIGATION_COLUMNS, NavigationOptions

__all__ = ["Family", "FAMILIES", "MeasureContext", "save_measure_inputs", "task_inputs", "to_frame",
           "load_context", "forget_contexts", "INPUT_DIRS", "prediction_sets",
           "MeasureOptions", "context_for"]

#: The directories under ``RUN/tables/`` that :func:`save_measure_inputs` writes (by need).
INPUT_DIRS = {"heldout_b": "b", "heldout_halves": "", "task_b": "b"}


# ------------------------------------------------------------------ frames

def _start(header: dict) -> tuple[float, float, float]:
    pose = header.get("start_pose")
    return (0.0, 0.0, 0.0) if pose is None else tuple(float(v) for v in pose)


def to_frame(x, y, th_deg, start_from, start_to, scale: float = 1.0):
    """Poses ``(x, y, th_deg)`` given in the frame of a log that started at ``start_from``
    (``[x_m, y_m, th_deg]`` in the world, a header's ``start_pose``), in the frame of a log that
    started at ``start_to``; ``scale`` is the poses' length unit per metre (1000 for mm).

    world = start_from (+) pose, result = inverse(start_to) (+) world (``se2``), headings wrapped
    into (-180, 180]; ``to_frame(*to_frame(x, y, th, s1, s2), s2, s1)`` gives the poses back.
    """
    fx, fy, fth = (float(v) for v in start_from)
    tx, ty, tth = (float(v) for v in start_to)
    wx, wy = out_of_frame((fx * scale, fy * scale, math.radians(fth)), np.asarray(x, dtype=float),
                          np.asarray(y, dtype=float))
    px, py = in_frame((tx * scale, ty * scale, math.radians(tth)), wx, wy)
    return px, py, wrap_deg_array(np.asarray(th_deg, dtype=float) + fth - tth)


def task_inputs(log_b, log_a) -> tuple[dict[str, np.ndarray], dict]:
    """Log b per reading in map a's frame (the arrays of ``tables/task_b/``) and its facts."""
    frame = log_b.frame
    start_b, start_a = _start(log_b.header), _start(log_a.header)

    def poses(xc, yc, tc):
        x, y, th = to_frame(frame[xc].to_numpy(float), frame[yc].to_numpy(float), frame[tc].to_numpy(float),
                            start_b, start_a, 1000.0)
        return np.ascontiguousarray(np.stack([x, y, th], axis=1))

    odometry = poses("x_mm", "y_mm", "th_deg")
    from_truth = bool(log_b.has_truth)
    true_poses = poses("true_x_mm", "true_y_mm", "true_th_deg") if from_truth else odometry.copy()
    arrays = {
        "odometry": odometry,
        "true_poses": true_poses,
        "sonar": frame["sonar"].to_numpy(np.int64),
        "range_mm": frame["range_mm"].to_numpy(float),
        "t_s": frame["t_s"].to_numpy(float) if "t_s" in frame else np.arange(len(frame), dtype=float),
        "mounts": np.ascontiguousarray(log_b.mounts, dtype=float),
    }
    meta = {"max_range_mm": float(log_b.max_range_mm), "from_truth": from_truth,
            "start_pose_a": list(start_a), "start_pose_b": list(start_b)}
    return arrays, meta


# ------------------------------------------------------------------ preparation

def _readings_in_cells(readings, grid: Grid, start_from, start_to):
    """A log's sensor readings (``geometry.Readings``, metres) in cells of ``grid`` in another frame."""
    x, y, th = to_frame(readings.x, readings.y, np.rad2deg(readings.heading), start_from, start_to)
    res = grid.resolution
    return (x - grid.x0) / res, (y - grid.y0) / res, np.deg2rad(th), readings.range_m / res, readings.no_echo


def prediction_sets(readings_a, grid: Grid, max_range_cells: float, max_range_policy: str,
                    options: "MeasureOptions", readings_b=None, start_a=(0.0, 0.0, 0.0),
                    start_b=(0.0, 0.0, 0.0)) -> dict[str, PredictionSet]:
    """The held-out families' sets of readings: ``heldout_halves`` (log a's readings, part =
    firing cycle's parity) and, with ``readings_b`` (``geometry.Readings`` in log b's frame),
    ``heldout_b`` (log b's readings in map a's frame)."""
    cone = options.heldout.cone_deg
    cx, cy, th, s, no_echo = _readings_in_cells(readings_a, grid, start_a, start_a)
    out = {"heldout_halves": PredictionSet.build(cx, cy, th, s, no_echo, readings_a.cycle % 2, 2, max_range_cells,
                                                 grid.nx, grid.ny, max_range_policy, cone)}
    if readings_b is not None:
        cx, cy, th, s, no_echo = _readings_in_cells(readings_b, grid, start_b, start_a)
        out["heldout_b"] = PredictionSet.build(cx, cy, th, s, no_echo, np.zeros(len(readings_b), np.int64), 1,
                                               max_range_cells, grid.nx, grid.ny, max_range_policy, cone)
    return out


def save_measure_inputs(logs: dict, grid: Grid, max_range_policy: str, options: "MeasureOptions",
                        directory: Path | None) -> dict[str, Any]:
    """Build (and with ``directory`` save under it) every family's prepared inputs: the
    ``INPUT_DIRS`` whose need the logs meet. Returns them by directory name."""
    from ..geometry import sensor_readings

    log_a, log_b = logs["a"], logs.get("b")
    out: dict[str, Any] = prediction_sets(
        sensor_readings(log_a), grid, log_a.max_range_mm / 1000.0 / grid.resolution, max_range_policy, options,
        None if log_b is None else sensor_readings(log_b), _start(log_a.header),
        _start(log_a.header) if log_b is None else _start(log_b.header))
    if log_b is not None:
        out["task_b"] = task_inputs(log_b, log_a)
    if directory is not None:
        for name, value in out.items():
            target = Path(directory) / name
            if isinstance(value, PredictionSet):
                value.save(target)
            else:
                arrays, meta = value
                target.mkdir(parents=True, exist_ok=True)
                for key, arr in arrays.items():
                    np.save(target / f"{key}.npy", arr)
                (target / "task.json").write_text(json.dumps(meta, indent=1))
    return out


def load_inputs(directory: str | Path) -> dict[str, Any]:
    """The saved inputs under ``directory`` (a run's ``tables/``), memory-mapped, by name."""
    directory = Path(directory)
    out: dict[str, Any] = {}
    for name in INPUT_DIRS:
        path = directory / name
        if not path.is_dir():
            continue
        if (path / "prediction.json").exists():
            out[name] = PredictionSet.load(path)
        else:
            meta = json.loads((path / "task.json").read_text())
            arrays = {p.stem: np.load(p, mmap_mode="r") for p in sorted(path.glob("*.npy"))}
            out[name] = (arrays, meta)
    return out


# ------------------------------------------------------------------ options

@dataclass(frozen=True)
class MeasureOptions:
    """The families' options, each family's defaults in its own module (``metrics.heldout``,
    ``metrics.localisation``, ``metrics.navigation``)."""

    heldout: HeldoutOptions = field(default_factory=HeldoutOptions)
    localisation: LocalisationOptions = field(default_factory=LocalisationOptions)
    navigation: NavigationOptions = field(default_factory=NavigationOptions)

    def by_family(self) -> dict[str, Any]:
        return {"heldout": self.heldout, "localisation": self.localisation, "navigation": self.navigation}


# ------------------------------------------------------------------ scoring

@dataclass(frozen=True)
class MeasureContext:
    grid: Grid
    occupied: np.ndarray | None
    observable: np.ndarray | None
    inputs: dict[str, Any]
    options: dict[str, Any]

    @property
    def task_meta(self) -> dict:
        return self.inputs["task_b"][1]


@dataclass(frozen=True)
class Family:
    name: str
    needs: str
    columns: tuple[str, ...]
    many: Callable[[MeasureContext, np.ndarray, tuple], dict]


def _truth_many(ctx, maps, parts):
    from ..metrics import batched

    return {"truth_auc": batched.truth_auc_many(maps, ctx.occupied, ctx.observable),
            "truth_ll": batched.truth_ll_many(maps, ctx.occupied, ctx.observable)}


def _heldout_many(ctx, maps, parts):
    pset, opts = ctx.inputs["heldout_b"], ctx.options["heldout"]
    auc, ll = heldout.heldout_many(maps, pset)
    return {"heldout_auc": auc, "heldout_ll": ll, "forward_ll": heldout.forward_ll_many(maps, pset, opts)}


def _halves_many(ctx, maps, parts):
    """The even cycles' maps predict the odd cycles' readings and back, the two averaged."""
    pset, opts = ctx.inputs["heldout_halves"], ctx.options["heldout"]
    even, odd = parts
    auc = (heldout.heldout_many(even, pset, part=1)[0] + heldout.heldout_many(odd, pset, part=0)[0]) / 2.0
    ll = (heldout.forward_ll_many(even, pset, opts, part=1) + heldout.forward_ll_many(odd, pset, opts, part=0)) / 2.0
    return {"heldout_halves_auc": auc, "forward_halves_ll": ll}


def _localisation_many(ctx, maps, parts):
    """Monte Carlo localisation of log b in each map a (``metrics.localisation``): NaN where log b
    has no true poses to judge it by (a real log), or none were prepared."""
    from ..metrics.localisation import localisation_scores

    arrays, meta = ctx.inputs.get("task_b", (None, {"from_truth": False}))  # none prepared: no poses either
    if not meta["from_truth"]:
        return {name: np.full(len(maps), np.nan) for name in LOCALISATION_COLUMNS}
    options = ctx.options["localisation"]
    free = None if ctx.observable is None else ctx.observable & ~ctx.occupied  # the global particles' start
    scores = localisation_scores(maps, ctx.grid, arrays["odometry"], arrays["true_poses"], arrays["sonar"],
                                 arrays["range_mm"], arrays["mounts"], meta["max_range_mm"], options, free_mask=free)
    # never found within the global filter's horizon: censored at the horizon (results hold finite values)
    horizon = (options.global_horizon_s if options.global_horizon_s is not None
               else len(arrays["sonar"]) * options.reading_period_s)
    scores["loc_global_converge_s"] = np.where(np.isinf(scores["loc_global_converge_s"]), horizon,
                                               scores["loc_global_converge_s"])
    return scores


def _navigation_many(ctx, maps, parts):
    from ..metrics.navigation import navigation_scores

    return navigation_scores(maps, ctx.occupied, ctx.observable, ctx.grid.resolution, ctx.options["navigation"])


#: The families, in results-column order (their columns are in ``evaluate.RESULT_COLUMNS``).
FAMILIES: tuple[Family, ...] = (
    Family("halves", "", ("heldout_halves_auc", "forward_halves_ll"), _halves_many),
    Family("heldout", "b", ("heldout_auc", "heldout_ll", "forward_ll"), _heldout_many),
    Family("localisation", "b", LOCALISATION_COLUMNS, _localisation_many),
    Family("truth_rank", "truth", ("truth_auc", "truth_ll"), _truth_many),
    Family("navigation", "truth", NAVIGATION_COLUMNS, _navigation_many),
)


def active(ctx: MeasureContext, has_b: bool, has_truth: bool) -> tuple[Family, ...]:
    """The families the run's inputs allow."""
    have = {"", *(["b"] if has_b else []), *(["truth"] if has_truth else [])}
    return tuple(f for f in FAMILIES if f.needs in have)


# Per process: a run's prepared inputs, loaded once per build (as ``evaluate._table``).
_CONTEXTS: dict[str, tuple[str, dict]] = {}
_LOADING = threading.Lock()


def load_context(directory: str, build: str, grid: Grid, truth, options: MeasureOptions) -> MeasureContext:
    """The context of a task: inputs under ``directory`` (memory-mapped, cached per build)."""
    from ..metrics import split_truth

    with _LOADING:
        cached = _CONTEXTS.get(directory)
        if cached is None or cached[0] != build:
            _CONTEXTS[directory] = (build, load_inputs(directory))
        inputs = _CONTEXTS[directory][1]
    occupied, observable = (None, None) if truth is None else split_truth(truth)
    return MeasureContext(grid, occupied, observable, inputs, options.by_family())


def context_for(grid: Grid, inputs: dict[str, Any], options: "MeasureOptions | None" = None) -> MeasureContext:
    """A context of inputs at hand (``prediction_sets``' or ``save_measure_inputs``'): for
    ``evaluate.evaluate_point`` outside a sweep (it sets the truth)."""
    return MeasureContext(grid, None, None, inputs, (options or MeasureOptions()).by_family())


def forget_contexts(directories) -> None:
    with _LOADING:
        for directory in directories:
            _CONTEXTS.pop(str(directory), None)
