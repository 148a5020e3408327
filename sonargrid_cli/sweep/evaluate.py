"""Sweep points: build their maps and compute every measure. Runs inside the workers.

Points are evaluated in batches of one rule, one model and one cone: the rule's
``build_many`` (one pass over each table per extent for Bayes and Dempster-Shafer, a
stack of single builds for HIMM), then every measure over the batch's stack of maps
(``metrics.batched`` and the families of ``sweep.measures``). One path: a point alone
(:func:`evaluate_point`) is a batch of one.
"""

from __future__ import annotations

import dataclasses
import math
import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import compiled_cache
from ..geometry import GeometryTable, Grid
from ..fusion import rules
from ..fusion.bayes import batch_size, build_maps
from ..metrics import batched
from ..metrics import (
    split_truth,
)
from ..models import make_model
from ..render.thumbnails import NOT_BUILT, thumbnail_shape, thumbnails
from . import measures
from .measures import MeasureContext, MeasureOptions


@dataclass(frozen=True)
class Column:
    """One results column a sweep point gets (besides ``point`` and its parameters)."""

    name: str
    dtype: str  # numpy dtype of a computed value: "float64", "int64" or "object" (text or None)
    needs: str  # "" always, "b" with a second log, "truth" with a true map
    doc: str


#: The authoritative list of results columns, in order: ``evaluate_point`` fills
#: exactly these (those whose ``needs`` the sweep has), after ``point`` and the
#: parameters; a failed point has only ``error`` among them. See :func:`result_columns`.
RESULT_COLUMNS: tuple[Column, ...] = (
    Column("vsdns", "float64", "", "paper's VSDNS, literal: per cell the std (N - 1) over all N readings, "
           "0 where a reading gave the cell nothing; mean of the non-zero sigmas"),
    Column("vsdns_seen", "float64", "", "VSDNS over only the values that reached each cell (0.1's vsdns)"),
    Column("noise_total", "float64", "", "D_map, the sum of the per-cell derivatives (3 x 3 window by default)"),
    Column("noise_mean", "float64", "", "D_map per cell with a full window"),
    Column("noise_known", "float64", "", "D_map per known cell (posterior other than 0.5)"),
    Column("entropy", "float64", "", "mean cell entropy of the known cells"),
    Column("half_agreement", "float64", "", "agreement of the maps of the even and the odd firing cycles"),
    Column("known_cells", "int64", "", "cells of map a with posterior other than 0.5"),
    Column("sampled_cells", "int64", "", "cells of map a that got at least one value other than 0.5 "
           "(Dempster-Shafer: cells updated; HIMM: cells with a certainty value above 0)"),
    Column("n_readings", "int64", "", "N: readings fused into map a (the geometry table's readings)"),
    Column("heldout_halves_auc", "float64", "", "heldout_auc of the even cycles' map on the odd cycles' readings "
           "and back, averaged"),
    Column("forward_halves_ll", "float64", "", "forward_ll of the even cycles' map on the odd cycles' readings "
           "and back, averaged"),
    Column("agree_positive", "int64", "b", "cells known in both maps, equal after thresholding"),
    Column("agree_negative", "int64", "b", "cells known in both maps, unequal after thresholding"),
    Column("agreement", "float64", "b", "agree_positive / (agree_positive + agree_negative)"),
    Column("agree_only_a", "int64", "b", "cells known in map a only"),
    Column("agree_only_b", "int64", "b", "cells known in map b only"),
    Column("agreement_all", "float64", "b", "fraction of all cells equal, every cell binary (unknown = empty)"),
    Column("agree_occupied", "int64", "b", "cells occupied in both maps"),
    Column("disagree_occupied", "int64", "b", "cells occupied in exactly one map"),
    Column("known_cells_b", "int64", "b", "cells of map b with posterior other than 0.5"),
    Column("heldout_auc", "float64", "b", "ROC AUC of map a at log b's axis samples: echo cells (occupied) "
           "against the cells up to one short of the echo (free); ties half"),
    Column("heldout_ll", "float64", "b", "class-balanced mean log-likelihood (nats) of log b's axis samples "
           "under map a"),
    Column("forward_ll", "float64", "b", "mean log-likelihood (nats) per reading of log b's ranges under a cone "
           "forward model on map a (Thrun 2003; metrics.heldout)"),
    Column("loc_rms_mm", "float64", "b", "Monte Carlo localisation of log b in map a, its odometry degraded "
           "(metrics.localisation): RMS position error against log b's true poses, mm; NaN for a log without them"),
    Column("loc_p95_mm", "float64", "b", "the same: 95th percentile of the position error, mm"),
    Column("loc_heading_deg", "float64", "b", "the same: mean absolute heading error, degrees"),
    Column("loc_lost", "float64", "b", "the same: share of the filter's updates with the error above 0.5 m"),
    Column("loc_odometry_rms_mm", "float64", "b", "RMS error of log b's degraded odometry alone, mm: the "
           "baseline a useless map reaches (the same for every map)"),
    Column("loc_global_converge_s", "float64", "b", "global localisation (particles over the truth's observable "
           "free cells): seconds until the error stays below 0.5 m; the horizon (metrics.localisation.global_horizon_s) "
           "if never within it"),
    Column("map_score", "float64", "truth", "Martin-Moravec map score of map a over the observable cells"),
    Column("map_score_all", "float64", "truth", "the same over every cell (0.1's score: rewards painting the unseen)"),
    Column("baron", "float64", "truth", "Baron's cross-correlation of map a and the true map, observable cells"),
    Column("occupied_f1", "float64", "truth", "occupied-cell F1 of map a at the threshold, observable cells"),
    Column("observable_cells", "int64", "truth", "cells some sonar of log a could have seen (truth scored there)"),
    Column("truth_auc", "float64", "truth", "ROC AUC of map a against the true occupancy, observable cells; "
           "ties half"),
    Column("truth_ll", "float64", "truth", "class-balanced mean log-likelihood (nats) of the truth under map a, "
           "observable cells"),
    Column("nav_success", "float64", "truth", "navigation (metrics.navigation): share of the truth's start-goal "
           "pairs for which map a gives a path collision-free in the truth (unknown cells traversable)"),
    Column("nav_collisions", "float64", "truth", "the same: share of pairs whose planned path collides in the truth"),
    Column("nav_length_ratio", "float64", "truth", "the same: mean planned / true shortest path length over the "
           "successful pairs"),
    Column("nav_success_unknown_blocked", "float64", "truth", "nav_success with unknown cells not traversable"),
    Column("nav_collisions_unknown_blocked", "float64", "truth", "nav_collisions with unknown cells not traversable"),
    Column("nav_length_ratio_unknown_blocked", "float64", "truth", "nav_length_ratio with unknown cells not "
           "traversable"),
    Column("build_ms", "float64", "", "time to build the maps and compute the measures, ms"),
    Column("error", "object", "", "None, or why the point failed"),
)


