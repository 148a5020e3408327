"""Every bundled world with its drive: the pairing, the clearance, the run size."""

import math

import numpy as np
import pytest

from sonargrid_cli.logs.robots import load_robot
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.sim.clearance import wall_distances, check_clearance, first_contact
from sonargrid_cli.formats.drive import load_drive
from sonargrid_cli.formats.path import sample_path
from sonargrid_cli.formats.world import load_world

WORLDS = sorted((CONFIGS_DIR / "worlds").glob("*.yaml"))
PAIRED = [p for p in WORLDS if load_world(p).default_drive is not None]
ROBOT = load_robot("amigo-sh")
PAPER_READINGS = 7500  # 5 minutes at 40 ms per firing


def test_every_world_but_the_validation_room_names_an_existing_drive():
    assert {p.stem for p in WORLDS} - {p.stem for p in PAIRED} == {"empty-4x4"}
    assert {p.stem for p in PAIRED} >= {"paper-room", "corridor", "office", "lab", "hall"}
    for p in PAIRED:
        assert load_world(p).default_drive.is_file(), p
    assert load_world(CONFIGS_DIR / "worlds" / "paper-room.yaml").default_drive.resolve() == \
        (CONFIGS_DIR / "drives" / "uturn.yaml").resolve()


@pytest.mark.parametrize("world_path", PAIRED, ids=lambda p: p.stem)
def test_bundled_drive_stays_clear_of_every_wall_and_is_paper_sized(world_path):
    world = load_world(world_path)
    drive = load_drive(world.default_drive)
    check_clearance(world, drive, ROBOT.radius_mm / 1000)  # raises if it touches
    # a margin for the wheel errors of a real run: 10 cm more than the disc
    assert first_contact(world, drive, ROBOT.radius_mm / 1000 + 0.1) is None
    readings = math.floor(drive.duration_s / (ROBOT.sonar_cycle_ms / 1000) + 1e-9)
    assert 0.6 * PAPER_READINGS <= readings <= PAPER_READINGS
    assert len({w.material for w in world.walls}) >= 2


def test_the_worlds_differ_in_character():
    def world(stem):
        return load_world(CONFIGS_DIR / "worlds" / f"{stem}.yaml")

    def span(w):
        pts = np.array([p for wall in w.walls for p in (wall.start, wall.end)])
        return pts.max(axis=0) - pts.min(axis=0)

    corridor, office, lab, hall = (world(s) for s in ("corridor", "office", "lab", "hall"))
    assert span(corridor)[0] >= 15  # long
    assert sum(w.length < 0.1 for w in office.walls) >= 12  # chair posts
    assert sum(w.length < 0.2 for w in lab.walls) >= 30  # clutter
    assert any(w.material.diffuse_db is not None for w in lab.walls)  # the rough wall
    # in the hall most of the walls are out of sonar range (5 m) wherever the robot is
    drive = load_drive(hall.default_drive)
    _, x, y, _ = sample_path(drive.start_pose, drive.commands, 0.5)
    along = np.concatenate([np.linspace(w.start, w.end, max(2, int(w.length / 0.1)))
                            for w in hall.walls])
    beyond = np.hypot(x[:, None] - along[None, :, 0], y[:, None] - along[None, :, 1]) > 5.0
    assert np.all(span(hall) >= 15) and beyond.mean() > 0.6
    # while the office and the lab are in range nearly everywhere
    drive = load_drive(lab.default_drive)
    _, x, y, _ = sample_path(drive.start_pose, drive.commands, 0.5)
    assert wall_distances(x, y, lab).min(axis=1).max() < 1.5
