"""``sonargrid import``: sonar logs recorded by other tools (``import rosbag``, ``import table``,
``import player``)."""

from __future__ import annotations

import warnings
from pathlib import Path

import click

from ..imports.poses import POSE_LOOKUPS
from ..imports.rosbag import (
    DEFAULT_POSE_TOPIC,
    DEFAULT_SONAR_TOPIC,
    STAMP_SOURCES,
    RosbagImportOptions,
    RosbagImportWarning,
    import_rosbag,
)
from ..imports.table import import_table
from ..logs import load_robot, write_log
from .common import check_can_create, make_dir, one_line_errors, parse_start_pose

# Options every import takes (one definition, as pip-tools' scripts/options.py).
out_option = click.option("--out", required=True, type=click.Path(dir_okay=False, path_type=Path),
                          help="The sonar log to write, e.g. run1.sonarlog.")
force_option = click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
pose_lookup_option = click.option(
    "--pose-lookup", type=click.Choice(POSE_LOOKUPS), default="interpolate", show_default=True,
    help="Pose at a reading's time: interpolated odometry, the nearest earlier pose, or the nearest in time.")
start_pose_option = click.option(
    "--start-pose", callback=parse_start_pose, metavar="X,Y,TH",
    help="Where the robot started in the world file's or map's frame (metres, metres, degrees), "
         "written to the log header as start_pose so a sweep's world or map_server truth can be placed.")


@click.group("import")
def import_group() -> None:
    """Turn recordings made by other tools into sonar logs.

    \b
    Examples:
      sonargrid import rosbag run1.bag --out run1.sonarlog --robot amigo
      sonargrid import table configs/imports/table-example.yaml --out example.sonarlog
      sonargrid import player pioneer.log --out pioneer.sonarlog --robot p3dx
    """


