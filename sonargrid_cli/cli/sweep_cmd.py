"""``sonargrid sweep``: one map per parameter set, every measure, to Parquet."""

from __future__ import annotations

import contextlib
import signal
from pathlib import Path

import click

from .. import _early_sigterm
from ..resources import CONFIGS_DIR
from .common import EXIT_INTERRUPTED, one_line_errors, scheduler_option

DEFAULT_CONFIG = CONFIGS_DIR / "paper.yaml"
EXIT_SOME_FAILED = 3
EXIT_INCOMPLETE = 4
INTERRUPTED = "interrupted: run the same command again to finish the remaining points"


def _jobs(ctx, param, value):
    from ..sweep.config import MAX_JOBS  # here, not at import: `sonargrid --help` stays light

    if value is not None and value > MAX_JOBS:
        raise click.BadParameter(f"{value} workers is more than {MAX_JOBS}", ctx=ctx, param=param)
    return value


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


@contextlib.contextmanager
def _sigterm_from_the_start():
    """SIGTERM as Ctrl-C from the command's first line (the run installs its own later), and
    a SIGTERM noted while the package was imported (``_early_sigterm``) acted on now."""
    try:
        previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    except ValueError:  # not the main thread
        yield
        return
    try:
        if _early_sigterm.received:
            _early_sigterm.received = False
            raise KeyboardInterrupt
        yield
    finally:
        signal.signal(signal.SIGTERM, previous if previous is not _early_sigterm._note else signal.SIG_DFL)


@click.command("sweep")
@click.argument("config", required=False, type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(path_type=Path), help="Run directory (default: runs/<name>).")
@click.option("--jobs", "-j", type=click.IntRange(min=1), callback=_jobs,
              help="Workers (default: the config's, else all cores).")
@click.option("--backend", type=click.Choice(["threads", "loky", "dask"]),
              help="threads in this process, loky worker processes, or a dask cluster (default: the config's, "
                   "else threads).")
@click.option("--scheduler", metavar="tcp://HOST:PORT", callback=scheduler_option,
              help="dask.distributed scheduler to run on (with --backend dask; default: a local cluster).")
@click.option("--save-maps", is_flag=True, help="Keep every posterior map in maps.npy (float32, points x ny x nx).")
@click.option("--new", is_flag=True, help="Start the run over, deleting its earlier results.")
@click.option("--dry-run", is_flag=True, help="Validate the config, print the number of points and the first few.")
@click.option("--task-size", type=click.IntRange(min=1),
              help="Points per worker task (default: about four tasks per worker, at most 32 points each).")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar.")
@one_line_errors
def sweep(config, out, jobs, backend, scheduler, save_maps, new, dry_run, task_size, quiet):
    """Sweep a sensor model's parameters over a log (CONFIG, default the bundled paper).

    CONFIG is a path or a bundled config's name: paper, smoke or standard.

    Builds one map per parameter set on joblib workers (threads by default) and writes every goodness
    measure to RUN_DIR/results.parquet. Killed or interrupted, the same command
    resumes where it stopped.

    \b
    Examples:
      sonargrid sweep                          # the paper's 1440-point sweep
      sonargrid sweep smoke --dry-run
      sonargrid sweep paper --jobs 2 --save-maps
      sonargrid sweep paper --backend dask --scheduler tcp://scheduler-host:8786
    """
    try:
        with _sigterm_from_the_start():
            _sweep(config, out, jobs, backend, scheduler, save_maps, new, dry_run, task_size, quiet)
    except KeyboardInterrupt:  # stopped before the run was opened: nothing to report but how to go on
        click.echo(INTERRUPTED, err=True)
        raise SystemExit(EXIT_INTERRUPTED) from None


def _sweep(config, out, jobs, backend, scheduler, save_maps, new, dry_run, task_size, quiet):
    from .. import api

    cfg = api.load_sweep_config(config if config else DEFAULT_CONFIG)
    if dry_run:
        from ..sweep.runner import check_grid

        check_grid(cfg)  # the run's own check: a fitted grid over the limit is refused here too
        points = cfg.points()
        for run in cfg.runs:
            click.echo(f"{cfg.source}: {run.model} model, {run.fusion_label} fusion, "
                       f"{len(run.points)} points, parameters {', '.join(run.parameter_names) or '(none)'}")
        click.echo(points.head(5).to_string())
        click.echo(f"points: {len(points)}")
        return
    try:
        outcome = api.sweep(cfg, out, jobs, backend, scheduler, save_maps, new, progress=not quiet,
                            task_size=task_size)
    except KeyboardInterrupt:  # stopped while opening the run: nothing to report but how to go on
        click.echo(INTERRUPTED, err=True)
        raise SystemExit(EXIT_INTERRUPTED) from None
    click.echo(f"{outcome.run_dir}: {outcome.n_done} of {outcome.n_points} points done "
               f"({outcome.n_computed} now, {outcome.wall_s:.1f} s), {outcome.n_failed} failed; "
               f"results in {outcome.run_dir / 'results.parquet'}")
    if outcome.interrupted:
        click.echo(INTERRUPTED, err=True)
        raise SystemExit(EXIT_INTERRUPTED)
    if outcome.n_missing:
        click.echo(f"Error: {outcome.run_dir}: {outcome.n_missing} of {outcome.n_points} points are missing "
                   f"from results.parquet ({outcome.missing_why}); run the same command again to compute them",
                   err=True)
        raise SystemExit(EXIT_INCOMPLETE)
    if outcome.n_failed:
        click.echo(f"{outcome.n_failed} points failed: see the 'error' column", err=True)
        raise SystemExit(EXIT_SOME_FAILED)
