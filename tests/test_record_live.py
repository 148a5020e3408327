"""End to end: the virtual robot (sim-robot) and ``sonargrid record`` over TCP and a pty.

The robot runs in real time (its protocol timing is honest: a SIP every 100 ms,
the 2 s watchdog, the 500 ms keep-alive), so every run here lasts a few seconds of
robot time. The robot's truth says what it sent intact; the recorded log must
hold exactly those readings (or, with a lost link, an ordered subset), with the
poses of their SIPs within the protocol's quantisation (1 mm on an amigo-sh, half a
heading unit = 0.044 deg).
"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from click.testing import CliRunner

from sonargrid_cli import arcos
from sonargrid_cli.arcos import PacketReceiver
from sonargrid_cli.cli import main
from sonargrid_cli.logs import read_log
from sonargrid_cli.record.decoder import GAP_S
from sonargrid_cli.record.replay import read_raw
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.robot import (FaultInjector, PtyEndpoint, TcpEndpoint, build_robot, parse_faults,
                                 random_streams, serve)

pytestmark = pytest.mark.realtime

WORLD = CONFIGS_DIR / "worlds" / "paper-room.yaml"
XY_TOL_MM = 0.5 + 1e-6  # amigo-sh: 1 mm per position unit, rounded
TH_TOL_DEG = 180 / 4096 + 1e-4  # half a heading unit (both decode 2 pi / 4096), plus the logs' 4-decimal rounding

DRIVE_YAML = """\
name: test-turns
start_pose: [1.0, 2.0, 0.0]
segments:
  - {forward_mm: 300, speed_mm_s: 200}
  - {turn_deg: 90, rate_deg_s: 60}
  - {v_mm_s: 150, w_deg_s: -30, duration_s: 2}
  - {turn_deg: -120, rate_deg_s: 60}
