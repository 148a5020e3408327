"""One bad client must not keep ``sonargrid sim-robot --tcp`` from the next (issue 20, item 6).

The robot serves one client at a time, as MobileSim does. A client that connects and
says nothing, one that drips a byte every 0.7 s (never a whole packet within ARIA's
100 ms gap limit), or one that opens the robot and then stops reading and writing, is
dropped once it has sent no valid packet for ``CLIENT_IDLE_S``; a client that connected
meanwhile waits in the listen queue and is served next. The real ``sim-robot`` process
is run, and both clients are real sockets on 127.0.0.1.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import threading
import time

import pytest

from sonargrid_cli import arcos
from sonargrid_cli.arcos import PacketReceiver
from sonargrid_cli.robot.transport import CLIENT_IDLE_S, TcpEndpoint

pytestmark = pytest.mark.realtime

#: What a normal client may need on top of the bad one's CLIENT_IDLE_S: its own handshake
#: (SYNC0 is retried every second, as ARIA does) and the server loop's slack.
SLACK_S = 2.0


def start_sim_robot():
    proc = subprocess.Popen([sys.executable, "-m", "sonargrid_cli", "sim-robot", "--tcp", "127.0.0.1:0",
                             "--max-time", "60"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline().strip()
    assert line.startswith("tcp://127.0.0.1:"), (line, proc.stderr.read() if proc.poll() is not None else "")
    return proc, int(line.rsplit(":", 1)[1])


@pytest.fixture
def sim_robot():
    proc, port = start_sim_robot()
    yield port
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def read_packets(sock, receiver, seconds, until_id=None):
    """Packets received within ``seconds`` (or until one with ``until_id``); None if the
    server closed the connection."""
    end, got = time.monotonic() + seconds, []
    while (left := end - time.monotonic()) > 0 and not any(p.id == until_id for p in got):
        sock.settimeout(left)
        try:
            data = sock.recv(4096)
        except socket.timeout:
            break
        except OSError:
            return None
        if not data:
            return None
        got.extend(receiver.data_received(data))
    return got


def handshake(sock, receiver):
    """SYNC0, SYNC1, SYNC2 (each retried once a second, as ARIA does) and OPEN 1: True when open."""
    for n, command in enumerate([arcos.sync0(), arcos.sync1(), arcos.sync2()]):
        for _ in range(3):
            sock.sendall(command)
            got = read_packets(sock, receiver, 1.0, until_id=n)
            if got is None:
                return False
            if any(p.id == n for p in got):
                break
        else:
            return False
    sock.sendall(arcos.encode_command(arcos.Command.OPEN, 1))
    return True


def normal_client(port, deadline_s):
    """Connect (again, if the server closes), sync, open, and read SIPs: seconds until the
    third SIP, or None if none came within ``deadline_s``."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < deadline_s:
        try:
            sock = socket.create_connection(("127.0.0.1", port), timeout=1.0)
        except OSError:
            time.sleep(0.2)
            continue
        receiver = PacketReceiver()
        try:
            if handshake(sock, receiver):
                sips = 0
                while time.monotonic() - t0 < deadline_s:
                    got = read_packets(sock, receiver, 0.3)
                    if got is None:
                        break
                    sips += sum(arcos.is_sip(p) for p in got)
                    sock.sendall(arcos.pulse())
                    if sips >= 3:
                        return time.monotonic() - t0
        except OSError:
            pass
        finally:
            sock.close()
        time.sleep(0.2)
    return None


def silent(sock, stop):
    stop.wait()


def dripping(sock, stop):
    """A byte every 0.7 s: SYNC0's bytes, one at a time, over and over."""
    data, k = arcos.sync0(), 0
    while not stop.wait(0.7):
        try:
            sock.sendall(data[k % len(data):k % len(data) + 1])
        except OSError:
            return
        k += 1


def opens_then_stops_reading(sock, stop):
    """Syncs and opens the robot, then neither reads nor writes (SIPs pile up unread)."""
    assert handshake(sock, PacketReceiver())
    stop.wait()


@pytest.mark.parametrize("bad", [silent, dripping, opens_then_stops_reading])
def test_a_bad_first_client_is_dropped_and_the_next_one_syncs(sim_robot, bad):
    first = socket.create_connection(("127.0.0.1", sim_robot), timeout=2.0)
    stop = threading.Event()
    thread = threading.Thread(target=bad, args=(first, stop), daemon=True)
    thread.start()
    try:
        time.sleep(1.5 if bad is opens_then_stops_reading else 0.3)  # the bad one holds the robot first
        took = normal_client(sim_robot, CLIENT_IDLE_S + SLACK_S + 3.0)
        assert took is not None, f"the second client never synced while a {bad.__name__} client was connected"
        assert took <= CLIENT_IDLE_S + SLACK_S, took
    finally:
        stop.set()
        thread.join(3)
    # the bad client was hung up on: its socket reads EOF (after any SIPs left unread)
    first.settimeout(2.0)
    try:
        while first.recv(65536):
            pass
    except ConnectionResetError:
        pass
    first.close()


def test_a_client_that_stops_reading_never_blocks_a_send():
    """Sends never wait on a client: once its buffers are full, the client is dropped."""
    endpoint = TcpEndpoint("127.0.0.1", 0)
    client = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        client.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        client.connect(("127.0.0.1", endpoint.port))
        deadline = time.monotonic() + 2.0
        while endpoint.poll_connection() != "connected":
            assert time.monotonic() < deadline, "no connection"
            time.sleep(0.01)
        chunk = bytes(50_000)
        t0 = time.monotonic()
        sent = 0
        while endpoint.write(chunk):
            sent += len(chunk)
            assert sent < 100_000_000, "the kernel took 100 MB for a client that reads nothing"
        assert time.monotonic() - t0 < 1.0  # never blocked waiting for the client
        assert endpoint.client is None and endpoint.poll_connection() == "disconnected"
    finally:
        client.close()
        endpoint.close()
