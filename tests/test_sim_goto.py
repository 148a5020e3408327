"""Waypoints in drive files: a turn toward the point, then straight to it."""

import math

import numpy as np
import pytest

from sonargrid_cli.errors import InputError
from sonargrid_cli.formats.drive import VelocityCommand, drive_from_dict
from sonargrid_cli.sim.motion import Calibration, OdometryNoise, simulate_motion
from sonargrid_cli.formats.path import advance, sample_path

EXACT = OdometryNoise(scale_sigma=0, base_sigma=0, slip_m_per_sqrt_m=0, tracking_sigma_mm_s=0)


def truth_at_end(drive):
    """The noise-free motion model's final pose, in the start frame (x_m, y_m, th_rad)."""
    t = np.array([drive.duration_s + 0.05])  # past the end: the last step has finished
    _, truth = simulate_motion(drive.commands, t, EXACT, Calibration(), np.random.default_rng(0))
    return truth[-1]


def test_goto_is_a_turn_then_a_straight_with_hand_checked_durations():
    drive = drive_from_dict({"start_pose": [0, 0, 0], "segments": [
        {"goto": [3, 4]},                                        # 53.13 deg left, 5 m
        {"goto": [3, 0], "speed_mm_s": 100, "rate_deg_s": 45},   # 143.13 deg right, 4 m
    ]})
    turn1 = math.degrees(math.atan2(4, 3))
    assert drive.commands[0] == VelocityCommand(0.0, 36.0, pytest.approx(turn1 / 36))
    assert drive.commands[1] == VelocityCommand(200.0, 0.0, pytest.approx(25.0))
    assert drive.commands[2] == VelocityCommand(0.0, -45.0, pytest.approx((90 + turn1) / 45))
    assert drive.commands[3] == VelocityCommand(100.0, 0.0, pytest.approx(40.0))
    assert drive.segment_of == (0, 0, 1, 1)


def test_goto_along_the_heading_needs_no_turn_and_turns_the_shorter_way():
    drive = drive_from_dict({"start_pose": [1, 1, 90], "segments": [
        {"goto": [1, 3]}, {"goto": [0.9, 3.1]}]})
    assert drive.commands[0] == VelocityCommand(200.0, 0.0, pytest.approx(10.0))
    assert drive.commands[1].w_deg_s == 36.0 and drive.commands[1].duration_s == pytest.approx(45 / 36)


@pytest.mark.parametrize("start", [(0.0, 0.0, 0.0), (1.0, 2.0, 90.0), (-2.0, 0.5, -137.0)])
def test_gotos_reach_their_points_in_the_noise_free_motion_model(start):
    points = [[3.0, 1.0], [3.2, 3.7], [0.4, 2.9], [-1.0, -1.5]]
    drive = drive_from_dict({"start_pose": list(start), "segments": [{"goto": p} for p in points]})
    x, y, _ = truth_at_end(drive)
    th0 = math.radians(start[2])
    world = (start[0] + x * math.cos(th0) - y * math.sin(th0), start[1] + x * math.sin(th0) + y * math.cos(th0))
    assert world == pytest.approx(tuple(points[-1]), abs=0.005)
    # and the ideal path passes through every waypoint
    _, px, py, _ = sample_path(drive.start_pose, drive.commands)
    for p in points:
        assert np.hypot(px - p[0], py - p[1]).min() < 1e-6


def test_repeated_gotos_drive_the_same_loop_each_time():
    loop = {"start_pose": [0, 0, 0], "repeat": 3, "segments": [{"goto": [2, 0]}, {"goto": [2, 2]}, {"goto": [0, 0]}]}
    drive = drive_from_dict(loop)
    # lap 1: 2 m east; turn 90 left, 2 m; turn 135 left, 2.83 m home (5 commands). Laps 2
    # and 3 start facing -135 deg: first a 135 deg left turn, then the same (6 each)
    flat = [[c.v_mm_s, c.w_deg_s, c.duration_s] for c in drive.commands]
    assert len(flat) == 17 and flat[5:11] == [pytest.approx(c) for c in flat[11:]]
    assert flat[5] == pytest.approx([0.0, 36.0, 135 / 36])
    assert flat[:5] == [pytest.approx(c) for c in flat[6:11]]
    x, y, _ = truth_at_end(drive)
    assert (x, y) == pytest.approx((0.0, 0.0), abs=0.005)


def test_a_goto_to_where_the_robot_is_adds_nothing_and_a_drive_that_never_moves_is_refused():
    drive = drive_from_dict({"start_pose": [1, 1, 0], "segments": [{"goto": [1, 1]}, {"pause_s": 2}]})
    assert drive.commands == (VelocityCommand(0.0, 0.0, 2.0),) and drive.segment_of == (1,)
    with pytest.raises(InputError, match="^d.yaml: segments: the robot never moves"):
        drive_from_dict({"start_pose": [1, 1, 0], "segments": [{"goto": [1, 1]}]}, "d.yaml")


def test_advance_is_the_closed_form_arc():
    # a quarter circle of radius 1 m to the left from the origin ends at (1, 1), facing north
    assert advance((0, 0, 0), 0.5, 0.5, math.pi) == pytest.approx((1.0, 1.0, math.pi / 2))
    assert advance((1, 2, math.pi / 2), 0.2, 0.0, 5.0) == pytest.approx((1.0, 3.0, math.pi / 2))


def test_motion_model_follows_commands_that_end_between_its_steps():
    # 1.005 s at 200 mm/s is 201 mm: half of the last 10 ms step counts
    x, y, th = truth_at_end(drive_from_dict({"segments": [{"v_mm_s": 200, "w_deg_s": 0, "duration_s": 1.005}]}))
    assert (x, y, th) == pytest.approx((0.201, 0.0, 0.0), abs=1e-9)
    # a turn of 1.2345 s at 36 deg/s, then 1 m: the heading is exact, not rounded to a step
    drive = drive_from_dict({"segments": [{"turn_deg": 44.442, "rate_deg_s": 36}, {"forward_mm": 1000, "speed_mm_s": 200}]})
    x, y, th = truth_at_end(drive)
    a = math.radians(44.442)
    assert (x, y, th) == pytest.approx((math.cos(a), math.sin(a), a), abs=1e-4)
