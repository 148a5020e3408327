"""``sonargrid import table``: specs and small tables written here, imported, compared by hand."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from sonargrid_cli.imports.table import import_table
from sonargrid_cli.logs import read_log
from sonargrid_cli.resources import CONFIGS_DIR
from .conftest import one_line_error, run_cli

EXAMPLE = CONFIGS_DIR / "imports" / "table-example.yaml"


def test_the_example_spec_imports_cleanly(tmp_path):
    out = tmp_path / "example.sonarlog"
    result = run_cli("import", "table", EXAMPLE, "--out", out)
    assert result.exit_code == 0, result.output
    assert result.stderr.strip().splitlines()[-1].startswith("70 readings of sonars 0,1,2,3,4,5,6,7 over 1.8 s")
    log = read_log(out)
    assert log.header["source"] == "table" and log.robot == "amigo"
    assert log.header["used_sonars"] == list(range(8))
    assert log.header["start_odometry"] == [1000.0, 500.0, 90.0]  # 100 cm, 50 cm, 900 tenths
    f = log.frame
    # 10 cycles 200 ms apart; sonars 6 and 7 fire every other cycle (empty cells are no reading)
    assert len(f) == 10 * 6 + 5 * 2
    assert f["sonar"].value_counts().to_dict() == {**{i: 10 for i in range(6)}, 6: 5, 7: 5}
    # the robot drives 40 mm per 200 ms along its heading: 20 mm at t = 0.1 s, in the start frame
    cycle = np.round((f["t_s"].to_numpy() - 0.1) / 0.2).astype(int)
    np.testing.assert_allclose(f["t_s"], 0.1 + 0.2 * cycle, atol=1e-9)
    np.testing.assert_allclose(f["x_mm"], 20.0 + 40.0 * cycle)
    assert (f["y_mm"] == 0).all() and (f["th_deg"] == 0).all()
    # cm -> mm; the 0 sentinel is no echo, written as the maximum range
    expected = {0: 1400, 1: 2172, 2: 5000, 3: 5000, 4: 2172, 5: 1400, 6: 2514, 7: 2514}
    assert (f["range_mm"] == f["sonar"].map(expected)).all()


def write(tmp_path: Path, spec: str, **files: str) -> Path:
    for name, text in files.items():
        (tmp_path / name).write_text(textwrap.dedent(text).lstrip())
    path = tmp_path / "spec.yaml"
    path.write_text(textwrap.dedent(spec).lstrip())
    return path


SPEC = """
    sonars: [[100, 0, 0], [0, 100, 90]]
    robot_name: course-bot
    max_range_mm: 3000
    pose_lookup: {lookup}
    poses:
      file: poses.txt
      delimiter: whitespace
      header: false
      columns: {{t: 0, x: 1, y: 2, th: 3}}
      units: {{t: s, xy: m, th: rad}}
    ranges:
      file: ranges.csv
      delimiter: ";"
      columns: {{t: t_us, sonars: {{1: left, 0: front}}}}
      units: {{t: us, range: mm}}
      no_echo: [-1, "max"]
      no_reading: ["-"]
"""
POSES = f"""
    0.0   0.0 0.0 0.0
    1.0   1.0 0.0 0.0
    2.0   1.0 0.0 {math.pi / 2}
"""
RANGES = """
    t_us;front;left
    500000;800;-
    1500000;max;1200
    2000000;4000.4;-1