def rule_columns(fusions=()) -> tuple[Column, ...]:
    """The measure columns the fusion rules ``fusions`` (names) add, in rule order."""
    names = {f.split("+")[0] for f in fusions}
    return tuple(Column(name, dtype, rule.name, doc) for rule in rules.RULES.values() if rule.name in names
                 for name, (dtype, doc) in rule.measures.items())


def result_columns(has_b: bool, has_truth: bool, fusions=()) -> tuple[Column, ...]:
    """The columns a sweep with (or without) a second log and a true map, and with the
    fusion rules ``fusions``, gets, in order (rules' own measures before ``build_ms``)."""
    have = {"", *(["b"] if has_b else []), *(["truth"] if has_truth else [])}
    base = tuple(c for c in RESULT_COLUMNS if c.needs in have)
    return base[:-2] + rule_columns(fusions) + base[-2:]


@dataclass(frozen=True)
class Task:
    """A batch of points for one worker. Tables travel as paths and are memory-mapped there."""

    table_dirs: dict[str, str]
    truth_path: str | None
    model: str  # the model of points without their own (``labels``)
    names: tuple[str, ...]
    points: tuple[int, ...]
    values: tuple[tuple[float, ...], ...]
    threshold: float
    window: tuple[int, int]
    keep_maps: bool
    build: str = ""  # which build of the tables: a directory rebuilt by a later sweep is a new build
    labels: tuple[tuple[str, str], ...] = ()  # per point: (model, fusion label)
    fusions: tuple[str, ...] = ()  # every rule label of the sweep: decides the rule-measure columns
    options: MeasureOptions = MeasureOptions()  # the measure families' options (config metrics.heldout, ...)
    keep_thumbs: bool = False  # also return each map a's thumbnail (``render.thumbnails``) for the report


