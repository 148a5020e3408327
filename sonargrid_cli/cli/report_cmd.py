"""``sonargrid report``: the paper's figures and tables from a sweep's run directory."""

from __future__ import annotations

from pathlib import Path

import click

from .common import one_line_errors

DEFAULT_RUN_DIR = Path("runs") / "paper"


def _bins(ctx, param, value):
    from ..sweep.config import MAX_BINS  # here, not at import: `sonargrid --help` stays light

    if value is not None and value > MAX_BINS:
        raise click.BadParameter(f"{value} bins is more than {MAX_BINS} (the bound of the config's "
                                 "metrics.bins)", ctx=ctx, param=param)
    return value


@click.command("report")
@click.argument("run_dir", required=False, type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(path_type=Path, file_okay=False),
              help="Report directory (default: RUN_DIR/report).")
@click.option("--bins", type=click.IntRange(min=1), callback=_bins,
              help="VSDNS histogram bins, at most 10000 (default: the config's, 14).")
@click.option("--force", is_flag=True,
              help="Write into an existing --out that is not a report (its index.html and figures/*.png are replaced).")
@one_line_errors
def report(run_dir, out, bins, force):
    """Write the report of a sweep (RUN_DIR, default runs/paper).

    Writes index.html (one self-contained page, readable offline), figures/*.png,
    summary.md and summary.json: the sensor models, standard against proposed, the
    VSDNS histogram and Tables 1-2, the derivative and two-run measures and, where
    the true map is known, how well each ground-free measure finds good maps.
    An existing --out is replaced only when it is a report (or with --force).

    \b
    Examples:
      sonargrid sweep && sonargrid report
      sonargrid report runs/smoke --out /tmp/smoke-report
    """
    from .. import api

    outcome = api.report(run_dir or DEFAULT_RUN_DIR, out, bins, force=force)
    click.echo(f"{outcome.index}: {len(outcome.figures)} figures, summary in "
               f"{outcome.out_dir / 'summary.md'} and {outcome.out_dir / 'summary.json'}")
    for warning in outcome.warnings:
        click.echo(f"warning: {warning}", err=True)
    if not outcome.complete:
        click.echo(f"warning: the run is {outcome.status} "
                   f"({outcome.summary['run']['done']} of {outcome.summary['run']['n_points']} points); "
                   "the report covers only the points done", err=True)
