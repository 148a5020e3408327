"""SYNC2 reply, SIP and CONFIGpac decoders/encoders."""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli import arcos
from sonargrid_cli.arcos import ConfigPacket, Packet, Sip, SonarReading
from sonargrid_cli.arcos.packet import frame, parse_frame
from sonargrid_cli.arcos.sip import _CONFIG_LAYOUT, _SIP_TAIL
from sonargrid_cli.errors import ParameterError

SIP_VECTOR = bytes.fromhex(
    "fa fb 2c 32 64 00 ce ff 00 04 c8 00 c8 00 82 00 00 00 00 1f 00 00 02 00 dc 05"
    " 01 88 13 00 00 00 00 00 82 00 00 00 00 00 00 00 00 81 00 66 b8".replace(" ", "")
)


# --- the SIP vector of arcos.md -------------------------------------------------


def test_sip_vector_every_field():
    sip = arcos.decode_sip(SIP_VECTOR)
    assert sip.packet_type == 0x32 and not sip.moving
    assert sip.x == 100
    assert sip.y == 0x7FCE and sip.y_signed == -50  # 15 bits, wrapped
    assert sip.x_signed == 100
    assert sip.th == 1024
    assert sip.left_vel == 200 and sip.right_vel == 200
    assert sip.battery == 130 and sip.battery_volts == pytest.approx(13.0)
    assert sip.stall_and_bumps == 0
    assert not (sip.left_stall or sip.right_stall)
    assert sip.front_bumpers == 0 and sip.rear_bumpers == 0
    assert sip.control == 0
    assert sip.flags == 0x1F
    assert sip.motors_enabled and sip.sonar_enabled and not sip.estop
    assert sip.sonar_arrays == 0x0F
    assert sip.compass == 0 and sip.compass_deg == 0
    assert sip.sonars == (SonarReading(0, 1500), SonarReading(1, 5000))
    assert sip.sonar_ranges_mm(1.0) == {0: 1500.0, 1: 5000.0}
    assert sip.sonars[0].range_mm() == 1500.0
    assert sip.wheel_velocities_mm_s(1.0) == (200.0, 200.0)
    assert sip.wheel_velocities_mm_s(0.6154) == pytest.approx((123.08, 123.08))
    # MobileSim's tail
    assert (sip.grip_state, sip.anport, sip.analog, sip.digin, sip.digout) == (0, 0, 0, 0, 0)
    assert sip.battery_x10 == 130
    assert sip.charge_state == 0
    assert sip.rot_vel == 0 and sip.rot_vel_deg_s == 0.0
    assert sip.fault_flags == 0
    assert sip.lat_vel == 0
    assert sip.temperature == -127
    assert sip.state_of_charge == 0
    assert sip.uc_time_us is None and sip.flags3 is None
    assert sip.extra == b""


def test_sip_vector_encodes_byte_for_byte():
    sip = arcos.decode_sip(SIP_VECTOR)
    assert arcos.encode_sip(sip) == SIP_VECTOR
    # a simulator that keeps y = -50 sends the same bytes
    assert arcos.encode_sip(dataclasses.replace(sip, y=-50)) == SIP_VECTOR


def test_sip_from_packet_or_bytes():
    assert arcos.decode_sip(parse_frame(SIP_VECTOR)) == arcos.decode_sip(SIP_VECTOR)


def test_sip_bits():
    sip = Sip(stall_and_bumps=0x0101 | (0x05 << 9) | (0x03 << 1), flags=0x21, compass=45)
    assert sip.left_stall and sip.right_stall
    assert sip.front_bumpers == 0x05 and sip.rear_bumpers == 0x03
    assert sip.motors_enabled and sip.estop and not sip.sonar_enabled
    assert sip.compass_deg == 90


def test_sip_without_tail_is_accepted():
    short = Sip(moving=True, x=5, sonars=((3, 700),))
    raw = arcos.encode_sip(short)
    assert raw[3] == 0x33
    back = arcos.decode_sip(raw)
    assert back == short
    assert all(getattr(back, name) is None for name, _ in _SIP_TAIL)
    assert back.rot_vel_deg_s is None