def warm_up(models: tuple[str, ...] = (), measures: bool = True) -> int:
    """A task a worker gets while the sweep builds its tables: by running it, the worker has
    imported this module, and compiled, or loaded from numba's cache, the batched Bayes
    kernel of each of ``models`` for the types of the memory-mapped tables, and (with
    ``measures``) the measures' compiled passes, so the compiling runs in the workers,
    beside the parent's (:func:`warm_up_tasks` shares it out). The cache is then marked
    warm for them (:func:`warm_names`).
    """
    from ..models import registry

    for name in models:
        compile_batched_kernel(name)
    if measures:
        batched.warm_up()
    cached = tuple(name for name in models if name in registry.MODELS and registry.get(name).builtin)
    compiled_cache.mark_warm(warm_names(cached, measures))  # a model from outside is compiled per process
    return os.getpid()


def warm_up_tasks(models: tuple[str, ...], n_workers: int) -> list[tuple[tuple[str, ...], bool]]:
    """:func:`warm_up`'s arguments for each of ``n_workers``: the kernels of ``models`` and the
    measures' passes dealt out in turn, so no two workers compile the same code (each loads
    the rest from the cache at its first batch)."""
    items = [*models, None]  # None: the measures
    shares = [items[i::n_workers] for i in range(max(n_workers, 1))]
    return [(tuple(m for m in share if m is not None), None in share) for share in shares if share]


def warm_names(models, measures: bool = True) -> tuple[str, ...]:
    """What :func:`warm_up` of ``models`` (and ``measures``) compiles, as ``compiled_cache`` marks it."""
    return (*(("measures",) if measures else ()), *(f"batched-{name}" for name in models))


def compile_batched_kernel(model_name: str) -> None:
    """Compile (or load) ``model_name``'s batched Bayes kernel on an empty read-only table.

    Any valid parameter set will do (the model's defaults): only the argument types
    matter. A model this process cannot build is left alone: its points record why.
    """
    from ..models import registry

    try:
        model = make_model(model_name, **registry.fill_log_facts(model_name, {}, 100.0, 0.1))
    except Exception:  # e.g. a model registered in the sweep's process only: its points say so
        return
    arrays = [np.zeros(1, np.int64), np.zeros(0, np.int32), np.zeros(0), np.zeros(0), np.zeros(0),
              np.zeros(0, bool), np.zeros(0, np.int64), np.zeros(0), np.zeros(0), np.zeros(0)]
    for a in arrays:
        a.flags.writeable = False  # as np.load(mmap_mode="r") gives them
    build_maps(GeometryTable(Grid(1.0, 1, 1), 360.0, math.inf, *arrays), [model], parts=2)


# Per worker process: each table is loaded once per build, by whichever worker thread
# asks first. Workers outlive a sweep (loky reuses them), and a later sweep may install
# new tables at the same path.
_TABLES: dict[str, tuple[str, GeometryTable]] = {}
_LOADING = threading.Lock()


def _table(directory: str, build: str) -> GeometryTable:
    with _LOADING:
        cached = _TABLES.get(directory)
        if cached is None or cached[0] != build:
            _TABLES[directory] = (build, GeometryTable.load(directory, mmap=True))
        return _TABLES[directory][1]


def forget_tables(directories) -> None:
    """Drop this process's memory maps of ``directories``' tables (a finished sweep's, under
    the threads backend: its workers are this process)."""
    with _LOADING:
        for directory in directories:
            _TABLES.pop(str(directory), None)
    measures.forget_contexts({str(Path(d).parent) for d in directories})


