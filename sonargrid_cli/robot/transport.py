"""Where the virtual robot's bytes go: a pseudo-terminal or a TCP listener, and the loop.

The loop (:func:`serve`) owns all I/O: it waits on the endpoint, feeds what arrives
to the :class:`~.server.VirtualAmigo`, lets robot time follow the clock, passes each
outgoing packet through the :class:`~.faults.FaultInjector` and reports every packet
that went out intact (for the truth log).

One bad TCP client never holds the robot: a client that has sent no valid packet for
:data:`CLIENT_IDLE_S` (silent, dripping bytes slower than the 100 ms gap limit, or gone
quiet after OPEN) is hung up on, and a send the client's buffers cannot take drops the
client at once (sends never wait). Clients that connect meanwhile wait in the listen
queue and are served in turn.
"""

from __future__ import annotations

import errno
import os
import select
import socket
import time
import tty

from ..errors import SonargridError
from .faults import INTACT, FaultInjector

__all__ = ["PtyEndpoint", "TcpEndpoint", "serve", "parse_hostport", "CLIENT_IDLE_S", "LISTEN_BACKLOG"]

#: A TCP client that sends no valid packet for this long is hung up on, so the next one
#: can be served. ARIA pulses every 0.5 s, record every 0.5 s and soar every 1 s; the
#: robot's own watchdog stops the motion after 2 s.
CLIENT_IDLE_S = 4.0
#: Clients that may wait in the listen queue while another one is served.
LISTEN_BACKLOG = 8


def parse_hostport(text: str, default_port: int = 8101) -> tuple[str, int]:
    """``HOST:PORT``, ``HOST`` or ``:PORT`` -> (host, port)."""
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = text, str(default_port)
    host = host or "127.0.0.1"
    try:
        port_n = int(port)
    except ValueError:
        raise SonargridError(f"--tcp: {port!r} is not a port number") from None
    if not 0 <= port_n <= 65535:
        raise SonargridError(f"--tcp: port {port_n} is out of range")
    return host, port_n


