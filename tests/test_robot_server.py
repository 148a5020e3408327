"""The virtual AmigoBot's state machine in simulated time (no port, no clock)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sonargrid_cli import arcos
from sonargrid_cli.errors import ParameterError
from sonargrid_cli.logs import load_robot
from sonargrid_cli.robot import FaultInjector, VirtualAmigo, build_robot, parse_faults
from sonargrid_cli.robot.faults import CORRUPT, DROP, INTACT, SILENT, FaultSpec
from sonargrid_cli.robot.kinematics import Kinematics
from sonargrid_cli.logs import read_log
from sonargrid_cli.resources import CONFIGS_DIR

from .conftest import one_line_error, run_cli

WORLD = CONFIGS_DIR / "worlds" / "paper-room.yaml"


def opened(robot=None, t=0.0):
    """A robot through SYNC0/1/2 and OPEN at time ``t``; returns (robot, replies)."""
    robot = robot or VirtualAmigo(load_robot("amigo-sh"))
    out = []
    for i, cmd in enumerate([arcos.sync0(), arcos.sync1(), arcos.sync2(), arcos.open()]):
        out += robot.data_received(cmd, t + 0.01 * i)
    return robot, out


def sips(packets):
    return [arcos.decode_sip(p.data) for p in packets if p.kind == "sip"]


def test_handshake_echoes_and_names_the_subclass():
    robot, out = opened()
    assert [p.data for p in out[:2]] == [arcos.sync0(), arcos.sync1()]
    reply = arcos.decode_sync2_reply(out[2].data)
    assert (reply.name, reply.robot_class, reply.subclass) == ("sonargrid", "Pioneer", "amigo-sh")
    assert robot.state == "open"


@pytest.mark.parametrize("first", [arcos.close(), arcos.encode_command(2), arcos.sync1(), arcos.open()])
def test_out_of_order_packets_before_sync_are_ignored(first):
    # soar sends CLOSE (no argument: the bytes of SYNC2) first; it must not be answered
    robot = VirtualAmigo(load_robot("amigo"))
    assert robot.data_received(first, 0.0) == []
    robot, out = opened(robot, 0.1)
    assert arcos.decode_sync2_reply(out[2].data).subclass == "amigo"
    assert robot.state == "open"


def test_a_frame_paused_for_more_than_100_ms_is_given_up():
    # the receiver's gap limit (arcos.md, "Framing"): bytes dripped 0.7 s apart never make a packet
    robot = VirtualAmigo(load_robot("amigo-sh"))
    sync0 = arcos.sync0()
    for k, byte in enumerate(sync0 * 3):
        assert robot.data_received(bytes([byte]), 0.7 * k) == []
    assert robot.last_packet_t == 0.0
    # the same bytes within 100 ms of each other are a SYNC0, answered
    out = []
    for k, byte in enumerate(sync0):
        out += robot.data_received(bytes([byte]), 20.0 + 0.05 * k)
    assert [p.data for p in out] == [sync0] and robot.last_packet_t == pytest.approx(20.25)


def test_no_sips_before_open_then_one_every_100_ms():
    robot = VirtualAmigo(load_robot("amigo-sh"))
    assert robot.advance(1.0) == []
    robot, _ = opened(robot, 1.0)
    out = robot.advance(2.0)
    times = [p.t_s for p in out if p.kind == "sip"]
    assert len(times) == 9 and np.allclose(np.diff(times), 0.1)


def test_close_goes_back_to_waiting_and_62_does_not_exit():
    robot, _ = opened()
    robot.data_received(arcos.battery_info(1), 0.1)
    assert robot.state == "open"
    robot.data_received(arcos.close(), 0.2)
    assert robot.state == "waiting" and robot.advance(1.0) == []


def test_config_answers_with_a_configpac():
    robot, _ = opened()
    out = robot.data_received(arcos.config(1), 0.1)
    cfg = arcos.decode_config([p for p in out if p.kind == "config"][0].data)
    assert cfg.subtype == "amigo-sh" and cfg.watchdog == 2000 and cfg.sonar_cycle == 40


def test_velocity_needs_motors_and_respects_acceleration():
    robot, _ = opened()
    robot.data_received(arcos.vel(300), 0.1)
    robot.advance(1.0)
    assert robot.kin.v == 0  # motors off
    robot.data_received(arcos.enable(1) + arcos.vel(300), 1.0)
    robot.advance(1.5)
    assert robot.kin.v == pytest.approx(150, abs=3.1)  # 300 mm/s^2 for 0.5 s
    robot.data_received(arcos.seta(-600) + arcos.stop(), 1.5)
    robot.advance(1.6)
    assert robot.kin.v == pytest.approx(90, abs=6.1)
    last = sips(robot.advance(3.0))[-1]
    assert not last.moving and last.motors_enabled


def test_watchdog_stops_motion_after_2_s_without_commands():
    robot, _ = opened()
    robot.data_received(arcos.enable(1) + arcos.vel(200), 0.1)
    robot.advance(2.0)
    assert robot.kin.v_target == 200
    robot.advance(2.2)
    assert robot.kin.v_target == 0 and robot.state == "open"


def test_odometry_in_sip_units_wraps_at_15_bits_and_4096():
    robot, _ = opened(VirtualAmigo(load_robot("amigo")))
    robot.kin.odo_x_mm = 0x7FFF * 0.5083 + 10 * 0.5083  # past the 15-bit wrap
    robot.kin.odo_y_mm = -50 * 0.5083
    robot.kin.odo_th_rad = math.radians(181.0)
    sip = sips(robot.advance(0.2))[-1]
    assert sip.x == 9 and sip.y == 0x8000 - 50
    # the firmware's unit, 4096 per turn: 181 deg x 4096 / 360 = 2059.38 -> 2059 - 4096
    # (ARIA's 0.00153 would give 3.15905 rad / 0.00153 = 2064.7 -> -2031)
    assert sip.th == -2037


def test_heading_command_turns_to_the_setpoint():
    robot, _ = opened()
    robot.data_received(arcos.enable(1) + arcos.setrv(90) + arcos.dhead(90), 0.1)
    for k in range(1, 40):
        robot.data_received(arcos.pulse(), 0.1 + 0.1 * k)
    assert math.degrees(robot.kin.odo_th_rad) == pytest.approx(90, abs=0.2)
    assert robot.kin.w == pytest.approx(0, abs=1.5)


def test_sonar_is_on_from_open_fires_in_turn_and_reports_in_the_next_sip():
    # no SONAR 1: ARIA never sends it at connect (arcos.md, "Connection" 4)
    robot = build_robot(WORLD, "amigo-sh", (1.0, 2.0, 0.0), np.random.default_rng(0))
    robot, _ = opened(robot)  # OPEN at t = 0.03
    out = [p for p in robot.advance(1.05) if p.kind == "sip"]
    numbers = [r.sonar for p in out for r in p.readings]
    assert numbers[:10] == [0, 1, 2, 3, 4, 5, 6, 7, 0, 1]
    assert len(numbers) == 26  # one every 40 ms from 0.03 to 1.03 s
    for p in out:
        decoded = arcos.decode_sip(p.data)
        assert [(s.number, s.range) for s in decoded.sonars] == [(r.sonar, r.range_mm) for r in p.readings]
        assert all(p.t_s - 0.1 - 1e-9 <= r.t_fired_s <= p.t_s for r in p.readings)
        assert decoded.sonar_enabled and decoded.rot_vel == 0 and decoded.fault_flags == 0
    ranges = [r.range_mm for p in out for r in p.readings]
    # sonar 0 looks at y = 4.5 m from y = 2.1 m: a wall about 2.4 m away
    assert abs(ranges[0] - 2400) < 60


def test_walls_stop_the_robot_with_bumper_and_stall():
    kin = Kinematics(start_pose=(0.5, 2.0, 180.0), walls=np.array([[0.0, 0.0, 0.0, 4.5]]), radius_mm=180)
    kin.set_velocity(300)
    for _ in range(300):
        kin.step(0.01)
    assert kin.x_m > 0.179 and kin.stalled and kin.bumped_front


def test_fault_spec_parsing():
    assert parse_faults("corrupt=0.1,drop=0.2,disconnect_after=4") == FaultSpec(0.1, 0.2, 4.0)
    assert not parse_faults(None).any
    for bad in ("corrupt=2", "lose=0.1", "drop=x", "disconnect_after=-1"):
        with pytest.raises(ParameterError):
            parse_faults(bad)


def test_faults_are_deterministic_for_a_seed_and_change_the_bytes():
    packet = arcos.encode_sip(arcos.Sip(x=1, sonars=[(0, 1000)]))

    def run(seed):
        inj = FaultInjector(parse_faults("corrupt=0.3,drop=0.2"), np.random.default_rng(seed))
        return [inj.apply(packet, 0.1 * k) for k in range(200)]

    a, b = run(7), run(7)
    assert a == b and a != run(8)
    kinds = [k for _, k in a]
    assert 20 < kinds.count(CORRUPT) < 80 and 20 < kinds.count(DROP) < 70
    for data, kind in a:
        if kind == CORRUPT:
            assert data != packet and len(data) == len(packet)
        elif kind == DROP:
            assert data is None
        else:
            assert kind == INTACT and data == packet


def test_disconnect_fault_goes_silent_then_comes_back():
    inj = FaultInjector(parse_faults("disconnect_after=2,silence=3"), np.random.default_rng(0))
    inj.link_opened(1.0)
    assert inj.apply(b"x", 2.9)[1] == INTACT
    assert inj.apply(b"x", 3.0)[1] == SILENT and inj.apply(b"x", 5.9)[1] == SILENT
    assert inj.apply(b"x", 6.1)[1] == INTACT


def drive(robot, commands, t0, until, dt=0.1):
    """Send ``commands`` at ``t0``, then a PULSE every ``dt`` (as ARIA does) up to ``until``: the SIPs."""
    out = robot.data_received(commands, t0)
    t = t0
    while t + dt <= until + 1e-9:
        t = round(t + dt, 6)
        out += robot.data_received(arcos.pulse(), t)
    return [(p.t_s, arcos.decode_sip(p.data), p.odometry) for p in out if p.kind == "sip"]


def test_sonar_0_turns_it_off_sonar_1_on_again_and_each_open_turns_it_on():
    robot, _ = opened()
    got = drive(robot, arcos.sonar(0), 0.5, 1.5)
    late = [s for t, s, _ in got if t > 0.65]
    assert late and all(not s.sonars and not s.sonar_enabled for s in late)
    got = drive(robot, arcos.sonar(1), 1.5, 2.5)
    late = [s for t, s, _ in got if t > 1.65]
    assert all(s.sonar_enabled for s in late) and sum(len(s.sonars) for s in late) >= 20
    robot.data_received(arcos.close(), 2.5)
    robot, _ = opened(robot, 3.0)
    assert sum(len(s.sonars) for _, s, _ in drive(robot, b"", 3.03, 3.6)) >= 12


def test_sonar_off_by_sonar_0_draws_no_reading_even_at_max_range():
    robot, _ = opened()
    robot.data_received(arcos.sonar(0), 0.03)
    assert robot.readings_fired == 0 and not any(s.sonars for _, s, _ in drive(robot, b"", 0.03, 1.0))


def decoded_x(robot, sips_):
    odo = arcos.OdometryIntegrator.for_robot(robot.robot)
    return [odo.update_sip(s).x_mm for _, s, _ in sips_]


@pytest.mark.parametrize("name", ["amigo-sh", "amigo"])
def test_move_drives_the_distance_under_its_limits_and_stops(name):
    robot, _ = opened(VirtualAmigo(load_robot(name)))
    got = drive(robot, arcos.enable(1) + arcos.move(500), 0.1, 4.0)
    x = decoded_x(robot, got)
    assert x[-1] == pytest.approx(500, abs=2)  # what a client decodes (amigo: 0.5083 mm units)
    assert max(x) <= 502  # no overshoot
    # SETV 400, SETA 300 by default: 500 mm is a triangle, peak sqrt(300 * 500) = 387 mm/s,
    # reached in 1.29 s; the move ends 2.58 s after it began. SIPs come every 0.1 s, so one
    # falls within 0.05 s of the peak: at least 387 - 300 x 0.05 = 372 mm/s
    peak = max(abs(s.left_vel + s.right_vel) / 2 * robot.vel_conv for _, s, _ in got)
    assert 372 <= peak <= 388
    done = next(t for t, s, _ in got if t > 0.3 and not s.moving)
    assert done == pytest.approx(0.1 + 2.58, abs=0.15)
    assert all(s.moving for t, s, _ in got if 0.25 < t < 2.5)
    assert robot.kin.v == 0 and robot.kin.move_left_mm is None


def test_move_backwards_and_with_setv():
    robot, _ = opened()
    got = drive(robot, arcos.enable(1) + arcos.setv(100) + arcos.move(-300), 0.1, 5.0)
    x = decoded_x(robot, got)
    assert x[-1] == pytest.approx(-300, abs=2)
    assert max(abs(s.left_vel) for _, s, _ in got) <= 100


def test_move_needs_motors_and_vel_or_stop_ends_it():
    robot, _ = opened()
    drive(robot, arcos.move(500), 0.1, 1.0)
    assert robot.kin.odo_x_mm == 0
    drive(robot, arcos.enable(1) + arcos.move(2000), 1.0, 2.0)
    drive(robot, arcos.stop(), 2.0, 4.0)
    stopped_at = robot.kin.odo_x_mm
    assert 100 < stopped_at < 600 and robot.kin.v == 0
    drive(robot, b"", 4.0, 5.0)
    assert robot.kin.odo_x_mm == stopped_at  # the MOVE did not resume
    drive(robot, arcos.move(1000), 5.0, 5.5)
    drive(robot, arcos.vel(0), 5.5, 8.0)
    assert robot.kin.move_left_mm is None and robot.kin.v == 0


def true_heading_deg(sip):
    """The SIP's heading in the firmware's unit: 360 / 4096 deg per THPOS unit."""
    return sip.th * 360 / 4096


def aria_heading_deg(sip):
    """ARIA's raw heading: AngleConvFactor (params/amigo-sh.p: 0.00153) x THPOS, in degrees."""
    return math.degrees(0.00153 * sip.th)


