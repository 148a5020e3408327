"""``sonargrid record``: record a sonar log from an AmigoBot over its serial link."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .common import FiniteFloat, check_can_create, one_line_errors, parse_start_pose


@click.command("record")
@click.option("--port", default=None, metavar="PORT",
              help="Serial port or pyserial URL: /dev/ttyUSB0, COM3, /dev/pts/N, socket://HOST:8101, loop://.")
@click.option("--baud", type=click.Choice(["9600", "19200", "38400", "57600", "115200"]), default="9600",
              show_default=True, help="Serial speed (ignored by socket:// ports).")
@click.option("--out", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="The .sonarlog to write.")
@click.option("--duration", type=FiniteFloat(min=0, min_open=True), default=None,
              help="Seconds to record (default: until the drive ends, or Ctrl-C).")
@click.option("--drive", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Drive the robot with this pattern (e.g. configs/drives/uturn.yaml); "
                   "without it record only listens.")
@click.option("--raw", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Also keep a timestamped capture of every byte received and sent.")
@click.option("--replay", "replay_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Decode a --raw capture offline instead of recording.")
@click.option("--append", is_flag=True, help="Continue an existing log.")
@click.option("--force", is_flag=True, help="Overwrite an existing log.")
@click.option("--start-pose", callback=parse_start_pose, metavar="X,Y,TH",
              help="Where the robot started in the world file's frame (metres, metres, degrees), "
                   "written to the log header as start_pose so a sweep's world-file truth can be placed.")
@click.option("--give-up-after", type=FiniteFloat(min=0, min_open=True), default=30.0, show_default=True,
              metavar="SECONDS",
              help="Fail after this long without a robot (port refused, connections closed, no SYNC reply); "
                   "reconnects back off from 0.5 s, doubling up to 5 s.")
@click.option("--heading-units", type=click.Choice(["true", "aria"]), default=None,
              help="How SIP headings are read: true (2 pi / 4096 rad per unit, one turn = 4096; the "
                   "default) or aria (the robot profile's AngleConvFactor, 0.00153, as ARIA and RosAria "
                   "read them, 0.26 %% low). Written to the log header; --append keeps the log's.")
@one_line_errors
def record(port, baud, out, duration, drive, raw, replay_path, append, force, start_pose, give_up_after,
           heading_units):
    """Record sonar readings and odometry poses from an ARCOS robot into a sonarlog.

    Connects as ARIA does (sync, OPEN, SONAR 1, and ENABLE 1 when driving), keeps
    the link alive, writes one row per new sonar reading with the odometry pose of
    its SIP, and reconnects after 2 s without a packet. Ctrl-C or SIGTERM stops
    the robot (STOP, ENABLE 0, CLOSE) and closes the log cleanly.

    The log (and --raw) is created exclusively before the robot is contacted, so a
    second record on the same file fails at once; no file may serve two roles. If
    the robot's odometry restarts at 0 (a reboot while the link was down), and with
    --append, the new poses continue from the log's last pose, said on stderr and
    listed in the header's frame_joins.

    Headings are true (the robot's 4096 units per turn) unless --heading-units aria
    reads them as ARIA does; the header's heading_units says which.

    \b
    Examples:
      sonargrid record --port /dev/ttyUSB0 --out run1.sonarlog --drive configs/drives/uturn.yaml
      sonargrid record --port socket://localhost:8101 --out sim.sonarlog --duration 60
      sonargrid record --replay run1.raw --out run1-again.sonarlog
    """
    from ..record import Recorder, StatusLine, replay

    if append and force:
        raise click.UsageError("--append and --force exclude each other")
    if append and start_pose is not None and out.exists() and out.stat().st_size > 0:
        raise click.UsageError("--start-pose goes into the header of a new log; --append keeps the existing header")
    if replay_path is not None:
        if port or drive or raw or duration:
            raise click.UsageError("--replay decodes a capture: it takes only --out, --append, --force, "
                                   "--start-pose or --heading-units")
        check_can_create(out)
        counts = replay(replay_path, out, append=append, start_pose=start_pose, force=force,
                        heading_units=heading_units)
        click.echo(f"replayed {replay_path}: {counts['rows']} readings from {counts['sips']} SIPs, "
                   f"{counts['bad_packets']} bad packets -> {out}", err=True)
        return
    if port is None:
        raise click.UsageError("give --port PORT (or --replay RAW)")
    for path in (out, raw):  # before connecting to the robot, not once it is moving
        if path is not None:
            check_can_create(path)
    drive_obj = None
    if drive is not None:
        from ..resources import find_config
        from ..formats.drive import load_drive

        drive_obj = load_drive(find_config(drive, "drive"))
    status = StatusLine(sys.stderr)
    recorder = Recorder(port, out, baud=int(baud), duration=duration, drive=drive_obj, raw=raw,
                        append=append, force=force, status=status, start_pose=start_pose,
                        give_up_after=give_up_after, heading_units=heading_units)
    summary = recorder.run()
    click.echo(f"record: {summary.rows} readings from {summary.sips} SIPs of {summary.robot or 'the robot'}, "
               f"{summary.bad_packets} bad packets, {summary.reconnects} reconnects, "
               f"{summary.frame_joins} frame joins, "
               f"{summary.elapsed_s:.1f} s ({summary.stopped_by}) -> {out}", err=True)
    if summary.safety_stop:
        click.echo(f"record: the drive was stopped early: {summary.safety_stop}", err=True)
