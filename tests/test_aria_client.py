"""sim-robot as a stock ARIA client meets it (../shared/spec/arcos.md, "What a stock ARIA client does").

The first tests play ARIA's documented sequence from Python over TCP against the real
``sonargrid sim-robot --tcp`` process: SYNC0-2, OPEN 1, CONFIG and BATTERYINFO, PULSE
every 500 ms, *no* SONAR 1 (ARIA assumes the sonar is on), then ``robot.move(500)``
(ENABLE 1, MOVE 500, a PULSE per 100 ms cycle) until ARIA's ``isMoveDone``, and
ENABLE 0 then CLOSE 1. The last test runs a real ARIA program when one is given in
``SONARGRID_ARIA_CLIENT``; it is skipped, saying so, otherwise.
"""

from __future__ import annotations

import csv
import math
import os
import socket
import subprocess
import sys
import time

import pytest

from sonargrid_cli import arcos
from sonargrid_cli.logs.robots import load_robot
from sonargrid_cli.arcos import OdometryIntegrator, PacketReceiver
from sonargrid_cli.logs import read_log

pytestmark = pytest.mark.realtime

ARIA_MOVE_DONE_MM = 40  # ArRobot's default myMoveDoneDist (ArRobot.cpp, isMoveDone)


def start_sim_robot(*extra):
    """``sonargrid sim-robot --tcp 127.0.0.1:0``: (process, port) once it listens."""
    proc = subprocess.Popen([sys.executable, "-m", "sonargrid_cli", "sim-robot", "--tcp", "127.0.0.1:0",
                             "--max-time", "60", *map(str, extra)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline().strip()
    assert line.startswith("tcp://127.0.0.1:"), (line, proc.stderr.read() if proc.poll() is not None else "")
    return proc, int(line.rsplit(":", 1)[1])


def stop(proc):
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


class AriaStyleClient:
    """ARIA's connection and motion sequence, played over a socket."""

    def __init__(self, port: int):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=2.0)
        self.receiver = PacketReceiver()
        self.sips: list[tuple[float, arcos.Sip]] = []
        self.odometry = None
        self.subclass = None

    def send(self, data: bytes) -> None:
        self.sock.sendall(data)

    def read(self, seconds: float) -> list:
        """Packets received for ``seconds``; SIPs are decoded and kept."""
        end, got = time.monotonic() + seconds, []
        while (left := end - time.monotonic()) > 0:
            self.sock.settimeout(left)
            try:
                data = self.sock.recv(4096)
            except socket.timeout:
                break
            if not data:
                break
            for packet in self.receiver.data_received(data):
                got.append(packet)
                if arcos.is_sip(packet):
                    sip = arcos.decode_sip(packet)
                    self.sips.append((time.monotonic(), sip))
                    if self.odometry is not None:
                        self.odometry.update_sip(sip)
        return got

    def connect(self) -> None:
        """SYNC0, SYNC1, SYNC2 (each answered), OPEN 1, CONFIG 1, BATTERYINFO 1."""
        for n, command in enumerate([arcos.sync0(), arcos.sync1(), arcos.sync2()]):
            self.send(command)
            replies = [p for p in self.read(1.0) if p.id == n]
            assert replies, f"no reply to SYNC{n}"
        self.subclass = arcos.decode_sync2_reply(replies[0]).subclass
        self.odometry = OdometryIntegrator.for_robot(load_robot(self.subclass))  # ARIA loads params/<subclass>.p
        self.send(arcos.encode_command(arcos.Command.OPEN, 1))
        self.send(arcos.config(1))
        self.read(0.2)
        self.send(arcos.battery_info(1))

    def idle(self, seconds: float, pulse_s: float = 0.5) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.read(min(pulse_s, end - time.monotonic()))
            self.send(arcos.pulse())

    def move(self, distance_mm: int, timeout_s: float) -> float:
        """``robot.move(d)`` and wait for ``isMoveDone()``: the seconds it took."""
        start = self.odometry.pose
        self.send(arcos.enable(1) + arcos.move(distance_mm))
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout_s:
            self.read(0.1)
            self.send(arcos.pulse())  # ARIA pulses every cycle while a MOVE runs (stateReflector)
            p = self.odometry.pose
            if math.hypot(p.x_mm - start.x_mm, p.y_mm - start.y_mm) >= abs(distance_mm) - ARIA_MOVE_DONE_MM:
                return time.monotonic() - t0
        raise AssertionError(f"isMoveDone() not true after {timeout_s} s; pose {self.odometry.pose}")

    def disconnect(self) -> None:
        self.send(arcos.enable(0))
        time.sleep(0.1)
        self.send(arcos.encode_command(arcos.Command.CLOSE, 1))
        self.sock.close()


@pytest.fixture
def sim_robot():
    proc, port = start_sim_robot()
    yield port
    stop(proc)


def test_aria_sequence_sees_sonar_without_sonar_1_and_move_500_stops_at_500(sim_robot):
    client = AriaStyleClient(sim_robot)
    client.connect()
    assert client.subclass == "amigo-sh"
    client.idle(1.5)
    readings = [r for _, s in client.sips for r in s.sonars]
    assert client.sips and all(s.sonar_enabled for _, s in client.sips[1:])
    assert {r.number for r in readings} == set(range(8))
    # paper-room from (1, 2, 0): walls within a few metres, so real echoes, not 5000 mm everywhere
    assert sum(r.range_mm() < 4000 for r in readings) >= 8

    took = client.move(500, timeout_s=5.0)
    assert 2.0 < took < 3.5  # the triangle of SETV 400, SETA 300: 2.58 s less the last 40 mm
    client.idle(1.0, pulse_s=0.1)
    pose, last = client.odometry.pose, client.sips[-1][1]
    assert pose.x_mm == pytest.approx(500, abs=3) and pose.y_mm == pytest.approx(0, abs=2)
    assert not last.moving and last.left_vel == last.right_vel == 0 and last.motors_enabled
    client.disconnect()


def test_after_close_the_robot_is_quiet_and_a_new_session_has_sonar_again(sim_robot):
    first = AriaStyleClient(sim_robot)
    first.connect()
    first.idle(0.5)
    first.disconnect()
    time.sleep(0.3)  # sim-robot serves one client at a time; let it read the first one's CLOSE
    second = AriaStyleClient(sim_robot)
    second.connect()
    second.idle(1.0)
    assert sum(len(s.sonars) for _, s in second.sips) >= 16
    second.disconnect()


def test_a_real_aria_client(tmp_path):
    """A real ARIA program against sim-robot: connects, gets sonar without SONAR 1, moves, disconnects.

    Set ``SONARGRID_ARIA_CLIENT`` to an ARIA program built elsewhere (e.g. AriaCoda's
    ``examples/simpleConnect`` or a program calling ``robot.move(500)``); it is run as
    ``CLIENT -remoteHost 127.0.0.1 -remoteRobotTcpPort PORT`` and must exit by itself.
    """
    client = os.environ.get("SONARGRID_ARIA_CLIENT")
    if not client:
        pytest.skip("no ARIA client available: set SONARGRID_ARIA_CLIENT=/path/to/an ARIA program to run it")
    if not os.access(client, os.X_OK):
        pytest.skip(f"SONARGRID_ARIA_CLIENT={client} is not an executable file")
    truth, commands = tmp_path / "truth.sonarlog", tmp_path / "commands.csv"
    proc, port = start_sim_robot("--truth", truth, "--command-log", commands)
    try:
        done = subprocess.run([client, "-remoteHost", "127.0.0.1", "-remoteRobotTcpPort", str(port)],
                              capture_output=True, text=True, timeout=120)
    finally:
        stop(proc)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    with open(commands, newline="") as f:
        rows = [(float(r["t_s"]), int(r["command"]), r["argument"]) for r in csv.DictReader(f)]
    numbers = [n for _, n, _ in rows]
    assert int(arcos.Command.OPEN) in numbers and int(arcos.Command.CLOSE) in numbers
    log = read_log(truth)
    assert (log.frame["range_mm"] < 4000).sum() > 0  # sonar on without SONAR 1
    frame = log.frame
    for t, n, arg in rows:
        if n == int(arcos.Command.MOVE):
            at = frame[frame["t_s"] >= t]
            assert len(at), "no reading after the MOVE"
            travelled = ((at["x_mm"] - at["x_mm"].iloc[0]) ** 2 + (at["y_mm"] - at["y_mm"].iloc[0]) ** 2) ** 0.5
            assert travelled.max() >= abs(int(arg)) - ARIA_MOVE_DONE_MM
