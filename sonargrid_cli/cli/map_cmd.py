"""``sonargrid map``: one map of one log, to look at."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from ..atomic import write_atomically
from ..errors import InputError, ParameterError
from ..geometry.grid import MAX_COORDINATE_M
from ..logs import SonarLog, read_log
from ..mapping import grid_for_log, header_used_sonars, map_log, model_for_log, select_readings
from ..fusion import RULES
from ..fusion.rules import label, parse_options
from ..models import MODELS
from .common import FiniteFloat, check_output, one_line_errors, parse_pair


def _parse_sets(values: tuple[str, ...]) -> dict:
    params = {}
    for item in values:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise click.BadParameter(f"expected NAME=VALUE (got {item!r})", param_hint="--set")
        try:
            params[name.strip()] = float(value)
        except ValueError:
            raise click.BadParameter(f"{name}: {value!r} is not a number", param_hint="--set") from None
    return params


def _options_help(rule) -> str:
    return ", ".join(f"{k} ({str(v).lower() if isinstance(v, bool) else f'{v:g}' if isinstance(v, float) else v})"
                     for k, v in rule.defaults.items())


def _rule_options(fusion: str, items) -> dict:
    """``--option`` values checked by the rule's options schema; a bare NAME only for a switch."""
    rule, options = RULES[fusion], parse_options(items)
    defaults = rule.defaults
    for name, value in options.items():
        if value is True and name in defaults and not isinstance(defaults[name], bool):
            raise click.BadParameter(f"{name} of fusion {fusion!r} is no switch: give its value, "
                                     f"--option {name}=VALUE", param_hint="--option")
    try:
        return rule.check_options(options)
    except ParameterError as exc:
        raise click.BadParameter(str(exc), param_hint="--option") from None


def _parse_sonars(value: str | None):
    if value is None:
        return None
    try:
        sonars = [int(v) for v in value.split(",") if v.strip()]
    except ValueError:
        raise click.BadParameter(f"expected comma-separated sonar numbers (got {value!r})",
                                 param_hint="--sonars") from None
    if not sonars:
        raise click.BadParameter("name at least one sonar, e.g. 0,1,2,3,4,5", param_hint="--sonars")
    return sonars


@click.command("map")
@click.argument("log", type=click.Path(path_type=Path))
@click.option("--model", type=click.Choice(sorted(MODELS)), default="proposed", show_default=True,
              help="Sensor model: " + "; ".join(f"{e.name} ({e.title})" for e in MODELS.values()) + ".")
@click.option("--set", "sets", multiple=True, metavar="NAME=VALUE",
              help="A model parameter (repeatable), with its default: "
                   + "; ".join(e.help() for e in MODELS.values()) + ".")
@click.option("--fusion", type=click.Choice(sorted(RULES)), default="bayes", show_default=True,
              help="Fusion rule: " + "; ".join(f"{r.name} ({r.title})" for r in RULES.values()) + ".")
@click.option("--option", "rule_options", multiple=True, metavar="NAME[=VALUE]",
              help="An option of the fusion rule (repeatable): NAME switches it on, NAME=VALUE sets it "
                   "(a number, true/false, a word), with its default: "
                   + "; ".join(f"{r.name}: {_options_help(r)}" for r in RULES.values() if r.defaults) + ".")
@click.option("--gro", is_flag=True, help="With --fusion himm: apply HIMM's growth-rate operator (--option gro).")
@click.option("--resolution", type=FiniteFloat(min=0, min_open=True), default=0.1, show_default=True, help="Cell size, metres.")
@click.option("--size", metavar="NXxNY", help="Grid size in cells, e.g. 100x100 (default: fitted to the log).")
@click.option("--origin", metavar="X0,Y0", help="Lower-left corner of the grid, metres (default: centred).")
@click.option("--sonars", metavar="LIST", help="Use only these sonars, e.g. 0,1,2,3,4,5 (any in the log's header) "
                   "[default: the header's used_sonars; all when it has none].")
@click.option("--max-range-policy", type=click.Choice(["drop", "free"]), default="drop", show_default=True,
              help="No-echo readings: ignored, or taken as empty space up to max range.")
@click.option("--npy", type=click.Path(path_type=Path), help="Save the posterior grid (float64, shape (ny, nx)).")
@click.option("--png", type=click.Path(path_type=Path), help="Save a picture of the map.")
@click.option("--ros-map", type=click.Path(path_type=Path), metavar="OUT.yaml",
              help="Save the map as a ROS map_server pair, OUT.yaml + OUT.pgm (trinary, as map_saver writes: "
                   "occupied where p >= 0.65, free where p <= 0.25), in the log's frame.")
