"""Drive files become velocity commands; kinematics and odometry drift."""

import math

import numpy as np
import pytest

from sonargrid_cli.errors import InputError
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.formats.drive import VelocityCommand, drive_from_dict, load_drive
from sonargrid_cli.sim.experiment import simulate_run
from sonargrid_cli.sim.motion import Calibration, OdometryNoise, draw_calibration, simulate_motion

EXACT = OdometryNoise(scale_sigma=0, base_sigma=0, slip_m_per_sqrt_m=0, tracking_sigma_mm_s=0)


def test_uturn_drive_is_five_minutes_of_alternating_u_turns():
    drive = load_drive(CONFIGS_DIR / "drives" / "uturn.yaml")
    assert drive.commands[:4] == (VelocityCommand(200, 0, 20), VelocityCommand(0, 36, 5),
                                  VelocityCommand(200, 0, 20), VelocityCommand(0, -36, 5))
    assert len(drive.commands) == 24 and drive.duration_s == pytest.approx(300)
    assert drive.start_pose == (1.0, 2.0, 0.0)


def test_segments_of_every_shape_and_sign():
    drive = drive_from_dict({"segments": [{"forward_mm": -500, "speed_mm_s": 250},
                                          {"turn_deg": -90, "rate_deg_s": 45},
                                          {"v_mm_s": 100, "w_deg_s": 10, "duration_s": 3},
                                          {"pause_s": 2}], "repeat": 2})
    assert drive.commands[:4] == (VelocityCommand(-250, 0, 2), VelocityCommand(0, -45, 2),
                                  VelocityCommand(100, 10, 3), VelocityCommand(0, 0, 2))
    assert drive.start_pose == (0.0, 0.0, 0.0) and drive.duration_s == pytest.approx(18)


@pytest.mark.parametrize("doc, where", [
    ({"segments": []}, "segments"),
    ({"segments": [{"forward_mm": 1000}]}, "segments[0]"),
    ({"segments": [{"pause_s": 1}, {"turn_deg": 90, "rate_deg_s": 0}]}, "segments[1].rate_deg_s"),
    ({"segments": [{"forward_mm": "far", "speed_mm_s": 100}]}, "segments[0].forward_mm"),
    ({"segments": [{"pause_s": 1}], "repeat": 0}, "repeat"),
    ({"segments": [{"pause_s": 1}], "start_pose": [1, 2]}, "start_pose"),
])
def test_bad_drive_names_file_and_key(doc, where):
    with pytest.raises(InputError) as err:
        drive_from_dict(doc, "d.yaml")
    assert str(err.value).startswith("d.yaml: " + where)


def test_exact_kinematics_square_and_arc():
    commands = [VelocityCommand(200, 0, 10), VelocityCommand(0, 45, 2),  # 2 m, then 90 deg
                VelocityCommand(100, 30, 6)]  # half circle of radius 0.1 / (pi/6) m
    times = np.array([10.0, 12.0, 18.0])
    odom, truth = simulate_motion(commands, times, EXACT, Calibration(), np.random.default_rng(0))
    radius = 0.1 / math.radians(30)
    expected = np.array([[2, 0, 0], [2, 0, math.pi / 2], [2 - 2 * radius, 0, 3 * math.pi / 2]])
    assert odom == pytest.approx(expected, abs=1e-6)
    assert truth == pytest.approx(expected, abs=1e-6)


def test_a_larger_right_wheel_curves_the_true_path_left():
    odom, truth = simulate_motion([VelocityCommand(200, 0, 10)], np.array([10.0]), EXACT,
                                  Calibration(1.0, 1.001, 1.0), np.random.default_rng(0))
    assert odom[0] == pytest.approx([2, 0, 0])
    # right wheel travels 2.002 m, left 2 m: heading 0.002 / 0.24 rad, offset d * th / 2
    th = 0.002 / 0.24
    assert truth[0, 2] == pytest.approx(th, rel=1e-3)
    assert truth[0, 1] == pytest.approx(2.001 * th / 2, rel=1e-2)


