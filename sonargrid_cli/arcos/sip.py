"""Server packets: the SYNC2 reply, the standard SIP (0x32/0x33) and the CONFIGpac (0x20).

Decoders read what a robot sends; encoders build the same bytes for a virtual
robot. Decoded values stay in the robot's raw units (the conversion factors
differ between ``amigo`` and ``amigo-sh``); helpers convert them with the
factors of a robot profile.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, make_dataclass

from .errors import DecodeError, ParameterError
from .packet import MAX_PACKET_BYTES, Packet, as_packet, frame

__all__ = [
    "SIP_STOPPED",
    "SIP_MOVING",
    "SYNC2_ID",
    "CONFIG_ID",
    "SonarReading",
    "Sync2Reply",
    "Sip",
    "ConfigPacket",
    "decode_sync2_reply",
    "encode_sync2_reply",
    "decode_sip",
    "encode_sip",
    "is_sip",
    "decode_config",
    "encode_config",
]

SIP_STOPPED = 0x32
SIP_MOVING = 0x33
SYNC2_ID = 0x02
CONFIG_ID = 0x20

# struct codes of the field kinds used in the layouts below (all little-endian)
_KINDS = {"u8": "<B", "i8": "<b", "u16": "<H", "i16": "<h", "u32": "<I"}


def _pack(kind: str, value: int, name: str) -> bytes:
    try:
        return struct.pack(_KINDS[kind], value)
    except struct.error:
        raise ParameterError(f"{name}={value!r} does not fit in {kind}") from None


def _read_cstr(data: bytes, pos: int) -> tuple[str, int, bool]:
    """A NUL-terminated string at ``pos``: (text, next position, was terminated)."""
    end = data.find(b"\x00", pos)
    if end < 0:
        return data[pos:].decode("latin-1"), len(data), False
    return data[pos:end].decode("latin-1"), end + 1, True


def _cstr(text: str, name: str) -> bytes:
    raw = text.encode("latin-1") if isinstance(text, str) else bytes(text)
    if b"\x00" in raw:
        raise ParameterError(f"{name} must not contain NUL")
    return raw + b"\x00"


def _read_fields(data: bytes, pos: int, layout) -> tuple[dict, int]:
    """The fields of ``layout`` read in order from ``pos`` while they are whole (a string with
    its NUL): ({name: value}, the position after the last one read)."""
    values = {}
    for name, kind in layout:
        if kind == "str":
            text, new_pos, terminated = _read_cstr(data, pos)
            if not terminated:
                break
            values[name], pos = text, new_pos
            continue
        st = struct.Struct(_KINDS[kind])
        if len(data) - pos < st.size:
            break
        (values[name],) = st.unpack_from(data, pos)
        pos += st.size
    return values, pos


def _write_fields(obj, layout, what: str) -> bytes:
    """The fields of ``layout`` packed in order up to the last one of ``obj`` that is not None;
    a None before it is a ParameterError."""
    present = [getattr(obj, name) is not None for name, _ in layout]
    n = max((i + 1 for i, p in enumerate(present) if p), default=0)
    if not all(present[:n]):
        gap = next(name for (name, _), p in zip(layout, present) if not p)
        raise ParameterError(f"{what} {gap} is None but a later field is set")
    parts = []
    for name, kind in layout[:n]:
        value = getattr(obj, name)
        parts.append(_cstr(value, name) if kind == "str" else _pack(kind, value, name))
    return b"".join(parts)


# --- SYNC2 reply ------------------------------------------------------------------


@dataclass(frozen=True)
class Sync2Reply:
    """The robot's answer to SYNC2: its name, class and subclass.

    The subclass (``amigo``, ``amigo-sh``) chooses the robot's parameters.
    """

    name: str
    robot_class: str
    subclass: str


def decode_sync2_reply(packet: Packet | bytes) -> Sync2Reply:
    """Read the three NUL-terminated strings of a SYNC2 reply (ID 2).

    Missing strings (a short reply) come back empty, as ARIA reads them.

    Parameters
    ----------
    packet : Packet or bytes
        The verified packet or its frame.

    Returns
    -------
    Sync2Reply

    Raises
    ------
    DecodeError
        The packet ID is not 2.
    """
    packet = as_packet(packet)
    if packet.id != SYNC2_ID:
        raise DecodeError(f"a SYNC2 reply has ID 2, got {packet.id:#04x}")
    data, pos, out = packet.data, 0, []
    for _ in range(3):
        text, pos, _ = _read_cstr(data, pos)
        out.append(text)
    return Sync2Reply(*out)


def encode_sync2_reply(name: str, robot_class: str, subclass: str) -> bytes:
    """Frame a SYNC2 reply, e.g. MobileSim's ``MobileSim\\0Pioneer\\0amigo\\0``."""
    data = (
        _cstr(name, "name") + _cstr(robot_class, "robot_class") + _cstr(subclass, "subclass")
    )
    return frame(SYNC2_ID, data)


