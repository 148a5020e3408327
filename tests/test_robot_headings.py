"""Headings past a full turn: sim-robot encodes 4096 THPOS units per turn (issue 20, item 18).

``/work/shared/spec/arcos.md``, "Headings": a robot encodes THPOS in its firmware's unit,
2 pi / 4096, whatever a client's parameter file says; a recorder decodes true headings
by default, and reads them as ARIA does (its parameter files' 0.00153, 0.26 % low) only
when asked, saying so in the log header. A robot encoding with 0.00153 wraps at 359.06
deg, and a client summing THPOS deltas then reads a 575 deg spin as 576.5 deg.

The spins here are checked against the robot's own truth log (``sim-robot --truth``:
the true heading when each reading was fired), never against the code's own decoding.
"""

from __future__ import annotations

import math
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from click.testing import CliRunner

from sonargrid_cli import arcos
from sonargrid_cli.arcos import PacketReceiver
from sonargrid_cli.cli import main
from sonargrid_cli.logs import read_log

pytestmark = pytest.mark.realtime

UNIT_DEG = 360 / 4096  # one THPOS unit of the firmware
ARIA_SCALE = 0.00153 / (2 * math.pi / 4096)  # how much of a true heading ARIA's 0.00153 reads: 0.9974


def start_sim_robot(truth):
    proc = subprocess.Popen([sys.executable, "-m", "sonargrid_cli", "sim-robot", "--tcp", "127.0.0.1:0",
                             "--max-time", "60", "--truth", str(truth)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline().strip()
    assert line.startswith("tcp://127.0.0.1:"), (line, proc.stderr.read() if proc.poll() is not None else "")
    return proc, int(line.rsplit(":", 1)[1])


def stop(proc):
    proc.terminate()  # SIGTERM: sim-robot closes its truth log
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def true_turn_deg(truth_path) -> float:
    """The robot's total turn from its truth log: the true headings at firing, unwrapped
    (a reading every 40 ms, so a step is at most 8 deg at 200 deg/s)."""
    th = read_log(truth_path).frame["true_th_deg"].to_numpy()
    unwrapped = np.degrees(np.unwrap(np.radians(th)))
    return float(unwrapped[-1] - unwrapped[0])


def test_a_client_summing_thpos_deltas_over_575_deg_agrees_with_the_truth_log(tmp_path):
    truth = tmp_path / "truth.sonarlog"
    proc, port = start_sim_robot(truth)
    try:
        sock = socket.create_connection(("127.0.0.1", port), timeout=2.0)
        receiver, sips = PacketReceiver(), []

        def read(seconds):
            end = time.monotonic() + seconds
            while (left := end - time.monotonic()) > 0:
                sock.settimeout(left)
                try:
                    data = sock.recv(4096)
                except socket.timeout:
                    break
                for p in receiver.data_received(data):
                    if arcos.is_sip(p):
                        sips.append(arcos.decode_sip(p))

        for command in (arcos.sync0(), arcos.sync1(), arcos.sync2()):
            sock.sendall(command)
            read(0.3)
        sock.sendall(arcos.open(1))
        read(0.3)
        assert sips, "no SIP after OPEN"
        sock.sendall(arcos.enable(1) + arcos.setrv(200) + arcos.setra(400) + arcos.dhead(575))
        t0 = time.monotonic()
        while time.monotonic() - t0 < 10:
            read(0.1)
            sock.sendall(arcos.pulse())
            if time.monotonic() - t0 > 1.0 and not sips[-1].moving:
                break
        read(0.5)  # at rest: the last readings are fired where the robot stopped
        sock.sendall(arcos.enable(0) + arcos.close(1))
        sock.close()
        time.sleep(0.2)
    finally:
        stop(proc)
    # what a client integrates (as ARIA's processMotorPacket does): deltas wrapped at 4096
    units = sum(arcos.unwrap_heading_delta(b.th - a.th) for a, b in zip(sips, sips[1:]))
    summed_deg = units * UNIT_DEG
    turned = true_turn_deg(truth)
    assert turned == pytest.approx(575, abs=1.0)  # DHEAD 575: past a full turn and a half
    # half a unit at each end; a robot encoding ARIA's 0.00153 would be 575 x 0.26 % = 1.5 deg off
    assert summed_deg == pytest.approx(turned, abs=UNIT_DEG)


SPIN = """\
name: spin
start_pose: [1.0, 2.0, 0.0]
segments:
  - {turn_deg: 575, rate_deg_s: 150}
"""


def test_record_reads_true_headings_by_default_and_aria_ones_on_request(tmp_path):
    drive, truth = tmp_path / "spin.yaml", tmp_path / "truth.sonarlog"
    drive.write_text(SPIN)
    out, raw = tmp_path / "spin.sonarlog", tmp_path / "spin.raw"
    proc, port = start_sim_robot(truth)
    try:
        result = CliRunner().invoke(main, ["record", "--port", f"socket://127.0.0.1:{port}", "--out", str(out),
                                           "--raw", str(raw), "--drive", str(drive), "--duration", "7"])
        time.sleep(0.3)
    finally:
        stop(proc)
    assert result.exit_code == 0, result.output
    turned = true_turn_deg(truth)
    assert turned > 540  # record's RVEL schedule: about 575 deg, whatever the timing left of it

    log = read_log(out)
    assert log.header["heading_units"] == "true"
    # the log's heading is wrapped to (-180, 180]; the truth's last reading is where the robot stopped
    last_true = read_log(truth).frame["true_th_deg"].iloc[-1]
    assert abs(math.remainder(log.frame["th_deg"].iloc[-1] - last_true, 360)) <= UNIT_DEG

    aria = tmp_path / "aria.sonarlog"
    again = CliRunner().invoke(main, ["record", "--replay", str(raw), "--out", str(aria), "--heading-units", "aria"])
    assert again.exit_code == 0, again.output
    aria_log = read_log(aria)
    assert aria_log.header["heading_units"] == "aria" and aria_log.header["angle_conv_factor"] == 0.00153
    # ARIA reads the whole turn 0.26 % short: about 1.5 deg less after 575 deg
    want = math.remainder(turned * ARIA_SCALE, 360)
    assert abs(math.remainder(aria_log.frame["th_deg"].iloc[-1] - want, 360)) <= UNIT_DEG
    assert abs(math.remainder(aria_log.frame["th_deg"].iloc[-1] - last_true, 360)) > 1.0
