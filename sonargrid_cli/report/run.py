"""Open a sweep's run directory for reporting: results, resolved config, manifest, truth, maps.

Nothing here draws or writes; :func:`open_run` checks that the directory is a run
and gathers what the report needs, :class:`MapSource` hands out posterior maps
(from ``maps.npy`` when the sweep kept them, rebuilt from the logs otherwise).
"""

from __future__ import annotations

import json
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError, ParameterError, SonargridError
from ..geometry import Grid
from ..sweep.store import MANIFEST, RESULTS
from ..yamlfile import read_yaml_file

from ..models import MODELS

#: Parameter columns of each model, in model order (the registry's).
MODEL_PARAMETERS = {name: entry.parameters for name, entry in MODELS.items()}
#: How the report names a parameter (the registry's labels: the paper's names for its models).
PARAMETER_LABELS = {p: label for entry in MODELS.values() for p, label in entry.labels.items()}


@dataclass
class Run:
    """One run directory, read.

    Attributes
    ----------
    dir : Path
    results : DataFrame
        One row per finished point (may be empty); metric columns missing from the
        sweep (no second log, no truth) are absent.
    config : dict
        The resolved config (``config.yaml``) as plain data.
    manifest : dict
    status : str
        ``complete``, ``incomplete``, ``interrupted``, ``running`` or ``unknown``.
    n_points : int
        Points the sweep was asked for.
    model : {'proposed', 'standard'}
    parameters : tuple of str
        The model's parameter columns present in the results, in model order.
    grid : Grid or None
    truth : ndarray or None
    """

    dir: Path
    results: pd.DataFrame
    config: dict
    manifest: dict
    status: str
    n_points: int
    model: str
    parameters: tuple[str, ...]
    grid: Grid | None
    truth: np.ndarray | None
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)  # one line each, naming the file: shown on the page and stderr

    @property
    def complete(self) -> bool:
        return self.status == "complete" and len(self.results) == self.n_points

    @property
    def ok(self) -> pd.DataFrame:
        """The rows whose point was evaluated without error."""
        if "error" not in self.results:
            return self.results
        return self.results[self.results["error"].isna()]

    @property
    def free_parameters(self) -> tuple[str, ...]:
        """Parameters that take more than one value in the results."""
        return tuple(p for p in self.parameters if self.results[p].nunique(dropna=True) > 1)

    @property
    def tied_parameters(self) -> dict[str, str]:
        params = self.config.get("parameters") or {}
        return {k: v for k, v in params.items() if isinstance(v, str)}


def _read_results(run_dir: Path) -> pd.DataFrame:
    path = run_dir / RESULTS
    if path.is_dir():  # pandas would read a directory as a (here empty) parquet dataset
        raise InputError(path, "is a directory, not a results file: remove it and run the same "
                         "`sonargrid sweep` again to write it from the run's chunks")
    if path.exists():
        try:
            frame = pd.read_parquet(path)
        except Exception as exc:  # a torn or foreign file: say which
            raise InputError(path, f"unreadable results: {type(exc).__name__}: {exc}") from None
        _check_results(path, frame)
        return frame, path
    chunks = sorted((run_dir / "chunks").glob("chunk-*.parquet"))
    parts = [_read_chunk(c) for c in chunks]
    parts = [p for p in parts if len(p)]
    if not parts:
        return pd.DataFrame({"point": pd.Series([], dtype=np.int64)}), run_dir / "chunks"
    frame = pd.concat(parts, ignore_index=True)
    frame = frame.drop_duplicates("point").sort_values("point").reset_index(drop=True)
    _check_results(run_dir / "chunks", frame)
    return frame, run_dir / "chunks"


