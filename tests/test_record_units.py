"""``record`` without a robot: handshake, decoding, the drive, captures, and the one-line errors."""

from __future__ import annotations

import errno
import math

import pytest
import serial
from click.testing import CliRunner

from sonargrid_cli import arcos
from sonargrid_cli.cli import main
from sonargrid_cli.errors import SonargridError
from sonargrid_cli.logs import read_log
from sonargrid_cli.record import Handshake, LogDecoder, PortError, ScriptedDriver, open_port, read_raw
from sonargrid_cli.record.decoder import ProtocolError, profile_for_subclass
from sonargrid_cli.record.replay import RawWriter, log_header
from sonargrid_cli.robot import PtyEndpoint
from sonargrid_cli.formats.drive import drive_from_dict

from .conftest import one_line_error


def P(frame):
    return arcos.parse_frame(frame)


# ---------------------------------------------------------------- handshake

def test_handshake_steps_through_sync0_sync1_sync2():
    hs = Handshake()
    assert hs.start(0.0) == [arcos.sync0()]
    assert hs.on_packet(P(arcos.sync0()), 0.1) == [arcos.sync1()]
    assert hs.on_packet(P(arcos.sync1()), 0.2) == [arcos.sync2()]
    assert hs.on_packet(P(arcos.encode_sync2_reply("MobileSim", "Pioneer", "amigo")), 0.3) == []
    assert hs.done and hs.reply.subclass == "amigo"


def test_handshake_restarts_on_a_wrong_reply_and_after_1_s():
    hs = Handshake(max_timeouts=2)
    hs.start(0.0)
    hs.on_packet(P(arcos.sync0()), 0.1)
    assert hs.on_packet(P(arcos.sync0()), 0.2) == [arcos.sync0()]  # SYNC0 again where SYNC1 was due
    assert hs.tick(1.1) == []
    assert hs.tick(1.25) == [arcos.sync0()]  # 1 s without a reply
    assert hs.tick(2.3) == [] and hs.failed


def test_handshake_closes_a_robot_that_is_already_open():
    hs = Handshake()
    hs.start(0.0)
    sip = P(arcos.encode_sip(arcos.Sip()))
    assert hs.on_packet(sip, 0.05) == [arcos.close()]
    assert hs.on_packet(sip, 0.15) == []  # still in flight: no second CLOSE
    assert hs.tick(0.3) == [arcos.sync0()]


# ---------------------------------------------------------------- decoding

def _stream(subclass, positions):
    out = arcos.encode_sync2_reply("r", "Pioneer", subclass)
    for k, (x, y, th) in enumerate(positions):
        out += arcos.encode_sip(arcos.Sip(x=x, y=y, th=th, sonars=[(k % 8, 1000 + k)]))
    return out


@pytest.mark.parametrize("subclass, factor", [("amigo", 0.5083), ("amigo-sh", 1.0)])
def test_subclass_picks_the_distance_factor(subclass, factor):
    dec = LogDecoder()
    got = dec.feed(b"WMS2\r" + _stream(subclass, [(100, 0, 0), (300, 0, 0), (32767, 50, 1024)]), 1.0)
    assert dec.profile.name == subclass
    assert [r[4] for r in got.rows] == [0, 1, 2] and [r[5] for r in got.rows] == [1000, 1001, 1002]
    assert got.rows[1][1] == pytest.approx(200 * factor)
    assert got.rows[2][1] == pytest.approx(-101 * factor, abs=1e-3)  # 15-bit wrap: 100 -> 32767
    assert got.rows[2][3] == pytest.approx(90.0, abs=1e-9)  # 1024 units: a quarter of the robot's 4096 per turn
    assert dec.receiver.junk_bytes == 5


@pytest.mark.parametrize("units, th_deg, per_turn", [
    ("true", 90.0, 360.0),  # 1024 of the robot's 4096 units per turn
    ("aria", math.degrees(1024 * 0.00153), math.degrees(4096 * 0.00153)),  # ARIA's params/amigo-sh.p: 89.77, 359.06
])
def test_heading_units_true_by_default_aria_on_request_and_said_in_the_header(units, th_deg, per_turn):
    dec = LogDecoder(heading_units=units)
    got = dec.feed(_stream("amigo-sh", [(0, 0, 0), (0, 0, 1024)]), 1.0)
    assert got.rows[1][3] == pytest.approx(th_deg, abs=1e-4)
    header = log_header(dec, "record")
    assert header["heading_units"] == units
    assert math.degrees(header["angle_conv_factor"] * 4096) == pytest.approx(per_turn)
    assert ("ARIA" in header["headings"]) == (units == "aria")


