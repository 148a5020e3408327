"""ARCOS framing, checksum and client commands: bytes in, bytes out, no port.

A packet on the wire is ``FA FB COUNT ID data... CK_HI CK_LO`` where ``COUNT``
counts the bytes after itself (ID, data and the two checksum bytes). Client
commands carry at most one argument, tagged ``0x3B`` (positive integer),
``0x1B`` (negative integer, magnitude sent) or ``0x2B`` (length-prefixed
string). See ``/work/shared/spec/arcos.md``.

This module holds both sides: :func:`encode_command` and the named builders for
a client, :func:`decode_command` for a (virtual) robot that must read them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from .errors import DecodeError, FrameError, ParameterError

__all__ = [
    "SYNC_BYTES",
    "MAX_PACKET_BYTES",
    "MAX_COUNT",
    "INT_ARG",
    "NEG_INT_ARG",
    "STR_ARG",
    "HOSTBAUD_CODES",
    "Command",
    "Packet",
    "CommandPacket",
    "checksum",
    "frame",
    "parse_frame",
    "encode_command",
    "decode_command",
    "pulse",
    "sync0",
    "sync1",
    "sync2",
    "enable",
    "seta",
    "setv",
    "seto",
    "move",
    "setrv",
    "vel",
    "head",
    "dhead",
    "config",
    "rvel",
    "setra",
    "sonar",
    "stop",
    "sonar_cycle",
    "hostbaud",
    "e_stop",
    "battery_info",
]
# ``open`` and ``close`` are defined below too but left out of ``__all__`` so a
# star import never hides the builtin ``open``.

#: The two header bytes that start every packet.
SYNC_BYTES = b"\xfa\xfb"
#: The largest packet ARCOS sends or expects, header and checksum included.
MAX_PACKET_BYTES = 200
#: The largest COUNT byte ARIA's receiver accepts.
MAX_COUNT = 255
#: Smallest legal COUNT: the ID byte plus the two checksum bytes.
MIN_COUNT = 3

INT_ARG = 0x3B
NEG_INT_ARG = 0x1B
STR_ARG = 0x2B

_U16_MAX = 0xFFFF

#: HOSTBAUD argument for each baud rate the AmigoBot can switch to.
HOSTBAUD_CODES = {9600: 0, 19200: 1, 38400: 2, 57600: 3, 115200: 4}


class Command(IntEnum):
    """Client command numbers (ARIA ``ArCommands``) that sonargrid uses."""

    PULSE = 0
    SYNC0 = 0
    OPEN = 1
    SYNC1 = 1
    CLOSE = 2
    SYNC2 = 2
    ENABLE = 4
    SETA = 5
    SETV = 6
    SETO = 7
    MOVE = 8
    SETRV = 10
    VEL = 11
    HEAD = 12
    DHEAD = 13
    CONFIG = 18
    RVEL = 21
    SETRA = 23
    SONAR = 28
    STOP = 29
    SONAR_CYCLE = 48
    HOSTBAUD = 50
    ESTOP = 55
    BATTERYINFO = 62


@dataclass(frozen=True)
class Packet:
    """One verified packet: its ID byte and the data between ID and checksum.

    ``bytes(packet)`` gives the frame back, checksum included.
    """

    id: int
    data: bytes = b""

    def __post_init__(self):
        if not 0 <= self.id <= 0xFF:
            raise ParameterError(f"packet id must be a byte, got {self.id!r}")
        object.__setattr__(self, "data", bytes(self.data))

    def to_bytes(self) -> bytes:
        """The packet framed for the wire (same as ``bytes(packet)``)."""
        return frame(self.id, self.data, limit=MAX_COUNT + 3)

    __bytes__ = to_bytes


@dataclass(frozen=True)
class CommandPacket:
    """A client command as the robot reads it.

    ``argument`` is None (no argument), an int (sign from the 0x3B/0x1B tag) or
    bytes (a 0x2B string argument).
    """

    number: int
    argument: int | bytes | None = None


def checksum(payload: bytes) -> int:
    """ARCOS checksum of the bytes from ID to the end of the data.

    Parameters
    ----------
    payload : bytes
        The ID byte followed by the data (``COUNT - 2`` bytes).

    Returns
    -------
    int
        16-bit checksum, sent high byte first.

    Notes
    -----
    Bytes are summed pairwise as big-endian 16-bit words modulo 0x10000; a
    leftover odd byte is XORed into the low byte (ARIA
    ``ArRobotPacket::calcCheckSum``).

    Examples
    --------
    >>> hex(checksum(bytes([0x01, 0x3B, 0x01, 0x00])))
    '0x23b'
    >>> hex(checksum(bytes([0x1D])))
    '0x1d'
    """
    payload = bytes(payload)
    n_even = len(payload) - len(payload) % 2
    total = sum(int.from_bytes(payload[i:i + 2], "big") for i in range(0, n_even, 2)) & 0xFFFF
    if len(payload) % 2:
        total ^= payload[-1]
    return total


def frame(packet_id: int, data: bytes = b"", *, limit: int = MAX_PACKET_BYTES) -> bytes:
    """Frame ``packet_id`` and ``data`` as ``FA FB COUNT ID data CK_HI CK_LO``.

    Parameters
    ----------
    packet_id : int
        The ID byte (a command number client to server, a packet type server
        to client).
    data : bytes, optional
        Everything between the ID and the checksum.
    limit : int, optional
        Longest frame allowed, header and checksum included (200 by default,
        the ARCOS maximum; at most 258, where COUNT reaches 255).

    Returns
    -------
    bytes
        The complete frame.

    Examples
    --------
    >>> frame(0x1D).hex(" ")
    'fa fb 03 1d 00 1d'
    """
    if not 0 <= packet_id <= 0xFF:
        raise ParameterError(f"packet id must be a byte, got {packet_id!r}")
    data = bytes(data)
    payload = bytes([packet_id]) + data
    count = len(payload) + 2
    if count > MAX_COUNT or count + 3 > limit:
        raise ParameterError(
            f"packet of {count + 3} bytes is longer than the {min(limit, MAX_COUNT + 3)}-byte limit"
        )
    ck = checksum(payload)
    return SYNC_BYTES + bytes([count]) + payload + bytes([ck >> 8, ck & 0xFF])


def parse_frame(raw: bytes) -> Packet:
    """Check one complete frame and return its :class:`Packet`.

    Parameters
    ----------
    raw : bytes
        Exactly one frame, header to checksum.

    Returns
    -------
    Packet

    Raises
    ------
    FrameError
        Wrong header, a COUNT that does not match the length, or a bad checksum.
    """
    raw = bytes(raw)
    if len(raw) < MIN_COUNT + 3 or raw[:2] != SYNC_BYTES:
        raise FrameError(f"not an ARCOS frame: {raw[:8].hex(' ')}")
    count = raw[2]
    if count < MIN_COUNT or count + 3 != len(raw):
        raise FrameError(f"COUNT {count} does not match a frame of {len(raw)} bytes")
    payload = raw[3:-2]
    want = (raw[-2] << 8) | raw[-1]
    got = checksum(payload)
    if want != got:
        raise FrameError(f"bad checksum: frame says {want:#06x}, bytes give {got:#06x}")
    return Packet(payload[0], payload[1:])


def as_packet(packet: Packet | bytes) -> Packet:
    """``packet`` itself, or the :class:`Packet` of a frame (checked by :func:`parse_frame`)."""
    return packet if isinstance(packet, Packet) else parse_frame(packet)


def _as_int(value, what: str) -> int:
    """An integer argument; floats are rounded as ARIA's ``roundShort`` does."""
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ParameterError(f"{what} must be finite, got {value!r}")
        return int(round(value))
    try:
        return int(value.__index__())
    except (AttributeError, TypeError):
        raise ParameterError(f"{what} must be an integer, got {value!r}") from None


