"""``record``'s promises (issue 11, items 4, 5, 8, 9, 12), each against a tiny loopback peer.

:class:`Peer` is a TCP server on 127.0.0.1 that plays one behaviour per connection:
close at once, send junk, or act as a minimal ARCOS robot (SYNC0-2 replies, then a
SIP every 10 ms along a scripted list of raw poses). The robot's SIPs are quick, so
each test lasts a second or two.
"""

from __future__ import annotations

import math
import os
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sonargrid_cli import arcos
from sonargrid_cli.arcos import PacketReceiver
from sonargrid_cli.se2 import compose
from sonargrid_cli.logs import read_log
from sonargrid_cli.record import LogDecoder
from sonargrid_cli.record.decoder import odometry_restarted
from sonargrid_cli.record.session import backoff_s

from .conftest import one_line_error, run_cli

HEADING_DEG = 360 / 4096  # the decoder reads true headings: 4096 units per turn (arcos.md, "Headings")


# ---------------------------------------------------------------- the loopback peer

class Peer:
    """A loopback TCP server; ``behaviour(conn, k)`` runs for connection k in its own thread."""

    def __init__(self, behaviour):
        self.behaviour = behaviour
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.sock.settimeout(0.05)
        self.url = f"socket://127.0.0.1:{self.sock.getsockname()[1]}"
        self.accepted: list[float] = []
        self.stop = threading.Event()
        self.threads = [threading.Thread(target=self._accept, daemon=True)]
        self.threads[0].start()

    def _accept(self):
        while not self.stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except (socket.timeout, OSError):
                continue
            self.accepted.append(time.monotonic())
            t = threading.Thread(target=self._serve, args=(conn, len(self.accepted) - 1), daemon=True)
            self.threads.append(t)
            t.start()

    def _serve(self, conn, k):
        try:
            self.behaviour(self, conn, k)
        except OSError:
            pass
        finally:
            conn.close()

    def close(self):
        self.stop.set()
        for t in self.threads:
            t.join(5)
        self.sock.close()


@pytest.fixture
def peer():
    made = []

    def make(behaviour):
        made.append(Peer(behaviour))
        return made[-1]

    yield make
    for p in made:
        p.close()


def close_at_once(peer, conn, k):
    conn.close()


def junk(peer, conn, k):
    while not peer.stop.is_set():
        conn.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")
        time.sleep(0.05)


def robot(connections, go=None, subclass="amigo-sh"):
    """A minimal ARCOS robot: connection k sends SIPs at the raw poses ``connections[k]``,
    each with one sonar reading, then closes (or, the last, repeats its final pose)."""

    def behave(peer, conn, k):
        if go is not None:
            go.wait(10)
        conn.settimeout(0.01)
        rx, step, is_open, sent = PacketReceiver(), 0, False, 0
        poses = connections[min(k, len(connections) - 1)]
        last = k >= len(connections) - 1
        while not peer.stop.is_set():
            try:
                data = conn.recv(4096)
                if not data:
                    return
            except socket.timeout:
                data = b""
            for p in rx.data_received(data):
                if not is_open and p.id == step:
                    conn.sendall((arcos.sync0(), arcos.sync1(),
                                  arcos.encode_sync2_reply("fake", "Pioneer", subclass))[step])
                    step += 1
                elif not is_open and step == 3 and p.id == 1:
                    is_open = True
                elif p.id == 2 and is_open:  # CLOSE
                    return
            if is_open:
                if not poses or (sent == len(poses) and not last):
                    return
                x, y, th = poses[min(sent, len(poses) - 1)]
                conn.sendall(arcos.encode_sip(arcos.Sip(x=x, y=y, th=th, flags=0x1F,
                                                        sonars=[(sent % 8, 1000 + sent)])))
                sent += 1
    return behave


def failed(result, *words) -> str:
    """A record that failed after its progress lines: exit 1, one ``Error:`` line, the last (see
    conftest.one_line_error, which also wants no other line)."""
    assert result.exit_code == 1, result.output
    lines = result.stderr.strip().splitlines()
    assert [line for line in lines if line.startswith("Error:")] == lines[-1:], result.stderr
    assert "internal error" not in lines[-1] and "Traceback" not in result.stderr
    for w in words:
        assert str(w) in lines[-1], (w, lines[-1])
    return lines[-1]