def test_calibration_is_per_robot_and_small():
    cal = draw_calibration(OdometryNoise(), np.random.default_rng(4))
    for scale in (cal.left_scale, cal.right_scale):
        assert abs(scale - 1) < 5e-4
    assert abs(cal.base_scale - 1) < 0.015


def test_odometry_drift_grows_but_stays_small():
    errors = []
    for seed in range(4):
        _, f = simulate_run(CONFIGS_DIR / "worlds" / "empty-4x4.yaml",
                            drive_from_dict({"start_pose": [0.5, 2, 0], "repeat": 3, "segments": [
                                {"forward_mm": 3000, "speed_mm_s": 200}, {"turn_deg": 180, "rate_deg_s": 36},
                                {"forward_mm": 3000, "speed_mm_s": 200}, {"turn_deg": -180, "rate_deg_s": 36}]}),
                            seed=seed)
        pos = np.hypot(f.x_mm - f.true_x_mm, f.y_mm - f.true_y_mm)
        head = np.abs((f.th_deg - f.true_th_deg + 180) % 360 - 180)
        errors.append((pos.iloc[: len(f) // 10].max(), pos.iloc[-len(f) // 10:].max(), head.max()))
    early, late, heading = np.array(errors).T
    assert np.all(late > early)  # it grows
    assert late.max() < 150 and heading.max() < 5.0  # mm, deg: small over 2.5 minutes
    assert late.mean() > 5  # but it is there


DRIVE_WITH_LINES = """name: lines
start_pose: [1.0, 2.0, 0.0]
segments:
  - {forward_mm: 1000, speed_mm_s: 200}
  - {goto: [2, 3]}
  - {pause_s: 1}
"""


@pytest.mark.parametrize("old, new, line, where", [
    ("speed_mm_s: 200", "speed_mm_s: 0", 4, "segments[0].speed_mm_s"),
    ("{goto: [2, 3]}", "{goto: [2, x]}", 5, "segments[1].goto[1]"),
    ("{goto: [2, 3]}", "{goto: [2, 3], speed_mm_s: -5}", 5, "segments[1].speed_mm_s"),
    ("{goto: [2, 3]}", "{goto: [2, 3], heading: 5}", 5, "segments[1]"),
    ("{pause_s: 1}", "{pause_s: .nan}", 6, "segments[2].pause_s"),
    ("[1.0, 2.0, 0.0]", "[1.0, 2.0]", 2, "start_pose"),
    ("name: lines", "name: lines\nrepeats: 2", 2, "repeats"),
])
def test_drive_errors_name_file_line_and_key(tmp_path, old, new, line, where):
    path = tmp_path / "d.yaml"
    path.write_text(DRIVE_WITH_LINES.replace(old, new))
    with pytest.raises(InputError) as err:
        load_drive(path)
    assert str(err.value).startswith(f"{path}:{line}: {where}: "), str(err.value)


def test_world_and_drive_errors_are_one_cli_line_with_file_and_line(tmp_path):
    from .conftest import one_line_error, run_cli

    world = tmp_path / "w.yaml"
    world.write_text("walls:\n  - {from: [0, 0], to: [4, 0], material: marble}\n")
    one_line_error(run_cli("simulate", world, "--out", tmp_path / "o"),
                   f"{world}:2", "walls[0].material", "unknown material 'marble'", "paint")
    drive = tmp_path / "d.yaml"
    drive.write_text(DRIVE_WITH_LINES.replace("{goto: [2, 3]}", "{goto: [2, x]}"))
    one_line_error(run_cli("simulate", CONFIGS_DIR / "worlds" / "empty-4x4.yaml", "--drive", drive,
                           "--out", tmp_path / "o"), f"{drive}:5", "segments[1].goto[1]")