def test_unknown_heading_units_are_refused():
    with pytest.raises(SonargridError, match="true, aria"):
        LogDecoder(heading_units="radians")


def test_sips_before_the_sync2_reply_make_no_rows_and_bad_packets_are_counted():
    dec = LogDecoder()
    sip = arcos.encode_sip(arcos.Sip(sonars=[(0, 900)]))
    assert dec.feed(sip, 0.0).rows == []
    bad = bytearray(sip)
    bad[10] ^= 0xFF
    got = dec.feed(bytes(bad) + _stream("amigo-sh", [(0, 0, 0)]), 0.05)
    assert len(got.rows) == 1 and dec.bad_packets == 1


def test_unknown_subclass_is_a_clear_error():
    with pytest.raises(ProtocolError, match="no robot profile"):
        profile_for_subclass("hovercraft")
    with pytest.raises(ProtocolError, match="names no subclass"):
        profile_for_subclass("")


# ---------------------------------------------------------------- drive

DRIVE = drive_from_dict({"segments": [{"forward_mm": 200, "speed_mm_s": 100},
                                      {"turn_deg": 90, "rate_deg_s": 45}]})


def test_driver_sends_each_segment_then_stops():
    d = ScriptedDriver(DRIVE)
    assert d.setup_commands() == [arcos.setv(100), arcos.setrv(45)]
    assert d.commands(0.0) == []  # not started
    d.start(1.0)
    assert d.commands(1.0) == [arcos.vel(100), arcos.rvel(0)]
    assert d.commands(2.0) == []
    assert d.commands(3.1) == [arcos.vel(0), arcos.rvel(45)]
    d.link_restored()
    assert d.commands(3.2) == [arcos.vel(0), arcos.rvel(45)]
    assert d.commands(5.1) == [arcos.stop()] and d.finished


@pytest.mark.parametrize("bits, why", [(0x0200, "front bumper"), (0x0002, "rear bumper"), (0x0101, "stall")])
def test_driver_safety_stop(bits, why):
    d = ScriptedDriver(DRIVE)
    d.start(0.0)
    d.commands(0.0)
    assert d.commands(0.5, arcos.Sip(stall_and_bumps=bits)) == [arcos.stop()]
    assert why in d.safety_stop and d.commands(0.6) == []


def test_driver_refuses_a_drive_faster_than_the_robot():
    with pytest.raises(ValueError, match="asks for"):
        ScriptedDriver(drive_from_dict({"segments": [{"forward_mm": 100, "speed_mm_s": 2000}]}))


# ---------------------------------------------------------------- captures

def test_raw_capture_round_trip_and_errors(tmp_path):
    path = tmp_path / "a.raw"
    w = RawWriter(path, "loop://")
    w.event(0.0, "session", "0")
    w.event(0.5, "rx", b"\xfa\xfb\x03\x00\x00\x00")
    w.close()
    header, events = read_raw(path)
    assert header["port"] == "loop://" and events[1].data == b"\xfa\xfb\x03\x00\x00\x00"
    bad = tmp_path / "bad.raw"
    bad.write_text("# sonargrid-raw: 1\n0.1 rx zz\n")
    with pytest.raises(SonargridError, match="bad.raw:2: rx data is not hex"):
        read_raw(bad)
    result = CliRunner().invoke(main, ["record", "--replay", str(path), "--out", str(tmp_path / "o.sonarlog")])
    assert result.exit_code == 1 and "no SYNC2 reply" in result.stderr


def _spin_capture(path):
    """A capture of an amigo-sh turning 2048 units (half a turn) in steps of 256 units."""
    w = RawWriter(path, "loop://")
    w.event(0.0, "session", "0")
    w.event(0.0, "open", "loop://")
    w.event(0.05, "rx", _stream("amigo-sh", [(0, 0, (256 * k) % 4096) for k in range(9)]))
    w.close()


