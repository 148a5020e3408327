"""Run a study: simulate every case's two runs (in parallel), sweep each case, and gather the verdict rows.

Each case lives in ``OUT/<world>/seed-<k>/``: ``run-1.sonarlog``, ``run-2.sonarlog``,
``world.yaml`` and the sweep's run directory ``sweep/``. Simulation is deterministic in
the seed and the sweep resumes, so an interrupted study is finished by the same command.
"""

from __future__ import annotations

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


def simulate_cases(cases, out_dir: Path, robot, n_jobs: int, echo=print, materials: dict | None = None) -> float:
    """Every run of ``cases`` not yet simulated (same seed: same runs), on ``n_jobs`` worker
    processes at once, and each case's copy of its world; returns the wall time.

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
    echo(f"simulating {len(todo)} runs on {workers} worker process{'es' if workers > 1 else ''}")
    if workers == 1:
        for case, case_dir, k in todo:
            _simulate_run(case, case_dir, robot, k, materials)
    else:
        from joblib import Parallel, delayed

        tasks = (delayed(_simulate_run)(case, case_dir, robot, k, materials) for case, case_dir, k in todo)
        for done, _ in enumerate(Parallel(n_jobs=workers, backend="loky", return_as="generator")(tasks), 1):
            if done % max(1, len(todo) // 10) == 0 or done == len(todo):
                echo(f"  simulated {done} of {len(todo)} runs ({time.perf_counter() - started:.0f} s)")
    return time.perf_counter() - started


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
              scheduler: str | None = None) -> StudyOutcome:
    """Simulate, sweep and judge every case of ``config``; returns the rows and the table.

    Each case's sweep runs on ``backend`` (and ``scheduler``), as ``sonargrid sweep`` does:
    on a dask cluster the batches of the case spread over its workers."""
    from ..sweep import run_sweep

    started = time.perf_counter()
    # absolute: the sweep configs made here resolve relative paths against the template's folder
    out_dir = Path(os.path.abspath(out_dir if out_dir is not None else Path("runs") / config.name))
    _open(out_dir, config, new)
    robot = load_robot(config.robot)
    cases = config.cases()
    rows: list[dict] = []
    task: list[dict] = []
    peer: list[dict] = []
    chosen = None  # the peers' selectors, fixed by the first case's columns
    interrupted = False
    simulation_s = simulate_cases(cases, out_dir, robot, jobs or config.jobs or os.cpu_count() or 1, echo,
                                  config.materials)
    if simulation_s:
        _record_seconds(out_dir, SIMULATION, simulation_s, add=True)
    sweeps_started = time.perf_counter()
    for i, case in enumerate(cases, 1):
        case_dir = out_dir / case.world_name / f"seed-{case.seed}"
        elapsed = time.perf_counter() - sweeps_started
        eta = "" if i == 1 else f", about {elapsed / (i - 1) * (len(cases) - i + 1):.0f} s to go"
        echo(f"[{i}/{len(cases)}] {case.label}: sweep ({elapsed:.0f} s so far{eta})")
        case_started = time.perf_counter()
        sweep = sweep_config_for(config.sweep, case_dir, case)
        outcome = run_sweep(sweep, case_dir / "sweep", jobs or config.jobs, backend, scheduler, progress=progress)
        if outcome.n_computed:
            _record_seconds(out_dir, case.label, time.perf_counter() - case_started)
        if outcome.interrupted:
            interrupted = True
            break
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
