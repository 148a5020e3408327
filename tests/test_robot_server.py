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
from sonargrid_cli.resources import CONFIGS_DIR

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
    assert sip.th == round(math.radians(181.0) / (2 * math.pi / 4096)) - 4096


def test_heading_command_turns_to_the_setpoint():
    robot, _ = opened()
    robot.data_received(arcos.enable(1) + arcos.setrv(90) + arcos.dhead(90), 0.1)
    for k in range(1, 40):
        robot.data_received(arcos.pulse(), 0.1 + 0.1 * k)
    assert math.degrees(robot.kin.odo_th_rad) == pytest.approx(90, abs=0.2)
    assert robot.kin.w == pytest.approx(0, abs=1.5)


def test_sonar_fires_in_turn_and_reports_in_the_next_sip():
    robot = build_robot(WORLD, "amigo-sh", (1.0, 2.0, 0.0), np.random.default_rng(0))
    robot, _ = opened(robot)
    robot.data_received(arcos.sonar(1), 0.05)
    out = [p for p in robot.advance(1.05) if p.kind == "sip"]
    numbers = [r.sonar for p in out for r in p.readings]
    assert numbers[:10] == [0, 1, 2, 3, 4, 5, 6, 7, 0, 1]
    assert len(numbers) == 25  # one every 40 ms for 1 s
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
