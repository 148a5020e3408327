"""World files: validation messages, derived corners and edges, and the true map."""

import math

import numpy as np
import pytest

from sonargrid_cli.errors import InputError
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.formats.world import Material, load_world, rasterize, transform_world, wedges, world_from_dict


def write(tmp_path, text):
    path = tmp_path / "w.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, where", [
    ("walls: []", "walls"),
    ("walls:\n  - {from: [0, 0]}", "walls[0]"),
    ("walls:\n  - {from: [0, 0], to: [1, x]}", "walls[0].to[1]"),
    ("walls:\n  - {from: [0, 0], to: [1, 0]}\n  - {points: [[0, 0], [0, 0, 1]]}", "walls[1].points[1]"),
    ("walls:\n  - {from: [0, 0], to: [1, 0], material: {roughness_mm: -1}}", "walls[0].material.roughness_mm"),
    ("walls:\n  - {from: [0, 0], to: [1, 0], material: {shiny: 1}}", "walls[0].material.shiny"),
    ("walls:\n  - {from: [0, 0], to: [1, 0], material: marble}", "walls[0].material"),
    ("materials: {a: {reflectivity: 0}}\nwalls:\n  - {from: [0, 0], to: [1, 0], material: a}",
     "materials.a.reflectivity"),
    ("walls:\n  - {from: [0, 0], to: [1, 0], material: {sonar_visible: 2}}", "walls[0].material.sonar_visible"),
    ("walls:\n  - {from: [0, 0], to: [0, 0]}", "walls[0]"),
])
def test_bad_world_names_file_and_key(tmp_path, text, where):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as err:
        load_world(path)
    assert str(path) in str(err.value) and where in str(err.value)


def test_unreadable_world_files(tmp_path):
    with pytest.raises(InputError, match="no such world file"):
        load_world(tmp_path / "missing.yaml")
    with pytest.raises(InputError, match="invalid YAML"):
        load_world(write(tmp_path, "walls: [\n"))
    with pytest.raises(InputError, match="mapping"):
        load_world(write(tmp_path, "- 1\n- 2\n"))


def test_materials_default_to_painted_and_named_ones_apply(tmp_path):
    world = load_world(write(tmp_path, """
materials: {brick: {roughness_mm: 3, diffuse_db: -20}}
walls:
  - {from: [0, 0], to: [2, 0], material: brick}
  - {points: [[2, 0], [2, 2], [0, 2]]}
"""))
    assert len(world.walls) == 3
    assert world.walls[0].material == Material(roughness_mm=3.0, diffuse_db=-20.0)
    assert world.walls[1].material == Material()  # R 1.0, h 0.2 mm, no diffuse, E -25, visible
    assert world.walls[2].start == (2.0, 2.0)


def test_room_corners_are_concave_and_door_jambs_are_edges():
    world = world_from_dict({"walls": [
        {"points": [[1, 0], [0, 0], [0, 3], [3, 3], [3, 0], [2, 0]]},  # a door from x=1 to 2
    ]})
    found = {(round(w.x, 6), round(w.y, 6), w.kind): w for w in wedges(world)}
    for corner in [(0, 0), (0, 3), (3, 3), (3, 0)]:
        c = found[(*corner, "corner")]
        assert math.degrees(c.width_rad) == pytest.approx(90)
        # the bisector points into the room (towards its centre)
        mid = c.start_rad + c.width_rad / 2
        to_centre = math.atan2(1.5 - corner[1], 1.5 - corner[0])
        assert math.cos(mid - to_centre) == pytest.approx(1.0)
        assert (*corner, "edge") in found  # the same vertex seen from outside: 270 deg
    for jamb in [(1, 0), (2, 0)]:
        assert math.degrees(found[(*jamb, "edge")].width_rad) == pytest.approx(360)
    assert len(found) == 10


def test_straight_joints_and_invisible_walls_make_no_vertex():
    world = world_from_dict({"walls": [
        {"points": [[0, 0], [1, 0], [2, 0.05]]},  # 2.9 deg bend: straight
        {"from": [5, 0], "to": [6, 0], "material": {"sonar_visible": False}},
    ]})
    kinds = sorted((w.x, w.kind) for w in wedges(world))
    assert kinds == [(0.0, "edge"), (2.0, "edge")]


def test_rasterize_marks_the_cells_walls_cross():
    world = world_from_dict({"walls": [{"from": [0.05, 0.25], "to": [0.95, 0.25]},
                                       {"from": [0.55, 0.0], "to": [0.55, 1.0]}]})
    grid = rasterize(world, 0.1, (0.0, 0.0), (10, 10))
    assert grid.dtype == np.uint8 and grid.shape == (10, 10)
    expected = np.zeros((10, 10), np.uint8)
    expected[2, 0:10] = 1  # y = 0.25 is in row 2; x 0.05..0.95 covers columns 0..9
    expected[:, 5] = 1  # x = 0.55 is in column 5
    assert np.array_equal(grid, expected)