def test_head_reaches_the_heading_asked_for_and_aria_sees_it_within_its_3_degrees():
    robot, _ = opened()
    got = drive(robot, arcos.enable(1) + arcos.setrv(90) + arcos.head(90), 0.1, 4.0)
    assert true_heading_deg(got[-1][1]) == pytest.approx(90, abs=0.05)
    assert math.degrees(robot.kin.odo_th_rad) == pytest.approx(90, abs=0.05)
    # ARIA reads it 0.26 % low: 90 x 0.00153 / (2 pi / 4096) = 89.77, within isHeadingDone's 3 deg
    assert aria_heading_deg(got[-1][1]) == pytest.approx(89.77, abs=0.05)
    assert not got[-1][1].moving


def test_head_across_180_turns_the_short_way():
    robot, _ = opened()
    drive(robot, arcos.enable(1) + arcos.setrv(90) + arcos.head(170), 0.1, 4.0)
    got = drive(robot, arcos.head(-170), 4.0, 6.0)
    # the short turn, 20 degrees through 180, not 340 degrees back: the odometric heading
    # (not wrapped) ends at 360 - 170 = 190 deg, the SIP's at -170
    assert math.degrees(robot.kin.odo_th_rad) == pytest.approx(190.0, abs=0.05)
    assert true_heading_deg(got[-1][1]) == pytest.approx(-170, abs=0.05)


