"""``sonargrid stats``: per-sonar facts of one log, or of two side by side."""

from __future__ import annotations

import io
from pathlib import Path

import click

from ..analysis import stats as st
from ..atomic import write_atomically
from ..errors import InputError
from ..logs import read_log
from .common import FiniteFloat, check_output, one_line_errors, parse_start_pose


def incidence_csv_path(csv: Path) -> Path:
    """Where ``--csv FILE`` puts the incidence table: ``FILE`` with ``.incidence`` before its suffix."""
    return csv.with_name(f"{csv.stem}.incidence{csv.suffix or '.csv'}")


def _names(paths: list[Path]) -> list[str]:
    names = [p.stem for p in paths]
    if len(set(names)) < len(names) or any(not n for n in names):
        names = [f"log{k}" for k in range(1, len(paths) + 1)]
    return names


@click.command("stats")
@click.argument("log", type=click.Path(path_type=Path))
@click.argument("log2", required=False, type=click.Path(path_type=Path))
@click.option("--straight", is_flag=True,
              help="Only readings on straight stretches: the odometry heading changes by less than "
                   "--straight-deg over the --straight-window consecutive readings of the log centred "
                   "on the reading (every sonar's; a robot standing still counts as straight).")
@click.option("--straight-window", type=click.IntRange(min=1), default=st.STRAIGHT_WINDOW, show_default=True,
              help="Readings in the straight-stretch window.")
@click.option("--straight-deg", type=FiniteFloat(min=0, min_open=True), default=st.STRAIGHT_MAX_TURN_DEG,
              show_default=True, help="Heading change below which a window is straight, degrees.")
@click.option("--set-aside", "set_aside", multiple=True, type=FiniteFloat(min=0), metavar="MM",
              help="A range (mm, repeatable) that is a device's code, not an echo: readings at exactly "
                   "this value are left out and their share shown as set_aside.")
@click.option("--world", type=click.Path(path_type=Path),
              help="World YAML or bundled name to cast each sonar's axis into, for every log "
                   "[default: each log header's world, if any].")
@click.option("--start-pose", callback=parse_start_pose, metavar="X,Y,TH",
              help="Where the log's start frame is in the world (metres, metres, degrees) "
                   "[default: the header's start_pose].")
@click.option("--csv", type=click.Path(path_type=Path),
              help="Write the per-sonar table as CSV (and the incidence table, when there is one, "
                   "as FILE.incidence.csv).")
@click.option("--png", type=click.Path(path_type=Path), help="Save a figure of the table.")
@click.option("--force", is_flag=True, help="Overwrite --csv and --png if they exist.")
@one_line_errors
def stats(log, log2, straight, straight_window, straight_deg, set_aside, world, start_pose, csv, png, force):
    """Per-sonar facts of LOG (and LOG2 beside it, with their difference).

    --straight keeps the readings on straight stretches (by default: the heading
    changes by less than 2 deg over the 16 readings centred on the reading).

    For each sonar of the header's used_sonars: its mount angle, readings, rate (Hz,
    over the whole log), the share of no-echo readings (at or beyond the header's
    max_range_mm), the echoes' range quantiles 5/25/50/75/95 % (no-echo readings left
    out) and the most frequent echo range with its share of the readings. With a world
    (--world, or the header's), the echo share against the angle of incidence on the
    first wall along the sonar's axis, in 10-degree bins, for axes meeting a wall within
    the maximum range (poses: the truth where the log has it, else the odometry).

    With LOG2, columns per log and their difference: LOG2 - LOG for shares, counts and
    rates, (LOG2 - LOG) / LOG for ranges (the _rel columns).

    \b
    Examples:
      sonargrid stats configs/data/paper-room/run-1.sonarlog
      sonargrid stats real.sonarlog sim/run-1.sonarlog --straight --csv cmp.csv --png cmp.png
    """
    for path, option in ((csv, "--csv"), (png, "--png")):
        check_output(path, option, force)
    if csv is not None:
        check_output(incidence_csv_path(csv), "--csv", force)
    if csv is not None and png is not None and csv.absolute() == png.absolute():
        raise click.BadParameter(f"{png} is also --csv: give the figure another name", param_hint="--png")
    paths = [log] + ([log2] if log2 is not None else [])
    logs = [read_log(p) for p in paths]
    names = _names(paths)
    worlds = [_world(sonar_log, world) for sonar_log in logs]  # before any output
    tables, incidences = {}, {}
    for name, path, sonar_log, the_world in zip(names, paths, logs, worlds):
        mask = st.straight_mask(sonar_log, straight_window, straight_deg) if straight else None
        tables[name] = st.sonar_stats(sonar_log, mask, set_aside=set_aside)
        kept = len(sonar_log) if mask is None else int(mask.sum())
        span = (float(sonar_log.frame["t_s"].iloc[-1] - sonar_log.frame["t_s"].iloc[0])
                if len(sonar_log) else 0.0)
        rule = (f"; straight stretches (heading change < {straight_deg:g} deg over {straight_window} "
                f"readings): {kept} of {len(sonar_log)}" if straight else "")
        click.echo(f"{path}: {len(sonar_log)} readings over {span:.1f} s, robot {sonar_log.robot}{rule}")
        if the_world is not None and len(sonar_log):
            placement = st.place_readings(sonar_log, the_world, start_pose)
            incidences[name] = st.incidence_stats(sonar_log, placement, mask)
    if len(logs) == 1:
        table = tables[names[0]]
        inc = incidences.get(names[0])
    else:
        table = st.compare(tables[names[0]], tables[names[1]], names)
        inc = None
        if len(incidences) == 2:
            inc = st.compare(incidences[names[0]], incidences[names[1]], names)
        elif incidences:
            only = next(iter(incidences))
            inc = incidences[only].add_suffix(f"_{only}")
    click.echo(st.format_table(table))
    if inc is not None:
        click.echo("echo share against the angle of incidence on the axis' first wall (bin's lower edge, deg):")
        click.echo(st.format_table(inc))
    if csv is not None:
        _write_csv(csv, table)
        click.echo(f"wrote {csv}")
        if inc is not None:
            _write_csv(incidence_csv_path(csv), inc)
            click.echo(f"wrote {incidence_csv_path(csv)}")
    if png is not None:
        from ..render.stats import save_stats_png  # matplotlib only when a figure is asked for

        what = " (straight stretches)" if straight else ""
        save_stats_png(png, tables, incidences, " vs ".join(str(p) for p in paths) + what)
        click.echo(f"wrote {png}")


def _world(sonar_log, world):
    """The world to place ``sonar_log`` in: ``--world`` (its errors stop the command), else
    the header's (one that cannot be found is a warning: the table comes without incidence)."""
    if world is not None:
        return st.world_for_log(sonar_log, world)
    try:
        return st.world_for_log(sonar_log)
    except InputError as exc:
        click.echo(f"warning: {exc}; no incidence table for it", err=True)
        return None


def _write_csv(path: Path, table) -> None:
    text = io.StringIO()
    table.to_csv(text, float_format="%.6g")
    data = text.getvalue().encode("utf-8")
    write_atomically(path, lambda out: out.write(data))
