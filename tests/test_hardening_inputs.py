"""Input holes of the hardening issue (20): each test fails without its fix.

Lengths of the sensor models, control characters and alias counts in YAML, drives of
astronomical duration, world coordinates and materials, repeated faults, study seeds,
the dry run's grid check, and SIGTERM early in a sweep.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sonargrid_cli.errors import InputError, ParameterError
from sonargrid_cli.logs import write_log
from sonargrid_cli.models import make_model
from sonargrid_cli.models.registry import MAX_LENGTH_CELLS
from sonargrid_cli.sweep.config import parse_config

from .conftest import one_line_error, run_cli

HEADER = {"sonargrid-log": 1, "robot": "amigo-sh", "sonars": [[70, 100, 90], [144, 30, 15]], "max_range_mm": 5000}


def one_reading_log(path):
    frame = pd.DataFrame({"t_s": [0.04], "x_mm": [250.0], "y_mm": [-120.0], "th_deg": [20.0], "sonar": [1],
                          "range_mm": [1234.0]})
    write_log(path, HEADER, frame)
    return path


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- 1, 2: model lengths

@pytest.mark.parametrize("model,name,value", [
    ("proposed", "p3", "1e20"), ("proposed", "p3", "1e6"), ("standard", "tolerance", "1e20"),
    ("standard", "max_range", "1e300"), ("elfes", "epsilon", "1e20"), ("elfes", "epsilon", "1e6"),
    ("elfes", "r_min", "1e20"), ("ros", "max_range", "1e300"), ("ros", "phi_v", "1e300"),
])
def test_map_refuses_a_length_beyond_any_grid(tmp_path, model, name, value):
    log = one_reading_log(tmp_path / "one.sonarlog")
    result = run_cli("map", log, "--model", model, "--set", f"{name}={value}", "--npy", tmp_path / "x.npy")
    one_line_error(result, f"{name}: {name} <= ", "(no grid reaches further)")
    assert not (tmp_path / "x.npy").exists()


@pytest.mark.parametrize("model,name", [("proposed", "p3"), ("standard", "tolerance"), ("elfes", "epsilon"),
                                        ("elfes", "r_min"), ("ros", "phi_v")])
def test_sweep_config_refuses_a_length_beyond_any_grid_naming_the_key(model, name):
    data = {"name": "t", "logs": {"a": "run-1.sonarlog"}, "model": model, "parameters": {name: [0.5, 1.0e6]}}
    with pytest.raises(InputError) as info:
        parse_config(data, source="c.yaml", check_files=False)
    assert f"parameters.{name}: {name} <= " in str(info.value)


def test_the_longest_length_is_accepted_and_its_table_fits():
    """A Region 1 as long as allowed on a small grid: the cone table is sized by the grid, not by the reach."""
    from sonargrid_cli.geometry.cone import build_cone_table

    assert make_model("proposed", p3=MAX_LENGTH_CELLS).p3 == MAX_LENGTH_CELLS
    with pytest.raises(ParameterError):
        make_model("proposed", p3=MAX_LENGTH_CELLS * 1.01)
    n = 200  # 200 readings x pi 1e8 rows each would be terabytes
    ones = np.full(n, 5.0)
    offsets, cell, r, alpha = build_cone_table(ones, ones, np.zeros(n), np.full(n, MAX_LENGTH_CELLS + 10.0),
                                               15.0, 10, 10)
    assert offsets[-1] == cell.size and cell.size <= n * 100


# --------------------------------------------------------------------------- 3: control characters in YAML

def _loaders():
    from sonargrid_cli.imports.table_spec import load_table_spec
    from sonargrid_cli.logs.robots import load_robot
    from sonargrid_cli.formats.drive import load_drive
    from sonargrid_cli.formats.world import load_world
    from sonargrid_cli.study.config import load_study
    from sonargrid_cli.sweep.config import load_config

    return [load_config, load_study, load_world, load_drive, load_table_spec, load_robot]


@pytest.mark.parametrize("loader", range(6))
@pytest.mark.parametrize("char", ["\x00", "\x07", "\x1b"])
def test_a_control_character_in_any_yaml_file_is_one_line_with_its_line(tmp_path, loader, char):
    path = tmp_path / "c.yaml"
    path.write_bytes(f"# a comment\nname: x{char}\n".encode())
    with pytest.raises(InputError) as info:
        _loaders()[loader](path)
    text = str(info.value)
    assert text.startswith(f"{path}:2: control character U+{ord(char):04X} at column 8"), text
    assert "\n" not in text


def test_a_nul_in_a_sweep_config_dry_run_and_a_log_header_and_a_run_config(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_bytes(b"name: x\x00\n")
    one_line_error(run_cli("sweep", path, "--dry-run"), f"{path}:1: control character U+0000")
    log = tmp_path / "bad.sonarlog"
    log.write_bytes(b"# sonargrid-log: 1\n# robot: x\x00\n")
    one_line_error(run_cli("map", log), f"{log}:2: control character U+0000 at column 11")
    run = tmp_path / "run"
    run.mkdir()
    (run / "manifest.json").write_text("{}")
    (run / "config.yaml").write_bytes(b"name: \x00\n")
    from sonargrid_cli.report.run import open_run

    with pytest.raises(InputError, match="config.yaml:1: control character U"):
        open_run(run)


# --------------------------------------------------------------------------- 4: only aliases count

@pytest.mark.slow
def test_a_large_file_without_aliases_is_not_an_alias_bomb(tmp_path):
    from sonargrid_cli.yamlfile import MAX_YAML_NODES, parse_yaml

    seeds = "seeds: [" + ", ".join(map(str, range(100_000))) + "]\n"
    assert len(parse_yaml(seeds).data["seeds"]) == 100_000  # 100,002 nodes, none of them an alias's
    bomb = "a: &a [" + ", ".join(["x"] * 10) + "]\n" + "".join(
        f"{c}: &{c} [" + ", ".join([f"*{p}"] * 10) + "]\n" for p, c in zip("abcd", "bcde"))
    with pytest.raises(InputError, match=f"aliases expand to more than {MAX_YAML_NODES} nodes"):
        parse_yaml(bomb)


# --------------------------------------------------------------------------- 16: 1e6 is a number

def test_exponents_without_a_dot_are_numbers_in_every_yaml_file(tmp_path):
    from sonargrid_cli.formats.drive import load_drive
    from sonargrid_cli.yamlfile import parse_yaml

    assert parse_yaml("a: 4e0\nb: 1e6\nc: -2E-3\nd: 1e\n").data == {"a": 4.0, "b": 1e6, "c": -2e-3, "d": "1e"}
    drive = write(tmp_path, "d.yaml", """
        segments:
          - {forward_mm: 1e3, speed_mm_s: 2e2}
        """)
    assert load_drive(drive).duration_s == pytest.approx(5.0)
    from sonargrid_cli.formats.world import load_world

    world = write(tmp_path, "w.yaml", """
        walls:
          - {from: [0, 0], to: [4e0, 0], material: {reflectivity: 5e-1}}
        """)
    wall = load_world(world).walls[0]
    assert wall.end == (4.0, 0.0) and wall.material.reflectivity == 0.5


# --------------------------------------------------------------------------- 8: drives of astronomical duration

@pytest.mark.parametrize("segments,words", [
    ("[{turn_deg: 1.0e+12, rate_deg_s: 30}]", ["d.yaml:2: segments[0]: the drive would last", "turn segment"]),
    ("[{goto: [3.0, 1.5], speed_mm_s: 1.0e-9}]", ["d.yaml:2: segments[0]:", "goto segment", "3600 s"]),
    ("[{forward_mm: 1.0e+300, speed_mm_s: 200}]", ["d.yaml:2: segments[0]:", "forward segment"]),
    ("[{pause_s: 1.0}, {forward_mm: 1.0e+300, speed_mm_s: 1.0e+300}]", ["segments[1]: this forward segment",
                                                                        "beyond 10000 m"]),
    ("[{pause_s: 1000}, {pause_s: 1000}]\nrepeat: 2", ["segments[1]:", "(repeat 2 of 2)", "3600 s"]),
])
def test_a_drive_beyond_the_longest_is_refused_naming_its_segment(tmp_path, segments, words):
    from sonargrid_cli.formats.drive import load_drive

    path = tmp_path / "d.yaml"
    path.write_text(f"name: d\nsegments: {segments}\n")
    with pytest.raises(InputError) as info:
        load_drive(path)
    for w in words:
        assert w in str(info.value), str(info.value)


def test_a_drive_repeated_a_billion_times_is_refused_before_the_work(tmp_path):
    from sonargrid_cli.formats.drive import load_drive

    path = tmp_path / "d.yaml"
    path.write_text("repeat: 1000000000\nsegments: [{pause_s: 1.0e-9}]\n")
    with pytest.raises(InputError, match=r"d.yaml:1: repeat: 1000000000 x 1 segments is more than 100,000"):
        load_drive(path)


# --------------------------------------------------------------------------- 9, 13: worlds and faults

@pytest.mark.parametrize("walls,words", [
    ("[{from: [1.0e+300, 0], to: [1, 0]}]", ["w.yaml:2: walls[0].from[0]: 1e+300 m is beyond 10000 m"]),
    ("[{points: [[0, 0], [0, -20000]]}]", ["walls[0].points[1][1]: -20000 m is beyond"]),
])
def test_a_world_point_beyond_the_largest_world_is_refused_naming_its_key(tmp_path, walls, words):
    from sonargrid_cli.formats.world import load_world

    path = tmp_path / "w.yaml"
    path.write_text(f"name: w\nwalls: {walls}\n")
    with pytest.raises(InputError) as info:
        load_world(path)
    for w in words:
        assert w in str(info.value), str(info.value)


def test_simulate_names_the_wall_point_not_the_grid(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_text("walls: [{from: [1.0e+300, 0], to: [1, 0]}]\n")
    one_line_error(run_cli("simulate", path, "--out", tmp_path / "out"), "walls[0].from[0]", "beyond")


@pytest.mark.parametrize("material", ["{reflectivity: 2}", "{reflectivity: 1.01}", "{reflectivity: 0}"])
def test_a_reflectivity_outside_its_physical_range_is_refused(tmp_path, material):
    from sonargrid_cli.formats.world import load_world

    path = tmp_path / "w.yaml"
    path.write_text(f"materials:\n  odd: {material}\nwalls: [{{from: [0, 0], to: [1, 0], material: odd}}]\n")
    with pytest.raises(InputError, match=r"w.yaml:2: materials.odd.reflectivity: must lie in \(0, 1\]"):
        load_world(path)
    path.write_text(f"walls: [{{from: [0, 0], to: [1, 0], material: {material}}}]\n")
    with pytest.raises(InputError, match=r"walls\[0\].material.reflectivity: must lie in \(0, 1\]"):
        load_world(path)


def test_a_repeated_fault_is_refused():
    from sonargrid_cli.robot.faults import parse_faults

    with pytest.raises(ParameterError, match="fault corrupt is given twice"):
        parse_faults("corrupt=0.1,corrupt=0.2")
    assert parse_faults("corrupt=0.1,drop=0.2").drop == 0.2
    one_line_error(run_cli("sim-robot", "--tcp", "127.0.0.1:0", "--max-time", "0.5", "--faults",
                           "corrupt=0.1,corrupt=0.2"),
                   "fault corrupt is given twice")


# --------------------------------------------------------------------------- 15: dry run's grid, study seeds

def test_dry_run_refuses_the_fitted_grid_the_run_refuses(tmp_path):
    data = Path(__file__).resolve().parents[1] / "configs" / "data" / "paper-room"
    path = write(tmp_path, "c.yaml", f"""
        name: t
        logs: {{a: {data / 'run-1.sonarlog'}}}
        grid: {{resolution: 0.001}}
        model: proposed
        parameters: {{p5: [10, 20]}}
        """)
    one_line_error(run_cli("sweep", path, "--dry-run"), f"{path}: grid.resolution: grid of", "too large")


@pytest.mark.parametrize("seeds,words", [
    ("[1, " + "9" * 400 + "]", ["s.yaml:3: seeds[1]: must be a whole number in 0..9223372036854775807",
                                "(400 characters)"]),
    ("[1, -2]", ["seeds[1]: must be a whole number in 0.."]),
    ("[1, 2, 1]", ["seeds: must be a list of distinct whole numbers: 1 is given twice"]),
])
def test_study_seeds_are_bounded(tmp_path, seeds, words):
    from sonargrid_cli.resources import CONFIGS_DIR
    from sonargrid_cli.study.config import load_study

    path = tmp_path / "s.yaml"
    path.write_text(f"worlds:\n  - {{world: {CONFIGS_DIR / 'worlds/paper-room.yaml'}, "
                    f"drive: {CONFIGS_DIR / 'drives/uturn.yaml'}}}\nseeds: {seeds}\n"
                    f"sweep: {CONFIGS_DIR / 'smoke.yaml'}\n")
    with pytest.raises(InputError) as info:
        load_study(path)
    text = str(info.value)
    assert len(text) < 300, text
    for w in words:
        assert w in text, text


# --------------------------------------------------------------------------- 17: SIGTERM early in a sweep

@pytest.mark.parametrize("delay_s", [0.4, 2.0])
def test_sigterm_early_in_a_sweep_is_an_interrupt_exit_130(tmp_path, delay_s):
    import os
    import signal
    import subprocess
    import sys
    import time

    from sonargrid_cli.resources import CONFIGS_DIR

    log = open(tmp_path / "stderr", "wb")
    proc = subprocess.Popen([sys.executable, "-m", "sonargrid_cli", "sweep", str(CONFIGS_DIR / "smoke.yaml"),
                             "--out", str(tmp_path / "run"), "-q", "--jobs", "1"],
                            stdout=subprocess.DEVNULL, stderr=log, start_new_session=True,
                            env=dict(os.environ, PYTHONUNBUFFERED="1"))
    log.close()
    try:
        time.sleep(delay_s)  # 0.4 s: still importing the package (numba), before any sweep code runs
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    stderr = (tmp_path / "stderr").read_text()
    assert code == 130, (code, stderr)
    assert "interrupted" in stderr and "Traceback" not in stderr, stderr


def test_only_the_sweep_command_notes_an_early_sigterm():
    from sonargrid_cli._early_sigterm import is_sweep_command

    assert is_sweep_command(["/venv/bin/sonargrid", "sweep", "c.yaml"])
    assert is_sweep_command(["-m", "sweep"], ["python", "-m", "sonargrid_cli", "sweep"])
    assert not is_sweep_command(["/venv/bin/sonargrid", "map", "x.sonarlog"])
    assert not is_sweep_command(["-m", "sweep"], ["python", "-m", "other", "sweep"])
    assert not is_sweep_command(["script.py", "sweep"])


def test_motion_refuses_commands_beyond_the_longest_drive_before_the_work():
    from sonargrid_cli.formats.drive import VelocityCommand
    from sonargrid_cli.sim.motion import Calibration, OdometryNoise, simulate_motion

    commands = [VelocityCommand(0.0, 30.0, 1.0e12 / 30.0)]  # as the drive file {turn_deg: 1e12, rate_deg_s: 30}
    with pytest.raises(ParameterError, match="more than 3600 s, the longest drive"):
        simulate_motion(commands, np.array([0.0]), OdometryNoise(), Calibration(), np.random.default_rng(0))


def test_a_max_range_taken_from_the_log_beyond_the_longest_length_says_where_it_came_from(tmp_path):
    log = one_reading_log(tmp_path / "one.sonarlog")  # 5 m max range: 12,500 cells at 0.4 mm
    one_line_error(run_cli("map", log, "--model", "standard", "--resolution", "0.0004"),
                   "max_range: max_range <= 10000 cells", "taken from the log", "coarser resolution")
    path = write(tmp_path, "c.yaml", f"""
        name: t
        logs: {{a: {log}}}
        grid: {{resolution: 0.0004}}
        model: standard
        parameters: {{beta: [10, 20]}}
        """)
    one_line_error(run_cli("sweep", path, "--dry-run"),
                   f"{path}: grid.resolution: max_range <= 10000 cells (no grid reaches further) fails",
                   "taken from log a")
