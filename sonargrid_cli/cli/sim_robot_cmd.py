"""``sonargrid sim-robot``: a virtual AmigoBot on a pseudo-terminal or a TCP port."""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

import click

from ..resources import CONFIGS_DIR, find_config
from .common import FiniteFloat, one_line_errors, parse_start_pose

DEFAULT_WORLD = CONFIGS_DIR / "worlds" / "paper-room.yaml"
DEFAULT_DRIVE = CONFIGS_DIR / "drives" / "uturn.yaml"


@click.command("sim-robot")
@click.option("--world", type=click.Path(path_type=Path), default=None,
              help="World YAML the sonar sees, or a bundled world's name (default: paper-room).")
@click.option("--robot", default="amigo-sh", show_default=True,
              help="Robot profile (its name is the SYNC2 subclass: amigo or amigo-sh).")
@click.option("--pty", "use_pty", is_flag=True,
              help="Serve on a new pseudo-terminal; its path is the first line of standard output.")
@click.option("--tcp", "tcp", default=None, is_flag=False, flag_value="127.0.0.1:8101", metavar="[HOST:PORT]",
              help="Listen on TCP like MobileSim (alone: 127.0.0.1:8101; port 0 picks a free one).")
@click.option("--start", default=None, metavar="X,Y,TH", callback=parse_start_pose,
              help="Start pose in the world, m, m, deg (default: the uturn drive's start, 1,2,0).")
@click.option("--faults", default=None, metavar="SPEC",
              help="corrupt=RATE,drop=RATE,disconnect_after=S[,silence=S]: link faults to inject.")
@click.option("--seed", type=click.IntRange(min=0), default=1, show_default=True,
              help="Seed of the sonar noise and of the faults.")
@click.option("--truth", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write the robot's truth (readings sent intact, true poses) to this sonarlog.")
@click.option("--command-log", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write every command the robot obeyed to this CSV file.")
@click.option("--max-time", type=FiniteFloat(min=0, min_open=True), default=None,
              help="Stop after this many seconds.")
@click.option("--force", is_flag=True, help="Overwrite an existing --truth or --command-log file.")
@one_line_errors
def sim_robot(world, robot, use_pty, tcp, start, faults, seed, truth, command_log, max_time, force):
    """Serve a virtual AmigoBot over the ARCOS protocol until Ctrl-C or SIGTERM.

    It answers the handshake as a robot does, sends a SIP every 100 ms once
    opened, obeys the driving and sonar commands, stops after 2 s without a
    command, moves with acceleration limits and fires the simulated sonar of
    `simulate` one transducer at a time. Stock clients (ARIA over TCP, soar
    over the pty) and `sonargrid record` can connect to it.

    Over TCP it serves one client at a time; others wait their turn. A client
    that sends no valid packet for 4 s is dropped, and so is one whose buffers
    are full (it stopped reading): sends never wait.

    \b
    Examples:
      sonargrid sim-robot --tcp 127.0.0.1:8101
      sonargrid sim-robot --pty --faults corrupt=0.05,drop=0.02
    """
    from ..robot import (
        CommandLog,
        FaultInjector,
        PtyEndpoint,
        TcpEndpoint,
        TruthLog,
        build_robot,
        parse_faults,
        parse_hostport,
        random_streams,
        serve,
    )
    from ..formats.drive import load_drive

    if use_pty == (tcp is not None):
        raise click.UsageError("give exactly one of --pty or --tcp HOST:PORT")
    _check_outputs(truth, command_log, force)
    world = find_config(world, "world") if world else DEFAULT_WORLD
    start_pose = start
    if start_pose is None:
        start_pose = load_drive(DEFAULT_DRIVE).start_pose if DEFAULT_DRIVE.is_file() else (1.0, 2.0, 0.0)
    spec = parse_faults(faults)
    sonar_rng, fault_rng = random_streams(seed)
    bot = build_robot(world or DEFAULT_WORLD, robot, start_pose, sonar_rng)
    injector = FaultInjector(spec, fault_rng)
    endpoint = PtyEndpoint() if use_pty else TcpEndpoint(*parse_hostport(tcp))

    truth_log = TruthLog(truth, bot.robot, {"world": str(world or DEFAULT_WORLD),
                                            "start_pose": list(start_pose), "seed": seed,
                                            "faults": faults or ""}) if truth else None
    cmd_log = CommandLog(command_log) if command_log else None
    stopping = []

    def _stop(signum, frame):
        stopping.append(signum)

    old = {s: signal.signal(s, _stop) for s in (signal.SIGINT, signal.SIGTERM)}
    # The first line of standard output is the address, so scripts and tests can read it.
    click.echo(endpoint.address if use_pty else f"tcp://{endpoint.address}")
    sys.stdout.flush()
    click.echo(f"sim-robot: {bot.robot.name} on {endpoint.kind} {endpoint.address}, "
               f"start {start_pose}, faults {faults or 'none'}, seed {seed}", err=True)

    def on_sent(packet, now):
        if truth_log is not None:
            truth_log.sent(packet, now)

    last_status = [time.monotonic()]

    def on_event(message):
        click.echo(f"sim-robot: {message}", err=True)

    def should_stop():
        if cmd_log is not None:
            cmd_log.update(bot)
        if time.monotonic() - last_status[0] >= 5.0:
            last_status[0] = time.monotonic()
            x, y, th = bot.kin.true_pose
            click.echo(f"sim-robot: {bot.state}, {bot.sips_made} SIPs, {bot.readings_fired} readings, "
                       f"faults {injector.counts}, true pose {x:.3f} m {y:.3f} m "
                       f"{th * 57.29577951308232:.1f} deg", err=True)
        return bool(stopping)

    try:
        serve(bot, endpoint, injector, on_sent=on_sent, should_stop=should_stop, on_event=on_event,
              max_time_s=max_time)
    finally:
        endpoint.close()
        if truth_log is not None:
            truth_log.close()
        if cmd_log is not None:
            cmd_log.update(bot)
            cmd_log.close()
        for s, handler in old.items():
            signal.signal(s, handler)
    click.echo(f"sim-robot: stopped after {bot.sips_made} SIPs and {bot.readings_fired} readings", err=True)


def _check_outputs(truth: Path | None, command_log: Path | None, force: bool) -> None:
    """Refuse, before anything starts, to overwrite a log without ``--force`` or to write two into one file."""
    outputs = [p for p in (truth, command_log) if p is not None]
    if len(outputs) == 2 and (truth.resolve() == command_log.resolve()
                              or (truth.exists() and command_log.exists() and truth.samefile(command_log))):
        raise click.UsageError(f"--truth and --command-log are the same file: {truth}")
    for path in outputs:
        if path.exists() and not force:
            raise click.ClickException(f"{path}: exists (use --force to overwrite it)")
