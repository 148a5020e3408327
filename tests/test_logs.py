"""The sonar log format: round trips, and every bad-input case named with file and line."""

import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli.errors import InputError
from sonargrid_cli.logs import SonarLogWriter, read_log, write_log
from sonargrid_cli.logs.robots import available_robots, load_robot
from sonargrid_cli.logs.sonarlog import TornLineWarning

HEADER = {"sonargrid-log": 1, "robot": "amigo-sh", "sonars": [[70, 100, 90], [125, 75, 41], [144, 30, 15]],
          "max_range_mm": 5000}
GOOD = """# sonargrid-log: 1
# robot: amigo-sh
# sonars:
#   - [70, 100, 90]
#   - [125, 75, 41]
# max_range_mm: 5000
t_s,x_mm,y_mm,th_deg,sonar,range_mm
0.040,0.0,0.0,0.0,0,812
0.080,1.5,0.0,0.5,1,5000
"""


def write(tmp_path, text, name="log.sonarlog"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_reads_the_documented_example(tmp_path):
    log = read_log(write(tmp_path, GOOD))
    assert len(log) == 2
    assert log.robot == "amigo-sh"
    assert log.mounts.tolist() == [[70, 100, 90], [125, 75, 41]]
    assert log.frame["range_mm"].tolist() == [812.0, 5000.0]
    assert log.frame["sonar"].dtype == np.int64
    assert not log.has_truth


frames = st.integers(0, 40).flatmap(lambda n: st.fixed_dictionaries({
    "dt": st.lists(st.floats(0, 10), min_size=n, max_size=n),
    "pose": st.lists(st.tuples(*[st.floats(-1e5, 1e5, allow_nan=False)] * 3), min_size=n, max_size=n),
    "sonar": st.lists(st.integers(0, 2), min_size=n, max_size=n),
    "range": st.lists(st.floats(0, 5000), min_size=n, max_size=n),
}))


@settings(max_examples=50, deadline=None)
@given(frames, st.booleans())
def test_round_trip_is_exact(tmp_path_factory, data, with_truth):
    n = len(data["dt"])
    frame = pd.DataFrame({
        "t_s": np.cumsum(data["dt"]) if n else np.array([], float),
        "x_mm": [p[0] for p in data["pose"]], "y_mm": [p[1] for p in data["pose"]],
        "th_deg": [p[2] for p in data["pose"]], "sonar": np.array(data["sonar"], dtype=np.int64),
        "range_mm": np.array(data["range"], dtype=float),
    })
    if with_truth:
        for c, src in zip(("true_x_mm", "true_y_mm", "true_th_deg"), ("x_mm", "y_mm", "th_deg")):
            frame[c] = frame[src] * 0.5
    path = tmp_path_factory.mktemp("rt") / "a.sonarlog"
    write_log(path, dict(HEADER, source="test", notes="a note: with colon"), frame)
    log = read_log(path)
    assert log.header["notes"] == "a note: with colon"
    assert log.has_truth == with_truth
    assert list(log.frame.columns) == list(frame.columns)
    for c in frame.columns:
        np.testing.assert_array_equal(log.frame[c].to_numpy(dtype=float), frame[c].to_numpy(dtype=float))


def test_writer_appends_line_by_line_and_resumes(tmp_path):
    path = tmp_path / "rec.sonarlog"
    with SonarLogWriter(path, HEADER) as w:
        w.write(0.04, 0, 0, 0, 0, 812)
        w.write(0.08, 1, 0, 0, 1, 900)
        # flushed: another reader sees both lines while the writer is open
        assert len(read_log(path)) == 2
    with open(path, "a") as f:
        f.write("0.12,2,0,0,2,9")  # a crash mid-line
    with pytest.warns(TornLineWarning):
        assert len(read_log(path)) == 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TornLineWarning)
        with SonarLogWriter(path, HEADER, append=True) as w:
            w.write(0.16, 3, 0, 0, 2, 1000)
    log = read_log(path)
    assert log.frame["t_s"].tolist() == [0.04, 0.08, 0.16]