def _empty_measures(frame: pd.DataFrame) -> list[str]:
    """Measure columns with no finite value over the points that did not fail and whose rule
    computes them (VSDNS: Bayes only; ``ds_*``: Dempster-Shafer only). The localisation columns
    are NaN by design where log b has no true poses (a real log): not a problem to warn of."""
    ok = frame["error"].isna() if "error" in frame else pd.Series(True, index=frame.index)
    fusion = (frame["fusion"].astype(str).str.split("+").str[0] if "fusion" in frame
              else pd.Series("bayes", index=frame.index))
    empty = []
    for column in _measure_columns():
        if column not in frame or column.startswith("loc_"):
            continue
        rule = "bayes" if column.startswith("vsdns") else "dempster-shafer" if column.startswith("ds_") else None
        rows = ok & (fusion == rule) if rule else ok
        if rows.any() and not np.isfinite(pd.to_numeric(frame.loc[rows, column], errors="coerce")
                                          .to_numpy(dtype=float)).any():
            empty.append(column)
    return empty


def _measure_columns() -> dict[str, str]:
    """Every measure column a sweep may write (name -> dtype), the rules' own included."""
    from ..sweep.evaluate import RESULT_COLUMNS, rule_columns
    from ..fusion.rules import RULES

    columns = (*RESULT_COLUMNS, *rule_columns(tuple(RULES)))
    return {c.name: c.dtype for c in columns if c.name not in ("build_ms", "error")}


def _check_results(path: Path, frame: pd.DataFrame) -> None:
    """Refuse results no sweep writes, in one line naming ``path`` (and the column and point):
    no ``point`` column, a point twice, no measure column, an infinite measure, or a count
    missing from a point that did not fail."""
    if "point" not in frame:
        raise InputError(path, "no 'point' column: not the results of a sweep")
    points = pd.to_numeric(frame["point"], errors="coerce")
    if points.isna().any() or not (points == np.floor(points)).all():
        row = int(np.argmax((points.isna() | (points != np.floor(points))).to_numpy()))
        raise InputError(path, f"row {row + 1}: point {frame['point'].iloc[row]!r} is not a point number")
    repeated = points.duplicated(keep=False)
    if repeated.any():
        first = int(points[repeated].iloc[0])
        raise InputError(path, f"holds point {first} {int((points == first).sum())} times "
                         f"({len(frame)} rows, {points.nunique()} points): a sweep writes each point once; "
                         "remove the file and run the same `sonargrid sweep` again to rewrite it")
    measures = _measure_columns()
    ok = frame["error"].isna().to_numpy() if "error" in frame else np.ones(len(frame), bool)
    present = [c for c in measures if c in frame]
    if ok.any() and not present:
        raise InputError(path, f"no measure column ({', '.join(list(measures)[:4])}, ...) for its "
                         f"{int(ok.sum())} points: not the results of a sweep")
    for column in present:
        values = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
        text = frame[column].notna().to_numpy() & np.isnan(values)
        infinite = np.isinf(values)
        missing = ok & np.isnan(values) if measures[column] == "int64" else np.zeros(len(frame), bool)
        for bad, why in ((text, "is not a number"), (infinite, "is {v:g} (a sweep writes only finite "
                                                                "values)"),
                         (missing, "has no value, though the point did not fail")):
            if bad.any():
                row = int(np.argmax(bad))
                raise InputError(path, f"column {column!r}, point {int(points.iloc[row])}: "
                                 + why.format(v=values[row]))


def _read_chunk(path: Path) -> pd.DataFrame:
    """A chunk checked as the sweep checks it (whole, checksums, digest)."""
    from ..sweep.chunks import BadChunk, read

    try:
        return read(path)
    except BadChunk as exc:
        raise InputError(path, f"unreadable chunk ({exc}): run the same `sonargrid sweep` "
                         "again to recompute it") from None


