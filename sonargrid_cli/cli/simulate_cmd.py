"""``sonargrid simulate``: simulated AmigoBot runs of the paper's experiment."""

from __future__ import annotations

import math
import shutil
import time
from pathlib import Path

import click
import numpy as np
import yaml

from ..errors import InputError, ParameterError
from ..geometry import Grid
from ..logs import load_robot, write_log
from ..resources import CONFIGS_DIR, find_config
from ..sim.clearance import check_clearance
from ..formats.drive import load_drive
from ..sim.experiment import simulate_run, true_map
from ..formats.world import load_world
from .common import FiniteFloat, make_dir, naming_output, one_line_errors

DEFAULT_WORLD = CONFIGS_DIR / "worlds" / "paper-room.yaml"
DEFAULT_DRIVE = CONFIGS_DIR / "drives" / "uturn.yaml"
TRUTH_MIN_SIZE_M = 10.0  # the true map covers at least this square around the walls


def _check_truth_size(resolution: float) -> None:
    """Refuse a resolution whose true map (at least TRUTH_MIN_SIZE_M square) is too many cells,
    before anything is written."""
    cells = math.ceil(TRUTH_MIN_SIZE_M / resolution)
    try:
        Grid(resolution, cells, cells)
    except ParameterError as exc:
        raise click.BadParameter(f"true map: {exc}", param_hint="'--resolution'") from None


def _shown(path: Path) -> str:
    """A path for the log header: relative to the project when it is a bundled config."""
    try:
        return str(Path(path).resolve().relative_to(CONFIGS_DIR.parent))
    except ValueError:
        return str(path)


@click.command("simulate")
@click.argument("world", required=False, type=click.Path(path_type=Path))
@click.option("--drive", type=click.Path(path_type=Path), default=None,
              help=f"Drive-pattern YAML or bundled name (default: the world's own `drive:`, else "
                   f"{DEFAULT_DRIVE.stem}).")
@click.option("--runs", type=click.IntRange(min=1), default=2, show_default=True,
              help="How many runs of the same drive (they differ only by noise).")
@click.option("--seed", type=click.IntRange(min=0), default=1, show_default=True,
              help="Seed of the experiment; the same seed gives the same runs.")
@click.option("--robot", default="amigo-sh", show_default=True,
              help="Robot profile name (configs/robots) or path to a profile YAML.")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Directory for run-N.sonarlog, world.yaml, truth.npy and truth.yaml.")
@click.option("--resolution", type=FiniteFloat(min=0, min_open=True), default=0.05,
              show_default=True, help="Cell size of the true map, metres.")
@click.option("--force", is_flag=True, help="Overwrite files already in --out.")
@one_line_errors
def simulate(world, drive, runs, seed, robot, out_dir, resolution, force):
    """Simulate RUNS sonar logs of an AmigoBot driving through WORLD.

    WORLD is a world YAML or a bundled world's name (default: paper-room). The logs are in
    the robot's start frame; truth.npy (grid[iy, ix], 1 occupied) is in the same
    frame, described by truth.yaml, so it overlays the maps built from the logs.

    \b
    Example:
      sonargrid simulate --runs 2 --seed 1 --out runs/paper-room
    """
    world_path = find_config(world, "world") if world else DEFAULT_WORLD
    world = load_world(world_path)
    drive_path = find_config(drive, "drive") if drive else (world.default_drive or DEFAULT_DRIVE)
    drive = load_drive(drive_path)
    robot = load_robot(robot)
    check_clearance(world, drive, robot.radius_mm / 1000)  # before anything is written
    _check_truth_size(resolution)
    try:
        grid, meta = true_map(world, drive.start_pose, resolution, min_size_m=TRUTH_MIN_SIZE_M)
    except ParameterError as exc:  # e.g. a 1 km world at 5 cm: too many cells; say which world and option
        raise InputError(world_path, f"its true map at --resolution {resolution:g} m: {exc}") from None
    targets = [out_dir / f"run-{k}.sonarlog" for k in range(1, runs + 1)]
    targets += [out_dir / name for name in ("world.yaml", "truth.npy", "truth.yaml")]
    existing = [p for p in targets if p.exists()]
    if existing and not force:
        raise click.ClickException(f"{existing[0]} exists (use --force to overwrite)")
    make_dir(out_dir)
    if Path(world_path).resolve() != (out_dir / "world.yaml").resolve():
        shutil.copyfile(world_path, out_dir / "world.yaml")
    for k in range(1, runs + 1):
        started = time.perf_counter()
        header, frame = simulate_run(world, drive, robot, seed=seed, run=k)
        header["world"] = "world.yaml"  # the copy beside the logs
        header["world_source"] = _shown(world_path)
        header["drive"] = _shown(drive_path)
        write_log(targets[k - 1], header, frame)
        click.echo(f"run {k}/{runs}: {len(frame)} readings -> {targets[k - 1]} "
                   f"({time.perf_counter() - started:.1f} s)", err=True)
    with naming_output(out_dir / "truth.npy"):
        np.save(out_dir / "truth.npy", grid)
    meta.update({"file": "truth.npy", "world": "world.yaml"})
    with naming_output(out_dir / "truth.yaml"):
        (out_dir / "truth.yaml").write_text(yaml.safe_dump(meta, sort_keys=False))
    click.echo(f"true map {grid.shape[1]}x{grid.shape[0]} cells -> {out_dir / 'truth.npy'}", err=True)