def test_partial_tail_field_is_kept_in_extra():
    head = arcos.encode_sip(Sip(grip_state=1, anport=2, analog=3, digin=4, digout=5))
    data = parse_frame(head).data + b"\x82"  # half of BATTERYX10
    sip = arcos.decode_sip(Packet(0x32, data))
    assert sip.digout == 5 and sip.battery_x10 is None and sip.extra == b"\x82"


def test_sip_too_short_is_an_error():
    with pytest.raises(arcos.DecodeError):
        arcos.decode_sip(Packet(0x32, bytes(10)))
    # announces 2 readings, holds 1
    data = parse_frame(arcos.encode_sip(Sip(sonars=((0, 1), (1, 2))))).data[:-3]
    with pytest.raises(arcos.DecodeError):
        arcos.decode_sip(Packet(0x32, data))
    with pytest.raises(arcos.DecodeError):
        arcos.decode_sip(Packet(0x20, bytes(30)))


def test_sip_encoder_rejects_gaps_and_overflow():
    with pytest.raises(ParameterError):
        arcos.encode_sip(Sip(battery_x10=130))  # grip_state ... digout missing
    with pytest.raises(ParameterError):
        arcos.encode_sip(Sip(battery=256))
    with pytest.raises(ParameterError):
        arcos.encode_sip(Sip(sonars=[(0, 70000)]))
    with pytest.raises(ParameterError):
        arcos.encode_sip(Sip(sonars=[(k % 8, 100) for k in range(60)]))  # > 200 bytes


def test_is_sip():
    assert arcos.is_sip(Packet(0x32)) and arcos.is_sip(Packet(0x33))
    assert not arcos.is_sip(Packet(0x20))


_u8 = st.integers(0, 0xFF)
_u16 = st.integers(0, 0xFFFF)
_i16 = st.integers(-0x8000, 0x7FFF)
_KIND_ST = {
    "u8": _u8,
    "i8": st.integers(-128, 127),
    "u16": _u16,
    "i16": _i16,
    "u32": st.integers(0, 0xFFFFFFFF),
    "str": st.text(st.characters(min_codepoint=1, max_codepoint=255), max_size=8),
}


@st.composite
def sips(draw):
    n_tail = draw(st.integers(0, len(_SIP_TAIL)))
    tail = {name: draw(_KIND_ST[kind]) for name, kind in _SIP_TAIL[:n_tail]}
    return Sip(
        moving=draw(st.booleans()),
        x=draw(st.integers(0, 0x7FFF)),
        y=draw(st.integers(0, 0x7FFF)),
        th=draw(_i16),
        left_vel=draw(_i16),
        right_vel=draw(_i16),
        battery=draw(_u8),
        stall_and_bumps=draw(_u16),
        control=draw(_i16),
        flags=draw(_u16),
        compass=draw(_u8),
        sonars=tuple(
            SonarReading(n, r) for n, r in draw(st.lists(st.tuples(_u8, _u16), max_size=16))
        ),
        **tail,
    )


@settings(max_examples=200, deadline=None)
@given(sips())
def test_sip_round_trip(sip):
    raw = arcos.encode_sip(sip)
    assert len(raw) <= 200
    assert arcos.decode_sip(raw) == sip
    assert arcos.encode_sip(arcos.decode_sip(raw)) == raw


@settings(max_examples=200, deadline=None)
@given(x=st.integers(-0x8000, 0xFFFF), y=st.integers(-0x8000, 0xFFFF))
def test_sip_positions_keep_15_bits(x, y):
    sip = arcos.decode_sip(arcos.encode_sip(Sip(x=x, y=y)))
    assert sip.x == x & 0x7FFF and sip.y == y & 0x7FFF


@settings(max_examples=200, deadline=None)
@given(sips(), st.data())
def test_truncated_sip_never_crashes_unexpectedly(sip, data):
    payload = parse_frame(arcos.encode_sip(sip)).data
    cut = data.draw(st.integers(0, len(payload)))
    try:
        got = arcos.decode_sip(Packet(sip.packet_type, payload[:cut]))
    except arcos.DecodeError:
        assert cut < 20 + 3 * len(sip.sonars)
    else:
        assert got.sonars == sip.sonars and got.x == sip.x


# --- SYNC2 reply ------------------------------------------------------------------