def _refuse_unprepared(run_dir: Path, manifest_path: Path) -> None:
    """A run whose preparation never finished is a run, not a stranger: say so, and how to go on."""
    from ..sweep.store import is_run_manifest

    try:
        manifest = json.loads(manifest_path.read_text())
    except (OSError, ValueError):
        return
    if is_run_manifest(manifest):
        status = manifest.get("status", "unknown")
        if status not in ("preparing", "failed", "unknown"):  # the sweep wrote config.yaml, then it went
            raise InputError(run_dir / "config.yaml", f"missing (the manifest says the run is {status}): run "
                             f"the same `sonargrid sweep CONFIG --out {run_dir}` to write it again")
        raise InputError(run_dir, f"a sweep run whose preparation did not finish (status {status}): fix the "
                         f"cause and run the same `sonargrid sweep CONFIG --out {run_dir}` to resume it")


def _read_truth(path: Path) -> np.ndarray:
    """The run's copy of the true map: a 2-D numeric grid."""
    from ..npyfile import load_npy

    try:
        truth = load_npy(path)
    except InputError as exc:  # empty, torn, pickled, a lying header or not .npy at all
        raise InputError(path, f"unreadable true map: {exc.reason}") from None
    if not isinstance(truth, np.ndarray) or truth.ndim != 2 or truth.dtype.kind not in "biuf":
        raise InputError(path, "not a true map (expected a 2-D numeric array)")
    return truth