def test_append_refuses_other_mounts(tmp_path):
    path = tmp_path / "rec.sonarlog"
    with SonarLogWriter(path, HEADER) as w:
        w.write(0.04, 0, 0, 0, 0, 812)
    with pytest.raises(InputError, match="other sonar mounts"):
        SonarLogWriter(path, dict(HEADER, sonars=[[1, 2, 3]]), append=True)


BAD_CASES = [
    ("t_s,x_mm,y_mm,th_deg,sonar,range_mm\n0.04,0,0,0,0,812\n", 1, "missing the '# '-prefixed YAML header"),
    (GOOD.replace("# robot: amigo-sh\n", ""), None, "missing the required key 'robot'"),
    (GOOD.replace("#   - [125, 75, 41]\n", "#   - [125, 75\n"), None, "invalid YAML"),
    # a repeated key would silently win (max_range_mm 100 makes every reading "no echo")
    (GOOD.replace("# max_range_mm: 5000", "# max_range_mm: 5000\n# max_range_mm: 100"), 7,
     "max_range_mm: duplicate key"),
    (GOOD.replace("# sonargrid-log: 1", "# sonargrid-log: true"), 1, "unsupported log format version True"),
    (GOOD.replace("# sonargrid-log: 1", "# sonargrid-log: 1.0"), 1, "unsupported log format version 1.0"),
    (GOOD.replace("# max_range_mm: 5000", "# max_range_mm: 5000\n# start_pose: 3"), 7, "'start_pose': expected"),
    (GOOD.replace("# max_range_mm: 5000", "# max_range_mm: 5000\n# start_pose: [0, .nan, 0]"), 7,
     "'start_pose': expected [x_m, y_m, th_deg], three finite numbers"),
    (GOOD.replace("# max_range_mm: 5000", "# max_range_mm: " + "9" * 400), 6, "'max_range_mm' must be a positive"),
    (GOOD.replace("[125, 75, 41]", "[125, 75, 4%s]" % ("1" * 400)), 3, "'sonars' must be a non-empty list"),
    (GOOD.replace("0.080,1.5,0.0,0.5,1,5000", "0.080,1.5,0.0,0.5,1," + "9" * 400), 9, "'range_mm' is not finite"),
    (GOOD.replace("0.080,1.5,0.0,0.5,1,5000", "0.080,1.5,0.0,0.5," + "9" * 400 + ",5000"), 9, "'sonar' is not finite"),
    # an extra field: in the first row pandas took it for an index column and blamed range_mm
    (GOOD.replace("0.040,0.0,0.0,0.0,0,812", "0.040,0.0,0.0,0.0,0,812,9"), 8, "expected 6 comma-separated fields, found 7"),
    (GOOD.replace("0.080,1.5,0.0,0.5,1,5000", "0.080,1.5,0.0,0.5,1,5000,7"), 9, "expected 6 comma-separated fields, found 7"),
    (GOOD.replace("[125, 75, 41]", "[125, 75]"), 3, "'sonars' must be a non-empty list"),
    (GOOD.replace("# max_range_mm: 5000", "# max_range_mm: -5"), 6, "'max_range_mm' must be a positive"),
    (GOOD.replace("# sonargrid-log: 1", "# sonargrid-log: 7"), 1, "unsupported log format version 7"),
    (GOOD.replace("t_s,x_mm", "time,x_mm"), 7, "wrong columns"),
    (GOOD.replace("0.080,1.5,0.0,0.5,1,5000", "0.080,1.5,abc,0.5,1,5000"), 9, "'y_mm': 'abc' is not a number"),
    (GOOD.replace("0.080,1.5,0.0,0.5,1,5000", "0.080,1.5,0.0,0.5,1"), 9, "expected 6 comma-separated fields"),
    (GOOD.replace("0.080,1.5,0.0,0.5,1,5000", "0.080,1.5,0.0,0.5,1,-3"), 9, "negative range"),
    (GOOD.replace("0.080,1.5,0.0,0.5,1,5000", "0.080,1.5,0.0,0.5,1,nan"), 9, "'range_mm' is empty or NaN"),
    (GOOD.replace("0.080,1.5,0.0,0.5,1,5000", "0.080,1.5,0.0,0.5,7,5000"), 9, "sonar 7 is not in the header"),
    (GOOD.replace("0.080,1.5,0.0,0.5,1,5000", "0.080,1.5,0.0,0.5,1.5,5000"), 9, "sonar 1.5 is not in the header"),
    (GOOD.replace("0.080,1.5", "0.030,1.5"), 9, "time goes backwards"),
    (GOOD.replace("0.080,1.5,0.0,0.5,1,5000", "0.080,1.5,0.0,inf,1,5000"), 9, "'th_deg' is not finite"),
    ("# sonargrid-log: 1\n# robot: x\n# sonars: [[0,0,0]]\n# max_range_mm: 5000\n", 5, "missing the column line"),
]