# --- standard SIP -----------------------------------------------------------------


@dataclass(frozen=True)
class SonarReading:
    """One new sonar reading in a SIP: transducer number and range in raw units."""

    number: int
    range: int

    def range_mm(self, range_conv: float = 1.0) -> float:
        """Range in mm (``RangeConvFactor`` is 1.0 on both AmigoBots)."""
        return self.range * range_conv


# The optional tail after the sonar block, in ARIA's order
# (ArRobot::processMotorPacket; MobileSim writes the same). Each field is read
# only if all its bytes are present.
_SIP_TAIL = (
    ("grip_state", "u8"),
    ("anport", "u8"),
    ("analog", "u8"),
    ("digin", "u8"),
    ("digout", "u8"),
    ("battery_x10", "u16"),
    ("charge_state", "u8"),
    ("rot_vel", "i16"),
    ("fault_flags", "u16"),
    ("lat_vel", "i16"),
    ("temperature", "i8"),
    ("state_of_charge", "u8"),
    ("uc_time_us", "u32"),
    ("flags3", "u32"),
)

_SIP_HEAD = struct.Struct("<HHhhhBHhHBB")  # x, y, th, lvel, rvel, battery, stall, control, flags, compass, count


def _bit(word: str, mask: int) -> property:
    """A property: whether the ``mask`` bit of the raw word ``word`` is set."""
    return property(lambda self: bool(getattr(self, word) & mask))


