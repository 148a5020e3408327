"""Every CLI failure a user can cause is one line on stderr (``Error: ...``, exit 1, or 2 for
usage), never ``internal error: ...`` or a traceback; and the log headers carry ``start_pose``."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sonargrid_cli.cli.common import one_line_errors
from sonargrid_cli.errors import InputError, ParameterError
from sonargrid_cli.geometry import Grid, fit_grid
from sonargrid_cli.geometry.grid import MAX_CELLS
from sonargrid_cli.logs import load_robot, read_log, write_log
from sonargrid_cli.logs.sonarlog import TornLineWarning
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.yamlfile import read_yaml_file

from .conftest import one_line_error, run_cli as run

AMIGO = load_robot("amigo-sh")  # 8 sonars, 0-5 used


def small_log(path: Path, rows=None, **header) -> Path:
    """A log of the amigo-sh with a few readings of sonars 0-5 (or ``rows``)."""
    if rows is None:
        rows = [(0.04 * (k + 1), 50.0 * k, 0.0, 0.0, k % 6, 1500.0) for k in range(12)]
    frame = pd.DataFrame(rows, columns=["t_s", "x_mm", "y_mm", "th_deg", "sonar", "range_mm"])
    write_log(path, {"sonargrid-log": 1, "robot": "amigo-sh", "sonars": [list(m) for m in AMIGO.sonars],
                     "max_range_mm": 5000.0, **header}, frame)
    return path


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "plain.txt"
    path.write_text("a regular file\n")
    return path


# ---------------------------------------------------------------- 1. unwritable or impossible outputs

def test_os_errors_become_one_line():
    @one_line_errors
    def renames():
        raise FileNotFoundError(2, "No such file or directory", "/a/b", None, "/c/d")

    @one_line_errors
    def nameless():
        raise PermissionError(13, "Permission denied")

    @one_line_errors
    def bare():
        raise OSError("disk on fire")

    import click

    for body, text in ((renames, "/a/b -> /c/d: No such file or directory"),
                       (nameless, "Permission denied"), (bare, "disk on fire")):
        with pytest.raises(click.ClickException) as info:
            body()
        assert info.value.message == text


@pytest.mark.parametrize("where", ["file", "file/sub", "/proc/x"])
def test_sweep_out_unwritable(tmp_path, a_file, where):
    out = {"file": a_file, "file/sub": a_file / "sub", "/proc/x": Path("/proc/x")}[where]
    line = one_line_error(run("sweep", CONFIGS_DIR / "smoke.yaml", "--out", out))
    assert str(a_file if where != "/proc/x" else out) in line


def test_report_out_unwritable(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "manifest.json").write_text("{}")
    (run_dir / "config.yaml").write_text("model: proposed\n")
    one_line_error(run("report", run_dir, "--out", "/proc/x"), "/proc/x")


def test_simulate_out_unwritable(tmp_path, a_file):
    one_line_error(run("simulate", "--runs", 1, "--out", "/proc/x"), "/proc/x")
    one_line_error(run("simulate", "--runs", 1, "--out", a_file / "sub"),
                   f"{a_file}: exists and is not a directory")


@pytest.fixture(scope="module")
def good_bag(tmp_path_factory):
    from .test_import_rosbag import Messages, rosaria_run, stores, write_bag

    store, name = stores()["ros1"]
    m = Messages(store)
    poses, clouds, _ = rosaria_run(m, np.asarray(load_robot("amigo").sonars), n_poses=11)
    return write_bag(tmp_path_factory.mktemp("bag") / name, store, {
        "/RosAria/pose": ("nav_msgs/msg/Odometry", poses),
        "/RosAria/sonar": ("sensor_msgs/msg/PointCloud", clouds)})


def test_import_out_unwritable(good_bag, a_file):
    one_line_error(run("import", "rosbag", good_bag, "--robot", "amigo", "--out", "/proc/x.sonarlog"),
                   "/proc/x.sonarlog")
    line = one_line_error(run("import", "rosbag", good_bag, "--robot", "amigo", "--out", a_file / "x.sonarlog"),
                          f"{a_file}: exists and is not a directory")
    assert "File exists" not in line


def test_record_out_and_raw_unwritable(tmp_path, a_file):
    one_line_error(run("record", "--port", "loop://", "--out", "/proc/x.sonarlog"), "/proc/x.sonarlog")
    one_line_error(run("record", "--port", "loop://", "--out", tmp_path / "r.sonarlog", "--raw", "/proc/x.raw"),
                   "/proc/x.raw")
    one_line_error(run("record", "--port", "loop://", "--out", a_file / "x.sonarlog"),
                   f"{a_file}: exists and is not a directory")
    assert not (tmp_path / "r.sonarlog").exists()


# ---------------------------------------------------------------- 2. too large a grid

def test_grid_cap():
    Grid(0.1, 5000, 10000)  # exactly MAX_CELLS is fine
    with pytest.raises(ParameterError, match=r"grid of 100,000 x 100,000 cells is too large \(at most 50,000,000\)"):
        Grid(0.1, 100_000, 100_000)
    with pytest.raises(ParameterError, match="too large"):
        fit_grid([0.0, 100.0], [0.0, 100.0], 1e-300)
    with pytest.raises(ParameterError, match="at most 10000 m"):
        fit_grid([0.0, 1e300], [0.0, 0.0], 0.1)
    with pytest.raises(ParameterError, match="not finite"):
        fit_grid([0.0, 1.0], [0.0, np.nan], 0.1)
    assert MAX_CELLS == 50_000_000


def test_map_refuses_a_huge_grid(tmp_path):
    log = small_log(tmp_path / "a.sonarlog")
    one_line_error(run("map", log, "--size", "100000x100000"),
                   "grid of 100,000 x 100,000 cells is too large (at most 50,000,000): use a coarser resolution")
    one_line_error(run("map", log, "--resolution", "0.0001"), "cells is too large")


# ---------------------------------------------------------------- 3. --npy / --png at exactly the path

@pytest.mark.slow
def test_map_writes_exactly_the_paths_given(tmp_path):
    log = small_log(tmp_path / "a.sonarlog")
    result = run("map", log, "--npy", tmp_path / "noext", "--png", tmp_path / "picture")
    assert result.exit_code == 0, result.output
    assert f"wrote {tmp_path / 'noext'}" in result.output
    assert np.load(tmp_path / "noext").ndim == 2 and not (tmp_path / "noext.npy").exists()
    assert (tmp_path / "picture").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (tmp_path / "picture.png").exists()
    for option in ("--npy", "--png"):
        line = one_line_error(run("map", log, option, tmp_path), str(tmp_path), "is a directory", code=2)
        assert option in line
    assert not (tmp_path.parent / f"{tmp_path.name}.npy").exists()


# ---------------------------------------------------------------- 4. nothing to map

def test_map_refuses_a_log_without_readings(tmp_path):
    log = small_log(tmp_path / "a.sonarlog")
    one_line_error(run("map", log, "--sonars", "7"), f"{log}: no readings (after selecting sonars 7)")
    one_line_error(run("map", log, "--sonars", ""), "--sonars", code=2)
    empty = small_log(tmp_path / "empty.sonarlog", rows=[])
    one_line_error(run("map", empty), f"{empty}: no readings")


# ---------------------------------------------------------------- 5. warnings are one line

def test_torn_line_warning_is_one_line(tmp_path):
    log = small_log(tmp_path / "torn.sonarlog")
    with open(log, "a") as f:
        f.write("0.6,10,0,0,1,15")  # no newline: a crash while appending
    before = warnings.showwarning
    result = run("map", log)
    assert result.exit_code == 0, result.output
    assert result.stderr.strip().splitlines() == [
        f"warning: {log}:{len(log.read_text().splitlines())}: dropped a torn final line "
        "(no newline: a crash while appending?)"]
    assert warnings.showwarning is before  # restored for library use
    with pytest.warns(TornLineWarning):
        read_log(log)


# ---------------------------------------------------------------- 6. start_pose in the header

def test_import_rosbag_writes_start_pose(good_bag, tmp_path):
    out = tmp_path / "run.sonarlog"
    result = run("import", "rosbag", good_bag, "--robot", "amigo", "--out", out, "--start-pose", "1.5,-2,90")
    assert result.exit_code == 0, result.output
    assert read_log(out).header["start_pose"] == [1.5, -2.0, 90.0]
    result = run("import", "rosbag", good_bag, "--robot", "amigo", "--out", out, "--force")
    assert result.exit_code == 0 and "start_pose" not in read_log(out).header
    one_line_error(run("import", "rosbag", good_bag, "--out", out, "--start-pose", "1,2"), "--start-pose", code=2)


def _capture(path: Path) -> Path:
    from sonargrid_cli import arcos
    from sonargrid_cli.record.replay import RawWriter

    w = RawWriter(path, "loop://")
    w.event(0.0, "session", "0")
    w.event(0.0, "open", "loop://")
    data = arcos.encode_sync2_reply("r", "Pioneer", "amigo-sh")
    for k in range(3):
        data += arcos.encode_sip(arcos.Sip(x=100 * k, y=0, th=0, sonars=[(k, 1000 + k)]))
    w.event(0.1, "rx", data)
    w.close()
    return path


def test_record_replay_writes_start_pose(tmp_path):
    raw = _capture(tmp_path / "a.raw")
    out = tmp_path / "o.sonarlog"
    result = run("record", "--replay", raw, "--out", out, "--start-pose", "1,2,-30")
    assert result.exit_code == 0, result.output
    log = read_log(out)
    assert log.header["start_pose"] == [1.0, 2.0, -30.0] and len(log) == 3
    one_line_error(run("record", "--replay", raw, "--out", out, "--append", "--start-pose", "1,2,0"),
                   "--start-pose", code=2)
    one_line_error(run("record", "--replay", raw, "--out", out, "--start-pose", "1,2,nan"), "--start-pose", code=2)


@pytest.mark.realtime
def test_record_live_writes_start_pose(tmp_path):
    from .test_record_live import RobotThread

    robot = RobotThread("tcp")
    try:
        out = tmp_path / "live.sonarlog"
        result = run("record", "--port", robot.url, "--out", out, "--duration", "1.2", "--start-pose", "1,2,0")
    finally:
        robot.stop()
    assert result.exit_code == 0, result.output
    assert read_log(out).header["start_pose"] == [1.0, 2.0, 0.0]


def test_sim_robot_truth_has_start_pose(tmp_path):
    truth = tmp_path / "truth.sonarlog"
    result = run("sim-robot", "--tcp", "127.0.0.1:0", "--max-time", "0.2", "--truth", truth, "--start", "3,4,45")
    assert result.exit_code == 0, result.output
    assert read_log(truth).header["start_pose"] == [3.0, 4.0, 45.0]


# ---------------------------------------------------------------- 7. a directory is not a world file

def test_directory_is_not_a_world_or_drive(tmp_path):
    one_line_error(run("simulate", tmp_path, "--out", tmp_path / "o"), f"{tmp_path}: is a directory, not a world file")
    one_line_error(run("simulate", "--drive", tmp_path, "--out", tmp_path / "o"),
                   f"{tmp_path}: is a directory, not a drive file")
    with pytest.raises(InputError, match="no such robot file"):
        read_yaml_file(tmp_path / "nope.yaml", "robot")


# ---------------------------------------------------------------- 8. bad YAML is one line

BAD_YAML = "name: t\nlogs: [a\n  b: c\n"


def test_bad_config_yaml_is_one_line(tmp_path):
    from sonargrid_cli.sweep.config import load_config

    path = tmp_path / "bad.yaml"
    path.write_text(BAD_YAML)
    with pytest.raises(InputError) as info:
        load_config(path)
    assert str(info.value) == f"{path}:3: invalid YAML: expected ',' or ']', but got ':'"
    one_line_error(run("sweep", path, "--out", tmp_path / "run"), f"{path}:3: invalid YAML")
    run_dir = tmp_path / "run2"
    run_dir.mkdir()
    (run_dir / "manifest.json").write_text("{}")
    (run_dir / "config.yaml").write_text(BAD_YAML)
    one_line_error(run("report", run_dir, "--out", tmp_path / "report"), "config.yaml")


# ---------------------------------------------------------------- 9. absurd coordinates

def test_map_refuses_absurd_coordinates(tmp_path):
    rows = [(0.04, 0.0, 0.0, 0.0, 0, 1500.0), (0.08, 1e300, 0.0, 0.0, 1, 1500.0)]
    log = small_log(tmp_path / "far.sonarlog", rows=rows)
    for extra in ([], ["--size", "10x10"]):
        one_line_error(run("map", log, *extra), f"{log}: reading 2: x_mm = 1e+300 is beyond")
    log = small_log(tmp_path / "long.sonarlog", rows=[(0.04, 0.0, 0.0, 0.0, 0, 1e300)])
    one_line_error(run("map", log), f"{log}: reading 1: range_mm")


def test_report_on_a_run_with_bad_config_yaml_is_one_line(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "manifest.json").write_text('{"sonargrid": 1, "status": "complete"}')
    (run_dir / "config.yaml").write_text("name: x\nparameters: [1, 2\n")
    result = run("report", run_dir)
    line = one_line_error(result, "config.yaml", "invalid YAML")
    assert "^" not in line


@pytest.mark.parametrize("args", [
    ("simulate", "--resolution", "nan"),
    ("simulate", "--resolution", "inf"),
    ("record", "--duration", "nan"),
    ("sim-robot", "--max-time", "nan"),
    ("map", "LOG", "--resolution", "nan"),
])
def test_float_options_refuse_nan_and_infinity(tmp_path, args):
    log = small_log(tmp_path / "a.sonarlog")
    args = [log if a == "LOG" else a for a in args]
    if args[0] in ("simulate", "record"):
        args = [*args, "--out", tmp_path / "o"]
    one_line_error(run(*args), "not a finite number", code=2)


def test_simulate_refuses_a_too_fine_truth_before_writing(tmp_path):
    out = tmp_path / "sim"
    line = one_line_error(run("simulate", "--out", out, "--runs", "1", "--resolution", "1e-9"), code=2)
    assert "'--resolution'" in line and "too large" in line
    assert not out.exists()  # it used to write run-1.sonarlog and world.yaml, then fail


_FSIZE_CHILD = """
import resource, signal, sys
import numpy as np
import pandas as pd
from sonargrid_cli.cli.common import naming_output, os_error_message
from sonargrid_cli.logs import write_log

signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # else the kernel kills the writer
resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
out = sys.argv[1]
try:
    with naming_output(out + "/truth.npy"):
        np.save(out + "/truth.npy", np.zeros(100_000, np.uint8))
except OSError as exc:
    print(os_error_message(exc))
n = 1000
frame = pd.DataFrame({"t_s": np.arange(n) * 0.04, "x_mm": np.zeros(n), "y_mm": np.zeros(n),
                      "th_deg": np.zeros(n), "sonar": np.zeros(n, int), "range_mm": np.full(n, 1000.0)})
try:
    write_log(out + "/run.sonarlog", {"sonargrid-log": 1, "robot": "r", "sonars": [[0, 0, 0]],
                                      "max_range_mm": 5000}, frame)
except OSError as exc:
    print(os_error_message(exc))
"""


def test_file_size_limit_is_named_with_its_file(tmp_path):
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", _FSIZE_CHILD, str(tmp_path)], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr[-500:]
    # numpy's short write ("100000 requested and 4096 written") and Python's EFBIG ("File too large")
    assert done.stdout.splitlines() == [f"{tmp_path}/truth.npy: file size limit exceeded",
                                        f"{tmp_path}/run.sonarlog: file size limit exceeded"]


@pytest.mark.parametrize("args,words", [
    (["simulate", "--duration", "5"], ["No such option", "--duration"]),
    (["map"], ["Missing argument", "LOG"]),
    (["report", "--bins", "0"], ["'--bins'", "0 is not in the range"]),
    (["report", "--bins", "1000000001"], ["'--bins'", "1000000001 bins is more than 10000"]),
    (["map", "a", "b", "c", "d"], ["unexpected extra arguments", "b c d"]),
])
def test_usage_errors_end_in_a_line_that_explains_itself(args, words):
    # click's three lines (usage, "Try ... --help", error) are kept; the last names what is wrong
    result = run(*args)
    assert result.stderr.splitlines()[0].startswith("Usage: ")
    one_line_error(result, *words, code=2)


def test_map_keeps_existing_outputs_without_force(tmp_path):
    log = small_log(tmp_path / "a.sonarlog")
    npy, png = tmp_path / "map.npy", tmp_path / "map.png"
    npy.write_bytes(b"an earlier map")
    png.write_bytes(b"an earlier picture")
    for option, path in (("--npy", npy), ("--png", png)):
        one_line_error(run("map", log, option, path), f"{path} exists (use --force to overwrite)")
    assert npy.read_bytes() == b"an earlier map" and png.read_bytes() == b"an earlier picture"
    result = run("map", log, "--npy", npy, "--png", png, "--force")
    assert result.exit_code == 0, result.output
    assert np.load(npy).ndim == 2 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p.name for p in tmp_path.iterdir() if ".tmp-" in p.name]  # written whole, renamed into place
    one_line_error(run("map", log, "--npy", npy, "--png", npy, "--force"), "is also --npy", code=2)


_FSIZE_SWEEP_CHILD = """
import resource, signal, sys
import numpy as np
from click.testing import CliRunner
from sonargrid_cli.atomic import write_atomically
from sonargrid_cli.cli import main
from sonargrid_cli.sweep.store import _atomic_write, RunWriteError

signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (8192, resource.RLIM_INFINITY))
config, out = sys.argv[1], sys.argv[2]
result = CliRunner().invoke(main, ["sweep", config, "--out", out + "/run"])
print(result.exit_code)
print(result.stderr.strip().splitlines()[-1])
try:
    write_atomically(out + "/map.npy", lambda f: np.save(f, np.zeros(100_000)))
except OSError as exc:
    print(f"{exc.filename}: {exc.strerror}")
try:
    _atomic_write(__import__("pathlib").Path(out + "/maps.npy"), lambda p: np.save(open(p, "wb"), np.zeros(100_000)))
except RunWriteError as exc:
    print(exc)
"""


@pytest.mark.slow
def test_a_sweep_cut_short_by_the_file_size_limit_names_the_file(tmp_path):
    import subprocess
    import sys

    from .test_report import make_config

    config = make_config(tmp_path, steps=30)
    done = subprocess.run([sys.executable, "-c", _FSIZE_SWEEP_CHILD, str(config), str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-800:]
    code, line, atomic, store = done.stdout.splitlines()
    assert code == "1" and line.startswith(f"Error: {tmp_path}/run/") and "internal error" not in line
    assert line.endswith(".npy: file size limit exceeded"), line  # a table array, named
    assert atomic == f"{tmp_path}/map.npy: file size limit exceeded"
    assert store.startswith(f"{tmp_path}/maps.npy: cannot write (file size limit exceeded)"), store


def test_simulate_of_a_world_too_large_for_its_true_map_names_world_and_resolution(tmp_path):
    world = tmp_path / "km.yaml"
    world.write_text("name: km\nwalls:\n  - {points: [[0, 0], [1000, 0], [1000, 1000], [0, 1000], [0, 0]]}\n")
    out = tmp_path / "sim"
    line = one_line_error(run("simulate", world, "--out", out, "--runs", "1"), f"{world}: ", "--resolution 0.05",
                          "too large")
    assert line.startswith(f"Error: {world}: ")
    assert not out.exists()
