"""``sonargrid study``: the same sweep in several worlds and seeds, and one cross-world verdict."""

from __future__ import annotations

from pathlib import Path

import click

from ..resources import CONFIGS_DIR
from .common import EXIT_INTERRUPTED, one_line_errors, scheduler_option

DEFAULT_STUDY = CONFIGS_DIR / "study.yaml"


@click.command("study")
@click.argument("config", required=False, type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              help="Study directory (default: runs/<name>).")
@click.option("--jobs", "-j", type=click.IntRange(min=1, max=1024), help="Worker processes per sweep.")
@click.option("--backend", type=click.Choice(["threads", "loky", "dask"]),
              help="Where each case's sweep runs its batches: threads in this process, loky worker processes, "
                   "or a dask cluster (default: the sweep config's, else threads). The runs are simulated "
                   "on this machine's cores, or with dask on the cluster's workers.")
@click.option("--scheduler", metavar="tcp://HOST:PORT", callback=scheduler_option,
              help="dask.distributed scheduler (with --backend dask; default: a local cluster). The study "
                   "directory must be on a file system every worker reads, as for a sweep.")
@click.option("--cases-at-once", type=click.IntRange(min=1, max=1024), default=1, show_default=True,
              help="Cases swept side by side (one line a case instead of progress bars). On a cluster, more "
                   "than one keeps its workers busy while a case prepares or finishes; on this machine's "
                   "cores it gains little.")
@click.option("--new", is_flag=True, help="Start the study over, deleting its earlier runs.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bars (the per-case lines stay).")
@one_line_errors
def study(config, out, jobs, backend, scheduler, cases_at_once, new, quiet):
    """Simulate, sweep and judge every world and seed of a study (CONFIG, default configs/study.yaml).

    For each world (with its drive) and seed: two simulated runs, the study's sweep
    over them, and each ground-free measure's Spearman with the observable map score
    and its pick's true rank. Then one table across all cases: median and worst.
    Writes OUT/verdict.md, verdict.json, cases.csv, measures.csv and picks.png;
    with a sweep of several model x fusion runs (configs/study-peers.yaml) also the
    peers' comparison, OUT/peers.md, peers.csv and peers.png. Interrupted, the same
    command resumes.

    \b
    Examples:
      sonargrid study                      # 5 worlds x 3 seeds, the paper's sweep in each
      sonargrid study configs/study.yaml --out runs/study --jobs 2
      sonargrid study configs/study-peers.yaml   # every model x fusion rule in every world
      sonargrid study --backend dask --scheduler tcp://scheduler-host:8786 --cases-at-once 4
    """
    from ..study import load_study, run_study
    from ..study.write import write_study

    if scheduler is not None and backend != "dask":
        raise click.BadParameter("only applies to --backend dask", param_hint="--scheduler")
    cfg = load_study(config or DEFAULT_STUDY)
    try:
        outcome = run_study(cfg, out, jobs, new, progress=not quiet, echo=lambda m: click.echo(m, err=True),
                            backend=backend, scheduler=scheduler, cases_at_once=cases_at_once)
    except KeyboardInterrupt:
        click.echo("interrupted: run the same command again to finish the study", err=True)
        raise SystemExit(EXIT_INTERRUPTED) from None
    if outcome.interrupted:
        click.echo("interrupted: run the same command again to finish the study", err=True)
        raise SystemExit(EXIT_INTERRUPTED)
    paths = write_study(outcome.out_dir, outcome.table, outcome.rows, outcome.task_table, outcome.task_rows,
                        outcome.peer_rows)
    click.echo(f"{outcome.cases} cases in {outcome.wall_s:.0f} s; verdict in {paths['markdown']}")
    click.echo(paths["markdown"].read_text().splitlines()[0])
    if "peers" in paths:
        click.echo(f"peers' comparison in {paths['peers']}")
