"""Run a study: simulate every case's two runs (in parallel), sweep each case, and gather the verdict rows.

Each case lives in ``OUT/<world>/seed-<k>/``: ``run-1.sonarlog``, ``run-2.sonarlog``,
``world.yaml`` and the sweep's run directory ``sweep/``. Simulation is deterministic in
the seed and the sweep resumes, so an interrupted study is finished by the same command.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ..errors import InputError
from ..logs import load_robot, write_log
from ..formats.drive import load_drive
from ..sim.experiment import simulate_run, true_map
from ..formats.world import load_world, world_from_dict
from ..yamlfile import YamlDocument, load_yaml, read_yaml_file
from . import peers
from .config import StudyCase, StudyConfig
from .verdict import across, across_task, case_rows, task_rows

MANIFEST = "study.json"
RUNS = 2  # two runs of the same drive per case: logs a and b of the sweep
MIN_GRID_M = 10.0  # the paper's maps are 10 m square; a larger world gets a larger grid
SIMULATION = "simulation"  # case_seconds' entry for the wall time of simulating the runs (all cases at once)


@dataclass(frozen=True)
class StudyOutcome:
    out_dir: Path
    cases: int
    rows: pd.DataFrame  # one row per case and measure
    table: pd.DataFrame  # one row per measure, across cases
    wall_s: float
    interrupted: bool
    task_rows: pd.DataFrame = field(default_factory=pd.DataFrame)  # per case, task truth and judged column
    task_table: pd.DataFrame = field(default_factory=pd.DataFrame)  # the same across cases (empty: no task columns)
    # a sweep of several model x fusion runs: per case, combination, truth and selector (study.peers)
    peer_rows: pd.DataFrame = field(default_factory=pd.DataFrame)


def _digest(config: StudyConfig) -> str:
    """What decides the study's results: its files' contents and its seeds."""
    h = hashlib.sha256()
    for _, world, drive in config.worlds:
        h.update(world.read_bytes())
        h.update(drive.read_bytes())
    h.update(config.sweep.read_bytes())
    h.update(json.dumps([config.seeds, config.robot, [w[0] for w in config.worlds]]).encode())
    if config.materials:  # (a study without them keeps the digest it always had)
        h.update(json.dumps(config.materials, sort_keys=True).encode())
    return h.hexdigest()[:16]


def _open(out_dir: Path, config: StudyConfig, new: bool) -> None:
    """Create or reopen the study directory; a directory of another study is never reused silently."""
    manifest = out_dir / MANIFEST
    digest = _digest(config)
    if out_dir.exists() and any(out_dir.iterdir()):
        if not manifest.exists():
            raise InputError(out_dir, "exists and is not a sonargrid study directory: choose another --out")
        try:
            old = json.loads(manifest.read_text()).get("digest")
        except (OSError, ValueError):
            old = None
        if new:
            shutil.rmtree(out_dir)
        elif old != digest:
            raise InputError(out_dir, "was made by a different study config (or its files changed): "
                             "use --new to start it over, or another --out")
    out_dir.mkdir(parents=True, exist_ok=True)
    seconds = {}
    if manifest.exists() and not new:
        try:
            seconds = json.loads(manifest.read_text()).get("case_seconds") or {}
        except (OSError, ValueError):
            seconds = {}
    _write_manifest(out_dir, {"digest": digest, "source": str(config.source),
                              "cases": [c.label for c in config.cases()], "case_seconds": seconds})


def _write_manifest(out_dir: Path, manifest: dict) -> None:
    tmp = out_dir / f".{MANIFEST}.tmp"
    tmp.write_text(json.dumps(manifest, indent=1))
    tmp.replace(out_dir / MANIFEST)


def _record_seconds(out_dir: Path, label: str, seconds: float, add: bool = False) -> None:
    """Keep how long a case's sweep (or, under :data:`SIMULATION`, the simulation of the study's
    runs) took, so a resumed study still knows what the whole cost."""
    manifest = json.loads((out_dir / MANIFEST).read_text())
    times = manifest.setdefault("case_seconds", {})
    times[label] = round(seconds + (times.get(label, 0.0) if add else 0.0), 1)
    _write_manifest(out_dir, manifest)


def world_data(world_file: Path, materials: dict | None = None) -> YamlDocument:
    """A world file's document, its ``materials:`` updated with the study's ``materials``
    (a world that names one of them gets the study's, everywhere it uses it)."""
    doc = load_yaml(world_file, "world")
    if not materials or not isinstance(doc.data, dict):
        return doc
    data = dict(doc.data)
    data["materials"] = {**dict(data.get("materials") or {}), **materials}
    return YamlDocument(doc.path, data, doc.lines)


def _write_world(world_file: Path, materials: dict | None, target: Path) -> None:
    """The case's world.yaml: the world file as it is, or with the study's materials in it."""
    if not materials:
        shutil.copyfile(world_file, target)
        return
    import yaml

    note = (f"# {world_file} with the study's materials (they replace the world's materials of the "
            f"same names)\n")
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_text(note + yaml.safe_dump(world_data(world_file, materials).data, sort_keys=False))
    tmp.replace(target)


def _simulate_run(case: StudyCase, case_dir: Path, robot, run: int, materials: dict | None = None) -> float:
    """One of the case's runs, written whole (a temporary file renamed into place); its seconds."""
    started = time.perf_counter()
    world, drive = world_from_dict(world_data(case.world, materials)), load_drive(case.drive)
    header, frame = simulate_run(world, drive, robot, seed=case.seed, run=run)
    header.update(world="world.yaml", world_source=str(case.world), drive=str(case.drive))
    write_log(case_dir / f"run-{run}.sonarlog", header, frame)
    return time.perf_counter() - started


def simulate_cases(cases, out_dir: Path, robot, n_jobs: int, echo=print, materials: dict | None = None,
                   client=None) -> float:
    """Every run of ``cases`` not yet simulated (same seed: same runs), on ``n_jobs`` worker
    processes at once (or on the workers of the dask ``client``), and each case's copy of its
    world; returns the wall time.

    The simulator runs in Python and numpy, one core a run, so the runs of all cases are
    shared out to the workers before any sweep starts (a case's two runs in parallel, and
    no core idle while one long world is simulated). A run interrupted is not kept.
    ``materials`` (the study's) replace the worlds' materials of the same names.
    """
    todo = []
    for case in cases:
        case_dir = out_dir / case.world_name / f"seed-{case.seed}"
        case_dir.mkdir(parents=True, exist_ok=True)
        if not (case_dir / "world.yaml").exists():
            _write_world(case.world, materials, case_dir / "world.yaml")
        todo += [(case, case_dir, k) for k in range(1, RUNS + 1) if not (case_dir / f"run-{k}.sonarlog").exists()]
    if not todo:
        return 0.0
    started = time.perf_counter()
    workers = max(1, min(n_jobs, len(todo)))
    if client is None and workers == 1:
        echo(f"simulating {len(todo)} runs on 1 worker process")
        for case, case_dir, k in todo:
            _simulate_run(case, case_dir, robot, k, materials)
        return time.perf_counter() - started
    from joblib import Parallel, delayed, parallel_config

    if client is None:
        echo(f"simulating {len(todo)} runs on {workers} worker processes")
        where = parallel_config(backend="loky", n_jobs=workers)
    else:
        echo(f"simulating {len(todo)} runs on the dask cluster")
        where = parallel_config(backend="dask", client=client)
    tasks = (delayed(_simulate_run)(case, case_dir, robot, k, materials) for case, case_dir, k in todo)
    with where:
        for done, _ in enumerate(Parallel(return_as="generator_unordered")(tasks), 1):
            if done % max(1, len(todo) // 10) == 0 or done == len(todo):
                echo(f"  simulated {done} of {len(todo)} runs ({time.perf_counter() - started:.0f} s)")
    return time.perf_counter() - started


def _sweep_setting(template: Path, key: str) -> str | None:
    """The study's sweep config's ``backend`` or ``scheduler`` (each case's sweep would take it;
    a wrong value is the case's sweep config's error, reported there)."""
    data = read_yaml_file(template, "sweep config") or {}
    value = data.get(key) if isinstance(data, dict) else None
    return value if isinstance(value, str) else None


def sweep_config_for(template: Path, case_dir: Path, case: StudyCase):
    """The template sweep, pointed at this case's logs and world, on a grid that holds the world."""
    from ..sweep.config import parse_config

    data = dict(read_yaml_file(template, "sweep config") or {})
    resolution = float((data.get("grid") or {}).get("resolution", 0.1))
    drive = load_drive(case.drive)
    _, meta = true_map(load_world(case.world), drive.start_pose, resolution, min_size_m=MIN_GRID_M)
    data.update(
        name=f"{case.world_name}-seed-{case.seed}",
        logs={"a": str(case_dir / "run-1.sonarlog"), "b": str(case_dir / "run-2.sonarlog")},
        truth=str(case_dir / "world.yaml"),
        grid={"resolution": resolution, "size": meta["size"], "origin": meta["origin"]},
    )
    data.pop("jobs", None)
    return parse_config(data, source=template)


def run_study(config: StudyConfig, out_dir: str | Path | None = None, jobs: int | None = None,
              new: bool = False, progress: bool = True, echo=print, backend: str | None = None,
              scheduler: str | None = None, cases_at_once: int = 1) -> StudyOutcome:
    """Simulate, sweep and judge every case of ``config``; returns the rows and the table.

    Each case's sweep runs on ``backend`` (and ``scheduler``), as ``sonargrid sweep`` does:
    on a dask cluster the batches of the case spread over its workers. ``cases_at_once``
    sweeps run side by side (each in a thread of this process, on one dask client for all
    of them with the dask backend), so that a cluster's workers take the next case's
    batches while a case prepares or finishes; the rows are the same whatever it is.
    """
    from ..sweep.runner import dask_client, interrupt_guard

    if cases_at_once < 1:
        raise ValueError(f"cases_at_once must be >= 1 (got {cases_at_once})")
    started = time.perf_counter()
    # absolute: the sweep configs made here resolve relative paths against the template's folder
    out_dir = Path(os.path.abspath(out_dir if out_dir is not None else Path("runs") / config.name))
    _open(out_dir, config, new)
    robot = load_robot(config.robot)
    cases = config.cases()
    n_jobs = jobs or config.jobs or os.cpu_count() or 1
    backend = backend or _sweep_setting(config.sweep, "backend") or "threads"
    scheduler = scheduler or _sweep_setting(config.sweep, "scheduler")
    # one client for the whole study on a cluster: its runs are simulated there too
    with dask_client(scheduler, n_jobs) if backend == "dask" else contextlib.nullcontext() as client:
        simulation_s = simulate_cases(cases, out_dir, robot, n_jobs, echo, config.materials, client)
        if simulation_s:
            _record_seconds(out_dir, SIMULATION, simulation_s, add=True)
        sweep_case = _CaseSweeper(config, out_dir, jobs or config.jobs, backend, scheduler, progress, client)
        with interrupt_guard():
            if cases_at_once == 1 or len(cases) == 1:
                outcomes = _one_by_one(cases, sweep_case, out_dir, echo)
            else:
                outcomes = _at_once(cases, sweep_case, out_dir, echo, cases_at_once)
    rows: list[dict] = []
    task: list[dict] = []
    peer: list[dict] = []
    chosen = None  # the peers' selectors, fixed by the first case's columns
    interrupted = len(outcomes) < len(cases)  # the helpers stop at the first case not finished
    for case, (sweep, outcome) in zip(cases, outcomes):  # in the study's order, however they ran
        if outcome.interrupted:
            interrupted = True
            break
        case_dir = out_dir / case.world_name / f"seed-{case.seed}"
        if outcome.n_failed:
            raise InputError(case_dir / "sweep", f"{outcome.n_failed} points failed: see the 'error' column "
                             "of results.parquet")
        frame = pd.read_parquet(case_dir / "sweep" / "results.parquet")
        rows.extend(case_rows(frame, case.label))
        task.extend(task_rows(frame, case.label))
        if sweep.several:
            chosen = chosen or peers.selectors(frame.columns)
            peer.extend(peers.case_rows(frame, case.label, chosen))
    rows_frame = pd.DataFrame(rows)
    table = across(rows) if rows else pd.DataFrame()
    return StudyOutcome(out_dir, len(cases), rows_frame, table, time.perf_counter() - started, interrupted,
                        pd.DataFrame(task), across_task(task), pd.DataFrame(peer))


@dataclass(frozen=True)
class _CaseSweeper:
    """One case's sweep, as every case of the study runs it: ``(sweep config, outcome, seconds)``."""

    config: StudyConfig
    out_dir: Path
    jobs: int | None
    backend: str | None
    scheduler: str | None
    progress: bool
    client: object = None  # the study's dask client, shared by its cases

    def __call__(self, case: StudyCase):
        from ..sweep import run_sweep

        started = time.perf_counter()
        case_dir = self.out_dir / case.world_name / f"seed-{case.seed}"
        sweep = sweep_config_for(self.config.sweep, case_dir, case)
        outcome = run_sweep(sweep, case_dir / "sweep", self.jobs, self.backend, self.scheduler,
                            progress=self.progress, client=self.client)
        return sweep, outcome, time.perf_counter() - started


def _one_by_one(cases, sweep_case: _CaseSweeper, out_dir: Path, echo) -> list:
    """Each case's sweep in turn, in this thread: ``[(sweep config, outcome), ...]`` in the
    study's order, up to the first interrupted one."""
    outcomes = []
    sweeps_started = time.perf_counter()
    for i, case in enumerate(cases, 1):
        elapsed = time.perf_counter() - sweeps_started
        eta = "" if i == 1 else f", about {elapsed / (i - 1) * (len(cases) - i + 1):.0f} s to go"
        echo(f"[{i}/{len(cases)}] {case.label}: sweep ({elapsed:.0f} s so far{eta})")
        sweep, outcome, seconds = sweep_case(case)
        if outcome.n_computed:
            _record_seconds(out_dir, case.label, seconds)
        outcomes.append((sweep, outcome))
        if outcome.interrupted:
            break
    return outcomes


def _at_once(cases, sweep_case: _CaseSweeper, out_dir: Path, echo, at_once: int) -> list:
    """Up to ``at_once`` cases' sweeps side by side, each in a thread (no progress bars: a line
    per case). As :func:`_one_by_one` returns. Interrupted
    (or a case failing), every running sweep stops at its next chunk and no other case begins."""
    from concurrent.futures import ThreadPoolExecutor, as_completed

    from ..sweep.runner import stop_sweeps, sweeps_stopping

    sweeps_started = time.perf_counter()
    echo(f"sweeping {len(cases)} cases, {at_once} at once")
    quiet = dataclasses.replace(sweep_case, progress=False)  # bars of cases side by side would garble
    outcomes: dict[int, tuple] = {}
    with ThreadPoolExecutor(max_workers=at_once, thread_name_prefix="case") as pool:
        def start(i):
            return None if sweeps_stopping() else quiet(cases[i])

        futures = {pool.submit(start, i): i for i in range(len(cases))}
        try:
            for done, future in enumerate(as_completed(futures), 1):
                i = futures[future]
                result = future.result()
                if result is None:
                    continue
                sweep, outcome, seconds = result
                if outcome.n_computed:
                    _record_seconds(out_dir, cases[i].label, seconds)
                outcomes[i] = (sweep, outcome)
                echo(f"[{done}/{len(cases)}] {cases[i].label}: "
                     f"{'interrupted' if outcome.interrupted else 'swept'} in {seconds:.0f} s "
                     f"({time.perf_counter() - sweeps_started:.0f} s so far)")
        except BaseException:
            stop_sweeps()  # the running sweeps stop at their next chunk; the rest never start
            for future in futures:
                future.cancel()
            raise
    ordered = []
    for i in range(len(cases)):  # the study's order, up to the first case not finished
        if i not in outcomes:
            break
        ordered.append(outcomes[i])
        if outcomes[i][1].interrupted:
            break
    return ordered