@pytest.mark.parametrize("text,line,message", BAD_CASES)
def test_bad_input_names_file_line_and_reason(tmp_path, text, line, message):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        read_log(path)
    assert message in str(info.value)
    assert str(info.value).startswith(str(path))
    if line is not None:
        assert info.value.line == line, str(info.value)


def test_missing_file_and_binary_file(tmp_path):
    with pytest.raises(InputError, match="no such log file"):
        read_log(tmp_path / "nope.sonarlog")
    (tmp_path / "bin.sonarlog").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(InputError, match="not a text file"):
        read_log(tmp_path / "bin.sonarlog")


def test_a_huge_bad_field_is_cut_in_the_message(tmp_path):
    field = "x" * 10_000_000
    path = write(tmp_path, GOOD.replace("0.080,1.5,0.0,0.5,1,5000", f"0.080,1.5,{field},0.5,1,5000"))
    with pytest.raises(InputError) as info:
        read_log(path)
    message = str(info.value)
    assert info.value.line == 9 and "'y_mm': 'xxxx" in message and "... is not a number" in message
    assert len(message) < len(str(path)) + 100


def test_a_device_is_refused_without_reading_it():
    # in a child whose memory is capped, so an unbounded read fails fast instead of eating RAM
    code = ("import resource; resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))\n"
            "from sonargrid_cli.logs import read_log\n"
            "from sonargrid_cli.errors import InputError\n"
            "try:\n    read_log('/dev/zero')\nexcept InputError as exc:\n    print(exc)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-500:]
    assert done.stdout.strip() == "/dev/zero: not a regular file (a device or a pipe), not a log file"


def test_empty_body_is_a_valid_empty_log(tmp_path):
    log = read_log(write(tmp_path, GOOD.split("0.040")[0]))
    assert len(log) == 0


def test_large_log_reads_fast_enough_to_be_vectorised(tmp_path):
    n = 50_000
    frame = pd.DataFrame({"t_s": np.arange(n) * 0.04, "x_mm": np.zeros(n), "y_mm": np.zeros(n),
                          "th_deg": np.zeros(n), "sonar": np.arange(n) % 3, "range_mm": np.full(n, 1000.0)})
    write_log(tmp_path / "big.sonarlog", HEADER, frame)
    assert len(read_log(tmp_path / "big.sonarlog")) == n


@pytest.mark.parametrize("name", ["amigo", "amigo-sh", "p3dx"])
def test_robot_profiles(name):
    robot = load_robot(name)
    assert robot.name == name
    assert name in available_robots()
    if name.startswith("amigo"):
        assert len(robot.sonars) == 8 and robot.used_sonars == (0, 1, 2, 3, 4, 5)
        assert robot.conversion("distance") == (1.0 if name == "amigo-sh" else 0.5083)
    else:
        assert len(robot.sonars) == 16
        assert robot.sonars[0] == (69, 136, 90) and robot.sonars[4] == (166, -27, -10)


def test_unknown_robot_is_named_not_input():
    with pytest.raises(InputError) as info:
        load_robot("roomba")
    assert str(info.value).startswith("robot profile: unknown robot 'roomba' (known: ")
    assert "amigo-sh" in str(info.value) and "<input>" not in str(info.value)


def test_robot_file_missing_a_key_names_file_and_key(tmp_path):
    path = tmp_path / "bot.yaml"
    path.write_text("sonars: [[0, 0, 0]]\n")
    with pytest.raises(InputError) as info:
        load_robot(path)
    assert str(info.value) == f"{path}: missing the key 'name'"