def run_task(task: Task, batch: bool = True):
    """Evaluate a batch; returns (rows, maps or None, thumbnails or None). A point that fails
    records its error (and gets no thumbnail: ``NOT_BUILT``).

    ``batch=False`` evaluates every point alone (the reference for the batched rows).
    """
    tables = {key: _table(d, task.build) for key, d in task.table_dirs.items()}
    truth = None if task.truth_path is None else np.load(task.truth_path, mmap_mode="r")
    # the families' inputs lie beside the tables (``measures.save_measure_inputs``)
    ctx = measures.load_context(str(Path(task.table_dirs["a"]).parent), task.build, tables["a"].grid, truth,
                                task.options)
    labels = task.labels or ((task.model, "bayes"),) * len(task.points)
    extra = rule_columns(task.fusions)
    items = [(point, dict(zip(task.names, values)), model, fusion)
             for point, values, (model, fusion) in zip(task.points, task.values, labels)]
    results: dict[int, tuple[dict, np.ndarray | None]] = {}
    if batch:
        for fusion, group in _batches(items, tables["a"].grid.n_cells):
            results.update(_evaluate_batch(tables, fusion, group, truth, task.threshold, task.window, ctx))
    rows, maps, thumbs = [], [], []
    shape = tables["a"].grid.shape
    for point, params, model, fusion in items:
        if point in results:
            row, posterior = results[point]
        else:
            row, posterior = _evaluate_one(tables, model, params, truth, task.threshold, task.window, fusion, ctx)
        row = {"point": point, "model": model, "fusion": fusion, **params,
               **({} if row.get("error") is not None else {c.name: np.nan for c in extra}), **row}
        rows.append(row)
        if task.keep_maps:
            maps.append(np.full(shape, np.nan, np.float32) if posterior is None else posterior.astype(np.float32))
        if task.keep_thumbs:
            thumbs.append(np.full(thumbnail_shape(*shape), NOT_BUILT, np.uint8) if posterior is None
                          else thumbnails(posterior[None])[0])
    return rows, (np.stack(maps) if task.keep_maps else None), (np.stack(thumbs) if task.keep_thumbs else None)


def _own(params: dict) -> dict:
    return {k: v for k, v in params.items() if v == v}  # NaN: a parameter of another run's model


def _evaluate_one(tables, model, params, truth, threshold, window, fusion, ctx=None):
    try:
        return evaluate_point(tables, model, _own(params), truth, threshold, window, fusion, ctx)
    except Exception as exc:  # one bad point must not stop the sweep: record why, go on
        return {"error": f"{type(exc).__name__}: {exc}"}, None


def _batches(items, n_cells: int):
    """The points of ``items`` whose model accepts them, as batches of one rule, one model and
    one cone (rows beyond a batch's widest cone are skipped), at most
    ``fusion.bayes.batch_size`` each: ``(fusion, [(point, model), ...])``."""
    groups: dict[tuple, list] = {}
    for point, params, model_name, fusion in items:
        try:
            model = make_model(model_name, **_own(params))
        except Exception:  # left to evaluate_point, which records why
            continue
        groups.setdefault((fusion, model_name, float(model.cone_deg)), []).append((point, model))
    size = batch_size(n_cells)
    for (fusion, _, _), group in groups.items():
        for i in range(0, len(group), size):
            yield fusion, group[i:i + size]


def _evaluate_batch(tables, fusion, group, truth, threshold, window, ctx=None) -> dict[int, tuple[dict, np.ndarray]]:
    """Every measure of a batch of points of one rule (``(point, model)`` pairs of one model),
    one row each; the batch's time is shared out evenly in ``build_ms``. If the batch fails
    (e.g. a cone wider than the table), the points are left to :func:`evaluate_point`."""
    start = time.perf_counter()
    points, models = [p for p, _ in group], [m for _, m in group]
    try:
        columns, post_a = _batch_measures(tables, fusion, models, truth, threshold, window, ctx)
    except Exception:
        return {}
    build_ms = (time.perf_counter() - start) * 1000.0 / len(points)
    return {point: (_row(columns, k, build_ms), post_a[k]) for k, point in enumerate(points)}


def _row(columns: dict, k: int, build_ms: float) -> dict:
    """Set ``k``'s row of a batch's ``columns``."""
    row = {name: kind(values[k]) for name, (kind, values) in columns.items()}
    row["build_ms"] = build_ms
    row["error"] = None
    return row