@dataclass(frozen=True)
class Sip:
    """A standard server information packet, in raw robot units.

    Attributes
    ----------
    moving : bool
        Type 0x33 (moving) rather than 0x32 (stopped).
    x, y : int
        Position, 15 bits (0..32767) as decoded (ARIA ignores bit 15). The
        encoder also accepts negative values; it writes the 15-bit value
        sign-extended to 16 bits, as a robot's signed counter reads
        (y = -50 or 0x7FCE both go out as ``CE FF``).
    th : int
        Heading, 4096 units per turn.
    left_vel, right_vel : int
        Wheel velocities (x VelConvFactor -> mm/s).
    battery : int
        Battery in 0.1 V.
    stall_and_bumps, control, flags : int
        Raw words; see the properties for their bits.
    compass : int
        Compass in 2-degree units.
    sonars : tuple of SonarReading
        Readings new since the last SIP.
    grip_state ... flags3 : int or None
        The optional tail, None where the packet ended before the field.
    extra : bytes
        Bytes after the last field read (unknown fields, or a partial one).
    """

    moving: bool = False
    x: int = 0
    y: int = 0
    th: int = 0
    left_vel: int = 0
    right_vel: int = 0
    battery: int = 0
    stall_and_bumps: int = 0
    control: int = 0
    flags: int = 0
    compass: int = 0
    sonars: tuple[SonarReading, ...] = ()
    grip_state: int | None = None
    anport: int | None = None
    analog: int | None = None
    digin: int | None = None
    digout: int | None = None
    battery_x10: int | None = None
    charge_state: int | None = None
    rot_vel: int | None = None
    fault_flags: int | None = None
    lat_vel: int | None = None
    temperature: int | None = None
    state_of_charge: int | None = None
    uc_time_us: int | None = None
    flags3: int | None = None
    extra: bytes = b""

    def __post_init__(self):
        object.__setattr__(
            self, "sonars", tuple(s if isinstance(s, SonarReading) else SonarReading(*s) for s in self.sonars)
        )
        object.__setattr__(self, "extra", bytes(self.extra))

    # bits and conversions that do not depend on the robot
    @property
    def packet_type(self) -> int:
        """0x33 when moving, 0x32 when stopped."""
        return SIP_MOVING if self.moving else SIP_STOPPED

    @property
    def battery_volts(self) -> float:
        return self.battery / 10.0

    motors_enabled = _bit("flags", 0x01)
    estop = _bit("flags", 0x20)
    left_stall = _bit("stall_and_bumps", 0x0001)
    right_stall = _bit("stall_and_bumps", 0x0100)

    @property
    def sonar_arrays(self) -> int:
        """FLAGS bits 1-4: which sonar arrays are on (bit 0 of the result = array 1)."""
        return (self.flags >> 1) & 0x0F

    @property
    def sonar_enabled(self) -> bool:
        return self.sonar_arrays != 0

    @property
    def rear_bumpers(self) -> int:
        """Bits 1-7 of STALLANDBUMPS, shifted down (bit 0 = first rear bumper)."""
        return (self.stall_and_bumps >> 1) & 0x7F

    @property
    def front_bumpers(self) -> int:
        """Bits 9-15 of STALLANDBUMPS, shifted down."""
        return (self.stall_and_bumps >> 9) & 0x7F

    @property
    def compass_deg(self) -> int:
        return 2 * self.compass

    @property
    def rot_vel_deg_s(self) -> float | None:
        """ROTVEL from the tail in deg/s (it is sent in 0.1 deg/s), if present."""
        return None if self.rot_vel is None else self.rot_vel / 10.0

    @property
    def x_signed(self) -> int:
        """x read as a signed 15-bit number (0x7FCE -> -50)."""
        return _signed15(self.x)

    @property
    def y_signed(self) -> int:
        """y read as a signed 15-bit number."""
        return _signed15(self.y)

    def wheel_velocities_mm_s(self, vel_conv: float) -> tuple[float, float]:
        """(left, right) wheel velocities in mm/s with the robot's VelConvFactor."""
        return self.left_vel * vel_conv, self.right_vel * vel_conv

    def sonar_ranges_mm(self, range_conv: float = 1.0) -> dict[int, float]:
        """New readings as {sonar number: range in mm}; a later reading of the same sonar wins."""
        return {s.number: s.range * range_conv for s in self.sonars}


def _signed15(v: int) -> int:
    v &= 0x7FFF
    return v - 0x8000 if v >= 0x4000 else v


def is_sip(packet: Packet) -> bool:
    """True for a standard SIP (ID 0x32 or 0x33)."""
    return packet.id in (SIP_STOPPED, SIP_MOVING)


