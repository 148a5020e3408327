"""ARCOS framing, checksum and commands against the vectors of arcos.md."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli import arcos
from sonargrid_cli.arcos import Command, CommandPacket, Packet
from sonargrid_cli.arcos.packet import checksum, decode_command, encode_command, frame, parse_frame
from sonargrid_cli.errors import ParameterError, SonargridError


def hexbytes(text: str) -> bytes:
    return bytes.fromhex(text.replace(" ", ""))


# Every worked packet of /work/shared/spec/arcos.md, byte for byte.
VECTORS = [
    ("pulse", arcos.pulse(), "FA FB 03 00 00 00"),
    ("sync0", arcos.sync0(), "FA FB 03 00 00 00"),
    ("sync1", arcos.sync1(), "FA FB 03 01 00 01"),
    ("open no arg", arcos.open(None), "FA FB 03 01 00 01"),
    ("sync2", arcos.sync2(), "FA FB 03 02 00 02"),
    ("close no arg", arcos.close(None), "FA FB 03 02 00 02"),
    ("open 1", arcos.open(), "FA FB 06 01 3B 01 00 02 3B"),
    ("enable 1", arcos.enable(1), "FA FB 06 04 3B 01 00 05 3B"),
    ("enable True", arcos.enable(True), "FA FB 06 04 3B 01 00 05 3B"),
    ("sonar 1", arcos.sonar(1), "FA FB 06 1C 3B 01 00 1D 3B"),
    ("vel 100", arcos.vel(100), "FA FB 06 0B 3B 64 00 6F 3B"),
    ("vel -100", arcos.vel(-100), "FA FB 06 0B 1B 64 00 6F 1B"),
    ("rvel -10", arcos.rvel(-10), "FA FB 06 15 1B 0A 00 1F 1B"),
    ("stop", arcos.stop(), "FA FB 03 1D 00 1D"),
    ("encode_command vel -100", encode_command(Command.VEL, -100), "FA FB 06 0B 1B 64 00 6F 1B"),
    ("encode_command stop", encode_command(29), "FA FB 03 1D 00 1D"),
]


@pytest.mark.parametrize("name, got, want", VECTORS, ids=[v[0] for v in VECTORS])
def test_spec_vectors(name, got, want):
    assert got == hexbytes(want)


@pytest.mark.parametrize(
    "number, arg, want",
    [
        (0, None, "FA FB 03 00 00 00"),
        (1, 1, "FA FB 06 01 3B 01 00 02 3B"),
        (4, 1, "FA FB 06 04 3B 01 00 05 3B"),
        (28, 1, "FA FB 06 1C 3B 01 00 1D 3B"),
        (11, 100, "FA FB 06 0B 3B 64 00 6F 3B"),
        (11, -100, "FA FB 06 0B 1B 64 00 6F 1B"),
        (21, -10, "FA FB 06 15 1B 0A 00 1F 1B"),
        (29, None, "FA FB 03 1D 00 1D"),
    ],
)
def test_spec_vectors_decode_on_the_server_side(number, arg, want):
    assert decode_command(hexbytes(want)) == CommandPacket(number, arg)


def test_checksum_hand_computed():
    # even length: 0x013B + 0x0100 = 0x023B
    assert checksum(bytes([0x01, 0x3B, 0x01, 0x00])) == 0x023B
    # odd length: 0x0B1B + 0x6400 = 0x6F1B, nothing left over
    assert checksum(bytes([0x0B, 0x1B, 0x64, 0x00])) == 0x6F1B
    # a single byte is XORed into zero
    assert checksum(bytes([0x1D])) == 0x001D
    # odd tail: 0x1234 + 0x5678 = 0x68AC, then ^ 0x9A = 0x6836
    assert checksum(bytes([0x12, 0x34, 0x56, 0x78, 0x9A])) == 0x6836
    # the sum wraps at 16 bits: 0xFFFF + 0x0002 = 0x0001
    assert checksum(bytes([0xFF, 0xFF, 0x00, 0x02])) == 0x0001
    # XOR, not addition, for the odd byte: 0x00FF ^ 0xFF = 0
    assert checksum(bytes([0x00, 0xFF, 0xFF])) == 0x0000
    assert checksum(b"") == 0


def test_builders_cover_the_command_table():
    cases = {
        arcos.seta(-300): (5, -300),
        arcos.setv(400): (6, 400),
        arcos.seto(): (7, None),
        arcos.move(-250): (8, -250),
        arcos.setrv(100): (10, 100),
        arcos.head(90): (12, 90),
        arcos.dhead(-45): (13, -45),
        arcos.config(): (18, 1),
        arcos.setra(-200): (23, -200),
        arcos.sonar(False): (28, 0),
        arcos.enable(False): (4, 0),
        arcos.sonar_cycle(40): (48, 40),
        arcos.hostbaud(38400): (50, 2),
        arcos.hostbaud(4): (50, 4),
        arcos.e_stop(): (55, None),
        arcos.battery_info(): (62, 1),
        arcos.close(): (2, 1),
    }
    for raw, (number, arg) in cases.items():
        assert decode_command(raw) == CommandPacket(number, arg)


def test_string_argument():
    raw = encode_command(15, "hi")
    assert raw == frame(15, bytes([0x2B, 2]) + b"hi")
    assert decode_command(raw) == CommandPacket(15, b"hi")
    assert decode_command(encode_command(15, "")) == CommandPacket(15, b"")


def test_float_arguments_round_like_aria():
    assert arcos.vel(99.6) == arcos.vel(100)
    with pytest.raises(ParameterError):
        arcos.vel(float("nan"))


@pytest.mark.parametrize("bad", [0x10000, -0x10000, "x" * 256])
def test_arguments_out_of_range(bad):
    with pytest.raises(ParameterError):
        encode_command(11, bad)


def test_bad_input_errors_are_sonargrid_errors():
    with pytest.raises(SonargridError):
        arcos.hostbaud(12345)
    with pytest.raises(SonargridError):
        encode_command(300)
    with pytest.raises(SonargridError):
        frame(1, bytes(195))  # 201 bytes on the wire
    frame(1, bytes(194))  # exactly 200 is fine


@pytest.mark.parametrize(
    "raw",
    [
        "FA FB 03 1D 00 1C",  # bad checksum
        "FA FC 03 1D 00 1D",  # bad header
        "FA FB 04 1D 00 1D",  # COUNT does not match
        "FA FB 02 1D 00",  # COUNT below 3
        "FA FB",
    ],
)
def test_parse_frame_rejects(raw):
    with pytest.raises(arcos.FrameError):
        parse_frame(hexbytes(raw))


@pytest.mark.parametrize(
    "data",
    [
        "3B 01",  # integer argument one byte short
        "1B 01 00 00",  # one byte too many
        "2B 05 41",  # string shorter than its length byte
        "99 01 00",  # unknown tag
    ],
)
def test_decode_command_rejects_malformed_arguments(data):
    with pytest.raises(arcos.DecodeError):
        decode_command(Packet(11, hexbytes(data)))


def test_packet_bytes_round_trip():
    p = Packet(0x20, b"abc")
    assert parse_frame(bytes(p)) == p


@settings(max_examples=300, deadline=None)
@given(
    number=st.integers(0, 255),
    arg=st.one_of(
        st.none(),
        st.integers(-0xFFFF, 0xFFFF),
        st.binary(max_size=190),
    ),
)
def test_command_round_trip(number, arg):
    raw = encode_command(number, arg)
    assert len(raw) == raw[2] + 3 <= 200
    assert decode_command(raw) == CommandPacket(number, arg)
    # -0 and 0 are the same argument; the tag follows the sign
    if isinstance(arg, int):
        assert raw[4] == (0x3B if arg >= 0 else 0x1B)


@settings(max_examples=300, deadline=None)
@given(packet_id=st.integers(0, 255), data=st.binary(max_size=194))
def test_frame_round_trip(packet_id, data):
    raw = frame(packet_id, data)
    assert parse_frame(raw) == Packet(packet_id, data)


@settings(max_examples=300, deadline=None)
@given(data=st.binary(max_size=194), where=st.integers(0), flip=st.integers(1, 255))
def test_any_single_byte_corruption_is_caught(data, where, flip):
    raw = bytearray(frame(7, data))
    i = 3 + where % (len(raw) - 3)  # ID, data or checksum
    raw[i] ^= flip
    with pytest.raises(arcos.FrameError):
        parse_frame(bytes(raw))


def naive_checksum(payload: bytes) -> int:
    """The definition read literally, for comparison."""
    words = [payload[i] * 256 + payload[i + 1] for i in range(0, len(payload) - 1, 2)]
    total = sum(words) % 0x10000
    if len(payload) % 2:
        total ^= payload[-1]
    return total


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=300))
def test_checksum_matches_definition(payload):
    assert checksum(payload) == naive_checksum(payload)