def log_rows(path):
    f = read_log(path).frame
    return f[["x_mm", "y_mm", "th_deg"]].to_numpy()


# ---------------------------------------------------------------- item 4: one output, two records

@pytest.mark.slow
def test_second_record_on_the_same_new_output_is_refused(peer, tmp_path):
    """By construction: A has claimed the new log and is held in the handshake when B starts."""
    go = threading.Event()
    bot = peer(robot([[(10 * i, 0, 0) for i in range(400)]], go=go))
    out = tmp_path / "one.sonarlog"
    a = subprocess.Popen([sys.executable, "-m", "sonargrid_cli", "record", "--port", bot.url, "--out", str(out),
                          "--duration", "1.0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 20
        while not bot.accepted and time.monotonic() < deadline:
            time.sleep(0.01)
        assert bot.accepted, "record A never connected"
        b = run_cli("record", "--port", bot.url, "--out", out, "--duration", "1.0")
        go.set()
        _, a_err = a.communicate(timeout=20)
    finally:
        go.set()
        if a.poll() is None:
            a.kill()
    assert a.returncode == 0, a_err
    one_line_error(b, str(out), "already exists (another record?) use --force or --append")
    assert len(bot.accepted) == 1  # B never contacted the robot
    f = read_log(out).frame  # one valid log, every row from A's one stream
    assert len(f) > 10 and (np.diff(f.range_mm) == 1).all()


def test_a_record_holds_its_output_locked(tmp_path):
    from sonargrid_cli.errors import SonargridError
    from sonargrid_cli.record.outputs import OutputClaim

    out = tmp_path / "held.sonarlog"
    first = OutputClaim(out)
    try:
        with pytest.raises(SonargridError, match="another record is writing it"):
            OutputClaim(out, append=True)
        with pytest.raises(SonargridError, match="another record is writing it"):
            OutputClaim(out, force=True)
    finally:
        first.release()
    assert not out.exists()  # created, nothing written: removed on release


# ---------------------------------------------------------------- item 5: one file, two roles

def test_raw_and_out_the_same_file_is_refused(tmp_path):
    x = tmp_path / "x.log"
    one_line_error(run_cli("record", "--port", "loop://", "--raw", x, "--out", x), str(x),
                   "--out and --raw are the same file")
    assert not x.exists()


@pytest.mark.parametrize("link", ["hard", "sym"])
def test_replay_onto_its_own_capture_is_refused(tmp_path, link):
    raw = tmp_path / "self.raw"
    raw.write_text("# sonargrid-raw: 1\n# port: loop://\n0.000000 session 0\n")
    before = raw.read_bytes()
    alias = tmp_path / "alias.sonarlog"
    (os.link if link == "hard" else os.symlink)(raw, alias)
    for out in (raw, alias):
        one_line_error(run_cli("record", "--replay", raw, "--out", out, "--force"), str(out),
                       "--out and --replay are the same file")
    assert raw.read_bytes() == before


def test_drive_file_as_output_is_refused(tmp_path):
    drive = tmp_path / "d.yaml"
    drive.write_text("segments:\n  - {forward_mm: 100, speed_mm_s: 100}\n")
    one_line_error(run_cli("record", "--port", "loop://", "--drive", drive, "--out", drive, "--force"),
                   "--out and --drive are the same file")
    assert drive.read_text().startswith("segments:")


# ---------------------------------------------------------------- item 8: frame joins

def _sip(x, y, th, k=0):
    return arcos.encode_sip(arcos.Sip(x=x, y=y, th=th, sonars=[(k % 8, 1000 + k)]))


def test_decoder_joins_a_restarted_odometry_onto_the_last_pose():
    dec = LogDecoder()
    dec.feed(arcos.encode_sync2_reply("r", "Pioneer", "amigo-sh"), 0.0)
    first = b"".join(_sip(x, 0, 0, k) for k, x in enumerate(range(0, 1001, 100)))
    first += _sip(1000, 0, 1024, 11)  # turned left by 1024 units
    before = dec.feed(first, 0.1).rows
    dec.new_connection()
    after = dec.feed(b"".join(_sip(x, 0, 0, k) for k, x in enumerate(range(0, 301, 100))), 5.0)
    th = 1024 * HEADING_DEG
    assert before[-1][1:4] == pytest.approx((1000, 0, th), abs=1e-3)
    # the first SIP after the restart is where the robot was; then it drives along its heading
    for row, d in zip(after.rows, range(0, 301, 100)):
        assert row[1:4] == pytest.approx((1000 + d * math.cos(math.radians(th)),
                                          d * math.sin(math.radians(th)), th), abs=1e-3)
    assert len(after.joins) == 1 and after.joins[0].pose == pytest.approx((1000, 0, th))


def test_decoder_does_not_join_a_robot_that_kept_its_odometry():
    dec = LogDecoder()
    dec.feed(arcos.encode_sync2_reply("r", "Pioneer", "amigo-sh") + _sip(500, 0, 0), 0.0)
    dec.new_connection()
    got = dec.feed(_sip(520, 0, 0), 3.0)
    assert got.joins == [] and got.rows[0][1] == pytest.approx(20)


@pytest.mark.parametrize("new, restarted", [((0, 0, 0), True), ((32767, 1, 4095), True),  # 15-bit wrap at 0
                                            ((0, 0, 2048), False), ((60, 0, 0), False), ((990, 0, 0), False)])
def test_odometry_restarted_needs_the_origin_and_a_jump(new, restarted):
    last = arcos.Sip(x=1000, y=0, th=0)
    assert odometry_restarted(last, arcos.Sip(x=new[0], y=new[1], th=new[2]), 1.0, arcos.ANGLE_CONV_FACTOR) is restarted


def test_robot_restart_mid_run_continues_the_frame(peer, tmp_path):
    turn = [(1000, 0, th) for th in range(0, 1025, 128)]  # at x 1000 mm, turning left to 1024 units
    bot = peer(robot([[(x, 0, 0) for x in range(0, 1000, 50)] + turn,  # then the robot "reboots":
                      [(x, 0, 0) for x in range(0, 3000, 10)]]))
    out, raw = tmp_path / "r.sonarlog", tmp_path / "r.raw"
    result = run_cli("record", "--port", bot.url, "--out", out, "--raw", raw, "--duration", 1.6)
    assert result.exit_code == 0, result.output
    assert "frame join" in result.stderr and "1 frame joins" in result.stderr
    log = read_log(out)
    joins = log.header["frame_joins"]
    assert len(joins) == 1 and "restarted" in joins[0]["reason"]
    p = log_rows(out)
    k = int(np.argmax(log.frame.t_s.to_numpy() >= joins[0]["t_s"]))
    th = 1024 * HEADING_DEG
    assert p[k - 1] == pytest.approx([1000, 0, th], abs=1e-3) and p[k] == pytest.approx(p[k - 1], abs=1e-3)
    step = np.hypot(*np.diff(p[:, :2], axis=0).T)
    assert step.max() <= 50 + 1e-6  # never a jump: 50 mm was the largest step the robot made
    d = p[-1, 0] - 1000, p[-1, 1]  # after the join it drove along its heading (90 deg left)
    assert math.atan2(d[1], d[0]) == pytest.approx(math.radians(th), abs=1e-3)
    again = tmp_path / "again.sonarlog"
    assert run_cli("record", "--replay", raw, "--out", again).exit_code == 0
    replayed = read_log(again)
    assert replayed.frame.equals(log.frame) and replayed.header["frame_joins"] == joins


def test_append_continues_from_the_last_pose(peer, tmp_path):
    bot = peer(robot([[(x, 0, 0) for x in range(0, 3933, 92)] + [(3932, 0, 0)] * 400]))
    out = tmp_path / "a.sonarlog"
    assert run_cli("record", "--port", bot.url, "--out", out, "--duration", 0.8).exit_code == 0
    assert log_rows(out)[-1][0] == pytest.approx(3932)
    n = len(read_log(out))
    bot2 = peer(robot([[(x, 0, 0) for x in range(0, 400, 10)]]))  # a new run of the odometry, from 0
    result = run_cli("record", "--port", bot2.url, "--out", out, "--append", "--duration", 0.8)
    assert result.exit_code == 0, result.output
    log = read_log(out)
    p = log_rows(out)
    assert p[n] == pytest.approx([3932, 0, 0]) and p[-1][0] > 3932 + 100
    assert log.header["frame_joins"][0]["pose"] == [3932, 0, 0]
    assert "--append" in log.header["frame_joins"][0]["reason"]


@given(st.tuples(*[st.floats(-1e4, 1e4)] * 2, st.floats(-180, 180)),
       st.tuples(*[st.floats(-1e4, 1e4)] * 2, st.floats(-180, 180)),
       st.tuples(*[st.floats(-1e4, 1e4)] * 2, st.floats(-180, 180)))
def test_compose_is_the_product_of_homogeneous_matrices(a, b, c):
    def matrix(p):
        r = math.radians(p[2])
        return np.array([[math.cos(r), -math.sin(r), p[0]], [math.sin(r), math.cos(r), p[1]], [0, 0, 1]])

    ab = compose(a, b)
    assert matrix(ab) == pytest.approx(matrix(a) @ matrix(b), abs=1e-6)
    assert -180 < ab[2] <= 180
    assert compose(ab, c) == pytest.approx(compose(a, compose(b, c)), abs=1e-5) or \
        abs(abs(compose(ab, c)[2] - compose(a, compose(b, c))[2]) - 360) < 1e-6
    assert compose((0.0, 0.0, 0.0), b)[:2] == b[:2]  # the identity leaves a log's first frame exact


# ---------------------------------------------------------------- item 9: bounded retries

def test_backoff_doubles_to_a_cap():
    assert [backoff_s(k) for k in range(7)] == [0.5, 1.0, 2.0, 4.0, 5.0, 5.0, 5.0]
    assert backoff_s(10 ** 6) == 5.0


def test_peer_that_accepts_and_closes_gives_up_with_backoff(peer, tmp_path):
    bot = peer(close_at_once)
    out = tmp_path / "c.sonarlog"
    line = failed(run_cli("record", "--port", bot.url, "--out", out, "--duration", 5,
                                  "--give-up-after", 1.7),
                          bot.url, "gave up after", "not a robot", "SYNC reply")
    assert "closed 3 of 3 connections" in line
    gaps = np.diff(bot.accepted)
    assert gaps == pytest.approx([0.5, 1.0], abs=0.15)  # 0.5 s, then doubled
    assert not out.exists()


def test_peer_that_sends_junk_is_not_a_robot(peer, tmp_path):
    bot = peer(junk)
    out = tmp_path / "j.sonarlog"
    t = time.monotonic()
    failed(run_cli("record", "--port", bot.url, "--out", out, "--give-up-after", 1),
                   bot.url, "not a robot: no SYNC reply", "hold no ARCOS packet")
    assert time.monotonic() - t < 2.5 and not out.exists()


def test_robot_gone_for_good_keeps_the_log_and_fails(peer, tmp_path):
    bot = peer(robot([[(x, 0, 0) for x in range(0, 300, 10)], []]))  # then every connection: nothing
    out = tmp_path / "g.sonarlog"
    line = failed(run_cli("record", "--port", bot.url, "--out", out, "--give-up-after", 1.2),
                          bot.url, "gave up after", "readings kept in", str(out))
    assert "30 readings" in line and len(read_log(out)) == 30


# ---------------------------------------------------------------- item 12: bad URLs

@pytest.mark.parametrize("url, words", [
    ("socket://127.0.0.1:99999", "port 99999 is out of range (1-65535)"),
    ("socket://127.0.0.1:0", "port 0 is out of range"),
    ("socket://127.0.0.1:abc", "port 'abc' is not a number"),
    ("socket://127.0.0.1", "no port number"),
    ("socket://127.0.0.1:8101?verbose=1", "bad option"),
    ("bogus://robot", "protocol 'bogus' not known"),
])
def test_bad_port_urls_name_the_url_and_the_reason(tmp_path, url, words):
    out = tmp_path / "u.sonarlog"
    line = one_line_error(run_cli("record", "--port", url, "--out", out), f"cannot open {url}: ", words)
    assert "'debug|info|warning|error'" not in line and not out.exists()