"""


@pytest.mark.parametrize("lookup, x_m, th_deg", [
    ("interpolate", [0.5, 1.0, 1.0, 1.0], [0.0, 45.0, 45.0, 90.0]),
    ("previous", [0.0, 1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 90.0]),
    ("nearest", [0.0, 1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 90.0]),  # 0.5 s: a tie takes the earlier pose
])
def test_units_sentinels_numbered_columns_and_lookups(tmp_path, lookup, x_m, th_deg):
    spec = write(tmp_path, SPEC.format(lookup=lookup), **{"poses.txt": POSES, "ranges.csv": RANGES})
    header, frame = import_table(spec)
    assert header["robot"] == "course-bot" and header["used_sonars"] == [0, 1]
    assert header["sonars"] == [[100.0, 0.0, 0.0], [0.0, 100.0, 90.0]] and header["max_range_mm"] == 3000
    # rows: 0.5 s front 800; 1.5 s front no echo, left 1200; 2.0 s front 4000.4 (beyond max), left no echo
    assert frame["t_s"].tolist() == [0.5, 1.5, 1.5, 2.0, 2.0][:len(frame)]
    assert frame["sonar"].tolist() == [0, 0, 1, 0, 1]
    assert frame["range_mm"].tolist() == [800, 3000, 1200, 3000, 3000]
    np.testing.assert_allclose(frame["x_mm"], np.array([x_m[0], x_m[1], x_m[2], x_m[3], x_m[3]]) * 1000)
    np.testing.assert_allclose(frame["th_deg"], [th_deg[0], th_deg[1], th_deg[2], th_deg[3], th_deg[3]])


def test_existing_output_needs_force(tmp_path):
    out = tmp_path / "x.sonarlog"
    out.write_text("keep me\n")
    one_line_error(run_cli("import", "table", EXAMPLE, "--out", out), str(out), "exists (use --force")
    assert out.read_text() == "keep me\n"
    result = run_cli("import", "table", EXAMPLE, "--out", out, "--force")
    assert result.exit_code == 0, result.output
    assert len(read_log(out)) == 70


def spec_error(tmp_path, spec, *words, poses=POSES, ranges=RANGES):
    path = write(tmp_path, spec, **{"poses.txt": poses, "ranges.csv": ranges})
    out = tmp_path / "x.sonarlog"
    line = one_line_error(run_cli("import", "table", path, "--out", out), *words)
    assert not out.exists()
    return line


BASE = SPEC.format(lookup="interpolate")


@pytest.mark.parametrize("edit, words", [
    (("pose_lookup: interpolate", "pose_lookup: closest"), ("spec.yaml:4:", "pose_lookup", "nearest")),
    (("robot_name: course-bot", "robt: amigo"), ("spec.yaml:2:", "robt: unknown key",)),
    (("robot_name: course-bot", "robot: amigo"), ("spec.yaml", "either 'robot'",)),
    (("robot_name: course-bot", "robot: r2d2\nrobt: x"), ("spec.yaml",)),
    (("max_range_mm: 3000", "max_range_mm: .nan"), ("spec.yaml:3:", "max_range_mm", "finite")),
    (("{t: s, xy: m, th: rad}", "{t: s, xy: m, th: grad}"), ("spec.yaml:10:", "poses.units.th", "tenths_deg")),
    (("{t: us, range: mm}", "{t: us}"), ("spec.yaml:15:", "ranges.units", "missing the key 'range'")),
    (("{1: left, 0: front}", "{2: left, 0: front}"), ("spec.yaml:14:", "sonar 2 is not on the robot", "0-1")),
    (("{1: left, 0: front}", "{1: front, 0: front}"), ("spec.yaml:14:", "same column")),
    (("file: poses.txt", "file: nope.txt"), ("spec.yaml:6:", "poses.file", "no such file")),
    (("columns: {t: 0, x: 1", "columns: {t: time, x: 1"), ("spec.yaml:9:", "poses.columns.t", "header: false")),
    (("delimiter: whitespace", "delimiter: pipe"), ("spec.yaml:7:", "poses.delimiter")),
    (('no_reading: ["-"]', 'no_reading: ["-", -1]'), ("spec.yaml:17:", "ranges.no_reading: -1.0 is also in no_echo")),
])
def test_spec_errors_name_the_spec_line(tmp_path, edit, words):
    assert edit[0] in BASE
    spec_error(tmp_path, BASE.replace(*edit), *words)


def test_an_unknown_robot_profile_names_the_spec(tmp_path):
    lines = [line for line in BASE.splitlines() if "robot_name" not in line and "max_range_mm" not in line]
    spec = "\n".join(lines).replace("sonars: [[100, 0, 0], [0, 100, 90]]", "robot: r2d2")
    spec_error(tmp_path, spec, "spec.yaml:1:", "robot", "unknown robot 'r2d2'")


@pytest.mark.parametrize("poses, ranges, words", [
    (POSES, RANGES.replace("t_us;front;left", "t_us;frnt;left"),
     ("ranges.csv:1:", "no column 'front'", "t_us, frnt, left")),
    (POSES.replace("1.0   1.0 0.0", "1.0   1.0 O.0"), RANGES, ("poses.txt:2:", "column 2", "'O.0' is not a finite")),
    (POSES.replace("2.0   1.0", "1.0   1.0"), RANGES, ("poses.txt:3:", "repeats the previous row's time")),
    (POSES.replace("2.0   1.0", "0.5   1.0"), RANGES, ("poses.txt:3:", "goes back in time")),
    (POSES, RANGES.replace("    500000;", "    -1;"), ("ranges.csv:2:", "before the first pose", "poses.txt line 1",
                                             "1 range row(s)")),
    (POSES, RANGES.replace("2000000", "2500000"), ("ranges.csv:4:", "after the last pose", "poses.txt line 3")),
    (POSES, RANGES.replace("1200", "12OO"), ("ranges.csv:3:", "column 'left'", "'12OO'")),
    (POSES, RANGES.replace("800;-", "800;"), ("ranges.csv:2:", "column 'left': empty")),
    (POSES, RANGES.replace("800;-", "-800;-"), ("ranges.csv:2:", "negative range -800")),
    (POSES, RANGES.replace("800;-", "800;-;7"), ("ranges.csv:2:", "4 fields, but the header line has 3")),
    (POSES, RANGES.replace("1200", "1200;7"), ("ranges.csv:3:", "4 fields, but the first data line has 3")),
    (POSES.replace("1.0   1.0 0.0 0.0", "1.0   1.0 0.0 0.0 9"), RANGES, ("poses.txt:2:", "5 fields")),
    (POSES.replace(f"{math.pi / 2}", "inf"), RANGES, ("poses.txt:3:", "'inf' is not a finite number")),
    (POSES, "t_us;front;left\n", ("ranges.csv:1:", "no data rows")),
])
def test_data_mismatches_name_file_line_and_column(tmp_path, poses, ranges, words):
    spec_error(tmp_path, BASE, *words, poses=poses, ranges=ranges)


def test_only_no_reading_cells_is_an_error(tmp_path):
    ranges = "t_us;front;left\n500000;-;-\n"
    spec_error(tmp_path, BASE, "ranges.csv", "no readings", ranges=ranges)


# ------------------------------------------------------------ hardening (issue 20)

def _inputs(tmp_path):
    spec = write(tmp_path, BASE, **{"poses.txt": POSES, "ranges.csv": RANGES})
    return spec, {p: p.read_bytes() for p in tmp_path.iterdir()}


@pytest.mark.parametrize("target, role", [
    ("spec.yaml", "SPEC"), ("poses.txt", "the spec's poses file"), ("ranges.csv", "the spec's ranges file"),
    ("link-to-poses", "the spec's poses file"), ("hard-link-to-ranges", "the spec's ranges file"),
    ("./sub/../ranges.csv", "the spec's ranges file"),
])
def test_out_may_not_be_an_input_even_with_force(tmp_path, target, role):
    spec, before = _inputs(tmp_path)
    (tmp_path / "sub").mkdir()
    (tmp_path / "link-to-poses").symlink_to(tmp_path / "poses.txt")
    (tmp_path / "hard-link-to-ranges").hardlink_to(tmp_path / "ranges.csv")
    out = tmp_path / target
    line = one_line_error(run_cli("import", "table", spec, "--out", out, "--force"), str(out),
                          f"--out and {role} are the same file")
    assert "--force" not in line or "own file" in line
    assert {p: p.read_bytes() for p in before} == before  # every input as it was


def test_out_may_not_be_the_specs_robot_profile(tmp_path):
    from sonargrid_cli.logs.robots import ROBOTS_DIR

    (tmp_path / "bot.yaml").write_bytes((ROBOTS_DIR / "amigo.yaml").read_bytes())
    lines = [line for line in BASE.splitlines() if "robot_name" not in line and "max_range_mm" not in line]
    spec = write(tmp_path, "\n".join(lines).replace("sonars: [[100, 0, 0], [0, 100, 90]]", "robot: bot.yaml"),
                 **{"poses.txt": POSES, "ranges.csv": RANGES})
    profile = (tmp_path / "bot.yaml").read_bytes()
    one_line_error(run_cli("import", "table", spec, "--out", tmp_path / "bot.yaml", "--force"),
                   "--out and the spec's robot profile are the same file")
    assert (tmp_path / "bot.yaml").read_bytes() == profile
    result = run_cli("import", "table", spec, "--out", tmp_path / "x.sonarlog")
    assert result.exit_code == 0, result.output


def test_rosbag_out_may_not_be_the_bag(tmp_path):
    bag = tmp_path / "run.bag"
    bag.write_bytes(b"#ROSBAG V2.0\n not really")
    one_line_error(run_cli("import", "rosbag", bag, "--out", bag, "--force"), str(bag),
                   "--out and BAG are the same file")
    assert bag.read_bytes() == b"#ROSBAG V2.0\n not really"


@pytest.mark.parametrize("poses, words", [
    (POSES.replace("1.0   1.0 0.0 0.0", "1.0   1e300 0.0 0.0"), ("poses.txt:2:", "column 1", "1e300", "beyond")),
    (POSES.replace("1.0   1.0 0.0 0.0", "1.0   1.0 -1e12 0.0"), ("poses.txt:2:", "column 2", "-1e12", "beyond")),
    # within the file's bound, but farther from the first pose than a map holds (10 km)
    (POSES.replace("2.0   1.0 0.0", "2.0   7100.0 7100.0"), ("poses.txt:3:", "columns 1, 2", "(7100.0, 7100.0)",
                                                         "from the first pose (line 1)", "10000 m")),
])
def test_a_pose_map_would_refuse_is_refused_at_import(tmp_path, poses, words):
    spec_error(tmp_path, BASE, *words, poses=poses)


def test_far_but_steady_coordinates_import_as_near_ones(tmp_path):
    """Poses 500 km from the file's origin (a map projection's) are fine: the log is in the start frame."""
    far = "\n".join(" ".join([t, str(float(x) + 5e5), str(float(y) - 3e5), th])
                    for t, x, y, th in (line.split() for line in textwrap.dedent(POSES).strip().splitlines()))
    _, near = import_table(write(tmp_path, BASE, **{"poses.txt": POSES, "ranges.csv": RANGES}))
    _, moved = import_table(write(tmp_path, BASE, **{"poses.txt": far + "\n", "ranges.csv": RANGES}))
    np.testing.assert_allclose(moved[["x_mm", "y_mm"]], near[["x_mm", "y_mm"]], atol=0.1)


@pytest.mark.parametrize("poses, ranges, words", [
    # a torn last-but-one row: its left cell was read as empty, which no_reading '' would drop
    (POSES, RANGES.replace("1500000;max;1200", "1500000;max"), ("ranges.csv:3:", "2 fields",
                                                                "the header line has 3", "short")),
    (POSES, RANGES.replace("500000;800;-", "500000"), ("ranges.csv:2:", "1 fields", "the header line has 3")),
    (POSES.replace("1.0   1.0 0.0 0.0", "1.0   1.0 0.0"), RANGES, ("poses.txt:2:", "3 fields",
                                                                 "the first data line has 4")),
])
def test_a_short_row_is_an_error_with_its_line(tmp_path, poses, ranges, words):
    spec = BASE.replace('no_reading: ["-"]', 'no_reading: ["-", ""]')
    spec_error(tmp_path, spec, *words, poses=poses, ranges=ranges)


def test_quoted_fields_and_trailing_comments_count_as_pandas_reads_them(tmp_path):
    spec = BASE.replace('      no_echo: [-1, "max"]', '      comment: "#"\n      no_echo: [-1, "max"]')
    ranges = RANGES.replace("500000;800;-", '"500000";"800";- # fired once').replace("1200", '"1200"')
    _, frame = import_table(write(tmp_path, spec, **{"poses.txt": POSES, "ranges.csv": ranges}))
    _, plain = import_table(write(tmp_path, BASE, **{"poses.txt": POSES, "ranges.csv": RANGES}))
    assert frame.equals(plain)
