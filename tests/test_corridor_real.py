"""configs/worlds/corridor-real.yaml and its drive: as docs/real-logs/make_corridor_real.py writes
them, and the part of the drive the fit compares with the real bag (issue 21)."""

import importlib.util
import sys

import pytest

from sonargrid_cli.formats.drive import load_drive
from sonargrid_cli.formats.world import load_world
from sonargrid_cli.resources import CONFIGS_DIR

REAL_LOGS = CONFIGS_DIR.parent / "docs" / "real-logs"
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
