"""Run a sweep: prepare once, fan the points out to joblib workers, store results as they finish."""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import signal
import sys
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .. import __version__, compiled_cache
from ..fusion import rules
from ..errors import InputError, ParameterError, SonargridError
from ..render.thumbnails import MAX_KEPT, thumbnail_shape
from . import chunks
from .config import SweepConfig
from .evaluate import Task, forget_tables, run_task, task_table_dirs, warm_names, warm_up, warm_up_tasks
from .prepare import complete_points, load_logs, prepare, sweep_grid
from .truth import truth_files
from .store import RunStore, RunWriteError, config_hash, file_hash, machine, now, versions
from .watchdog import init_worker

_PACKAGE = Path(__file__).resolve().parents[1]  # sonargrid_cli/: its compiled files are scanned


@dataclass(frozen=True)
class SweepOutcome:
    run_dir: Path
    n_points: int
    n_done: int
    n_failed: int
    n_computed: int
    wall_s: float
    interrupted: bool
    n_missing: int = 0  # points not in results.parquet with valid values (an incomplete run)
    missing_why: str = ""


def code_digest(config: SweepConfig) -> str:
    """The digest of every compiled source (the package's, and the files of any model the
    config uses that was registered from outside it): an edited formula is a new run."""
    from ..models import registry

    extra = tuple(f for run in config.runs for f in registry.get(run.model).source_files
                  if _PACKAGE not in Path(f).resolve().parents)
    return compiled_cache.sources_digest(extra)


def fingerprint(config: SweepConfig) -> dict:
    """What decides a run's results: the config's hash, the logs' and truth's hashes, the code
    version and the digest of the compiled code (:func:`code_digest`).

    (The truth raster's ``.yaml`` is hashed apart from ``logs``, whose keys name the files
    the config lists.)
    """
    logs = {"a": file_hash(config.logs.a)}
    if config.logs.b is not None:
        logs["b"] = file_hash(config.logs.b)
    out = {"config": config_hash(config.to_dict()), "logs": logs, "version": __version__,
           "code": code_digest(config)}
    if config.truth is not None:
        logs["truth"] = file_hash(config.truth)
        if config.truth.suffix.lower() == ".npy":  # a raster: the .yaml beside it places it on the grid
            sidecar = config.truth.with_suffix(".yaml")
            out["truth_yaml"] = file_hash(sidecar) if sidecar.exists() else None  # prepare says it is missing
        else:  # a map_server map: its image (a world file has none)
            out.update({"truth_image": file_hash(f) if f.is_file() else None for f in truth_files(config.truth)})
    return out


def plan_tasks(pending: list[int], n_workers: int, task_size: int | None) -> list[list[int]]:
    """Batches of points: several per worker, so the progress bar moves and a kill loses little."""
    if task_size is None:
        task_size = max(1, min(32, math.ceil(len(pending) / (4 * max(n_workers, 1)))))
    return [pending[i:i + task_size] for i in range(0, len(pending), task_size)]


def batch_order(pending: list[int], points: pd.DataFrame, labels: pd.DataFrame) -> list[int]:
    """``pending`` ordered by model, rule, cone and Region-1 half-width, so a task's Bayes
    points share an extent and batch together, one pass over a table per extent
    (``fusion.bayes.build_maps``); results are stored by point, whatever the order."""
    from ..models import registry

    frame = labels.loc[pending, ["model", "fusion"]].copy()
    frame["cone"] = 0.0
    frame["halfwidth"] = 0.0
    for model, rows in frame.groupby("model").groups.items():
        entry = registry.get(model)
        columns = {n: points.loc[rows, n].to_numpy(float) for n in entry.parameters}
        cone, halfwidth = entry.extent(columns)
        frame.loc[rows, "cone"] = np.broadcast_to(np.asarray(cone, float), len(rows))
        frame.loc[rows, "halfwidth"] = np.broadcast_to(np.asarray(halfwidth, float), len(rows))
    # Widest cones (the longest tasks) first: the last tasks are short, so no worker idles long at the end.
    order = frame.sort_values(["model", "fusion", "cone", "halfwidth"], ascending=[True, True, False, True],
                              kind="stable")
    return [int(i) for i in order.index]


#: Set by a Ctrl-C or SIGTERM during a sweep (:func:`interrupt_guard`).
_INTERRUPT = threading.Event()


def stop_sweeps() -> None:
    """Ask every running sweep of this process to stop at its next chunk, as a signal does."""
    _INTERRUPT.set()


def sweeps_stopping() -> bool:
    """Whether a signal (or :func:`stop_sweeps`) has asked the sweeps to stop."""
    return _INTERRUPT.is_set()


