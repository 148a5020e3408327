"""The truth a sweep scores against: a raster and its placement checked, never a truth of nothing."""

import numpy as np
import pytest

from sonargrid_cli.errors import InputError
from sonargrid_cli.geometry import Grid
from sonargrid_cli.sweep.truth import truth_on_grid

from .conftest import one_line_error
from .synthetic import ROOM_WORLD
from .spoiled import lying_header_npy, torn_header_npy
from .test_sweep_run import make_config
from .test_sweep_store import manifest, sweep

GRID = Grid(0.1, 10, 10)  # 1 m x 1 m, lower-left corner at the origin
BOMB = "l0: &l0 [x, x, x, x, x, x, x, x, x]\n" + "".join(  # 9**7 nodes in 400 bytes
    f"l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]\n" for i in range(1, 7))


def raster(tmp_path, array, sidecar="resolution: 0.05\norigin: [0.0, 0.0]\n", name="truth"):
    path = tmp_path / f"{name}.npy"
    np.save(path, array)
    path.with_suffix(".yaml").write_text(sidecar)
    return path


def one_cell(shape=(4, 4), at=(1, 3)):
    array = np.zeros(shape, dtype=np.uint8)
    array[at] = 1
    return array


def test_a_raster_cell_lands_in_the_grid_cell_holding_its_centre(tmp_path):
    # raster cell (iy 1, ix 3) of 5 cm: centre (0.175, 0.075) m, in grid cell (ix 1, iy 0)
    expected = np.zeros(GRID.shape, dtype=np.uint8)
    expected[0, 1] = 1
    np.testing.assert_array_equal(truth_on_grid(raster(tmp_path, one_cell()), {}, GRID), expected)


@pytest.mark.parametrize("sidecar, words", [
    ("resolution: .nan\norigin: [0, 0]\n", ["truth.yaml:1", "resolution", "finite number > 0", "nan"]),
    ("resolution: 0\norigin: [0, 0]\n", ["truth.yaml:1", "resolution", "> 0"]),
    ("resolution: -0.05\norigin: [0, 0]\n", ["truth.yaml:1", "resolution"]),
    ("resolution: " + "1" * 400 + "\norigin: [0, 0]\n", ["truth.yaml:1", "resolution"]),
    ("resolution: fine\norigin: [0, 0]\n", ["truth.yaml:1", "resolution", "'fine'"]),
    ("resolution: 0.05\norigin: [.nan, 0]\n", ["truth.yaml:2", "origin", "two finite numbers"]),
    ("resolution: 0.05\norigin: [0]\n", ["truth.yaml:2", "origin"]),
    ("resolution: 0.05\n", ["truth.yaml", "'origin' is missing"]),
    ("- 0.05\n", ["truth.yaml", "must be a mapping"]),
    ("resolution: 0.05\nresolution: 0.1\norigin: [0, 0]\n", ["truth.yaml:2", "duplicate key"]),
    (BOMB, ["truth.yaml", "aliases expand to more than"]),  # read with the project's safe YAML reader
])
def test_a_bad_placement_is_refused_with_file_line_and_key(tmp_path, sidecar, words):
    with pytest.raises(InputError) as info:
        truth_on_grid(raster(tmp_path, one_cell(), sidecar), {}, GRID)
    message = str(info.value)
    assert "\n" not in message
    for word in words:
        assert word in message, message


@pytest.mark.parametrize("origin", ["[5.0, 5.0]", "[-0.3, 0.0]", "[1.0e+300, 0.0]"])
def test_a_raster_that_covers_no_cell_of_the_grid_is_refused(tmp_path, origin):
    path = raster(tmp_path, one_cell(), f"resolution: 0.05\norigin: {origin}\n")
    with pytest.raises(InputError, match="no occupied cell on the sweep's grid"):
        truth_on_grid(path, {}, GRID)


@pytest.mark.parametrize("content, word", [
    (b"", "not a truth raster"),
    (b"\x93NUMPY\x01\x00garbage", "not a truth raster"),
    (b"this is text", "not a truth raster"),
    (torn_header_npy(), "torn .npy header"),
    (lying_header_npy(), "not a truth raster"),
])
def test_an_empty_or_corrupt_npy_is_one_line(tmp_path, content, word):
    path = raster(tmp_path, one_cell())
    path.write_bytes(content)
    with pytest.raises(InputError, match=word) as info:
        truth_on_grid(path, {}, GRID)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("array, word", [
    (np.ones(4), "2-D"),
    (np.ones((0, 3)), "non-empty"),
    (np.array([[1.0, np.nan]]), "finite"),
    (np.array([["a", "b"]]), "numbers"),
])
def test_a_raster_of_the_wrong_shape_or_values_is_refused(tmp_path, array, word):
    with pytest.raises(InputError, match=word):
        truth_on_grid(raster(tmp_path, array), {}, GRID)


def test_a_pickled_object_is_not_loaded(tmp_path):
    path = raster(tmp_path, one_cell())
    np.save(path, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(InputError, match="not a truth raster"):
        truth_on_grid(path, {}, GRID)


def test_an_upper_case_world_yaml_is_a_world(tmp_path):
    (tmp_path / "room.yaml").write_text(ROOM_WORLD)
    (tmp_path / "World.YAML").write_text(ROOM_WORLD)
    grid = Grid(0.1, 60, 40, -1.55, -2.05)
    expected = truth_on_grid(tmp_path / "room.yaml", {"start_pose": [0, 0, 0]}, grid)
    assert expected.sum() > 100
    np.testing.assert_array_equal(truth_on_grid(tmp_path / "World.YAML", {"start_pose": [0, 0, 0]}, grid), expected)


def test_a_world_outside_the_grid_is_refused(tmp_path):
    (tmp_path / "room.yaml").write_text(ROOM_WORLD)
    with pytest.raises(InputError, match="no occupied cell"):
        truth_on_grid(tmp_path / "room.yaml", {"start_pose": [50.0, 50.0, 0]}, Grid(0.1, 60, 40, -1.55, -2.05))


def test_a_sweep_with_a_nan_raster_resolution_fails_in_one_line(tmp_path):
    np.save(tmp_path / "truth.npy", one_cell((100, 100), (50, 50)))
    (tmp_path / "truth.yaml").write_text("resolution: .nan\norigin: [-2.0, -2.0]\n")
    cfg_path = make_config(tmp_path)
    cfg_path.write_text(cfg_path.read_text().replace("truth: room.yaml", "truth: truth.npy"))
    one_line_error(sweep(cfg_path, tmp_path / "run"), "truth.yaml:1", "resolution")
    assert manifest(tmp_path / "run")["status"] == "failed"