@pytest.mark.parametrize("name", ["amigo-sh", "amigo", "p3dx"])
def test_sip_heading_decodes_to_the_robots_true_odometry_whatever_the_profile(name):
    # sim-robot encodes 4096 units per turn for every profile (arcos.md, "Headings") and a
    # client decoding with 2 pi / 4096 gets the robot's odometry to half a unit (0.044 deg)
    # after a 150 degree turn; ARIA's 0.00153 reads it 0.26 % low (0.39 deg at 150)
    robot, _ = opened(VirtualAmigo(load_robot(name)))
    got = drive(robot, arcos.enable(1) + arcos.setrv(60) + arcos.rvel(30), 0.1, 5.1)
    odo = arcos.OdometryIntegrator.for_robot(load_robot(name))
    aria = arcos.OdometryIntegrator.for_robot(load_robot(name), "aria")
    for _, s, exact in got:
        odo.update_sip(s)
        aria.update_sip(s)
        # the SIP's own frame, as the robot's odometry
        assert odo.encoder_pose.th_deg == pytest.approx(exact[2], abs=180 / 4096 + 1e-9)
    assert abs(exact[2]) > 100
    assert aria.encoder_pose.th_deg == pytest.approx(exact[2] * 0.00153 / (2 * math.pi / 4096),
                                                     abs=0.00153 * 180 / math.pi)