def decode_sip(packet: Packet | bytes) -> Sip:
    """Decode a standard SIP.

    Parameters
    ----------
    packet : Packet or bytes
        The verified packet or its frame.

    Returns
    -------
    Sip
        Every field of the fixed part and the sonar block; the optional tail
        fields that are present (others None); unread bytes in ``extra``.

    Raises
    ------
    DecodeError
        Not a SIP, or shorter than the fixed part and sonar block it announces.

    Notes
    -----
    x and y are masked to 15 bits as ARIA does; integrate them as deltas
    (:class:`~sonargrid_cli.arcos.odometry.OdometryIntegrator`).
    """
    packet = as_packet(packet)
    if not is_sip(packet):
        raise DecodeError(f"a SIP has ID 0x32 or 0x33, got {packet.id:#04x}")
    data = packet.data
    if len(data) < _SIP_HEAD.size:
        raise DecodeError(f"SIP of {len(data)} data bytes is shorter than its {_SIP_HEAD.size}-byte head")
    x, y, th, lvel, rvel, batt, stall, control, flags, compass, count = _SIP_HEAD.unpack_from(data)
    pos = _SIP_HEAD.size
    if len(data) < pos + 3 * count:
        raise DecodeError(f"SIP announces {count} sonar readings but holds {(len(data) - pos) // 3}")
    sonars = tuple(
        SonarReading(data[pos + 3 * k], data[pos + 3 * k + 1] | (data[pos + 3 * k + 2] << 8))
        for k in range(count)
    )
    tail, pos = _read_fields(data, pos + 3 * count, _SIP_TAIL)
    return Sip(
        moving=packet.id == SIP_MOVING,
        x=x & 0x7FFF,
        y=y & 0x7FFF,
        th=th,
        left_vel=lvel,
        right_vel=rvel,
        battery=batt,
        stall_and_bumps=stall,
        control=control,
        flags=flags,
        compass=compass,
        sonars=sonars,
        extra=data[pos:],
        **tail,
    )


def encode_sip(sip: Sip) -> bytes:
    """Frame a SIP for a virtual robot.

    The tail is written field by field up to the last one that is not None;
    a None before a set field is an error (the layout is positional). ``extra``
    is appended as is.

    Parameters
    ----------
    sip : Sip

    Returns
    -------
    bytes
        The complete frame (at most 200 bytes).

    Raises
    ------
    ParameterError
        A value that does not fit its field, a gap in the tail, or too many
        sonar readings.
    """
    for name in ("x", "y"):
        v = getattr(sip, name)
        if not -0x8000 <= v <= 0xFFFF:
            raise ParameterError(f"{name}={v} does not fit in 16 bits")
    parts = [
        _pack("i16", _signed15(sip.x), "x"),
        _pack("i16", _signed15(sip.y), "y"),
        _pack("i16", sip.th, "th"),
        _pack("i16", sip.left_vel, "left_vel"),
        _pack("i16", sip.right_vel, "right_vel"),
        _pack("u8", sip.battery, "battery"),
        _pack("u16", sip.stall_and_bumps, "stall_and_bumps"),
        _pack("i16", sip.control, "control"),
        _pack("u16", sip.flags, "flags"),
        _pack("u8", sip.compass, "compass"),
        _pack("u8", len(sip.sonars), "sonar count"),
    ]
    for s in sip.sonars:
        parts.append(_pack("u8", s.number, "sonar number") + _pack("u16", s.range, "sonar range"))
    parts += [_write_fields(sip, _SIP_TAIL, "SIP tail field"), sip.extra]
    return frame(sip.packet_type, b"".join(parts), limit=MAX_PACKET_BYTES)


# --- CONFIGpac --------------------------------------------------------------------

