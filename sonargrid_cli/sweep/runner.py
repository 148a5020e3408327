"""Run a sweep: prepare once, fan the points out to joblib workers, store results as they finish."""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import signal
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from .. import __version__
from .config import SweepConfig
from .evaluate import Task, run_task, task_table_dirs
from .prepare import prepare
from .store import RunStore, config_hash, file_hash, machine, now, versions

BACKENDS = ("loky", "dask")


@dataclass(frozen=True)
class SweepOutcome:
    run_dir: Path
    n_points: int
    n_done: int
    n_failed: int
    n_computed: int
    wall_s: float
    interrupted: bool


def fingerprint(config: SweepConfig) -> dict:
    """What decides a run's results: the config's hash, the logs' and truth's hashes, the code version.

    (The truth raster's ``.yaml`` is hashed apart from ``logs``, whose keys name the files
    the config lists.)
    """
    logs = {"a": file_hash(config.logs.a)}
    if config.logs.b is not None:
        logs["b"] = file_hash(config.logs.b)
    out = {"config": config_hash(config.to_dict()), "logs": logs, "version": __version__}
    if config.truth is not None:
        logs["truth"] = file_hash(config.truth)
        if config.truth.suffix.lower() == ".npy":  # a raster: the .yaml beside it places it on the grid
            sidecar = config.truth.with_suffix(".yaml")
            out["truth_yaml"] = file_hash(sidecar) if sidecar.exists() else None  # prepare says it is missing
    return out


def plan_tasks(pending: list[int], n_workers: int, task_size: int | None) -> list[list[int]]:
    """Batches of points: several per worker, so the progress bar moves and a kill loses little."""
    if task_size is None:
        task_size = max(1, min(32, math.ceil(len(pending) / (4 * max(n_workers, 1)))))
    return [pending[i:i + task_size] for i in range(0, len(pending), task_size)]


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """Treat SIGTERM like Ctrl-C, so finished chunks are kept and the run is marked interrupted."""
    def handler(signum, frame):
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _backend(backend: str, scheduler: str | None, jobs: int):
    from joblib import parallel_config

    if backend == "loky":
        with parallel_config(backend="loky", n_jobs=jobs):
            yield
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        from ..errors import SonargridError

        raise SonargridError("the dask backend needs dask.distributed: pip install 'sonargrid[dask]'") from None
    if scheduler:
        client = Client(scheduler, timeout="10s")
        cluster = None
    else:
        cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        with parallel_config(backend="dask"):
            yield
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(config: SweepConfig, out_dir: str | Path | None = None, jobs: int | None = None,
              backend: str | None = None, scheduler: str | None = None, save_maps: bool = False,
              new: bool = False, progress: bool = True, task_size: int | None = None) -> SweepOutcome:
    """Run (or resume) the sweep of ``config``; returns what was done.

    Results go to ``out_dir`` (default ``runs/<name>``) chunk by chunk; an interrupted
    run is resumed by calling this again with the same config and logs.
    """
    started = time.perf_counter()
    run_dir = Path(out_dir) if out_dir is not None else Path("runs") / config.name
    backend = backend or config.backend
    scheduler = scheduler or config.scheduler
    jobs = jobs or config.jobs or os.cpu_count() or 1
    store = RunStore(run_dir)
    with _sigterm_as_interrupt():  # from the start: an interrupt in prepare also leaves a resumable run
        manifest = store.open(fingerprint(config), new, save_maps)  # takes the lock, writes the manifest
        try:
            return _run(store, manifest, config, run_dir, jobs, backend, scheduler, progress, task_size,
                        started)
        finally:
            store.close()


def _interrupted_in_preparation(store: RunStore, manifest: dict, config: SweepConfig,
                                started: float) -> SweepOutcome:
    """Mark a run stopped before its points started; the same command resumes it."""
    n_points = manifest.get("n_points") or len(config.points())
    done = len(store.done_points())
    manifest.update(status="interrupted", ended=now(), done=done,
                    last_wall_s=round(time.perf_counter() - started, 3))
    store.write_manifest(manifest)
    return SweepOutcome(store.dir, n_points, done, manifest.get("failed", 0), 0,
                        time.perf_counter() - started, True)


def _run(store: RunStore, manifest: dict, config: SweepConfig, run_dir: Path, jobs: int, backend: str,
         scheduler: str | None, progress: bool, task_size: int | None, started: float) -> SweepOutcome:
    from joblib import Parallel, delayed
    from tqdm import tqdm

    save_maps = bool(manifest["save_maps"])
    built = None
    try:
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

        done = store.done_points()
        pending = [int(i) for i in points.index if int(i) not in done]
        maps = store.maps(len(points), grid.shape) if save_maps else None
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
    tasks = [Task(table_dirs, truth_path, config.model, names, tuple(batch),
                  tuple(tuple(float(v) for v in points.loc[i]) for i in batch),
                  config.metrics.threshold, tuple(config.metrics.window), save_maps, build)
             for batch in plan_tasks(pending, jobs, task_size)]

    computed = 0
    interrupted = False
    bar = tqdm(total=len(points), initial=len(done), unit="map", desc=config.name, disable=not progress,
               file=sys.stderr, dynamic_ncols=True, smoothing=0.1)
    try:
        with _backend(backend, scheduler, jobs):
            results = Parallel(return_as="generator_unordered")(delayed(run_task)(t)
                                                                for t in tasks)
            for rows, stack in results:
                if maps is not None:
                    maps[[r["point"] for r in rows]] = stack
                    maps.flush()
                store.write_chunk(rows)
                computed += len(rows)
                bar.update(len(rows))
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        frame = store.consolidate(points)
        n_failed = int(frame["error"].notna().sum()) if "error" in frame else 0
        manifest.update(status="interrupted" if interrupted else ("complete" if len(frame) == len(points)
                                                                  else "incomplete"),
                        ended=now(), done=len(frame), failed=n_failed,
                        last_wall_s=round(time.perf_counter() - started, 3))
        store.write_manifest(manifest)
    return SweepOutcome(run_dir, len(points), len(frame), n_failed, computed,
                        time.perf_counter() - started, interrupted)