def _reporting(category, read):
    """``read()``, then the importer's own warnings (``category``) as ``warning:`` lines; any other
    warning passed on as it came."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", category)
        result = read()
    for warning in caught:
        if issubclass(warning.category, category):
            click.echo(f"warning: {warning.message}", err=True)
        else:
            warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
    return result


def _parse_sonar_map(ctx, param, values) -> dict:
    mapping = {}
    for value in values:
        name, sep, number = value.rpartition("=")
        try:
            if not sep or not name:
                raise ValueError
            mapping[name] = int(number)
            if mapping[name] < 0:
                raise ValueError
        except ValueError:
            raise click.BadParameter(f"expected NAME=N with N a sonar number >= 0 (got {value!r})",
                                     ctx=ctx, param=param) from None
    return mapping


def _parse_topics(ctx, param, values):
    if not values:
        return None
    topics = tuple(t.strip() for value in values for t in value.split(",") if t.strip())
    if not topics:
        raise click.BadParameter("name at least one topic", ctx=ctx, param=param)
    return topics


def _check_out(out: Path, force: bool) -> None:
    """Refuse an existing output without --force, and one that could not be created, before any work."""
    if out.exists() and not force:
        raise click.ClickException(f"{out} exists (use --force to overwrite)")
    if out.is_dir():
        raise click.ClickException(f"{out} is a directory, not a log file")
    check_can_create(out)


def _write(out: Path, header: dict, frame, start_pose) -> float:
    """Write the log, with --start-pose in its header; the seconds it spans."""
    if start_pose is not None:
        header["start_pose"] = list(start_pose)  # the log is in the start frame; this places it in the world
    make_dir(out.parent)
    write_log(out, header, frame)
    return float(frame["t_s"].iloc[-1] - frame["t_s"].iloc[0]) if len(frame) else 0.0


@import_group.command("rosbag")
@click.argument("bag", type=click.Path(path_type=Path))
@out_option
@click.option("--robot", default="p3dx", show_default=True,
              help="Robot profile (p3dx, amigo, amigo-sh, or a profile YAML): sonar mounts and max range.")
@click.option("--pose-topic", default=DEFAULT_POSE_TOPIC, show_default=True,
              help="nav_msgs/Odometry topic, e.g. /odom.")
@click.option("--sonar-topic", default=DEFAULT_SONAR_TOPIC, show_default=True,
              help="sensor_msgs/PointCloud topic of echo end points (point i is sonar i).")
@click.option("--range-topics", multiple=True, callback=_parse_topics, metavar="TOPICS",
              help="Read sensor_msgs/Range topics instead of the point cloud: names or patterns, "
                   "comma-separated or repeated, e.g. '/sonar/*'. "
                   "[default: the point cloud; every Range topic if the bag has none]")
@click.option("--sonar-map", multiple=True, callback=_parse_sonar_map, metavar="NAME=N",
              help="Range frame id or topic -> sonar number, repeatable, e.g. front_left=1 "
                   "[default: the trailing number of the frame id or topic, as in sonar_3 or /sonar/3].")
@click.option("--stamps", type=click.Choice(STAMP_SOURCES), default="header", show_default=True,
              help="Message times: header stamps, or the bag's record times.")
@pose_lookup_option
@click.option("--changed-only", is_flag=True,
              help="Keep a transducer's reading only when its range changed (RosAria repeats "
                   "each transducer's latest reading in every cloud).")
@force_option
@start_pose_option
@one_line_errors
def rosbag(bag, out, robot, pose_topic, sonar_topic, range_topics, sonar_map, stamps, pose_lookup,
           changed_only, force, start_pose):
    """Import a RosAria recording (ROS 1 .bag file or ROS 2 bag directory) as a sonar log.

    Reads the odometry (--pose-topic) and the sonar point cloud (--sonar-topic) or
    sensor_msgs/Range topics (--range-topics). Each reading gets the odometry at its
    time, in the robot's start frame (the first pose is the origin). Readings at the
    maximum range stay at the robot profile's maximum. No ROS install is needed.

    \b
    Examples:
      sonargrid import rosbag run1.bag --out run1.sonarlog --robot amigo
      sonargrid import rosbag run2/ --out run2.sonarlog --robot p3dx \\
          --range-topics '/sonar/*' --sonar-map sonar_front=3
    """
    from ..record.outputs import check_distinct

    _check_out(out, force)  # before reading the bag
    check_distinct({"--out": out}, {"BAG": bag, **({"--robot": Path(robot)} if Path(robot).suffix else {})})
    profile = load_robot(robot)
    options = RosbagImportOptions(pose_topic=pose_topic, sonar_topic=sonar_topic,
                                  range_topics=range_topics, sonar_map=sonar_map, stamps=stamps,
                                  pose_lookup=pose_lookup, changed_only=changed_only)
    header, frame = _reporting(RosbagImportWarning, lambda: import_rosbag(bag, profile, options))
    duration = _write(out, header, frame, start_pose)
    click.echo(f"{len(frame)} readings over {duration:.1f} s from {', '.join(header['sonar_topics'])} "
               f"-> {out}", err=True)


@import_group.command("table")
@click.argument("spec", type=click.Path(path_type=Path))
@out_option
@force_option
@start_pose_option
@one_line_errors
def table(spec, out, force, start_pose):
    """Import plain text / CSV logs (a poses file and a ranges file) described by SPEC.yaml.

    SPEC names the files, their columns (one per transducer for the ranges), units
    (s/ms/us/ns; mm/cm/m; deg/rad/tenths_deg), the values meaning "no echo" or "no
    reading", and the sonar mounts (a robot profile, or listed). Each range row gets
    the pose at its time (interpolated, nearest or previous), in the robot's start
    frame. See configs/imports/table-example.yaml.

    \b
    Example:
      sonargrid import table configs/imports/table-example.yaml --out example.sonarlog
    """
    from ..imports.table_spec import load_table_spec
    from ..record.outputs import check_distinct

    _check_out(out, force)
    loaded = load_table_spec(spec)
    check_distinct({"--out": out}, loaded.inputs())  # even with --force: never write over an input
    header, frame = import_table(loaded)
    duration = _write(out, header, frame, start_pose)
    click.echo(f"{len(frame)} readings of sonars {','.join(map(str, header['used_sonars']))} over "
               f"{duration:.1f} s from {header['ranges_file']} -> {out}", err=True)


def _parse_device(ctx, param, value):
    if value is None:
        return None
    interface, sep, index = value.partition(":")
    if not sep or not interface or not index.isdigit():
        raise click.BadParameter(f"expected INTERFACE:INDEX, e.g. sonar:0 (got {value!r})", ctx=ctx, param=param)
    return f"{interface}:{int(index)}"


@import_group.command("player")
@click.argument("logfile", type=click.Path(path_type=Path))
@out_option
@click.option("--robot", default="p3dx", show_default=True,
              help="Robot profile (p3dx, amigo, amigo-sh, or a profile YAML): the sonar mounts when the log "
                   "has no geometry message, and the maximum range unless a ranger config gives it.")
@click.option("--position", callback=_parse_device, metavar="position2d:N",
              help="The odometry device [default: the log's only position2d device].")
@click.option("--sonar", callback=_parse_device, metavar="sonar:N|ranger:N",
              help="The range device [default: the log's only sonar or ranger device].")
@pose_lookup_option
@force_option
@start_pose_option
@one_line_errors
def player(logfile, out, robot, position, sonar, pose_lookup, force, start_pose):
    """Import a Player/Stage text logfile (writelog driver, Player 2.x and 3.x) as a sonar log.

    Reads position2d odometry (1:1) and sonar (1:1 ranges, 1:2 or 4:1 geometry) or ranger
    (1:1 or 1:2 ranges, 4:1 geometry, 4:5 config) messages; range i of a message is sonar i.
    Sonar mounts come from the log's first geometry message, else from --robot. Each reading
    gets the odometry at its time, in the robot's start frame (the first pose is the origin).

    \b
    Example:
      sonargrid import player pioneer.log --out pioneer.sonarlog --robot p3dx
    """
    from ..imports.player import PlayerImportWarning, import_player
    from ..record.outputs import check_distinct

    _check_out(out, force)
    check_distinct({"--out": out}, {"LOGFILE": logfile, **({"--robot": Path(robot)} if Path(robot).suffix else {})})
    profile = load_robot(robot)
    header, frame = _reporting(PlayerImportWarning, lambda: import_player(logfile, profile, position, sonar,
                                                                          pose_lookup))
    duration = _write(out, header, frame, start_pose)
    click.echo(f"{len(frame)} readings of {header['sonar_device']} (sonars {','.join(map(str, header['used_sonars']))}) "
               f"over {duration:.1f} s, mounts from {header['mounts_from']} -> {out}", err=True)