@contextlib.contextmanager
def interrupt_guard():
    """Treat SIGTERM like Ctrl-C, so finished chunks are kept and the run is marked interrupted.

    Both also set :data:`_INTERRUPT`, which the result loop checks after every chunk: a
    KeyboardInterrupt raised while compiled code called back into Python (numba unpickling an
    object) can be lost there, and the sweep then ran to its end (seen in the resume test).
    Only the main thread receives signals: a sweep in another thread (a study's cases run at
    once, inside the study's guard) stops through the flag alone, and leaves it as it is.
    """
    def handler(signum, frame):
        _INTERRUPT.set()
        raise KeyboardInterrupt

    try:
        previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGTERM, signal.SIGINT)}
    except ValueError:  # not the main thread
        yield
        return
    _INTERRUPT.clear()
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@contextlib.contextmanager
def _backend(backend: str, scheduler: str | None, jobs: int, client=None):
    """joblib's backend for the sweep's batches; ``client``, an open dask client to use (a study's, shared)."""
    from joblib import parallel_config

    if backend == "threads":  # the kernels release the GIL: threads run them side by side
        with parallel_config(backend="threading", n_jobs=jobs):
            yield
        return
    if backend == "loky":  # each worker ends when this process does, even by SIGKILL
        with parallel_config(backend="loky", n_jobs=jobs, initializer=init_worker, initargs=(os.getpid(),)):
            yield
        return
    with dask_client(scheduler, jobs) if client is None else contextlib.nullcontext(client) as client:
        with parallel_config(backend="dask", client=client):
            yield


