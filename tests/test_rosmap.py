"""ROS map_server maps: read per the map_server rules, written so map_server reads them, as a truth.

Every written file is read back by ``map_server_read`` below, a parser of its own written from
the map_server documentation (wiki.ros.org/map_server, "YAML format" and "Value
Interpretation"), sharing nothing with ``formats/rosmap.py``; expected cells are worked out
by hand from the pixel values.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from sonargrid_cli.errors import InputError
from sonargrid_cli.formats.rosmap import FREE, OCCUPIED, UNKNOWN, cells_from_posterior, load_rosmap, write_rosmap
from sonargrid_cli.geometry import Grid
from sonargrid_cli.sweep.truth import truth_on_grid

from .synthetic import room_log


# ---------------------------------------------------------------- the independent parser

def map_server_read(yaml_path: Path):
    """map_server's loader, from its documentation: the YAML's keys; the image's pixels averaged
    over channels; occ = (255 - v) / 255 (negate: v / 255); occ > occupied_thresh -> 100,
    occ < free_thresh -> 0, else -1; the image's first row is the map's top. Returns the
    OccupancyGrid data as rows bottom-up (``data[iy][ix]``), the resolution and the origin."""
    meta = yaml.safe_load(Path(yaml_path).read_text())
    for key in ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"):
        assert key in meta, key
    assert meta.get("mode", "trinary") == "trinary"
    raw = (Path(yaml_path).parent / meta["image"]).read_bytes()
    assert raw[:2] == b"P5"
    # Netpbm: whitespace-separated width, height, maxval (comments from '#' to the line's end),
    # then a single whitespace character, then width*height bytes
    fields, i = [], 2
    while len(fields) < 3:
        while raw[i:i + 1].isspace():
            i += 1
        if raw[i:i + 1] == b"#":
            while raw[i:i + 1] != b"\n":
                i += 1
            continue
        j = i
        while not raw[j:j + 1].isspace():
            j += 1
        fields.append(int(raw[i:j]))
        i = j
    width, height, maxval = fields
    assert maxval == 255
    pixels = raw[i + 1:]
    assert len(pixels) == width * height
    data = []
    for row in range(height - 1, -1, -1):  # bottom row first
        out = []
        for col in range(width):
            v = pixels[row * width + col]
            occ = v / 255.0 if meta["negate"] else (255 - v) / 255.0
            out.append(100 if occ > meta["occupied_thresh"] else 0 if occ < meta["free_thresh"] else -1)
        data.append(out)
    return np.array(data), meta["resolution"], meta["origin"]


AS_ROS = {OCCUPIED: 100, FREE: 0, UNKNOWN: -1}


def pgm(path: Path, rows_top_first, maxval=255, magic="P5"):
    rows = np.asarray(rows_top_first)
    header = f"{magic}\n# a comment\n{rows.shape[1]} {rows.shape[0]}\n{maxval}\n".encode()
    if magic == "P2":
        path.write_bytes(header + " ".join(str(int(v)) for v in rows.ravel()).encode() + b"\n")
    else:
        path.write_bytes(header + rows.astype(np.uint8 if maxval < 256 else ">u2").tobytes())
    return path


def map_yaml(tmp_path: Path, image="map.pgm", **keys) -> Path:
    meta = {"image": image, "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196, **keys}
    path = tmp_path / "map.yaml"
    path.write_text(yaml.safe_dump({k: v for k, v in meta.items() if v is not None}, sort_keys=False,
                                   default_flow_style=None))
    return path


# ---------------------------------------------------------------- reading

def test_pixels_are_classified_by_the_map_server_rules(tmp_path):
    # top row: 0 (occ 1.0), 254 (occ 1/255), 205 (occ 50/255 = 0.19608 > 0.196: unknown), 100 (occ 0.608)
    # bottom row: 89 (occ 0.651 > 0.65), 90 (occ 0.647), 206 (occ 0.192 < 0.196), 255 (occ 0)
    pgm(tmp_path / "map.pgm", [[0, 254, 205, 100], [89, 90, 206, 255]])
    ros = load_rosmap(map_yaml(tmp_path))
    np.testing.assert_array_equal(ros.cells, [[OCCUPIED, UNKNOWN, FREE, FREE],      # iy 0: the image's last row
                                              [OCCUPIED, FREE, UNKNOWN, UNKNOWN]])


def test_negate_swaps_white_and_black_but_not_the_thresholds(tmp_path):
    pgm(tmp_path / "map.pgm", [[0, 255, 128]])  # negate: occ = v / 255: 0, 1, 0.502
    ros = load_rosmap(map_yaml(tmp_path, negate=1))
    np.testing.assert_array_equal(ros.cells, [[FREE, OCCUPIED, UNKNOWN]])


def test_a_pixel_on_a_threshold_is_unknown(tmp_path):
    pgm(tmp_path / "map.pgm", [[51, 52]])  # occ 204/255 = 0.8 exactly, and 0.796
    ros = load_rosmap(map_yaml(tmp_path, occupied_thresh=0.8, free_thresh=0.1))
    np.testing.assert_array_equal(ros.cells, [[UNKNOWN, UNKNOWN]])
    ros = load_rosmap(map_yaml(tmp_path, occupied_thresh=0.79, free_thresh=0.1))
    np.testing.assert_array_equal(ros.cells, [[OCCUPIED, OCCUPIED]])


def test_ascii_and_sixteen_bit_pgm_read_as_the_eight_bit_one(tmp_path):
    rows = [[0, 254, 205], [100, 255, 30]]
    pgm(tmp_path / "map.pgm", rows)
    expected = load_rosmap(map_yaml(tmp_path)).cells
    pgm(tmp_path / "ascii.pgm", rows, magic="P2")
    np.testing.assert_array_equal(load_rosmap(map_yaml(tmp_path, image="ascii.pgm")).cells, expected)
    pgm(tmp_path / "deep.pgm", np.asarray(rows) * 257, maxval=65535)
    np.testing.assert_array_equal(load_rosmap(map_yaml(tmp_path, image="deep.pgm")).cells, expected)


def test_png_gray_and_colour_average_their_channels(tmp_path):
    from PIL import Image

    Image.fromarray(np.array([[0, 254, 205]], dtype=np.uint8), "L").save(tmp_path / "gray.png")
    assert load_rosmap(map_yaml(tmp_path, image="gray.png")).cells.tolist() == [[OCCUPIED, FREE, UNKNOWN]]
    # (0 + 0 + 255) / 3 = 85: occ 0.667 occupied; (255, 255, 249): 253, free; (255, 255, 105): 205, unknown
    rgb = np.array([[[0, 0, 255], [255, 255, 249], [255, 255, 105]]], dtype=np.uint8)
    Image.fromarray(rgb, "RGB").save(tmp_path / "colour.png")
    assert load_rosmap(map_yaml(tmp_path, image="colour.png")).cells.tolist() == [[OCCUPIED, FREE, UNKNOWN]]


def test_the_origin_yaw_turns_the_map_about_its_corner(tmp_path):
    pgm(tmp_path / "map.pgm", [[254, 254], [0, 254]])  # occupied: the lower-left pixel only
    ros = load_rosmap(map_yaml(tmp_path, origin=[2.0, 1.0, math.pi / 2]))
    # its centre, (0.05, 0.05) from the corner, turned 90 degrees: (2 - 0.05, 1 + 0.05)
    assert ros.state_at(np.array([1.95, 2.05, 1.95]), np.array([1.05, 1.05, 1.15])).tolist() == \
        [OCCUPIED, UNKNOWN, FREE]


# ---------------------------------------------------------------- writing, read by the independent parser

def test_written_maps_load_in_map_server_as_written(tmp_path):
    cells = np.array([[OCCUPIED, FREE, UNKNOWN], [FREE, FREE, OCCUPIED]], dtype=np.int8)
    yaml_path, pgm_path = write_rosmap(tmp_path / "out.yaml", cells, 0.05, (-1.25, 2.5), "a note\nsecond line")
    assert pgm_path == tmp_path / "out.pgm"
    data, resolution, origin = map_server_read(yaml_path)
    np.testing.assert_array_equal(data, np.vectorize(AS_ROS.get)(cells))
    assert resolution == 0.05 and origin == [-1.25, 2.5, 0.0]


def test_posteriors_are_classified_as_map_saver_does():
    p = np.array([[0.5, 0.65, 0.6499, 0.25, 0.2501, 0.0, 1.0]])
    assert cells_from_posterior(p).tolist() == [[UNKNOWN, OCCUPIED, UNKNOWN, FREE, UNKNOWN, FREE, OCCUPIED]]


def test_a_written_map_read_as_truth_gives_its_cells_back(tmp_path):
    rng = np.random.default_rng(3)
    cells = rng.choice([OCCUPIED, FREE, UNKNOWN], size=(30, 40)).astype(np.int8)
    write_rosmap(tmp_path / "out.yaml", cells, 0.1, (-1.5, -2.0))
    grid = Grid(0.1, 40, 30, -1.5, -2.0)  # the map's own grid; the log starts at the map's (0, 0, 0)
    np.testing.assert_array_equal(truth_on_grid(tmp_path / "out.yaml", {}, grid, (0.0, 0.0, 0.0)), cells)


def test_truth_pose_places_the_map_in_the_logs_frame(tmp_path):
    pixels = np.full((3, 20), 254)
    pixels[2, 10] = 0  # lowest row: the pixel centred at map (1.05, 0.05)
    pgm(tmp_path / "map.pgm", pixels)
    path = map_yaml(tmp_path)
    grid = Grid(0.1, 10, 10, -0.5, -0.5)
    # the log starts at map (1.0, 0.0) facing +y: map (1.05, 0.05) is at log (0.05, -0.05): cell ix 5, iy 4
    truth = truth_on_grid(path, {}, grid, (1.0, 0.0, 90.0))
    assert np.argwhere(truth == OCCUPIED).tolist() == [[4, 5]]
    # the same from the log header's start_pose, when the config gives no truth_pose
    np.testing.assert_array_equal(truth_on_grid(path, {"start_pose": [1.0, 0.0, 90.0]}, grid), truth)
    # map (mx, my) is log (my, 1 - mx): the map covers log x 0..0.3 (columns 5..7), y -1..1; off it, unknown
    assert (truth[:, 5:8] != UNKNOWN).all() and (truth[:, :5] == UNKNOWN).all() and (truth[:, 8:] == UNKNOWN).all()
    assert truth[0, 5] == FREE and truth[4, 6] == FREE


def test_a_coarser_grid_keeps_every_wall(tmp_path):
    pixels = np.full((10, 10), 254)
    pixels[:, 3] = 0  # a wall one 5 cm pixel thick, at map x 0.15..0.2
    pgm(tmp_path / "map.pgm", pixels)
    truth = truth_on_grid(map_yaml(tmp_path, resolution=0.05), {}, Grid(0.2, 4, 4, 0.0, 0.0), (0.0, 0.0, 0.0))
    # each 20 cm cell holds up to 4 x 4 pixels of the 0.5 m map; the wall's are centred in column 0 (x 0.175);
    # row and column 3 (0.6..0.8 m) are off the map
    row = [OCCUPIED, FREE, FREE, UNKNOWN]
    assert truth.tolist() == [row, row, row, [UNKNOWN] * 4]


def test_unknown_map_cells_are_unobservable(tmp_path):
    from sonargrid_cli.logs import read_log
    from sonargrid_cli.mapping import grid_for_log
    from sonargrid_cli.sweep.truth import observable_truth

    log = read_log(room_log(tmp_path / "room.sonarlog", true_poses=True))
    grid = grid_for_log(log, 0.1, None, None)
    cells = np.full(grid.shape, FREE, dtype=np.int8)
    cells[:, :3] = OCCUPIED
    cells[:, grid.nx // 2] = UNKNOWN  # a column the robot drives across: seen, but unknown in the map
    write_rosmap(tmp_path / "out.yaml", cells, grid.resolution, (grid.x0, grid.y0))
    truth = truth_on_grid(tmp_path / "out.yaml", {}, grid, (0.0, 0.0, 0.0))
    scored = observable_truth(truth, log, grid, 15.0)
    assert (scored[:, grid.nx // 2] == -1).all()
    assert (scored[:, grid.nx // 2 + 1] == FREE).any()  # its neighbours were seen


# ---------------------------------------------------------------- refused, in one line

@pytest.mark.parametrize("change, words", [
    ({"resolution": None}, ["map.yaml", "resolution"]),
    ({"free_thresh": 0.7}, ["map.yaml:6", "free_thresh", "below occupied_thresh"]),
    ({"mode": "raw"}, ["map.yaml", "mode", "raw"]),
    ({"origin": [0, 0]}, ["map.yaml:3", "origin", "[x, y, yaw]"]),
    ({"negate": 2}, ["map.yaml:4", "negate", "0 or 1"]),
    ({"occupied_thresh": 1.5}, ["occupied_thresh", "[0, 1]"]),
    ({"image": "missing.pgm"}, ["map.yaml:1", "missing.pgm", "no such image"]),
])
def test_a_bad_map_yaml_is_one_line_naming_file_line_and_key(tmp_path, change, words):
    pgm(tmp_path / "map.pgm", [[0, 254]])
    with pytest.raises(InputError) as info:
        load_rosmap(map_yaml(tmp_path, **change))
    message = str(info.value)
    assert "\n" not in message
    for w in words:
        assert w in message, (w, message)


@pytest.mark.parametrize("content, words", [
    (b"P5\n4 2\n255\n" + bytes(7), ["needs 8 bytes", "found 7"]),  # a torn image
    (b"P5\n4 2\n255\n" + bytes(9), ["needs 8 bytes", "found 9"]),
    (b"P5\n4\n", ["torn PGM header"]),
    (b"P2\n2 1\n255\n0 x\n", ["whole numbers"]),
    (b"P2\n2 1\n255\n0 300\n", ["beyond its maxval"]),
    (b"GIF89a....", ["not a PGM", "or PNG"]),
    (b"\x89PNG\r\n\x1a\nbroken", ["not a readable PNG"]),
])
def test_a_bad_image_is_one_line_naming_the_image(tmp_path, content, words):
    (tmp_path / "map.pgm").write_bytes(content)
    with pytest.raises(InputError) as info:
        load_rosmap(map_yaml(tmp_path))
    message = str(info.value)
    assert message.startswith(str(tmp_path / "map.pgm")) and "\n" not in message, message
    for w in words:
        assert w in message, (w, message)


def test_a_transparent_png_is_refused(tmp_path):
    from PIL import Image

    Image.fromarray(np.array([[[0, 0, 0, 255], [255, 255, 255, 0]]], dtype=np.uint8), "RGBA").save(tmp_path / "a.png")
    with pytest.raises(InputError, match="transparent"):
        load_rosmap(map_yaml(tmp_path, image="a.png"))


def test_a_map_truth_without_a_pose_says_how_to_place_it(tmp_path):
    pgm(tmp_path / "map.pgm", [[0, 254]])
    with pytest.raises(InputError, match="truth_pose.*start_pose"):
        truth_on_grid(map_yaml(tmp_path), {}, Grid(0.1, 4, 4))


# ---------------------------------------------------------------- the config and the run's identity

def test_truth_pose_is_checked_and_kept(tmp_path):
    from sonargrid_cli.sweep.config import parse_config

    base = {"name": "t", "logs": {"a": "a.sonarlog"}, "truth": "map.yaml"}
    config = parse_config({**base, "truth_pose": [1, 2, 30]}, tmp_path / "c.yaml", check_files=False)
    assert config.truth_pose == (1.0, 2.0, 30.0)
    assert parse_config(config.to_dict(), tmp_path / "c.yaml", check_files=False).truth_pose == (1.0, 2.0, 30.0)
    for bad, words in (({"truth_pose": [1, 2]}, "truth_pose: expected"),
                       ({"truth_pose": [1, 2, ".nan"]}, "truth_pose"),
                       ({"truth": "truth.npy", "truth_pose": [0, 0, 0]}, "raster"),
                       ({"truth": None, "truth_pose": [0, 0, 0]}, "needs a truth")):
        with pytest.raises(InputError, match=words):
            parse_config({**base, **bad}, tmp_path / "c.yaml", check_files=False)


def test_editing_the_maps_image_changes_the_runs_fingerprint(tmp_path):
    from sonargrid_cli.sweep.config import parse_config
    from sonargrid_cli.sweep.runner import fingerprint

    room_log(tmp_path / "a.sonarlog")
    pgm(tmp_path / "map.pgm", [[0, 254]])
    map_yaml(tmp_path)
    config = parse_config({"name": "t", "logs": {"a": "a.sonarlog"}, "truth": "map.yaml",
                           "truth_pose": [0, 0, 0]}, tmp_path / "c.yaml")
    before = fingerprint(config)
    pgm(tmp_path / "map.pgm", [[0, 0]])
    assert fingerprint(config)["truth_image"] != before["truth_image"]


# ---------------------------------------------------------------- sonargrid map --ros-map

def test_map_writes_a_pair_map_server_loads(tmp_path, cli):
    log = room_log(tmp_path / "room.sonarlog")
    out = tmp_path / "out.yaml"
    result = cli("map", log, "--npy", tmp_path / "p.npy", "--ros-map", out, "--origin", "-1.5,-2.0",
                 "--size", "40x40")
    assert result.exit_code == 0, result.output
    data, resolution, origin = map_server_read(out)
    posterior = np.load(tmp_path / "p.npy")
    expected = np.where(posterior >= 0.65, 100, np.where(posterior <= 0.25, 0, -1))
    np.testing.assert_array_equal(data, expected)
    assert (data == 100).any() and (data == 0).any() and (data == -1).any()
    assert resolution == 0.1 and origin == [-1.5, -2.0, 0.0]
    # a pair is never overwritten without --force: neither its .yaml nor its .pgm
    out.unlink()
    again = cli("map", log, "--ros-map", out)
    assert again.exit_code == 1 and "out.pgm exists (use --force" in again.output
    assert cli("map", log, "--ros-map", out, "--force").exit_code == 0


def test_map_refuses_a_ros_map_name_that_is_not_a_yaml_or_is_another_output(tmp_path, cli, expect_error):
    log = room_log(tmp_path / "room.sonarlog")
    expect_error(cli("map", log, "--ros-map", tmp_path / "out.pgm"), "--ros-map", "map.yaml", code=2)
    expect_error(cli("map", log, "--ros-map", tmp_path / "out.yaml", "--npy", tmp_path / "out.pgm"),
                 "is also --npy", code=2)
