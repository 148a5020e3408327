"""One sweep point: build its map(s) and compute every measure. Runs inside the workers."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..geometry import GeometryTable
from ..maps import build_map
from ..metrics import (
    baron_correlation,
    derivative_noise,
    map_agreement,
    map_score,
    mean_entropy,
    occupied_f1,
    vsdns_from_moments,
)
from ..models import make_model


@dataclass(frozen=True)
class Task:
    """A batch of points for one worker. Tables travel as paths and are memory-mapped there."""

    table_dirs: dict[str, str]
    truth_path: str | None
    model: str
    names: tuple[str, ...]
    points: tuple[int, ...]
    values: tuple[tuple[float, ...], ...]
    threshold: float
    window: tuple[int, int]
    keep_maps: bool
    build: str = ""  # which build of the tables: a directory rebuilt by a later sweep is a new build


# Per worker process: each table is loaded once per build. Workers outlive a sweep
# (loky reuses them), and a later sweep may install new tables at the same path.
_TABLES: dict[str, tuple[str, GeometryTable]] = {}


def _table(directory: str, build: str) -> GeometryTable:
    cached = _TABLES.get(directory)
    if cached is None or cached[0] != build:
        _TABLES[directory] = (build, GeometryTable.load(directory, mmap=True))
    return _TABLES[directory][1]


def run_task(task: Task):
    """Evaluate a batch; returns (rows, maps or None). A point that fails records its error."""
    tables = {key: _table(d, task.build) for key, d in task.table_dirs.items()}
    truth = None if task.truth_path is None else np.load(task.truth_path, mmap_mode="r")
    rows, maps = [], []
    for point, values in zip(task.points, task.values):
        params = dict(zip(task.names, values))
        try:
            row, posterior = evaluate_point(tables, task.model, params, truth, task.threshold, task.window)
        except Exception as exc:  # one bad point must not stop the sweep: record why, go on
            row, posterior = {"error": f"{type(exc).__name__}: {exc}"}, None
        row = {"point": point, **params, **row}
        rows.append(row)
        if task.keep_maps:
            shape = next(iter(tables.values())).grid.shape
            maps.append(np.full(shape, np.nan, np.float32) if posterior is None else posterior.astype(np.float32))
    return rows, (np.stack(maps) if task.keep_maps else None)


def evaluate_point(tables: dict[str, GeometryTable], model_name: str, params: dict, truth, threshold: float,
                   window) -> tuple[dict, np.ndarray]:
    """Every measure of one parameter set: the paper's three, the extra ones, and the true scores."""
    start = time.perf_counter()
    model = make_model(model_name, **params)
    evidence = build_map(tables["a"], model, parts=2)
    post_a = evidence.posterior()
    noise_total, noise_mean = derivative_noise(post_a, window)
    halves = map_agreement(evidence.part_posterior(0), evidence.part_posterior(1), threshold)
    row = {
        "vsdns": vsdns_from_moments(evidence.count, evidence.total, evidence.total_sq),
        "noise_total": noise_total,
        "noise_mean": noise_mean,
        "entropy": mean_entropy(post_a),
        "half_agreement": halves.agreement,
        "known_cells": int(np.count_nonzero(post_a != 0.5)),
        "sampled_cells": int(np.count_nonzero(evidence.count)),
    }
    if "b" in tables:
        post_b = build_map(tables["b"], model, moments=False).posterior()
        agree = map_agreement(post_a, post_b, threshold)
        row.update(agree_positive=agree.positive, agree_negative=agree.negative, agreement=agree.agreement,
                   agree_only_a=agree.only_a, agree_only_b=agree.only_b,
                   known_cells_b=int(np.count_nonzero(post_b != 0.5)))
    if truth is not None:
        row.update(map_score=map_score(post_a, truth), baron=baron_correlation(post_a, truth),
                   occupied_f1=occupied_f1(post_a, truth, threshold))
    row["build_ms"] = (time.perf_counter() - start) * 1000.0
    row["error"] = None
    return row, post_a


def task_table_dirs(run_dir: Path, keys) -> dict[str, str]:
    return {key: str(Path(run_dir) / "tables" / key) for key in keys}
