"""Drives must not pass through walls: the ideal path against the robot's disc."""

import pytest

from sonargrid_cli.errors import InputError
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.sim.clearance import check_clearance, first_contact
from sonargrid_cli.formats.drive import drive_from_dict, load_drive
from sonargrid_cli.sim.experiment import simulate_run
from sonargrid_cli.formats.world import load_world, world_from_dict

from .conftest import one_line_error, run_cli

EMPTY = CONFIGS_DIR / "worlds" / "empty-4x4.yaml"  # walls x 0..4, y 0..4
R = 0.18  # AmigoBot radius


def drive_file(tmp_path, text):
    path = tmp_path / "d.yaml"
    path.write_text(text)
    return path


INTO_EAST_WALL = """name: crash
start_pose: [1.0, 2.0, 0.0]
segments:
  - {turn_deg: 90, rate_deg_s: 45}
  - {turn_deg: -90, rate_deg_s: 45}
  - {forward_mm: 3000, speed_mm_s: 200}
"""


def test_a_drive_into_a_wall_is_refused_at_its_segment_place_and_time(tmp_path):
    world, drive = load_world(EMPTY), load_drive(drive_file(tmp_path, INTO_EAST_WALL))
    hit = first_contact(world, drive, R)
    # the disc touches x = 4 when the centre passes x = 4 - 0.18 = 3.82 m, after
    # 4 s of turning and 2.82 m at 0.2 m/s: t = 4 + 14.1 s (to within the 5 mm sampling)
    assert hit.segment == 2 and hit.command == 2
    assert hit.x_m == pytest.approx(3.82, abs=0.006) and hit.y_m == pytest.approx(2.0)
    assert hit.t_s == pytest.approx(18.1, abs=0.03)
    assert hit.distance_m < R and world.walls[hit.wall].start[0] == world.walls[hit.wall].end[0] == 4
    with pytest.raises(InputError) as err:
        check_clearance(world, drive, R)
    msg = str(err.value)
    assert msg.startswith(f"{tmp_path / 'd.yaml'}:6: segments[2]: ")  # file:line of the segment
    assert "walls[0]" in msg and "(3.82, 2.00)" in msg and "t = 18.1 s" in msg and "\n" not in msg


@pytest.mark.parametrize("end_y, touches", [(1.83, True), (1.81, False)])
def test_passing_a_wall_end_closer_than_the_radius_touches_it(end_y, touches):
    # along y = 2 past the free end (3, end_y) of a wall: the gap is 2 - end_y
    world = world_from_dict({"walls": [{"from": [3, -1], "to": [3, end_y]}]})
    drive = drive_from_dict({"start_pose": [1, 2, 0], "segments": [{"goto": [5, 2]}]})
    hit = first_contact(world, drive, R)
    assert (hit is not None) == touches
    if touches:  # first inside the disc where (x - 3)^2 + 0.17^2 = 0.18^2: x = 3 - 0.0592
        assert hit.x_m == pytest.approx(2.9408, abs=0.006) and 0.17 <= hit.distance_m < R


def test_an_arc_is_checked_along_the_arc_not_its_chord():
    # a half circle of radius 1 m about (2, 2), from (2, 1) round by (3, 2) to (2, 3);
    # its chord stays 1 m from the wall x = 3.5, the arc comes within 0.5 m
    world = world_from_dict({"walls": [{"from": [3.5, 0], "to": [3.5, 4]}]})
    arc = {"v_mm_s": 200, "w_deg_s": 11.459156, "duration_s": 15.70796}
    drive = drive_from_dict({"start_pose": [2, 1, 0], "segments": [arc]})
    assert first_contact(world, drive, 0.45) is None
    hit = first_contact(world, drive, 0.55)
    assert hit is not None and hit.x_m == pytest.approx(2.95, abs=0.01)


def test_a_start_inside_the_disc_names_the_start_pose():
    world = load_world(EMPTY)
    drive = drive_from_dict({"start_pose": [0.1, 2, 0], "segments": [{"pause_s": 1}]}, "d.yaml")
    with pytest.raises(InputError, match=r"^d\.yaml: start_pose: .*t = 0\.0 s"):
        check_clearance(world, drive, R)


def test_invisible_walls_still_stop_the_robot():
    world = world_from_dict({"walls": [{"from": [2, 0], "to": [2, 4], "material": {"sonar_visible": False}}]})
    drive = drive_from_dict({"start_pose": [1, 2, 0], "segments": [{"goto": [3, 2]}]})
    assert first_contact(world, drive, R) is not None


def test_simulate_refuses_the_drive_before_simulating(tmp_path):
    drive = drive_file(tmp_path, INTO_EAST_WALL)
    with pytest.raises(InputError, match="segments\\[2\\]"):
        simulate_run(EMPTY, drive)
    line = one_line_error(run_cli("simulate", EMPTY, "--drive", drive, "--out", tmp_path / "out"),
                          f"{drive}:6", "segments[2]", "(3.82, 2.00)", "t = 18.1 s")
    assert "walls[0]" in line