def test_replay_heading_units_and_append_keeps_the_logs_own(tmp_path):
    raw, out = tmp_path / "spin.raw", tmp_path / "spin.sonarlog"
    _spin_capture(raw)
    assert CliRunner().invoke(main, ["record", "--replay", str(raw), "--out", str(out)]).exit_code == 0
    log = read_log(out)
    assert log.header["heading_units"] == "true" and log.frame["th_deg"].iloc[-1] == pytest.approx(180.0)
    aria = tmp_path / "aria.sonarlog"
    result = CliRunner().invoke(main, ["record", "--replay", str(raw), "--out", str(aria), "--heading-units", "aria"])
    assert result.exit_code == 0, result.output
    # ARIA's 0.00153: 2048 units are 179.53 deg, not half a turn
    assert read_log(aria).frame["th_deg"].iloc[-1] == pytest.approx(math.degrees(2048 * 0.00153), abs=1e-4)
    # --append onto a log of true headings: aria ones are refused in one line, the log untouched
    before = out.read_bytes()
    line = one_line_error(CliRunner().invoke(main, ["record", "--replay", str(raw), "--out", str(out), "--append",
                                                    "--heading-units", "aria"]), str(out), "'true'", "'aria'")
    assert "--append" in line and out.read_bytes() == before
    # without the option, --append continues in the log's own units
    assert CliRunner().invoke(main, ["record", "--replay", str(raw), "--out", str(aria), "--append"]).exit_code == 0
    appended = read_log(aria)
    assert appended.header["heading_units"] == "aria" and len(appended.frame) == 2 * len(log.frame)


# ---------------------------------------------------------------- one-line errors

def _fails(exc):
    def opener(*args, **kwargs):
        raise exc
    return opener


@pytest.mark.parametrize("code, words", [(errno.ENOENT, "no such port"), (errno.EACCES, "permission denied"),
                                         (errno.EBUSY, "busy")])
def test_port_errors_are_one_line(code, words):
    with pytest.raises(PortError, match=words) as info:
        open_port("/dev/ttyUSB7", opener=_fails(serial.SerialException(code, "could not open port")))
    assert "\n" not in str(info.value) and str(info.value).startswith("cannot open /dev/ttyUSB7: ")


def test_missing_port_one_line_and_no_output(tmp_path):
    out = tmp_path / "x.sonarlog"
    result = CliRunner().invoke(main, ["record", "--port", str(tmp_path / "ttyUSB0"), "--out", str(out)])
    assert result.exit_code == 1
    assert result.stderr.strip().splitlines() == [f"Error: cannot open {tmp_path / 'ttyUSB0'}: no such port"]
    assert not out.exists()


def test_busy_port_is_refused(tmp_path):
    pty = PtyEndpoint()
    holder = serial.Serial(pty.path, exclusive=True)
    try:
        result = CliRunner().invoke(main, ["record", "--port", pty.path, "--out", str(tmp_path / "b.sonarlog")])
    finally:
        holder.close()
        pty.close()
    assert result.exit_code == 1 and "busy" in result.stderr.strip().splitlines()[-1]


def test_loop_url_is_not_a_robot(tmp_path):
    result = CliRunner().invoke(main, ["record", "--port", "loop://", "--out", str(tmp_path / "l.sonarlog")])
    assert result.exit_code == 1 and "names no subclass" in result.stderr.strip().splitlines()[-1]


def test_existing_output_is_not_overwritten_without_force(tmp_path):
    out = tmp_path / "keep.sonarlog"
    out.write_text("precious\n")
    result = CliRunner().invoke(main, ["record", "--port", "loop://", "--out", str(out)])
    one_line_error(result, str(out), "already exists (another record?) use --force or --append")
    assert out.read_text() == "precious\n"
    result = CliRunner().invoke(main, ["record", "--port", "loop://", "--out", str(out), "--append", "--force"])
    assert result.exit_code == 2 and out.read_text() == "precious\n"
    result = CliRunner().invoke(main, ["record", "--out", str(out)])
    assert result.exit_code == 2 and "--port" in result.stderr