def _encode_argument(arg) -> bytes:
    if arg is None:
        return b""
    if isinstance(arg, (str, bytes, bytearray)):
        raw = arg.encode("latin-1") if isinstance(arg, str) else bytes(arg)
        if len(raw) > 0xFF:
            raise ParameterError(f"string argument of {len(raw)} bytes is longer than 255")
        return bytes([STR_ARG, len(raw)]) + raw
    value = _as_int(arg, "command argument")
    if abs(value) > _U16_MAX:
        raise ParameterError(f"integer argument {value} does not fit in 16 bits")
    tag = INT_ARG if value >= 0 else NEG_INT_ARG
    mag = abs(value)
    return bytes([tag, mag & 0xFF, mag >> 8])


def encode_command(number: int, arg: int | str | bytes | None = None) -> bytes:
    """Frame a client command with an optional argument.

    Parameters
    ----------
    number : int or Command
        Command number, 0..255.
    arg : int, str, bytes or None, optional
        None sends no argument; an int is sent as 0x3B (>= 0) or 0x1B (< 0)
        with its magnitude as u16 LE; a str/bytes is sent as 0x2B, length
        byte, characters (latin-1).

    Returns
    -------
    bytes
        The complete frame.

    Examples
    --------
    >>> encode_command(Command.VEL, -100).hex(" ")
    'fa fb 06 0b 1b 64 00 6f 1b'
    """
    number = _as_int(number, "command number")
    return frame(number, _encode_argument(arg))


def decode_command(packet: Packet | bytes) -> CommandPacket:
    """Read a client command as the robot does.

    Parameters
    ----------
    packet : Packet or bytes
        A verified packet, or one complete frame (checked first).

    Returns
    -------
    CommandPacket
        The command number and its argument (None, int or bytes).

    Raises
    ------
    FrameError
        ``packet`` is bytes that are not a valid frame.
    DecodeError
        The argument is malformed (unknown tag, too few bytes, bytes left over).
    """
    packet = as_packet(packet)
    data = packet.data
    if not data:
        return CommandPacket(packet.id, None)
    tag = data[0]
    if tag in (INT_ARG, NEG_INT_ARG):
        if len(data) != 3:
            raise DecodeError(
                f"command {packet.id}: an integer argument needs 2 bytes, got {len(data) - 1}"
            )
        mag = data[1] | (data[2] << 8)
        return CommandPacket(packet.id, mag if tag == INT_ARG else -mag)
    if tag == STR_ARG:
        if len(data) < 2 or len(data) != 2 + data[1]:
            raise DecodeError(f"command {packet.id}: string argument length does not match")
        return CommandPacket(packet.id, bytes(data[2:]))
    raise DecodeError(f"command {packet.id}: unknown argument tag {tag:#04x}")


