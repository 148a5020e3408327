"""``sonargrid study``: the same sweep in several worlds and seeds, and one cross-world verdict."""

from __future__ import annotations

from pathlib import Path

import click

from ..resources import CONFIGS_DIR
from .common import one_line_errors

DEFAULT_STUDY = CONFIGS_DIR / "study.yaml"
EXIT_INTERRUPTED = 130


@click.command("study")
@click.argument("config", required=False, type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(file_okay=False, path_type=Path),
              help="Study directory (default: runs/<name>).")
@click.option("--jobs", "-j", type=click.IntRange(min=1, max=1024), help="Worker processes per sweep.")
@click.option("--new", is_flag=True, help="Start the study over, deleting its earlier runs.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bars (the per-case lines stay).")
@one_line_errors
def study(config, out, jobs, new, quiet):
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
    """
    from ..study import load_study, run_study
    from ..study.write import write_study

    cfg = load_study(config or DEFAULT_STUDY)
    try:
        outcome = run_study(cfg, out, jobs, new, progress=not quiet, echo=lambda m: click.echo(m, err=True))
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