def test_sync2_reply_mobilesim():
    raw = frame(2, b"MobileSim\0Pioneer\0amigo\0")
    assert arcos.encode_sync2_reply("MobileSim", "Pioneer", "amigo") == raw
    reply = arcos.decode_sync2_reply(raw)
    assert reply == arcos.Sync2Reply("MobileSim", "Pioneer", "amigo")


def test_sync2_reply_short_or_unterminated():
    assert arcos.decode_sync2_reply(Packet(2, b"AmigoBot\0Pioneer")) == arcos.Sync2Reply(
        "AmigoBot", "Pioneer", ""
    )
    assert arcos.decode_sync2_reply(Packet(2)) == arcos.Sync2Reply("", "", "")
    with pytest.raises(arcos.DecodeError):
        arcos.decode_sync2_reply(Packet(1))
    with pytest.raises(ParameterError):
        arcos.encode_sync2_reply("a\0b", "Pioneer", "amigo")


@settings(max_examples=200, deadline=None)
@given(st.lists(_KIND_ST["str"], min_size=3, max_size=3))
def test_sync2_round_trip(names):
    assert arcos.decode_sync2_reply(arcos.encode_sync2_reply(*names)) == arcos.Sync2Reply(*names)


# --- CONFIGpac --------------------------------------------------------------------


def test_config_layout_matches_dataclass():
    assert [f.name for f in dataclasses.fields(ConfigPacket)] == [n for n, _ in _CONFIG_LAYOUT]


AMIGO_CONFIG = ConfigPacket(
    robot_type="Pioneer",
    subtype="amigo-sh",
    serial_number="AMSH0001",
    four_mots=0,
    rot_vel_top=300,
    trans_vel_top=1000,
    rot_accel_top=500,
    trans_accel_top=2000,
    pwm_max=500,
    name="amigo",
    sip_cycle_time=100,
    host_baud=0,
    aux1_baud=0,
    has_gripper=0,
    front_sonar=1,
    rear_sonar=1,
    low_battery=110,
)


def test_config_hand_built_bytes():
    want = (
        b"Pioneer\0amigo-sh\0AMSH0001\0"
        + bytes([0])
        + (300).to_bytes(2, "little")
        + (1000).to_bytes(2, "little")
        + (500).to_bytes(2, "little")
        + (2000).to_bytes(2, "little")
        + (500).to_bytes(2, "little")
        + b"amigo\0"
        + bytes([100, 0, 0])
        + (0).to_bytes(2, "little")
        + (1).to_bytes(2, "little")
        + bytes([1])
        + (110).to_bytes(2, "little")
    )
    raw = arcos.encode_config(AMIGO_CONFIG)
    assert raw == frame(0x20, want)
    got = arcos.decode_config(raw)
    assert got == AMIGO_CONFIG
    assert got.rev_count is None and got.gyro_fw_version is None
    assert not got.autobaud


def test_config_short_packets_are_tolerated():
    payload = parse_frame(arcos.encode_config(AMIGO_CONFIG)).data
    for cut in range(len(payload) + 1):
        got = arcos.decode_config(Packet(0x20, payload[:cut]))
        present = [getattr(got, n) for n, _ in _CONFIG_LAYOUT if getattr(got, n) is not None]
        want = [getattr(AMIGO_CONFIG, n) for n, _ in _CONFIG_LAYOUT][: len(present)]
        assert present == want
    assert arcos.decode_config(Packet(0x20, b"Pio")).robot_type is None
    with pytest.raises(arcos.DecodeError):
        arcos.decode_config(Packet(0x32))


def test_config_autobaud_and_gaps():
    full = {n: (0 if k != "str" else "") for n, k in _CONFIG_LAYOUT}
    cfg = ConfigPacket(**{**full, "reset_baud": 2})
    assert cfg.autobaud
    assert arcos.decode_config(arcos.encode_config(cfg)) == cfg
    with pytest.raises(ParameterError):
        arcos.encode_config(ConfigPacket(name="amigo"))


@st.composite
def configs(draw):
    n = draw(st.integers(0, len(_CONFIG_LAYOUT)))
    return ConfigPacket(**{name: draw(_KIND_ST[kind]) for name, kind in _CONFIG_LAYOUT[:n]})


@settings(max_examples=200, deadline=None)
@given(configs())
def test_config_round_trip(cfg):
    assert arcos.decode_config(arcos.encode_config(cfg)) == cfg