def open_run(run_dir: str | Path) -> Run:
    """Read a run directory made by ``sonargrid sweep``.

    Raises
    ------
    InputError
        When the directory does not exist or is not a run (no manifest, config or results).
    """
    run_dir = Path(run_dir)
    if not run_dir.exists():
        raise InputError(run_dir, "no such run directory (make one with `sonargrid sweep CONFIG --out DIR`)")
    if not run_dir.is_dir():
        raise InputError(run_dir, "is a file, not a run directory")
    manifest_path, config_path = run_dir / MANIFEST, run_dir / "config.yaml"
    if manifest_path.exists() and not config_path.exists():
        _refuse_unprepared(run_dir, manifest_path)
    if not manifest_path.exists() or not config_path.exists():
        missing = MANIFEST if not manifest_path.exists() else "config.yaml"
        raise InputError(run_dir, f"not a sonargrid run directory (no {missing}); "
                         "make one with `sonargrid sweep CONFIG --out DIR`")
    try:
        manifest = json.loads(manifest_path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(manifest_path, f"unreadable manifest: {exc}") from None
    config = read_yaml_file(config_path, "run config") or {}
    if not isinstance(manifest, dict) or not isinstance(config, dict):
        raise InputError(run_dir, "not a sonargrid run directory (manifest or config is not a mapping)")
    results, results_path = _read_results(run_dir)
    runs = config.get("runs")
    model = str(runs[0].get("model", "proposed") if isinstance(runs, list) and runs
                and isinstance(runs[0], dict) else config.get("model", "proposed"))
    if model not in MODEL_PARAMETERS:
        raise InputError(config_path, f"unknown model {model!r}")
    parameters = tuple(p for p in MODEL_PARAMETERS[model] if p in results.columns)
    n_points = int(manifest.get("n_points", len(results)))
    status = str(manifest.get("status", "unknown"))
    grid = None
    g = config.get("grid") or {}
    if isinstance(g, dict) and g.get("size") and g.get("origin"):
        try:
            grid = Grid(float(g["resolution"]), int(g["size"][0]), int(g["size"][1]),
                        float(g["origin"][0]), float(g["origin"][1]))
        except (KeyError, IndexError, TypeError, ValueError) as exc:  # ParameterError is a ValueError
            raise InputError(config_path, f"grid: not a grid ({exc})") from None
    truth = None
    if (run_dir / "truth.npy").exists():
        truth = _read_truth(run_dir / "truth.npy")
        if grid is not None and truth.shape != grid.shape:
            raise InputError(run_dir / "truth.npy", f"a {truth.shape[0]} x {truth.shape[1]} true map, but the "
                             f"run's grid (config.yaml) is {grid.ny} x {grid.nx} cells: run the same "
                             "`sonargrid sweep` again to write it")
    run = Run(run_dir, results, config, manifest, status, n_points, model, parameters, grid, truth)
    empty = _empty_measures(results)
    if empty:
        run.warnings.append(f"{results_path}: no finite value in column{'s' if len(empty) > 1 else ''} "
                            f"{', '.join(empty)} over the points that did not fail: what needs "
                            f"{'them' if len(empty) > 1 else 'it'} is left out of the report")
    return run


class MapSource:
    """Posterior maps of a run: from ``maps.npy`` when kept, else rebuilt from the logs.

    Rebuilding reads the sweep's logs and builds log a's geometry table once, on first
    need (the sweep's other tables, its truth and its measures' inputs serve no map), and builds each map as the sweep did: the row's model under the row's
    fusion rule (``fusion.rules``; a run from before the ``model``/``fusion`` columns is
    its config's model under Bayes). Maps are cached by (model, rule label, parameters).
    """

    def __init__(self, run: Run):
        self.run = run
        self._stack = None
        path = run.dir / "maps.npy"
        if path.exists():
            from ..npyfile import load_npy

            try:
                self._stack = load_npy(path, mmap=True)
            except InputError as exc:
                run.notes.append(f"maps.npy is unreadable ({exc.reason}); maps were rebuilt from the logs")
        self._frame = None
        self._table = None
        self._config = None
        self._cache: dict[tuple, np.ndarray] = {}
        self.rebuilt = 0

    def config(self):
        if self._config is None:
            from ..sweep.config import load_config

            self._config = load_config(self.run.dir / "config.yaml")
        return self._config

    def frame(self):
        """The sweep's logs, grid and table extent (``sweep.prepare.sweep_frame``), read on first call."""
        if self._frame is None:
            from ..sweep.prepare import sweep_frame

            self._frame = sweep_frame(self.config())
        return self._frame

    def table(self):
        """Log a's geometry table as the sweep built it, on first call: every map is rebuilt from it."""
        if self._table is None:
            self._table = self.frame().table("a", self.config().max_range_policy)
        return self._table

    def grid(self) -> Grid:
        return self.run.grid if self.run.grid is not None else self.frame().grid

    def default_combination(self) -> tuple[str, str]:
        """The (model, rule label) of the report's paper sections: the results' first pair, or
        the config's model under Bayes for results without those columns."""
        from .peers import combinations

        pairs = combinations(self.run.results)
        return (str(pairs[0][0]), str(pairs[0][1])) if pairs else (self.run.model, "bayes")

    def for_point(self, point: int) -> np.ndarray:
        """The map of sweep point ``point`` (its ``point`` column value)."""
        if self._stack is not None and 0 <= point < self._stack.shape[0]:
            m = np.asarray(self._stack[point], dtype=np.float64)
            if np.isfinite(m).all():
                return m
        results = self.run.results
        row = results.loc[results["point"] == point]
        if row.empty:
            raise SonargridError(f"point {point} is not in the results")
        row = row.iloc[0]
        model = str(row["model"]) if "model" in row and isinstance(row["model"], str) else self.run.model
        fusion = str(row["fusion"]) if "fusion" in row and isinstance(row["fusion"], str) else "bayes"
        if model not in MODEL_PARAMETERS:
            raise SonargridError(f"point {point}: unknown model {model!r}")
        params = {p: float(row[p]) for p in MODEL_PARAMETERS[model] if p in row and row[p] == row[p]}
        return self.for_params(params, model, fusion)

    def for_params(self, params: dict, model: str | None = None, fusion: str | None = None) -> np.ndarray:
        """The map of any parameter set the sweep's tables serve (e.g. Table 1's mean set) under
        ``model`` and the rule ``fusion`` (a label, e.g. ``himm+gro``); both default to
        :meth:`default_combination`."""
        if model is None or fusion is None:
            default_model, default_fusion = self.default_combination()
            model = default_model if model is None else model
            fusion = default_fusion if fusion is None else fusion
        key = (model, fusion, tuple(sorted((k, round(float(v), 12)) for k, v in params.items())))
        if key not in self._cache:
            from ..fusion import rules
            from ..models import make_model

            rule, options = rules.parse_label(fusion)
            built = rule.build(self.table(), make_model(model, **params), moments=False, **options)
            self._cache[key] = built.posterior()
            self.rebuilt += 1
        return self._cache[key]


class RunResults:
    """A sweep's run directory, opened: its results and the map of any point.

    Attributes
    ----------
    dir : Path
    results : DataFrame
        One row per finished point: ``point``, ``model``, ``fusion``, the parameters, every measure.
    config : dict
        The resolved config.
    grid : Grid
    truth : ndarray or None
        The three-state true map the run scored against.
    status : str
        ``complete``, ``incomplete``, ``interrupted``, ``running``...
    """

    def __init__(self, run, source=None):
        self.run = run  # report.run.Run: what open_run read (the report holds one too)
        self.source = source if source is not None else MapSource(run)
        self.dir, self.results, self.config = self.run.dir, self.run.results, self.run.config
        self.truth, self.status = self.run.truth, self.run.status
        self._rows = None  # point -> its results row, built on first need

    @property
    def grid(self) -> Grid:
        return self.source.grid()

    def map(self, point: int) -> np.ndarray:
        """The map of sweep point ``point``: from ``maps.npy`` when kept, else rebuilt as the sweep built it."""
        return self.source.for_point(int(point))

    def maps(self, points=None) -> np.ndarray:
        """The maps of ``points`` (default every point of the results, in their order), ``(K, ny, nx)``.

        Rebuilt maps are built in batches of one model, rule and cone (one pass over the table
        per batch, as the sweep builds them) on one thread per core: the 1440 maps of the paper's sweep
        take about 21 s of CPU.
        """
        from ..fusion import rules
        from ..fusion.bayes import batch_size
        from ..models import make_model

        points = self.results["point"].to_numpy() if points is None else np.asarray(points)
        stack = self.source._stack
        grid = self.grid
        out = np.empty((len(points), grid.ny, grid.nx))
        todo = []
        for k, point in enumerate(points):
            if stack is not None and 0 <= point < stack.shape[0] and np.isfinite(stack[point]).all():
                out[k] = stack[point]
            else:
                todo.append(k)
        groups: dict[tuple, list] = {}
        for k in todo:
            model, fusion, params = self.point_setup(int(points[k]))
            rule = rules.parse_label(fusion)[0]
            if not rule.batched:
                out[k] = self.map(int(points[k]))
                continue
            built = make_model(model, **params)
            groups.setdefault((fusion, model, float(built.cone_deg)), []).append((k, built))
        size = batch_size(grid.n_cells)
        batches = [(fusion, group[i:i + size]) for (fusion, _, _), group in groups.items()
                   for i in range(0, len(group), size)]
        if batches:
            table = self.source.table()

            def build(batch):  # the kernels release the GIL: one thread per core
                fusion, part = batch
                rule, options = rules.parse_label(fusion)
                maps = rule.build_many(table, [b for _, b in part], 1, False, **options).posteriors()
                out[[k for k, _ in part]] = maps

            with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
                list(pool.map(build, batches))
        self.source.rebuilt += sum(len(g) for g in groups.values())
        return out

    def point_setup(self, point: int) -> tuple[str, str, dict]:
        """``(model, fusion label, parameters)`` of sweep point ``point``, from its results row."""
        if self._rows is None:  # one look-up table, not a scan of the results per point (1440 scans: 6 s)
            self._rows = dict(zip(self.results["point"].astype(int), self.results.to_dict("records")))
        row = self._rows.get(int(point))
        if row is None:
            raise ParameterError(f"point {point} is not in the results of {self.dir}")
        model = str(row["model"]) if isinstance(row.get("model"), str) else self.run.model
        fusion = str(row["fusion"]) if isinstance(row.get("fusion"), str) else "bayes"
        params = {p: float(row[p]) for p in MODEL_PARAMETERS.get(model, ()) if p in row and row[p] == row[p]}
        return model, fusion, params