"""


@pytest.fixture
def drive_file(tmp_path):
    path = tmp_path / "turns.yaml"
    path.write_text(DRIVE_YAML)
    return path


class RobotThread:
    """The virtual robot served in this process, so a test can read its truth directly."""

    def __init__(self, kind="tcp", faults=None, seed=1):
        sonar_rng, fault_rng = random_streams(seed)
        self.robot = build_robot(WORLD, "amigo-sh", (1.0, 2.0, 0.0), sonar_rng)
        self.injector = FaultInjector(parse_faults(faults), fault_rng)
        self.endpoint = TcpEndpoint("127.0.0.1", 0) if kind == "tcp" else PtyEndpoint()
        self.url = (f"socket://127.0.0.1:{self.endpoint.port}" if kind == "tcp" else self.endpoint.path)
        self.sent = []
        self._stop = threading.Event()
        self.thread = threading.Thread(
            target=serve, args=(self.robot, self.endpoint, self.injector),
            kwargs={"on_sent": lambda packet, now: self.sent.append(packet), "should_stop": self._stop.is_set},
            daemon=True)
        self.thread.start()

    def truth(self):
        """Readings sent intact, in order: (sonar, range, odometry x, y, th of their SIP)."""
        return [(r.sonar, r.range_mm, *p.odometry) for p in self.sent if p.kind == "sip" for r in p.readings]

    def command_numbers(self):
        return [(int(c.number), c.argument) for _, c in self.robot.commands]

    def stop(self):
        self._stop.set()
        self.thread.join(5)
        self.endpoint.close()


@pytest.fixture
def robots():
    started = []

    def start(*args, **kwargs):
        r = RobotThread(*args, **kwargs)
        started.append(r)
        return r

    yield start
    for r in started:
        r.stop()


def record(args):
    result = CliRunner().invoke(main, ["record", *map(str, args)])
    return result


def rows(log_path):
    f = read_log(log_path).frame
    return list(zip(f.sonar.astype(int), f.range_mm, f.x_mm, f.y_mm, f.th_deg))


def same_reading(rec, tru) -> bool:
    return (rec[0] == tru[0] and rec[1] == tru[1] and abs(rec[2] - tru[2]) <= XY_TOL_MM
            and abs(rec[3] - tru[3]) <= XY_TOL_MM
            and abs((rec[4] - tru[4] + 180) % 360 - 180) <= TH_TOL_DEG)


def match_in_order(recorded, truth):
    """Indices into ``truth`` of each recorded row (an ordered subsequence), or fail."""
    out, j = [], 0
    for k, rec in enumerate(recorded):
        while j < len(truth) and not same_reading(rec, truth[j]):
            j += 1
        assert j < len(truth), f"recorded row {k} {rec} is not in the robot's truth"
        out.append(j)
        j += 1
    return out


def readings_in_capture(raw_path):
    """Every sonar reading in an intact SIP of the raw capture, decoded independently."""
    _, events = read_raw(raw_path)
    rx, last, n, known = PacketReceiver(), None, [], False
    for ev in events:
        if ev.kind == "open":
            rx.reset()
            last = None
        if ev.kind != "rx":
            continue
        packets = []
        if last is not None and ev.t - last > GAP_S and rx.pending:
            packets += rx.flush()
        last = ev.t
        packets += rx.data_received(ev.data)
        for p in packets:
            if p.id == arcos.SYNC2_ID and p.data:
                known = True
            elif arcos.is_sip(p) and known:
                n += [(s.number, s.range) for s in arcos.decode_sip(p).sonars]
    return n


def check_against_truth(log_path, raw_path, robot, exact=True):
    recorded, truth = rows(log_path), robot.truth()
    assert recorded, "nothing recorded"
    match_in_order(recorded, truth)
    # no reading that arrived intact was lost
    assert [(s, r) for s, r, *_ in recorded] == readings_in_capture(raw_path)
    if exact:
        assert len(recorded) == len(truth)
    return recorded, truth


def test_tcp_drive_matches_truth_and_replays(robots, tmp_path, drive_file):
    bot = robots("tcp")
    out, raw = tmp_path / "run.sonarlog", tmp_path / "run.raw"
    result = record(["--port", bot.url, "--out", out, "--drive", drive_file, "--raw", raw, "--duration", 6])
    assert result.exit_code == 0, result.output
    recorded, truth = check_against_truth(out, raw, bot)
    log = read_log(out)
    assert log.robot == "amigo-sh" and len(log.mounts) == 8
    poses = np.array([r[2:] for r in recorded])
    assert poses[:, 0].max() > 250 and np.abs(poses[:, 2]).max() > 45  # it drove and turned
    assert len(recorded) >= 5 * 20  # ~25 readings/s
    cmds = bot.command_numbers()
    assert (4, 1) in cmds and (28, 1) in cmds and (11, 200) in cmds and (21, 60) in cmds
    assert cmds[-3:] == [(29, None), (4, 0), (2, 1)]  # STOP, ENABLE 0, CLOSE
    # --replay decodes the capture into the same rows
    again = tmp_path / "again.sonarlog"
    result = record(["--replay", raw, "--out", again])
    assert result.exit_code == 0, result.output
    assert read_log(again).frame.equals(log.frame)


def test_pty_cli_robot_matches_truth(tmp_path, drive_file):
    truth_path = tmp_path / "truth.sonarlog"
    cmd_log = tmp_path / "commands.csv"
    proc = subprocess.Popen(
        [sys.executable, "-m", "sonargrid_cli", "sim-robot", "--pty", "--truth", str(truth_path),
         "--command-log", str(cmd_log), "--seed", "3"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = proc.stdout.readline().strip()
        assert path.startswith("/dev/"), path
        out, raw = tmp_path / "pty.sonarlog", tmp_path / "pty.raw"
        result = record(["--port", path, "--out", out, "--drive", drive_file, "--raw", raw, "--duration", 5])
        assert result.exit_code == 0, result.output
    finally:
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    truth = read_log(truth_path)
    assert truth.has_truth
    t = truth.frame
    truth_rows = list(zip(t.sonar, t.range_mm, t.x_mm, t.y_mm, t.th_deg))
    recorded = rows(out)
    assert len(recorded) == len(truth_rows) > 80
    match_in_order(recorded, truth_rows)
    # the pose of a reading's SIP is at most one SIP period (100 ms) after its firing
    f = read_log(out).frame
    dist = np.hypot(f.x_mm - t.true_x_mm, f.y_mm - t.true_y_mm)
    assert dist.max() < 0.1 * 200 + 2
    numbers = [line.split(",")[1] for line in cmd_log.read_text().splitlines()[1:]]
    assert numbers[-3:] == ["29", "4", "2"]


@pytest.mark.parametrize("faults", ["corrupt=0.15", "drop=0.15"])
def test_corrupt_and_drop_lose_nothing_received_intact(robots, tmp_path, drive_file, faults):
    bot = robots("tcp", faults=faults, seed=5)
    out, raw = tmp_path / "f.sonarlog", tmp_path / "f.raw"
    result = record(["--port", bot.url, "--out", out, "--drive", drive_file, "--raw", raw, "--duration", 5])
    assert result.exit_code == 0, result.output
    faulty = bot.injector.counts["corrupt"] + bot.injector.counts["drop"]
    assert faulty >= 5, bot.injector.counts
    check_against_truth(out, raw, bot, exact=True)
    if faults.startswith("corrupt"):
        assert "0 bad packets" not in result.stderr


@pytest.mark.parametrize("kind", ["tcp", "pty"])
def test_disconnect_reconnects_and_continues_the_log(robots, tmp_path, drive_file, kind):
    bot = robots(kind, faults="disconnect_after=2.5,silence=2.5", seed=2)
    out, raw = tmp_path / "d.sonarlog", tmp_path / "d.raw"
    result = record(["--port", bot.url, "--out", out, "--drive", drive_file, "--raw", raw, "--duration", 8.5])
    assert result.exit_code == 0, result.output
    assert "reconnecting" in result.stderr and "reconnected" in result.stderr
    recorded, truth = check_against_truth(out, raw, bot, exact=False)
    t = read_log(out).frame.t_s.to_numpy()
    gaps = np.flatnonzero(np.diff(t) > 2.0)
    assert len(gaps) >= 1  # the gap shows in the timestamps
    between = t[gaps[0] + 1:gaps[1] + 1] if len(gaps) > 1 else t[gaps[0] + 1:]
    assert len(between) > 10  # it went on recording after the link came back
    # anything the robot sent intact that is missing arrived while the port was closed
    assert len(truth) - len(recorded) <= 12
    assert bot.robot.opens >= 2


def test_sigterm_stops_robot_and_closes_log(robots, tmp_path):
    bot = robots("tcp")
    out = tmp_path / "term.sonarlog"
    proc = subprocess.Popen([sys.executable, "-m", "sonargrid_cli", "record", "--port", bot.url,
                             "--out", str(out), "--drive", str(CONFIGS_DIR / "drives" / "uturn.yaml")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and bot.robot.sips_made < 15:
        time.sleep(0.1)
    assert bot.robot.sips_made >= 15, "record never opened the robot"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert "SIGTERM" in err
    log = read_log(out)  # a valid log, every line complete
    assert len(log) > 10 and out.read_bytes().endswith(b"\n")
    cmds = bot.command_numbers()
    assert cmds[-3:] == [(29, None), (4, 0), (2, 1)]
    assert bot.robot.state == "waiting" and not bot.robot.kin.moving


def test_soar_client_reads_sips_and_sonar_from_pty():
    soar_arcos = pytest.importorskip("soar.robot.arcos", reason="soar is not installed (pip install soar)")
    proc = subprocess.Popen([sys.executable, "-m", "sonargrid_cli", "sim-robot", "--pty"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    client = soar_arcos.ARCOSClient()
    try:
        path = proc.stdout.readline().strip()
        client.connect(forced_ports=[path])
        assert client.standard["TYPE"] == "STANDARD"
        assert client.standard["FLAGS"] & 0x2
        assert any(d != 5000 for d in client.sonars[:8])  # the room's walls are in range
        assert all(k < 8 for k in client.standard["SONARS"])
        assert client.standard["BATTERYX10"] == 130
    finally:
        client.disconnect()
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=10)
    assert proc.returncode == 0


def test_append_continues_the_log_and_its_capture(robots, tmp_path):
    bot = robots("tcp")
    out, raw = tmp_path / "a.sonarlog", tmp_path / "a.raw"
    assert record(["--port", bot.url, "--out", out, "--raw", raw, "--duration", 1.5]).exit_code == 0
    first = len(read_log(out))
    result = record(["--port", bot.url, "--out", out, "--raw", raw, "--duration", 1.5, "--append"])
    assert result.exit_code == 0, result.output
    log = read_log(out)
    assert len(log) > first > 10
    assert (log.frame.t_s.diff().dropna() >= 0).all()
    again = tmp_path / "again.sonarlog"
    assert record(["--replay", raw, "--out", again]).exit_code == 0
    assert read_log(again).frame.equals(log.frame)


def test_aria_style_client_over_tcp(robots):
    """The sequence a stock ARIA client sends (arcos.md, 'What a stock ARIA client does'), over TCP.

    No ARIA library is installable here, so this replays its documented behaviour byte for byte:
    SYNC0-2, OPEN 1, CONFIG 1 every 200 ms for up to 1 s, BATTERYINFO (62), SETV, SETRV,
    PULSE every 500 ms, then ENABLE 0 and, 100 ms later, CLOSE 1.
    """
    import socket

    robot = robots()
    host, port = "127.0.0.1", robot.endpoint.port
    receiver = PacketReceiver()
    packets = []
    with socket.create_connection((host, port), timeout=2) as sock:
        sock.settimeout(0.05)

        def pump(seconds):
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                try:
                    data = sock.recv(4096)
                except socket.timeout:
                    continue
                packets.extend(receiver.data_received(data))

        for sync in (arcos.sync0(), arcos.sync1(), arcos.sync2()):
            sock.sendall(sync)
            pump(0.3)
        sync2 = [p for p in packets if p.id == 2 and p.data]
        assert sync2, "no SYNC2 reply"
        assert arcos.decode_sync2_reply(sync2[0]).subclass == "amigo-sh"
        sock.sendall(arcos.open(1))
        config = []
        for _ in range(5):
            sock.sendall(arcos.config(1))
            pump(0.2)
            config = [p for p in packets if p.id == 0x20]
            if config:
                break
        assert config, "no CONFIGpac in 1 s"
        sock.sendall(arcos.battery_info() + arcos.setv(500) + arcos.setrv(100))
        for _ in range(4):
            sock.sendall(arcos.pulse())
            pump(0.5)
        sips = [arcos.decode_sip(p) for p in packets if arcos.is_sip(p)]
        assert len(sips) >= 15  # a SIP every 100 ms over ~2 s: command 62 did not end the session
        sock.sendall(arcos.enable(False))
        pump(0.1)
        sock.sendall(arcos.close(1))
        pump(0.3)
    numbers = [n for n, _ in robot.command_numbers()]
    assert numbers[-2:] == [int(arcos.Command.ENABLE), int(arcos.Command.CLOSE)]
    assert int(arcos.Command.BATTERYINFO) in numbers and int(arcos.Command.CONFIG) in numbers
    assert receiver.bad_checksums == 0