@click.option("--force", is_flag=True, help="Overwrite --npy, --png and --ros-map (its .yaml and .pgm) if they exist.")
@one_line_errors
def map_command(log, model, sets, fusion, rule_options, gro, resolution, size, origin, sonars, max_range_policy, npy, png,
                ros_map, force):
    """Build one evidence-grid map of LOG with a sensor model.

    \b
    Example:
      sonargrid map configs/data/paper-room/run-1.sonarlog --set p5=10 --png map.png
    """
    params = _parse_sets(sets)
    if gro and fusion != "himm":
        raise click.BadParameter(f"only applies to --fusion himm (fusion is {fusion})", param_hint="--gro")
    options = _rule_options(fusion, (*rule_options, *(["gro"] if gro else [])))
    size = parse_pair(size, "x", int, "--size")
    origin = parse_pair(origin, ",", float, "--origin")
    sonar_list = _parse_sonars(sonars)
    if size is not None and min(size) < 1:
        raise click.BadParameter("both sizes must be at least 1", param_hint="--size")
    outputs = [(npy, "--npy"), (png, "--png")]
    if ros_map is not None:
        from ..formats.rosmap import image_path_for

        if ros_map.suffix.lower() not in (".yaml", ".yml"):
            raise click.BadParameter(f"{ros_map}: give the YAML's name, e.g. map.yaml (the .pgm goes beside it)",
                                     param_hint="--ros-map")
        outputs += [(ros_map, "--ros-map"), (image_path_for(ros_map), "--ros-map")]
    seen: dict = {}
    for path, option in outputs:  # one file, one role
        if path is not None and path.absolute() in seen:
            raise click.BadParameter(f"{path} is also {seen[path.absolute()]}: give each output its own name",
                                     param_hint=option)
        if path is not None:
            seen[path.absolute()] = option
    for path, option in outputs:  # before the work, not after it
        check_output(path, option, force)
    sonar_log = read_log(log)
    _check_bounds(sonar_log)
    chosen = sonar_list if sonar_list is not None else header_used_sonars(sonar_log)
    n_all = len(sonar_log)
    sonar_log = select_readings(sonar_log, sonar_list)
    if sonar_list is None and len(sonar_log) < n_all:
        click.echo(f"{log}: ignoring {n_all - len(sonar_log)} readings of sonars not in the header's "
                   f"used_sonars ({','.join(map(str, chosen))}); choose others with --sonars", err=True)
    if len(sonar_log) == 0:
        source = "" if sonar_list is not None else "the header's used_sonars, "
        after = "" if chosen is None else f" (after selecting {source}sonars {','.join(map(str, chosen))})"
        raise InputError(log, f"no readings{after}: nothing to map")
    model_obj = model_for_log(model, params, sonar_log, resolution)
    grid = grid_for_log(sonar_log, resolution, size, origin)
    result = map_log(sonar_log, model_obj, grid, max_range_policy, fusion, **options)
    posterior = result.posterior
    described = ", ".join(f"{k}={v:g}" for k, v in zip(MODELS[model].parameters, model_obj.params()))
    rule = label(fusion, options)
    measures = "".join(f", {k} {v:.6g}" for k, v in result.evidence.measures().items())
    click.echo(f"{log}: {len(sonar_log)} readings, grid {grid.nx}x{grid.ny} at {grid.resolution:g} m, "
               f"{model} model ({described}), {rule} fusion; known cells {int(np.sum(posterior != 0.5))}"
               f"{measures}")
    if npy is not None:  # exactly this path (np.save(path) would add ".npy"), whole or not at all
        write_atomically(npy, lambda out: np.save(out, posterior))
        click.echo(f"wrote {npy}")
    if png is not None:
        from ..render.maps import save_map_png  # matplotlib only when a picture is asked for

        save_map_png(png, posterior, grid, f"{log.name}: {model} model, {described}, {rule}")
        click.echo(f"wrote {png}")
    if ros_map is not None:
        from ..formats.rosmap import cells_from_posterior, write_rosmap

        written = write_rosmap(ros_map, cells_from_posterior(posterior), grid.resolution, (grid.x0, grid.y0),
                               f"sonargrid map {log.name}: {model} model, {described}, {rule}\n"
                               "frame: the log's (its start pose is the origin)")
        click.echo(f"wrote {written[0]} and {written[1]}")


def _check_bounds(sonar_log: SonarLog) -> None:
    """Refuse poses and ranges beyond MAX_COORDINATE_M (they would overflow the grid arithmetic)."""
    limit_mm = MAX_COORDINATE_M * 1000.0
    for column in ("x_mm", "y_mm", "range_mm"):
        values = sonar_log.frame[column].to_numpy(dtype=float)
        beyond = np.abs(values) > limit_mm
        if beyond.any():
            row = int(np.argmax(beyond))
            raise InputError(sonar_log.path, f"reading {row + 1}: {column} = {values[row]:g} is beyond "
                             f"the {limit_mm:g} mm this map can hold")
