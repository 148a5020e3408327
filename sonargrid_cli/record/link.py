"""The client side of the ARCOS link: opening a port, and the handshake as a state machine.

:func:`open_port` opens anything :func:`serial.serial_for_url` opens (``/dev/ttyUSB0``,
``COM3``, ``/dev/pts/N``, ``socket://HOST:8101``, ``loop://``) and turns every
failure into a :class:`PortError` with one clear line. :class:`Handshake` is the
connection sequence ARIA follows (``arcos.md``, "Connection"), fed packets and time,
returning the bytes to send; it never touches the port.
"""

from __future__ import annotations

import errno
from urllib.parse import parse_qs, urlsplit

from .. import arcos
from ..errors import SonargridError

__all__ = ["PortError", "LinkLost", "open_port", "check_socket_url", "Handshake", "STEP_TIMEOUT_S"]

#: How long the client waits for each handshake reply.
STEP_TIMEOUT_S = 1.0


class PortError(SonargridError):
    """The port cannot be opened (missing, busy, no permission, refused)."""


class LinkLost(Exception):
    """Reading or writing the open port failed (cable pulled, socket closed)."""


_REASONS = {
    errno.ENOENT: "no such port",
    errno.ENODEV: "no such device",
    errno.ENXIO: "no such device",
    errno.EACCES: "permission denied (is your user in the 'dialout' group?)",
    errno.EPERM: "permission denied (is your user in the 'dialout' group?)",
    errno.EBUSY: "the port is busy (another program has it open)",
    errno.EAGAIN: "the port is busy (another program has it open)",
}


def _reason(exc: Exception) -> str:
    code = getattr(exc, "errno", None)
    if code in _REASONS:
        return _REASONS[code]
    text = str(exc)
    if "Connection refused" in text:
        return "connection refused (is the robot, MobileSim or sonargrid sim-robot listening there?)"
    if "exclusively lock" in text:
        return "the port is busy (another program has it open)"
    if "Name or service not known" in text or "nodename nor servname" in text:
        return "unknown host"
    # pyserial's text repeats the port name ("could not open port X: [Errno 5] ..."): drop that part
    head, sep, tail = text.partition(": ")
    if sep and "port" in head.lower():
        text = tail
    return text.strip() or type(exc).__name__


def check_socket_url(port: str) -> None:
    """Refuse a malformed ``socket://HOST:PORT`` before pyserial does, with the reason.

    pyserial's own message for ``socket://127.0.0.1:99999`` is a usage string whose tail
    reads ``'debug|info|warning|error'``; this says the port is out of range.
    """
    if not port.lower().startswith("socket://"):
        return
    parts = urlsplit(port)
    try:
        number = parts.port
    except ValueError:
        _, _, text = parts.netloc.rpartition(":")
        digits = text.lstrip("-+")
        if digits.isdigit():
            raise PortError(f"cannot open {port}: port {text} is out of range (1-65535)") from None
        raise PortError(f"cannot open {port}: port {text!r} is not a number (expected socket://HOST:PORT)") from None
    if number is None:
        raise PortError(f"cannot open {port}: no port number (expected socket://HOST:PORT)")
    if not 1 <= number <= 65535:
        raise PortError(f"cannot open {port}: port {number} is out of range (1-65535)")
    if not parts.hostname:
        raise PortError(f"cannot open {port}: no host (expected socket://HOST:PORT)")
    options = parse_qs(parts.query, keep_blank_values=True)
    levels = ("debug", "info", "warning", "error")
    if (parts.query and not options) or set(options) - {"logging"} \
            or any(v not in levels for v in options.get("logging", [])):
        raise PortError(f"cannot open {port}: bad option {parts.query!r} "
                        "(socket:// takes only ?logging=debug|info|warning|error)")
    if parts.path not in ("", "/"):
        raise PortError(f"cannot open {port}: unexpected path {parts.path!r} (expected socket://HOST:PORT)")


def open_port(port: str, baud: int = 9600, timeout: float = 0.05, opener=None):
    """Open ``port`` raw 8N1 at ``baud``, exclusively where the OS supports it.

    Parameters
    ----------
    port : str
        A device path or a pyserial URL.
    baud : int
    timeout : float
        Read timeout, seconds (the recording loop polls).
    opener : callable, optional
        ``serial.serial_for_url`` or a stand-in (tests).

    Raises
    ------
    PortError
        One line naming the port and the reason.
    """
    import serial

    opener = opener or serial.serial_for_url
    check_socket_url(port)
    try:
        return opener(port, baudrate=baud, bytesize=8, parity="N", stopbits=1, timeout=timeout,
                      write_timeout=1.0, xonxoff=False, rtscts=False, exclusive=True)
    except ValueError as exc:
        raise PortError(f"cannot open {port}: {exc}") from None
    except (serial.SerialException, OSError) as exc:
        raise PortError(f"cannot open {port}: {_reason(exc)}") from None


class Handshake:
    """SYNC0, SYNC1, SYNC2 in turn, 1 s for each reply; then the caller sends OPEN.

    A reply with the wrong number restarts at SYNC0; a SIP means the robot is
    already open, so CLOSE is sent and the handshake starts again a moment later.

    Parameters
    ----------
    max_timeouts : int
        Give up (:attr:`failed`) after this many unanswered steps.

    Attributes
    ----------
    done : bool
        The SYNC2 reply arrived (:attr:`reply`).
    failed : bool
    """

    def __init__(self, max_timeouts: int = 4):
        self.max_timeouts = max_timeouts
        self.step = 0
        self.sent_at = 0.0
        self.timeouts = 0
        self.reply = None
        self.done = False
        self.failed = False
        self.closes_sent = 0
        self._resync_at: float | None = None
        self._closing_until = -1.0

    _SYNC = (arcos.sync0, arcos.sync1, arcos.sync2)

    def start(self, now: float) -> list[bytes]:
        self.step, self.sent_at = 0, now
        return [arcos.sync0()]

    def on_packet(self, packet, now: float) -> list[bytes]:
        if self.done or self.failed:
            return []
        if arcos.is_sip(packet):
            if now < self._closing_until:
                return []  # SIPs still in flight after our CLOSE
            self.closes_sent += 1
            self._closing_until = now + 0.5
            self._resync_at = now + 0.2
            self.step = 0
            return [arcos.close()]
        if self._resync_at is not None:
            return []
        if packet.id == self.step:
            if self.step == 2:
                self.reply = arcos.decode_sync2_reply(packet)
                self.done = True
                return []
            self.step += 1
            self.sent_at = now
            return [self._SYNC[self.step]()]
        if packet.id in (0, 1, 2):  # the wrong step: start over
            return self.start(now)
        return []  # other packets (a late CONFIGpac...) are not handshake replies

    def tick(self, now: float) -> list[bytes]:
        if self.done or self.failed:
            return []
        if self._resync_at is not None:
            if now >= self._resync_at:
                self._resync_at = None
                return self.start(now)
            return []
        if now - self.sent_at >= STEP_TIMEOUT_S:
            self.timeouts += 1
            if self.timeouts >= self.max_timeouts:
                self.failed = True
                return []
            return self.start(now)
        return []
