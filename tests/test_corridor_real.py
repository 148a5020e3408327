"""configs/worlds/corridor-real.yaml and its drive: as docs/real-logs/make_corridor_real.py writes
them, and the part of the drive the fit compares with the real bag (issue 21)."""

import importlib.util
import sys
from pathlib import Path

import pytest

from sonargrid_cli.formats.drive import load_drive
from sonargrid_cli.formats.world import load_world
from sonargrid_cli.resources import CONFIGS_DIR

REAL_LOGS = Path(__file__).resolve().parents[1] / "docs" / "real-logs"  # this checkout's (CONFIGS_DIR may be an install's)
WORLD = CONFIGS_DIR / "worlds" / "corridor-real.yaml"
DRIVE = CONFIGS_DIR / "drives" / "corridor-real.yaml"


def _module(name):
    spec = importlib.util.spec_from_file_location(name, REAL_LOGS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def test_the_world_is_what_the_generator_writes(tmp_path):
    pytest.importorskip("shapely")
    make = _module("make_corridor_real")
    world, drive = tmp_path / "w.yaml", tmp_path / "d.yaml"
    make.write(dict(make.MATERIAL), world_path=world, drive_path=drive)
    assert world.read_text() == WORLD.read_text()
    assert drive.read_text() == DRIVE.read_text()


def test_the_fit_compares_the_bags_path_only():
    pytest.importorskip("pandas")
    fit = _module("fit_corridor_real")
    bag = fit.bag_drive(DRIVE)
    full = load_drive(DRIVE)
    # the bag is 65.6 s long; the simulated path is slower on the spot (turns at each waypoint)
    assert 70 <= bag.duration_s <= 95 < full.duration_s
    assert bag.commands[-1].v_mm_s == 0 and bag.commands[-1].w_deg_s == 0  # ends standing, as the bag


def test_the_world_names_the_fitted_material_and_the_smooth_stretches():
    world = load_world(WORLD)
    names = {w.material for w in world.walls}
    assert len(names) == 2  # real-wall and paint
    assert any(w.material.diffuse_db is None for w in world.walls)  # the stretches sonar 5 does not hear
    assert any(w.material.diffuse_db == -10.0 and w.material.edge_db == -15.0 for w in world.walls)


def test_the_fit_sets_aside_the_simulated_readings_where_the_bag_reads_the_code():
    pd = pytest.importorskip("pandas")
    import numpy as np

    from sonargrid_cli.logs.sonarlog import SonarLog

    fit = _module("fit_corridor_real")
    # the runs of the code per sonar: from its first cloud to the next reading of that sonar
    frame = pd.DataFrame({"t_s": [0.0, 0.0, 0.1, 0.1, 0.2, 0.2, 0.3, 0.3], "x_mm": 0.0, "y_mm": 0.0, "th_deg": 0.0,
                          "sonar": [0, 4] * 4, "range_mm": [2465.0, 900.0, 2465.0, 2465.0, 800.0, 2465.0, 2465.0, 5000.0]})
    header = {"sonars": [[0.0, 0.0, 0.0]] * 8, "max_range_mm": 5000.0, "used_sonars": list(range(8))}
    runs = fit.code_runs(SonarLog(None, header, frame))
    assert runs.values.tolist() == [[0, 0.0, 0.2], [0, 0.3, 0.3], [4, 0.1, 0.3]]
    # the committed runs: sonar 4 reads the code through the 4 s standing at the start
    committed = pd.read_csv(fit.CODE_RUNS, comment="#")
    first = committed[committed.sonar == 4].iloc[0]
    assert first.t0_s == 0.0 and first.t1_s > 4.0
    # a simulated reading standing at the start is in that run; placed on the bag's path by the waypoints
    sim = pd.DataFrame({"t_s": [1.0, 1.04], "sonar": [4, 3], "true_x_mm": [0.0, 0.0], "true_y_mm": [0.0, 0.0]})
    times = fit.bag_times(sim)
    assert np.all(times <= 4.0)
    assert fit.matched_codes(sim, committed).tolist() == [True, bool(((committed.sonar == 3) & (committed.t0_s <= 0.0)).any())]