def _batch_measures(tables, fusion, models, truth, threshold, window, ctx=None) -> tuple[dict, np.ndarray]:
    """Every measure column of K maps of one rule, name -> (int or float, (K,) values), and map a's stack.

    ``ctx``: the measure families' prepared inputs (``measures.load_context``), required."""
    rule, options = rules.parse_label(fusion)
    table = tables["a"]
    evidence = rule.build_many(table, models, 2, True, **options)
    post_a = evidence.posteriors()
    n_readings = table.n_readings
    k = len(models)
    noise = batched.derivative_noise_many(post_a, window)
    parts = (evidence.part_posteriors(0), evidence.part_posteriors(1))
    halves = batched.map_agreement_many(*parts, threshold)
    moments = evidence.moments
    literal, seen = ([np.nan] * k,) * 2 if moments is None else batched.vsdns_pair_many(*moments, n_readings)
    columns = {
        "vsdns": (float, literal),
        "vsdns_seen": (float, seen),
        "noise_total": (float, noise.total),
        "noise_mean": (float, noise.mean),
        "noise_known": (float, noise.known),
        "entropy": (float, batched.mean_entropy_many(post_a)),
        "half_agreement": (float, halves.agreement),
        "known_cells": (int, _known(post_a)),
        "sampled_cells": (int, evidence.sampled_cells),
        "n_readings": (int, [n_readings] * k),
    }
    families, ctx = _families(ctx, truth)
    columns.update(_family_values(families, "", lambda f: f.many(ctx, post_a, parts)))
    if "b" in tables:
        post_b = rule.build_many(tables["b"], models, 1, False, **options).posteriors()
        agree, occupied = batched.both_agreements_many(post_a, post_b, threshold)
        columns.update(agree_positive=(int, agree.positive), agree_negative=(int, agree.negative),
                       agreement=(float, agree.agreement), agree_only_a=(int, agree.only_a),
                       agree_only_b=(int, agree.only_b), agreement_all=(float, occupied.agreement_all),
                       agree_occupied=(int, occupied.agree_occupied),
                       disagree_occupied=(int, occupied.disagree_occupied), known_cells_b=(int, _known(post_b)))
        columns.update(_family_values(families, "b", lambda f: f.many(ctx, post_a, parts)))
    if truth is not None:
        occupied, observable = split_truth(truth)
        columns.update(map_score=(float, batched.map_score_many(post_a, occupied, observable)),
                       map_score_all=(float, batched.map_score_many(post_a, occupied)),
                       baron=(float, batched.baron_correlation_many(post_a, occupied, observable)),
                       occupied_f1=(float, batched.occupied_f1_many(post_a, occupied, threshold,
                                                                    observable=observable)),
                       observable_cells=(int, [int(np.count_nonzero(observable))] * k))
        columns.update(_family_values(families, "truth", lambda f: f.many(ctx, post_a, parts)))
    columns.update({name: (float, values) for name, values in evidence.measures().items()})
    return columns, post_a


def _families(ctx: MeasureContext | None, truth):
    """The measure families (``measures.FAMILIES``) and their context, holding ``truth`` split."""
    if ctx is None:
        raise ValueError("no prepared inputs for the measure families (measures.load_context)")
    occupied, observable = (None, None) if truth is None else split_truth(truth)
    return measures.FAMILIES, dataclasses.replace(ctx, occupied=occupied, observable=observable)


def _family_values(families, needs: str, score) -> dict:
    """The columns of the families of ``needs``, as ``name -> (float, values)``, in family order."""
    out = {}
    for family in families:
        if family.needs == needs:
            values = score(family)
            out.update({name: (float, values[name]) for name in family.columns})
    return out


def _known(maps: np.ndarray) -> np.ndarray:
    return np.count_nonzero((maps != 0.5).reshape(maps.shape[0], -1), axis=1)


def evaluate_point(tables: dict[str, GeometryTable], model_name: str, params: dict, truth, threshold: float,
                   window, fusion: str = "bayes", ctx: MeasureContext | None = None) -> tuple[dict, np.ndarray]:
    """Every measure of one parameter set under one fusion rule (label, e.g. ``himm+gro``), as a
    batch of one: the paper's three, the extra ones, the families', the rule's own, and the
    true scores. ``ctx`` holds the families' prepared inputs (``measures.load_context``), required.

    VSDNS needs the per-cell sums of P(s|O) - 0.5, which only the Bayes rule keeps: NaN
    under the others.
    """
    start = time.perf_counter()
    columns, post_a = _batch_measures(tables, fusion, [make_model(model_name, **params)], truth, threshold,
                                      window, ctx)
    return _row(columns, 0, (time.perf_counter() - start) * 1000.0), post_a[0]


def task_table_dirs(run_dir: Path, keys) -> dict[str, str]:
    return {key: str(Path(run_dir) / "tables" / key) for key in keys}