def test_transform_world_into_the_start_frame():
    world = world_from_dict({"walls": [{"from": [2, 1], "to": [2, 3]}]})
    local = transform_world(world, (1.0, 1.0, 90.0))
    # a wall 1 m east of a robot facing north is 1 m to its right
    (x0, y0), (x1, y1) = local.walls[0].start, local.walls[0].end
    assert (x0, y0) == pytest.approx((0.0, -1.0)) and (x1, y1) == pytest.approx((2.0, -1.0))


def test_bundled_worlds_load_and_fit_a_10m_square():
    room = load_world(CONFIGS_DIR / "worlds" / "paper-room.yaml")
    pts = np.array([p for w in room.walls for p in (w.start, w.end)])
    assert np.all(pts.max(axis=0) - pts.min(axis=0) <= 10.0)
    assert len({w.material for w in room.walls}) >= 3
    jambs = [w for w in wedges(room) if w.kind == "edge" and math.isclose(w.width_rad, 2 * math.pi)]
    assert len(jambs) >= 4  # two doors
    empty = load_world(CONFIGS_DIR / "worlds" / "empty-4x4.yaml")
    assert sorted(w.kind for w in wedges(empty)).count("corner") == 4


WORLD_WITH_LINES = """name: lines
materials:
  tile: {roughness_mm: 0.5}
walls:
  - {from: [0, 0], to: [2, 0], material: brick}
  - {from: [2, 0], to: [2, 1]}
"""


@pytest.mark.parametrize("old, new, line, where", [
    ("[2, 1]}", "[2, 1]}\n  - {from: [0, 1], to: [1, 1], material: {shiny: 1}}", 7, "walls[2].material.shiny"),
    ("[2, 1]", "[2, x]", 6, "walls[1].to[1]"),
    ("tile: {roughness_mm: 0.5}", "tile: {roughness_mm: -1}", 3, "materials.tile.roughness_mm"),
    ("name: lines", "name: lines\nsonar: {m0: 40}", 2, "sonar.m0"),
    ("name: lines", "name: lines\nwals: []", 2, "wals"),
    ("walls:\n", "walls:\n  - {from: [0, 0], to: [1, 0], colour: red}\n", 5, "walls[0].colour"),
])
def test_world_errors_name_file_line_and_key(tmp_path, old, new, line, where):
    path = write(tmp_path, WORLD_WITH_LINES.replace(old, new))
    with pytest.raises(InputError) as err:
        load_world(path)
    assert str(err.value).startswith(f"{path}:{line}: {where}: "), str(err.value)


def test_unknown_material_lists_the_defined_ones(tmp_path):
    path = write(tmp_path, WORLD_WITH_LINES.replace("material: brick", "material: marble"))
    with pytest.raises(InputError) as err:
        load_world(path)
    assert str(err.value) == (f"{path}:5: walls[0].material: unknown material 'marble' "
                              "(defined: block, brick, curtain, glass, metal, paint, tile, wood)")


def test_standard_materials_are_the_spec_defaults_and_a_file_may_redefine_one(tmp_path):
    from sonargrid_cli.formats.world import MATERIALS

    assert MATERIALS["paint"] == Material()  # R 1, h 0.2 mm, no diffuse (section 4)
    assert (MATERIALS["brick"].roughness_mm, MATERIALS["brick"].diffuse_db) == (3.0, -20.0)
    assert (MATERIALS["block"].diffuse_db, MATERIALS["curtain"].reflectivity) == (-15.0, 0.3)
    world = load_world(write(tmp_path, "materials: {brick: {roughness_mm: 5}}\n"
                                       "walls:\n  - {from: [0, 0], to: [1, 0], material: brick}\n"
                                       "  - {from: [1, 0], to: [1, 1], material: glass}\n"))
    assert world.walls[0].material == Material(roughness_mm=5.0)
    assert world.walls[1].material == MATERIALS["glass"] and world.walls[1].source == "walls[1]"


def test_default_drive_is_relative_to_the_world_file(tmp_path):
    path = write(tmp_path, "drive: ../drives/d.yaml\nwalls:\n  - {from: [0, 0], to: [1, 0]}\n")
    assert load_world(path).default_drive == tmp_path / "../drives/d.yaml"
    assert world_from_dict({"walls": [{"from": [0, 0], "to": [1, 0]}]}).default_drive is None
    with pytest.raises(InputError, match=r":1: drive: expected the path"):
        load_world(write(tmp_path, "drive: 3\nwalls:\n  - {from: [0, 0], to: [1, 0]}\n"))