class PtyEndpoint:
    """A pseudo-terminal in raw mode; clients open :attr:`path` like a serial port.

    The endpoint keeps the slave side open itself, so a client that closes and
    reopens the port (as serial clients do when they reconnect) never leaves the
    master side hung up. Writes never block: bytes the pty cannot take are dropped,
    as bytes sent to an unplugged cable are.
    """

    kind = "pty"

    def __init__(self):
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)
        tty.setraw(self.master)
        os.set_blocking(self.master, False)
        self.path = os.ttyname(self._slave)

    @property
    def address(self) -> str:
        return self.path

    def wait(self, timeout: float) -> None:
        select.select([self.master], [], [], max(0.0, timeout))

    def poll_connection(self) -> str | None:
        return None  # a pty has no connection events

    def read(self) -> bytes:
        try:
            return os.read(self.master, 4096)
        except BlockingIOError:
            return b""
        except OSError as exc:
            if exc.errno == errno.EIO:
                return b""
            raise

    def write(self, data: bytes) -> bool:
        try:
            return os.write(self.master, data) == len(data)
        except (BlockingIOError, OSError):
            return False

    def hang_up(self) -> None:
        """Nothing to hang up on a pty: silence is enough."""

    def pause(self, until: float) -> None:
        pass

    def close(self) -> None:
        for fd in (self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass


class TcpEndpoint:
    """A TCP listener that serves one client at a time, as MobileSim does.

    While a client is served, the next ones wait in the listen queue (up to
    :data:`LISTEN_BACKLOG`) and are accepted, in order, when it leaves or is dropped.
    Sends never block: a client whose buffers are full (it stopped reading) is dropped.

    Parameters
    ----------
    host, port : str, int
        Where to listen; port 0 picks a free port (see :attr:`address`).

    Attributes
    ----------
    drop_reason : str or None
        Why the last client was dropped by the endpoint itself (None: it left).
    """

    kind = "tcp"

    def __init__(self, host: str = "127.0.0.1", port: int = 8101):
        self.host = host
        self.listener = None
        self.client: socket.socket | None = None
        self._events: list[str] = []
        self._paused_until = None
        self.drop_reason: str | None = None
        self._listen(port)
        self.port = self.listener.getsockname()[1]

    def _listen(self, port: int) -> None:
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((self.host, port))
        except OSError as exc:
            s.close()
            raise SonargridError(f"cannot listen on {self.host}:{port}: {exc.strerror}") from None
        s.listen(LISTEN_BACKLOG)
        s.setblocking(False)
        self.listener = s

    @property
    def address(self) -> str:
        return f"{self.host}:{self.port}"

    def wait(self, timeout: float) -> None:
        # the listener only while no client is served: a waiting client would wake the loop at once
        fds = [self.client] if self.client is not None else [s for s in (self.listener,) if s is not None]
        if fds:
            select.select(fds, [], [], max(0.0, timeout))
        else:
            time.sleep(max(0.0, timeout))

    def poll_connection(self) -> str | None:
        """"connected", "disconnected" or None, after accepting or losing a client."""
        if self._events:
            return self._events.pop(0)
        if self._paused_until is not None and time.monotonic() >= self._paused_until:
            self._paused_until = None
            self._listen(self.port)
        if self.listener is not None and self.client is None:
            try:
                conn, _ = self.listener.accept()
            except (BlockingIOError, OSError):
                conn = None
            if conn is not None:
                self.client = self._setup(conn)
                self.drop_reason = None
                return "connected"
        return None

    @staticmethod
    def _setup(conn):
        conn.setblocking(False)
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return conn

    def read(self) -> bytes:
        if self.client is None:
            return b""
        try:
            data = self.client.recv(4096)
        except BlockingIOError:
            return b""
        except OSError:
            data = b""
        if not data:
            self._drop()
            self._events.append("disconnected")
        return data

    def write(self, data: bytes) -> bool:
        if self.client is None:
            return False
        try:
            sent = self.client.send(data)
        except BlockingIOError:
            sent = 0
        except OSError:
            self._drop()
            self._events.append("disconnected")
            return False
        if sent < len(data):  # its buffers are full: it stopped reading; never wait for it
            self.hang_up(f"it stopped reading ({len(data) - sent} bytes would not go out)")
            return False
        return True

    def _drop(self) -> None:
        if self.client is not None:
            try:
                self.client.close()
            except OSError:
                pass
            self.client = None

    def hang_up(self, reason: str | None = None) -> None:
        """Close the client's connection (the disconnect fault, or ``reason`` for dropping it)."""
        if self.client is not None:
            self._drop()
            self.drop_reason = reason
            self._events.append("disconnected")

    def pause(self, seconds: float) -> None:
        """Stop listening for ``seconds``: clients are refused, as when the robot is away."""
        if self.listener is not None:
            self.listener.close()
            self.listener = None
        self._paused_until = time.monotonic() + seconds

    def close(self) -> None:
        self._drop()
        if self.listener is not None:
            self.listener.close()
            self.listener = None


def serve(robot, endpoint, injector: FaultInjector, *, on_sent=None, should_stop=lambda: False,
          clock=time.monotonic, on_event=None, max_time_s: float | None = None) -> None:
    """Run ``robot`` on ``endpoint`` in real time until ``should_stop()``.

    Parameters
    ----------
    robot : VirtualAmigo
    endpoint : PtyEndpoint or TcpEndpoint
    injector : FaultInjector
    on_sent : callable(Outgoing, now), optional
        Called for every packet that went out intact.
    should_stop : callable() -> bool
    on_event : callable(str), optional
        Told about connections, OPEN/CLOSE and faults (for a status line).
    max_time_s : float, optional
        Stop after this much robot time.
    """
    t0 = clock()
    connected_at = 0.0
    opens = robot.opens
    state = robot.state
    silent = False
    tell = on_event or (lambda message: None)
    while not should_stop():
        now = clock() - t0
        if max_time_s is not None and now >= max_time_s:
            break
        endpoint.wait(min(0.01, max(0.0, robot.next_event_s - now)))
        now = clock() - t0
        event = endpoint.poll_connection()
        while event is not None:
            if event == "connected":
                robot.connection_made(now)
                connected_at = now
                tell("client connected")
            else:
                robot.connection_lost(now)
                reason = getattr(endpoint, "drop_reason", None)
                tell(f"client dropped: {reason}" if reason else "client disconnected")
            event = endpoint.poll_connection()
        out = robot.advance(now)
        data = endpoint.read()
        if injector.silent(now):
            if not silent:
                silent = True
                tell(f"fault: link silent for {injector.spec.silence:g} s")
                if endpoint.kind == "tcp":
                    endpoint.hang_up()
                    endpoint.pause(injector.spec.silence)
            data = b""  # unplugged: nothing gets through either way
        elif silent:
            silent = False
            tell("fault: link back")
        if data:
            out.extend(robot.data_received(data, now))
        if (endpoint.kind == "tcp" and endpoint.client is not None
                and now - max(connected_at, robot.last_packet_t) > CLIENT_IDLE_S):
            endpoint.hang_up(f"no valid packet for {CLIENT_IDLE_S:g} s")
        if robot.opens != opens:
            opens = robot.opens
            injector.link_opened(now)
        if robot.state != state:
            state = robot.state
            tell(f"robot {state}")
        for packet in out:
            wire, kind = injector.apply(packet.data, now)
            if wire is None:
                continue
            if endpoint.write(wire) and kind == INTACT and on_sent is not None:
                on_sent(packet, now)