# Field order and types as ARIA's ArRobotConfigPacketReader::packetHandler reads
# them. "str" is NUL-terminated.
_CONFIG_LAYOUT = (
    ("robot_type", "str"),
    ("subtype", "str"),
    ("serial_number", "str"),
    ("four_mots", "u8"),  # read and ignored by ARIA
    ("rot_vel_top", "u16"),
    ("trans_vel_top", "u16"),
    ("rot_accel_top", "u16"),
    ("trans_accel_top", "u16"),
    ("pwm_max", "u16"),
    ("name", "str"),
    ("sip_cycle_time", "u8"),
    ("host_baud", "u8"),
    ("aux1_baud", "u8"),
    ("has_gripper", "u16"),
    ("front_sonar", "u16"),
    ("rear_sonar", "u8"),
    ("low_battery", "u16"),
    ("rev_count", "u16"),
    ("watchdog", "u16"),
    ("normal_mpacs", "u8"),
    ("stall_val", "u16"),
    ("stall_count", "u16"),
    ("joy_vel", "u16"),
    ("joy_rot_vel", "u16"),
    ("rot_vel_max", "u16"),
    ("trans_vel_max", "u16"),
    ("rot_accel", "u16"),
    ("rot_decel", "u16"),
    ("rot_kp", "u16"),
    ("rot_kv", "u16"),
    ("rot_ki", "u16"),
    ("trans_accel", "u16"),
    ("trans_decel", "u16"),
    ("trans_kp", "u16"),
    ("trans_kv", "u16"),
    ("trans_ki", "u16"),
    ("front_bumps", "u8"),
    ("rear_bumps", "u8"),
    ("has_charger", "u8"),
    ("sonar_cycle", "u8"),
    ("reset_baud", "u8"),  # 2 = the robot obeys HOSTBAUD
    ("gyro_type", "u8"),
    ("drift_factor", "i16"),
    ("aux2_baud", "u8"),
    ("aux3_baud", "u8"),
    ("ticks_mm", "u16"),
    ("shutdown_voltage", "u16"),
    ("firmware_version", "str"),
    ("gyro_cw", "u16"),
    ("gyro_ccw", "u16"),
    ("kinematics_delay", "u8"),
    ("lat_vel_top", "u16"),
    ("lat_accel_top", "u16"),
    ("lat_vel_max", "u16"),
    ("lat_accel", "u16"),
    ("lat_decel", "u16"),
    ("powerbot_charge_threshold", "u16"),
    ("pdb_port", "u8"),
    ("gyro_rate_limit", "u16"),
    ("high_temperature_shutdown", "i8"),
    ("power_bits", "u16"),
    ("battery_type", "u8"),
    ("state_of_charge_low", "u16"),
    ("state_of_charge_shutdown", "u16"),
    ("firmware_bootloader_version", "str"),
    ("config_flags", "u32"),
    ("gyro_fw_version", "i16"),
)


def _autobaud(self) -> bool:
    """Whether the robot switches speed on HOSTBAUD (reset_baud byte == 2)."""
    return self.reset_baud == 2


# one field per entry of the layout, in its order, each None by default
ConfigPacket = make_dataclass(
    "ConfigPacket",
    [(name, (str if kind == "str" else int) | None, None) for name, kind in _CONFIG_LAYOUT],
    frozen=True,
    namespace={
        "__module__": __name__,
        "__doc__": """A CONFIGpac (0x20), the robot's answer to CONFIG.

    Fields follow ARIA's ``ArRobotConfigPacketReader`` in order (``_CONFIG_LAYOUT``). Old
    firmware (AmigOS) sends fewer fields than ARIA knows; fields past the end of the
    packet are None. Velocities are mm/s and deg/s, accelerations mm/s^2 and
    deg/s^2, the cycles ms, bauds codes 0..4 (9600..115200), voltages 0.1 V.
    """,
        "autobaud": property(_autobaud),
    },
)


def decode_config(packet: Packet | bytes) -> ConfigPacket:
    """Decode a CONFIGpac, tolerating packets that end early.

    Fields are read in ARIA's order until the data runs out; a field cut off
    by the end of the packet (or a string without its NUL) is not read, and it
    and all later fields are None.

    Parameters
    ----------
    packet : Packet or bytes
        The verified packet or its frame.

    Returns
    -------
    ConfigPacket

    Raises
    ------
    DecodeError
        The packet ID is not 0x20.
    """
    packet = as_packet(packet)
    if packet.id != CONFIG_ID:
        raise DecodeError(f"a CONFIGpac has ID 0x20, got {packet.id:#04x}")
    return ConfigPacket(**_read_fields(packet.data, 0, _CONFIG_LAYOUT)[0])


def encode_config(config: ConfigPacket) -> bytes:
    """Frame a CONFIGpac for a virtual robot.

    Fields are written in order up to the last one that is not None; a None
    before a set field is an error.

    Parameters
    ----------
    config : ConfigPacket

    Returns
    -------
    bytes
        The complete frame.

    Raises
    ------
    ParameterError
        A value that does not fit, a gap, or a packet over 200 bytes.
    """
    return frame(CONFIG_ID, _write_fields(config, _CONFIG_LAYOUT, "CONFIGpac field"), limit=MAX_PACKET_BYTES)