@contextlib.contextmanager
def dask_client(scheduler: str | None, jobs: int):
    """A dask.distributed client of ``scheduler``, or of a local cluster of ``jobs`` worker processes
    on 127.0.0.1 (closed on exit)."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise SonargridError("the dask backend needs dask.distributed: pip install 'sonargrid[dask]'") from None
    if scheduler:
        client, cluster = Client(scheduler, timeout="10s", set_as_default=False), None
    else:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
        client = Client(cluster, set_as_default=False)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(config: SweepConfig, out_dir: str | Path | None = None, jobs: int | None = None,
              backend: str | None = None, scheduler: str | None = None, save_maps: bool = False,
              new: bool = False, progress: bool = True, task_size: int | None = None,
              client=None) -> SweepOutcome:
    """Run (or resume) the sweep of ``config``; returns what was done.

    Results go to ``out_dir`` (default ``runs/<name>``) chunk by chunk; an interrupted
    run is resumed by calling this again with the same config and logs. ``client``: an
    open dask client for the dask backend (a study shares one among the cases it runs
    at once) instead of one made for this sweep. Run in a thread other than the main
    one, the sweep stops at its next chunk once :func:`interrupt_guard` has seen a signal.
    """
    started = time.perf_counter()
    run_dir = Path(out_dir) if out_dir is not None else Path("runs") / config.name
    backend = backend or config.backend
    scheduler = scheduler or config.scheduler
    if scheduler and backend != "dask":
        raise ParameterError(f"scheduler {scheduler!r} only applies to the dask backend (backend is "
                             f"{backend!r}): give --backend dask, or leave the scheduler out")
    jobs = jobs or config.jobs or os.cpu_count() or 1
    check_grid(config)
    store = RunStore(run_dir)
    with interrupt_guard():  # from the start: an interrupt in prepare also leaves a resumable run
        manifest = store.open(fingerprint(config), new, save_maps)  # takes the lock, writes the manifest
        try:
            return _run(store, manifest, config, run_dir, jobs, backend, scheduler, progress, task_size,
                        started, client)
        finally:
            store.close()


def check_grid(config: SweepConfig) -> None:
    """Refuse a grid too large to build before anything is created, naming the config's key.

    (The logs are read again by :func:`prepare`: they take milliseconds; an error in them
    is left to prepare, which records it in the run's manifest.)
    """
    try:
        logs = load_logs(config)
    except SonargridError:
        return
    try:
        grid = sweep_grid(config, logs)
    except ParameterError as exc:
        if "too large" in str(exc):  # the grid's cell count: set by the config
            key = "grid.size" if config.grid.size is not None else "grid.resolution"
            raise InputError(config.source, f"{key}: {exc}") from None
        logs = " and ".join(str(p) for p in (config.logs.a, config.logs.b) if p is not None)
        raise InputError(logs, f"no grid can be fitted to these logs: {exc}") from None
    complete_points(config, logs, grid)  # max_range taken from the log obeys the model's limits


def _interrupted_in_preparation(store: RunStore, manifest: dict, config: SweepConfig,
                                started: float) -> SweepOutcome:
    """Mark a run stopped before its points started; the same command resumes it."""
    n_points = manifest.get("n_points") or len(config.points())
    done = manifest.get("done", 0)  # as the last run left it: its chunks are checked when it goes on
    manifest.update(status="interrupted", ended=now(), done=done,
                    last_wall_s=round(time.perf_counter() - started, 3))
    store.write_manifest(manifest)
    return SweepOutcome(store.dir, n_points, done, manifest.get("failed", 0), 0,
                        time.perf_counter() - started, True)


def _run(store: RunStore, manifest: dict, config: SweepConfig, run_dir: Path, jobs: int, backend: str,
         scheduler: str | None, progress: bool, task_size: int | None, started: float, client) -> SweepOutcome:
    try:
        with contextlib.ExitStack() as workers:  # whatever happens, the backend is left
            return _run_with(workers, store, manifest, config, run_dir, jobs, backend, scheduler, progress,
                             task_size, started, client)
    finally:
        forget_tables(task_table_dirs(run_dir, ("a", "b")).values())


def _run_with(workers: contextlib.ExitStack, store: RunStore, manifest: dict, config: SweepConfig,
              run_dir: Path, jobs: int, backend: str, scheduler: str | None, progress: bool,
              task_size: int | None, started: float, client) -> SweepOutcome:
    from joblib import Parallel, delayed
    from tqdm import tqdm

    save_maps = bool(manifest["save_maps"])
    built = None
    try:
        # The workers start, and import the package, while this process builds the tables.
        workers.enter_context(_backend(backend, scheduler, jobs, client))
        compile_first = tuple(sorted({run.model for run in config.runs if run.fusion == rules.BAYES.name}))
        # Threads share numba's one compiler lock with the tables' kernels: with nothing in
        # the cache yet (right after install), compile in worker processes, side by side.
        cold = backend == "threads" and not compiled_cache.is_warm(warm_names(compile_first))
        shares = warm_up_tasks(compile_first, jobs)
        with _backend("loky", None, len(shares)) if cold else contextlib.nullcontext():
            warming = Parallel(return_as="generator_unordered")(delayed(warm_up)(*share) for share in shares)
        workers.callback(_close_quietly, warming)
        t0 = time.perf_counter()
        built = store.new_table_dir()  # built apart, then renamed to tables/: never rewritten in place
        inputs = prepare(config, table_dir=built)
        store.install_tables(built)
        build = built.name
        table_s = time.perf_counter() - t0
        if inputs.truth is not None:
            store.write_truth(inputs.truth)
        resolved = config.to_dict()
        resolved["grid"] = inputs.grid.to_dict()
        store.write_config(resolved)
        points, grid, table_keys = inputs.points, inputs.grid, tuple(inputs.tables)
        labels = inputs.labels
        checked = pd.concat([labels, points], axis=1)  # what each chunk row must match
        manifest.update(
            n_points=len(points), grid=inputs.grid.to_dict(), versions=versions(), machine=machine(),
            backend=backend, jobs=jobs, status="running", last_started=now(),
            logs={k: {"path": str(p), "readings": len(inputs.logs[k])}
                  for k, p in (("a", config.logs.a), ("b", config.logs.b)) if p is not None},
            tables={k: {"rows": t.n_rows, "readings": t.n_readings, "mbytes": round(t.nbytes / 1e6, 1)}
                    for k, t in inputs.tables.items()},
            table_build_s=round(table_s, 3),
        )
        store.write_manifest(manifest)
        del inputs  # the workers memory-map the saved tables: free this process's copies
        if sweeps_stopping():  # a signal seen by another thread (a study's cases at once)
            raise KeyboardInterrupt

        measures = manifest.get("columns")  # the evaluator's measures, as its first chunk wrote them
        done = store.done_points(checked, measures)
        pending = [int(i) for i in points.index if int(i) not in done]
        maps = store.maps(len(points), grid.shape) if save_maps else None
        keep_thumbs = len(points) <= MAX_KEPT  # the report's explorer embeds at most these
        thumbs = store.thumbs(len(points), thumbnail_shape(*grid.shape)) if keep_thumbs else None
    except KeyboardInterrupt:
        return _interrupted_in_preparation(store, manifest, config, started)
    except Exception as exc:  # e.g. a malformed log: say so in the manifest; the run stays resumable
        manifest.update(status="failed", error=f"{type(exc).__name__}: {exc}", ended=now())
        store.write_manifest(manifest)
        raise
    finally:
        if built is not None and built.exists():  # prepare failed: drop the half-built tables
            shutil.rmtree(built, ignore_errors=True)
    names = tuple(points.columns)
    table_dirs = task_table_dirs(run_dir, table_keys)
    truth_path = str(store.truth_path) if store.truth_path.exists() and config.truth is not None else None
    fusions = tuple(dict.fromkeys(labels["fusion"]))
    values = dict(zip(points.index, map(tuple, points.to_numpy(float).tolist())))  # one conversion, not a .loc per point
    point_labels = dict(zip(labels.index, zip(labels["model"], labels["fusion"])))
    tasks = [Task(table_dirs, truth_path, config.model, names, tuple(batch), tuple(values[i] for i in batch),
                  config.metrics.threshold, tuple(config.metrics.window), save_maps, build,
                  tuple(point_labels[i] for i in batch), fusions, config.metrics.measure_options(), keep_thumbs)
             for batch in plan_tasks(batch_order(pending, points, labels), jobs, task_size)]

    computed = 0
    interrupted = False
    failure = None
    bar = tqdm(total=len(points), initial=len(done), unit="map", desc=config.name, disable=not progress,
               file=sys.stderr, dynamic_ncols=True, smoothing=0.1)
    try:
        with workers:
            for _ in warming:  # started before the tables: done by now, or nearly
                pass
            results = Parallel(return_as="generator_unordered")(delayed(run_task)(t)
                                                                for t in tasks)
            try:
                for rows, stack, tiles in results:
                    if maps is not None:
                        maps[[r["point"] for r in rows]] = stack
                        maps.flush()
                    if thumbs is not None:
                        thumbs[[r["point"] for r in rows]] = tiles
                        thumbs.flush()
                    frame = chunks.to_frame(rows)
                    measures = _record_measures(store, manifest, frame, names, measures)
                    store.write_chunk(frame)
                    computed += len(rows)
                    bar.update(len(rows))
                    if _INTERRUPT.is_set():  # the KeyboardInterrupt itself was lost on the way
                        raise KeyboardInterrupt
            finally:  # stopped early (an error, Ctrl-C): cancel the rest now, quietly
                _close_quietly(results)
    except KeyboardInterrupt:
        interrupted = True
    except Exception as exc:  # e.g. a full disk: the manifest says so, the finished chunks are kept
        failure = exc
    finally:
        bar.close()
    frame, aside_before = None, len(store.set_aside)
    try:
        frame = store.consolidate(checked, measures)
    except RunWriteError as exc:
        failure = failure or exc
    n_done = 0 if frame is None else len(frame)
    n_failed = int(frame["error"].notna().sum()) if frame is not None and "error" in frame else 0
    n_missing = len(points) - n_done
    why = _why_missing(store.set_aside[aside_before:], n_missing, interrupted)
    if failure is not None:
        status = "failed"
        manifest["error"] = f"{type(failure).__name__}: {failure}"
    else:
        status = "interrupted" if interrupted else ("complete" if n_missing == 0 else "incomplete")
    manifest.update(status=status, ended=now(), done=n_done, failed=n_failed, missing=n_missing,
                    last_wall_s=round(time.perf_counter() - started, 3))
    try:
        store.write_manifest(manifest)
    except RunWriteError as exc:
        failure = failure or exc
    if failure is not None:
        raise failure
    return SweepOutcome(run_dir, len(points), n_done, n_failed, computed, time.perf_counter() - started,
                        interrupted, n_missing, why)


def _close_quietly(results) -> None:
    """Close a joblib result generator, cancelling what it still runs, without joblib's warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # joblib's "tasks executed but not used", "cancelled"
        results.close()


def _record_measures(store: RunStore, manifest: dict, frame: pd.DataFrame, names: tuple[str, ...],
                     measures: dict | None) -> dict | None:
    """The evaluator's measure columns and kinds, from the first chunk whose points all succeeded.

    Saved in the manifest before that chunk is written, so every later check of this run's
    chunks (this resume or the next) knows the full schema the evaluator writes.
    """
    if frame["error"].notna().any():
        return measures
    others = {str(c) for c in frame.columns} - set(chunks.BASE) - set(names) - {"model", "fusion"}
    if measures is not None and others <= set(measures):
        return measures  # nothing new: no need to look at the kinds
    kinds = chunks.column_kinds(frame)
    found = {k: v for k, v in kinds.items() if k in others}
    manifest["columns"] = {**(measures or {}), **found}  # a new measure: later resumes check for it
    store.write_manifest(manifest)
    return manifest["columns"]


def _why_missing(set_aside: list[Path], n_missing: int, interrupted: bool) -> str:
    """Why points are missing from results.parquet, for the one-line message."""
    if n_missing == 0:
        return ""
    if set_aside:
        names = ", ".join(p.name for p in set_aside)
        return f"damaged result chunks were set aside ({names})"
    return "interrupted" if interrupted else "not computed"