# --- named builders -------------------------------------------------------------


def pulse() -> bytes:
    """PULSE (0): keep-alive, sent whenever no command went out for 500 ms."""
    return encode_command(Command.PULSE)


def sync0() -> bytes:
    """SYNC0 (0): first step of the connection handshake."""
    return encode_command(Command.SYNC0)


def sync1() -> bytes:
    """SYNC1 (1): second step of the handshake."""
    return encode_command(Command.SYNC1)


def sync2() -> bytes:
    """SYNC2 (2): third step; the robot answers with its name, class, subclass."""
    return encode_command(Command.SYNC2)


def open(arg: int | None = 1) -> bytes:  # noqa: A001 - the ARCOS name
    """OPEN (1): start the servers (SIPs every 100 ms). ARIA sends OPEN 1."""
    return encode_command(Command.OPEN, arg)


def close(arg: int | None = 1) -> bytes:
    """CLOSE (2): stop the servers and disconnect. ARIA sends CLOSE 1."""
    return encode_command(Command.CLOSE, arg)


def enable(on: bool | int = True) -> bytes:
    """ENABLE (4): motors on (1) or off (0)."""
    return encode_command(Command.ENABLE, _as_int(on, "enable"))


def seta(accel_mm_s2: int) -> bytes:
    """SETA (5): translational acceleration (> 0) or deceleration (< 0), mm/s^2."""
    return encode_command(Command.SETA, accel_mm_s2)


def setv(max_mm_s: int) -> bytes:
    """SETV (6): maximum translational velocity, mm/s."""
    return encode_command(Command.SETV, max_mm_s)


def seto() -> bytes:
    """SETO (7): reset the robot's odometry to 0, 0, 0."""
    return encode_command(Command.SETO)


def move(distance_mm: int) -> bytes:
    """MOVE (8): drive a distance, mm (negative backwards)."""
    return encode_command(Command.MOVE, distance_mm)


def setrv(max_deg_s: int) -> bytes:
    """SETRV (10): maximum rotational velocity, deg/s."""
    return encode_command(Command.SETRV, max_deg_s)


def vel(mm_s: int) -> bytes:
    """VEL (11): translational velocity, mm/s (negative backwards)."""
    return encode_command(Command.VEL, mm_s)


def head(deg: int) -> bytes:
    """HEAD (12): turn to an absolute heading, degrees."""
    return encode_command(Command.HEAD, deg)


def dhead(deg: int) -> bytes:
    """DHEAD (13): turn by a relative heading, degrees (positive CCW)."""
    return encode_command(Command.DHEAD, deg)


def config(arg: int = 1) -> bytes:
    """CONFIG (18): ask for a CONFIGpac (0x20). ARIA sends CONFIG 1."""
    return encode_command(Command.CONFIG, arg)


def rvel(deg_s: int) -> bytes:
    """RVEL (21): rotational velocity, deg/s (positive CCW)."""
    return encode_command(Command.RVEL, deg_s)


def setra(accel_deg_s2: int) -> bytes:
    """SETRA (23): rotational acceleration (> 0) or deceleration (< 0), deg/s^2."""
    return encode_command(Command.SETRA, accel_deg_s2)


def sonar(on: bool | int = True) -> bytes:
    """SONAR (28): sonar on (1) or off (0); not on by default."""
    return encode_command(Command.SONAR, _as_int(on, "sonar"))


def stop() -> bytes:
    """STOP (29): stop; the motors stay enabled."""
    return encode_command(Command.STOP)


def sonar_cycle(ms: int) -> bytes:
    """SONAR_CYCLE (48): milliseconds per transducer."""
    return encode_command(Command.SONAR_CYCLE, ms)


def hostbaud(rate: int) -> bytes:
    """HOSTBAUD (50): switch the host port's speed.

    ``rate`` is a baud rate (9600 ... 115200) or its code 0..4. The robot
    obeys only when its CONFIGpac's autobaud byte is 2.
    """
    rate = _as_int(rate, "baud rate")
    if rate in HOSTBAUD_CODES:
        code = HOSTBAUD_CODES[rate]
    elif rate in HOSTBAUD_CODES.values():
        code = rate
    else:
        raise ParameterError(
            f"unsupported baud rate {rate} (use one of {sorted(HOSTBAUD_CODES)} or 0..4)"
        )
    return encode_command(Command.HOSTBAUD, code)


def e_stop() -> bytes:
    """ESTOP (55): emergency stop."""
    return encode_command(Command.ESTOP)


def battery_info(arg: int = 1) -> bytes:
    """BATTERYINFO (62): what stock ARIA sends after connecting (a robot may ignore it)."""
    return encode_command(Command.BATTERYINFO, arg)
