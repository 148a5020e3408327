"""Whole simulated runs and ``sonargrid simulate``."""

import time

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from sonargrid_cli.cli.simulate_cmd import simulate
from sonargrid_cli.logs import read_log
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.formats.drive import drive_from_dict
from sonargrid_cli.sim.experiment import COLUMNS, simulate_run, true_map
from sonargrid_cli.formats.world import load_world, world_from_dict

ROOM = CONFIGS_DIR / "worlds" / "paper-room.yaml"
UTURN = CONFIGS_DIR / "drives" / "uturn.yaml"
EMPTY = CONFIGS_DIR / "worlds" / "empty-4x4.yaml"
# 20 s east along the middle of the empty room at 100 mm/s
STRAIGHT = drive_from_dict({"start_pose": [1.0, 2.0, 0.0],
                            "segments": [{"forward_mm": 2000, "speed_mm_s": 100}]})


@pytest.fixture(scope="module")
def paper_runs():
    started = time.perf_counter()
    runs = [simulate_run(ROOM, UTURN, "amigo-sh", seed=1, run=k) for k in (1, 2)]
    return runs, (time.perf_counter() - started) / 2


@pytest.mark.slow
def test_five_minute_run_is_fast_and_the_right_size(paper_runs):
    (runs, seconds) = paper_runs
    header, frame = runs[0]
    assert 6000 <= len(frame) <= 8000
    assert seconds < 20


def test_columns_and_header(paper_runs):
    header, frame = paper_runs[0][0]
    assert list(frame.columns) == COLUMNS
    assert header["sonargrid-log"] == 1 and header["source"] == "simulate"
    assert header["robot"] == "amigo-sh" and len(header["sonars"]) == 8
    assert header["sonars"][2] == [144.0, 30.0, 15.0]
    assert header["max_range_mm"] == 5000 and header["start_pose"] == [1.0, 2.0, 0.0]
    assert (header["seed"], header["run"]) == (1, 1)
    for key in ("created", "world"):
        assert key in header


def test_firing_order_and_40ms_cycle(paper_runs):
    frame = paper_runs[0][0][1]
    k = np.arange(len(frame))
    assert np.array_equal(frame.sonar.to_numpy(), k % 6)
    assert np.allclose(frame.t_s.to_numpy(), k * 0.040)


def test_readings_are_whole_mm_within_limits(paper_runs):
    r = paper_runs[0][0][1].range_mm.to_numpy()
    assert r.dtype.kind == "i"
    assert r.min() >= 150 and r.max() == 5000
    assert 0.2 < (r == 5000).mean() < 0.6
    assert np.all((r == 5000) | (r < 5000))


def test_two_runs_differ_only_by_noise(paper_runs):
    (h1, f1), (h2, f2) = paper_runs[0]
    assert np.array_equal(f1.t_s, f2.t_s) and np.array_equal(f1.sonar, f2.sonar)
    # same path: poses agree to a few cm; readings mostly agree but are not copies
    assert np.abs(f1.true_x_mm - f2.true_x_mm).max() < 300
    assert not np.array_equal(f1.true_x_mm, f2.true_x_mm)
    same_echo = (f1.range_mm < 5000) & (f2.range_mm < 5000)
    diff = np.abs(f1.range_mm - f2.range_mm)[same_echo]
    assert np.median(diff) < 50 and (diff > 0).mean() > 0.5


def test_deterministic_for_a_seed():
    a = simulate_run(EMPTY, STRAIGHT, seed=7, run=2)[1]
    b = simulate_run(EMPTY, STRAIGHT, seed=7, run=2)[1]
    c = simulate_run(EMPTY, STRAIGHT, seed=8, run=2)[1]
    assert a.equals(b) and not a.equals(c)


