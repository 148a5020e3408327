"""``sonargrid import player``: Player/Stage writelog text logs, on fixtures written from Player's
data-logging documentation (tests/fixtures/player/); the expected rows are worked out by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sonargrid_cli.errors import InputError
from sonargrid_cli.imports.player import PlayerImportWarning, import_player
from sonargrid_cli.logs import load_robot, read_log

FIXTURES = Path(__file__).parent / "fixtures" / "player"
HEAD = "0000000100.000 16777343 6665"  # time host robot


def test_a_p2os_sonar_log_with_its_geometry():
    with pytest.warns(PlayerImportWarning):
        header, frame = import_player(FIXTURES / "p2os-sonar.log", load_robot("p3dx"))
    # the 4:1 geometry line: metres and radians -> mm and degrees (1.571 rad = 90.012 deg, 0.873 = 50.019, ...)
    assert header["sonars"] == [[75.0, 130.0, 90.012], [115.0, 115.0, 50.019], [150.0, 80.0, 30.023],
                                [170.0, 25.0, 10.027], [170.0, -25.0, -10.027], [150.0, -80.0, -30.023],
                                [115.0, -115.0, -50.019], [75.0, -130.0, -90.012]]
    assert header["mounts_from"] == "log line 9" and header["player_version"] == "2.0.5"
    assert header["max_range_mm"] == 5000.0 and header["used_sonars"] == list(range(8))
    assert header["start_odometry"] == [1000.0, 2000.0, 90.012]
    # two sonar messages between the poses; the third, after the last pose, is dropped
    assert frame["t_s"].tolist() == [0.05] * 8 + [0.15] * 8
    assert frame["sonar"].tolist() == list(range(8)) * 2
    assert frame["range_mm"].tolist() == [1000, 2000, 5000, 500, 250, 3210, 4999, 5000] + [1500] * 8
    # the robot faces +y at (1, 2) and drives 0.1 m along it: in its start frame, along x
    assert frame["x_mm"].tolist() == [50.0] * 8 + [150.0] * 8
    assert np.allclose(frame["y_mm"], 0.0, atol=0.1) and (frame["th_deg"] == 0).all()


def test_the_p2os_log_says_what_it_dropped_and_skipped():
    with pytest.warns(PlayerImportWarning) as caught:
        import_player(FIXTURES / "p2os-sonar.log", load_robot("p3dx"))
    messages = [str(w.message) for w in caught]
    assert any("dropped 8 reading(s)" in m for m in messages)
    assert any("skipped 1 laser message(s)" in m for m in messages)
    assert any("skipped 1 position2d:0 4:1 message(s)" in m for m in messages)


def test_a_stage_ranger_log_with_device_and_element_poses():
    with pytest.warns(PlayerImportWarning, match="position2d:0 4:1"):
        header, frame = import_player(FIXTURES / "stage-ranger.log", load_robot("p3dx"))
    # the device sits at (0.1, 0) facing back (pi); element 0 is 0.05 ahead of it, element 1 0.05 to its
    # left facing left: in the robot's frame (0.05, 0) facing back, and (0.1, -0.05) facing right
    assert header["sonars"] == [[50.0, 0.0, 180.0], [100.0, -50.0, -90.0]]
    assert header["max_range_mm"] == 3000.0  # the 4:5 config's max_range, not the profile's 5000
    assert header["sonar_device"] == "ranger:1" and header["player_version"] == "3.0.2"
    assert frame["t_s"].tolist() == [0.1, 0.1] and frame["x_mm"].tolist() == [20.0, 20.0]
    assert frame["range_mm"].tolist() == [2500, 3000]


def test_without_geometry_the_robot_profile_gives_the_mounts():
    header, frame = import_player(FIXTURES / "no-geometry.log", load_robot("amigo"))
    assert header["sonars"] == [list(m) for m in load_robot("amigo").sonars]
    assert header["mounts_from"] == "robot amigo"
    assert frame["range_mm"].tolist() == [800, 900, 1000, 1100, 1200, 1300, 1400, 1500]
    assert frame["th_deg"].tolist() == [5.73] * 8  # halfway to 0.2 rad: 0.1 rad = 5.730 deg


def write(tmp_path, *lines) -> Path:
    path = tmp_path / "bad.log"
    path.write_text("## Player version 3.0.2 \n" + "".join(line + "\n" for line in lines))
    return path


ODOM = f"{HEAD} position2d 00 001 001 +0.000 +0.000 +0.000 +0.000 +0.000 +0.000 0"
ODOM_LATER = ODOM.replace("0000000100.000", "0000000101.000")


@pytest.mark.parametrize("lines, line, words", [
    ([ODOM, f"{HEAD} sonar"], 3, ["found 4 fields"]),
    ([ODOM, f"{HEAD} sonar 00 001 001 0008 1.0 2.0"], 3, ["ends before its range"]),
    ([ODOM, f"{HEAD} sonar 00 001 001 0002 1.0 2.0 3.0"], 3, ["2 ranges", "found 4"]),
    ([ODOM, f"{HEAD} sonar 00 001 001 0002 1.0 abc"], 3, ["range", "'abc' is not a number"]),
    ([ODOM, f"{HEAD} sonar 00 001 001 0002 1.0 -0.5"], 3, ["negative"]),
    ([ODOM, "nan 16777343 6665 sonar 00 001 001 0001 1.0"], 3, ["time", "not a finite number"]),
    ([ODOM, f"{HEAD} position2d 00 001 001 +0.000 +0.000"], 3, ["ends before its px, py, pa"]),
    ([ODOM, f"{HEAD} sonar 00 004 001 0002 0.1 0.0 0.0"], 3, ["2 sonar poses"]),
    ([ODOM_LATER, ODOM, f"{HEAD} sonar 00 001 001 0001 1.0"], 3, ["position2d:0 time 100", "goes back"]),
    ([ODOM, f"{HEAD} sonar 00 001 001 0001 1.0", "1.0 7 6665 sonar 00 001 001 0001 1.0"], 4,
     ["a second sonar:0", "one robot's log"]),
])
def test_a_bad_line_is_one_error_naming_the_file_and_line(tmp_path, lines, line, words):
    path = write(tmp_path, *lines)
    with pytest.raises(InputError) as info:
        import_player(path, load_robot("p3dx"))
    message = str(info.value)
    assert message.startswith(f"{path}:{line}: ") and "\n" not in message, message
    for w in words:
        assert w in message, (w, message)


def test_more_ranges_than_the_profile_has_sonars_names_the_line_and_the_option(tmp_path):
    ranges = " ".join(["1.0"] * 16)
    path = write(tmp_path, ODOM, f"{HEAD} sonar 00 001 001 0016 {ranges}", ODOM_LATER)
    with pytest.raises(InputError, match=r"bad.log:3: sonar:0: a message of 16 ranges, but robot profile "
                                         r"'amigo' has 8 sonars: give the right one with --robot"):
        import_player(path, load_robot("amigo"))


def test_several_sonar_devices_need_a_choice(tmp_path):
    path = write(tmp_path, ODOM, f"{HEAD} sonar 00 001 001 0001 1.0", f"{HEAD} sonar 01 001 001 0001 2.0",
                 ODOM_LATER)
    with pytest.raises(InputError, match=r"several sonar devices \(sonar:0, sonar:1\): choose one with --sonar"):
        import_player(path, load_robot("p3dx"))
    header, frame = import_player(path, load_robot("p3dx"), sonar="sonar:1")
    assert frame["range_mm"].tolist() == [2000] and header["sonar_device"] == "sonar:1"
    with pytest.raises(InputError, match="no sonar messages from ranger:0"):
        import_player(path, load_robot("p3dx"), sonar="ranger:0")


def test_several_odometry_devices_need_a_choice(tmp_path):
    moved = f"{HEAD} position2d 01 001 001 +5.000 +0.000 +0.000 +0.000 +0.000 +0.000 0"
    path = write(tmp_path, ODOM, moved, f"{HEAD} sonar 00 001 001 0001 1.0", ODOM_LATER,
                 moved.replace("0000000100.000", "0000000101.000"))
    with pytest.raises(InputError, match=r"several odometry devices \(position2d:0, position2d:1\)"):
        import_player(path, load_robot("p3dx"))
    header, _ = import_player(path, load_robot("p3dx"), position="position2d:1")
    assert header["position_device"] == "position2d:1" and header["start_odometry"] == [5000.0, 0.0, 0.0]


def test_a_ranger_rangestamped_message_gives_its_ranges(tmp_path):
    # 1:2: the ranges first, then have_geom (0: no geometry follows)
    path = write(tmp_path, ODOM, f"{HEAD} ranger 00 001 002 0003 0.500 1.000 9.000 0", ODOM_LATER)
    header, frame = import_player(path, load_robot("p3dx"))
    assert frame["range_mm"].tolist() == [500, 1000, 5000] and header["sonar_device"] == "ranger:0"


def test_a_log_without_sonar_or_odometry_says_which(tmp_path):
    with pytest.raises(InputError, match="no sonar messages"):
        import_player(write(tmp_path, ODOM, ODOM_LATER), load_robot("p3dx"))
    with pytest.raises(InputError, match="no odometry messages"):
        import_player(write(tmp_path, f"{HEAD} sonar 00 001 001 0001 1.0"), load_robot("p3dx"))


def test_the_command_writes_a_log_the_reader_takes(tmp_path, cli, expect_error):
    out = tmp_path / "p2os.sonarlog"
    result = cli("import", "player", FIXTURES / "p2os-sonar.log", "--out", out, "--start-pose", "1,2,90")
    assert result.exit_code == 0, result.output
    assert "warning: " in result.stderr and "16 readings of sonar:0" in result.stderr
    log = read_log(out)
    assert len(log) == 16 and log.header["start_pose"] == [1.0, 2.0, 90.0] and log.header["source"] == "player"
    expect_error(cli("import", "player", FIXTURES / "p2os-sonar.log", "--out", out), "exists", "--force")
    expect_error(cli("import", "player", FIXTURES / "p2os-sonar.log", "--out", tmp_path / "x.sonarlog",
                     "--sonar", "sonar"), "INTERFACE:INDEX", code=2)
    bad = write(tmp_path, ODOM, f"{HEAD} sonar")
    expect_error(cli("import", "player", bad, "--out", tmp_path / "y.sonarlog"), "bad.log:3", "found 4 fields")