# ---------------------------------------------------------------- sim-robot never overwrites a log unasked

@pytest.mark.parametrize("option", ["--truth", "--command-log"])
def test_sim_robot_refuses_to_overwrite_a_log_without_force(tmp_path, option):
    log = tmp_path / "old.log"
    log.write_text("a log from yesterday\n")
    line = one_line_error(run_cli("sim-robot", "--tcp", "127.0.0.1:0", "--max-time", "0.2", option, log),
                          str(log), "--force")
    assert "exists" in line
    assert log.read_text() == "a log from yesterday\n"


def test_sim_robot_overwrites_with_force(tmp_path):
    truth, commands = tmp_path / "truth.sonarlog", tmp_path / "commands.csv"
    truth.write_text("old\n")
    commands.write_text("old\n")
    result = run_cli("sim-robot", "--tcp", "127.0.0.1:0", "--max-time", "0.2", "--truth", truth,
                     "--command-log", commands, "--force")
    assert result.exit_code == 0, result.output
    assert read_log(truth).header["source"] == "sim-robot truth"
    assert commands.read_text() == "t_s,command,argument\n"


def test_sim_robot_refuses_one_file_for_both_logs(tmp_path):
    log = tmp_path / "both.log"
    one_line_error(run_cli("sim-robot", "--tcp", "127.0.0.1:0", "--max-time", "0.2", "--truth", log,
                           "--command-log", tmp_path / "." / "both.log"), "same file", str(log), code=2)
    assert not log.exists()