def test_readings_come_from_the_firing_time_true_pose():
    # side sonars 0 (+90 deg at y +100 mm) and 5 (-90 deg at y -100 mm) face the walls
    # y = 4 and y = 0 of the empty room; the robot drives along y = 2 (world)
    _, f = simulate_run(EMPTY, STRAIGHT, seed=3, run=1)
    for sonar, wall in ((0, 4.0), (5, 0.0)):
        rows = f[f.sonar == sonar]
        th = np.radians(rows.true_th_deg)
        y_sensor = 2.0 + rows.true_y_mm / 1e3 + 0.070 * np.sin(th) + (0.1 if sonar == 0 else -0.1) * np.cos(th)
        expected = np.abs(wall - y_sensor) * 1000
        good = rows.range_mm < 5000
        assert good.mean() > 0.95
        assert np.median(np.abs(rows.range_mm[good] - expected[good])) < 10


def test_world_overrides_reach_the_sonar(tmp_path):
    world = world_from_dict({"walls": [{"points": [[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]]}],
                             "sonar": {"p_outlier": 1.0}})
    f = simulate_run(world, STRAIGHT)[1]
    assert (f.range_mm < 5000).all()  # every reading an outlier: none at max range
    with pytest.raises(Exception, match="sonar.m00"):
        simulate_run(world_from_dict({"walls": [{"from": [0, 0], "to": [1, 0]}], "sonar": {"m00": 1}},
                                     tmp_path / "w.yaml"), STRAIGHT)


def test_true_map_is_in_the_start_frame():
    world = load_world(EMPTY)
    grid, meta = true_map(world, (1.0, 2.0, 90.0), 0.05)
    res, (x0, y0) = meta["resolution"], meta["origin"]
    assert grid.shape == tuple(reversed(meta["size"])) and min(meta["size"]) >= 200

    def cell(x, y):  # the cells either side of a point on a cell boundary
        return max(grid[int((y + dy - y0) // res), int((x + dx - x0) // res)]
                   for dx in (-0.01, 0.01) for dy in (-0.01, 0.01))

    # facing north from (1, 2): the north wall y = 4 is 2 m ahead, the west wall x = 0
    # 1 m to the left, the east wall x = 4 3 m to the right
    assert cell(2.0, 0.0) == 1 and cell(0.0, 1.0) == 1 and cell(0.0, -3.0) == 1
    assert cell(1.0, 0.0) == 0 and cell(0.0, -1.0) == 0 and cell(2.5, 0.0) == 0


SHORT_DRIVE = "start_pose: [2, 2, 0]\nsegments:\n  - {turn_deg: 90, rate_deg_s: 45}\n"


def test_cli_writes_runs_world_and_truth(tmp_path):
    drive = tmp_path / "d.yaml"
    drive.write_text(SHORT_DRIVE)
    out = tmp_path / "out"
    result = CliRunner().invoke(simulate, [str(EMPTY), "--drive", str(drive), "--out", str(out), "--seed", "3"])
    assert result.exit_code == 0, result.output
    assert "run 2/2" in result.output
    for name in ("run-1.sonarlog", "run-2.sonarlog", "world.yaml", "truth.npy", "truth.yaml"):
        assert (out / name).is_file()
    log = read_log(out / "run-2.sonarlog")
    assert len(log) == 50 and log.header["run"] == 2 and log.has_truth
    assert (out / "world.yaml").read_text() == EMPTY.read_text()
    meta = yaml.safe_load((out / "truth.yaml").read_text())
    assert np.load(out / "truth.npy").shape == (meta["size"][1], meta["size"][0])
    assert meta["frame"] == "start" and meta["start_pose"] == [2.0, 2.0, 0.0]

    again = CliRunner().invoke(simulate, [str(EMPTY), "--drive", str(drive), "--out", str(out)])
    assert again.exit_code == 1 and "exists" in again.output and "--force" in again.output
    forced = CliRunner().invoke(simulate, [str(EMPTY), "--drive", str(drive), "--out", str(out), "--force"])
    assert forced.exit_code == 0


def test_cli_bad_input_is_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("walls:\n  - {from: [0, 0], to: [1]}\n")
    result = CliRunner().invoke(simulate, [str(bad), "--out", str(tmp_path / "o")])
    assert result.exit_code == 1
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0] and "walls[0].to" in lines[0]
    assert not (tmp_path / "o").exists()
