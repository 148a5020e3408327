"""The report's explorer: the sprite sheet holds every map, the data every column, and in a
real browser a click on a dot shows that dot's map and parameters beside the pick and the best."""

import base64
import io
import json
import re

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from sonargrid_cli import api
from sonargrid_cli.render import thumbnails as thumbs
from sonargrid_cli.report import explorer

from .cdp import Browser
from .test_api import CONFIG
from .test_report import _chromium
from .synthetic import ROOM_WORLD, room_log


def _palette_rgb(image) -> np.ndarray:
    return np.asarray(image.getpalette(), dtype=int).reshape(-1, 3)


def test_sprite_sheet_holds_every_map_north_up_in_the_report_colours():
    rng = np.random.default_rng(0)
    maps = rng.uniform(0, 1, (5, 3, 4))
    maps[:, 0, 0] = 0.5  # unknown
    maps[:, 0, 1], maps[:, 0, 2] = 0.0, 1.0
    png, columns = explorer.sprite_sheet(thumbs.thumbnails(maps))
    image = Image.open(io.BytesIO(png))
    assert image.mode == "P" and columns == 2 and image.size == (2 * 4, 3 * 3)
    sheet, colours = np.asarray(image), _palette_rgb(image)
    for i in range(5):
        r, c = divmod(i, columns)
        tile = sheet[r * 3:(r + 1) * 3, c * 4:(c + 1) * 4][::-1]  # drawn north up: flip back
        np.testing.assert_array_equal(tile, np.rint(maps[i] * (thumbs.LEVELS - 1)))
        assert tuple(colours[tile[0, 0]]) == (255, 255, 255)  # 0.5 is white
        blue, red = colours[tile[0, 1]], colours[tile[0, 2]]
        assert blue[2] > 200 > blue[0] and red[0] > 200 > red[2]  # empty blue, occupied red


def test_large_maps_are_reduced_keeping_thin_walls_and_corridors():
    side = 4 * thumbs.THUMB_CELLS - 2  # blocks of 4 x 4 cells, the last partly padding
    maps = np.full((2, side, side - 5), 0.5)
    maps[0, 9, :] = 0.97  # a one-cell wall along row 9
    maps[1, :, 13] = 0.0  # a one-cell free corridor along column 13
    maps[1, 0, 12] = 0.6  # in the corridor's first block, less certain: the corridor wins
    tiles = thumbs.thumbnails(maps)
    assert tiles.shape == (2, thumbs.THUMB_CELLS, thumbs.THUMB_CELLS - 1)
    unknown, levels = thumbs.LEVELS // 2, thumbs.LEVELS - 1
    np.testing.assert_array_equal(tiles[0, 2], round(0.97 * levels))  # row 9 lies in block row 2
    assert (np.delete(tiles[0], 2, axis=0) == unknown).all()
    np.testing.assert_array_equal(tiles[1][:, 3], 0)  # column 13 lies in block column 3
    assert (np.delete(tiles[1], 3, axis=1) == unknown).all()


def test_data_has_measures_truths_and_parameters_with_their_direction():
    frame = pd.DataFrame({"point": [0, 1, 2], "p1": [0.1, 0.2, 0.3], "p5": [6.0, 6.0, 6.0],
                          "vsdns": [0.3, 0.1, np.nan], "agree_occupied": [5, 6, 7], "disagree_occupied": [5, 2, 0],
                          "map_score": [1.0, 3.0, 2.0], "n_readings": [9, 9, 9], "build_ms": [1.0, 2.0, 3.0]})

    class FakeRun:
        model, parameters = "proposed", ("p1", "p5")

    data = explorer.explorer_data(FakeRun(), frame)
    assert data["measures"] == ["vsdns", "occupied_jaccard"]  # a formula measure too
    assert data["columns"]["occupied_jaccard"] == [0.5, 0.75, 1.0]
    assert data["columns"]["vsdns"] == [0.3, 0.1, None]
    assert data["truths"] == ["map_score"] and data["y"] == "map_score"
    # VSDNS lowest (NaN left out), the Jaccard and the map score highest
    assert data["best"] == {"vsdns": 1, "occupied_jaccard": 2, "map_score": 1}
    assert data["columns"]["p5"] == [6.0, 6.0, 6.0]  # a parameter, even when constant
    assert "n_readings" not in data["columns"] and "build_ms" not in data["columns"]  # the same for all, no property
    assert data["labels"]["p5"] == "P5"


@pytest.fixture(scope="module")
def explored(tmp_path_factory):
    """A 4-point sweep (maps not kept; their thumbnails are, in thumbs.npy) and its report."""
    d = tmp_path_factory.mktemp("explorer")
    room_log(d / "a.sonarlog", 60, seed=1, true_poses=True)
    room_log(d / "b.sonarlog", 60, seed=2, true_poses=True)
    (d / "room.yaml").write_text(ROOM_WORLD)
    (d / "sweep.yaml").write_text(CONFIG)
    api.sweep(d / "sweep.yaml", d / "run")
    outcome = api.report(d / "run")
    return d / "run", outcome


@pytest.mark.slow
def test_the_page_carries_every_map_and_the_summary_says_where(explored):
    run_dir, outcome = explored
    html = outcome.index.read_text()
    payload = json.loads(re.search(r'<script id="ex-data" type="application/json">(.*?)</script>', html,
                                   re.S).group(1))
    run = api.open_run(run_dir)
    assert payload["points"] == run.results["point"].tolist()
    sheet = Image.open(io.BytesIO(base64.b64decode(payload["sprite"].split(",", 1)[1])))
    np.testing.assert_array_equal(np.asarray(sheet)[:payload["ny"], :payload["nx"]][::-1],
                                  thumbs.quantise(run.map(payload["points"][0])))
    assert "5b. Explorer" in (outcome.out_dir / "summary.md").read_text()
    assert "http" not in html.replace("http://www.w3.org/2000/svg", "")  # nothing to fetch


@pytest.mark.slow
def test_a_click_shows_that_point_s_map_and_parameters(explored, tmp_path):
    browser = _chromium()
    if browser is None:
        pytest.skip("chromium is not installed (Debian: apt-get install chromium); browser check skipped")
    run_dir, outcome = explored
    run = api.open_run(run_dir)
    results = run.results
    target = int(results["point"].iloc[2])
    pick = int(results["point"].iloc[int(np.nanargmin(results["vsdns"]))])
    best = int(results["point"].iloc[int(np.nanargmax(results["map_score"]))])
    with Browser(browser, tmp_path / "profile") as page:
        page.send("Network.enable")
        page.send("Page.navigate", url=outcome.index.as_uri())
        page.wait_for("document.getElementById('explorer') && document.getElementById('explorer').dataset.ready")
        page.evaluate("document.getElementById('ex-plot').scrollIntoView()")
        centre = page.evaluate(f"(function () {{ var r = document.querySelector('#ex-plot circle[data-point=\"{target}\"]')"
                               ".getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2]; })()")
        assert page.evaluate("document.getElementById('ex-map-point').dataset.point") is None  # nothing shown yet
        page.click(*centre)
        shown = page.wait_for("document.getElementById('ex-map-point').dataset.point")
        caption = page.evaluate("document.getElementById('ex-cap-point').textContent")
        table = page.evaluate("document.getElementById('ex-params').textContent")
        # the map on the canvas, cell by cell, against the palette colour of the point's own map
        pixels = page.evaluate("(function () { var c = document.getElementById('ex-map-point'), s = +c.dataset.scale;"
                               " var d = c.getContext('2d').getImageData(0, 0, c.width, c.height);"
                               " var out = []; for (var y = 0; y < c.height; y += s) for (var x = 0; x < c.width;"
                               " x += s) { var k = 4 * (y * c.width + x); out.push([d.data[k], d.data[k + 1],"
                               " d.data[k + 2]]); } return [c.width / s, out]; })()")
        picked = page.evaluate("[document.getElementById('ex-map-pick').dataset.point,"
                               " document.getElementById('ex-map-best').dataset.point]")
        urls = {e["params"]["request"]["url"].split(":", 1)[0] for e in page.events
                if e.get("method") == "Network.requestWillBeSent"}
    row = results.loc[results["point"] == target].iloc[0]
    assert int(shown) == target
    assert f"point {target} " in caption and f"P5={row['p5']:g}" in caption and f"P2={row['p2']:g}" in caption
    assert f"{row['map_score']:.4g}" in table
    nx, cells = pixels
    grid = run.grid
    assert nx == grid.nx and len(cells) == grid.nx * grid.ny
    sprite_colours = np.asarray(explorer._palette()).reshape(-1, 3)
    expected = sprite_colours[thumbs.quantise(run.map(target))[::-1]].reshape(-1, 3)
    np.testing.assert_array_equal(np.asarray(cells), expected)
    assert [int(p) for p in picked] == [pick, best]
    assert urls <= {"file", "data"}, urls  # nothing from the network


def test_a_sweep_keeps_every_maps_thumbnail_and_the_explorer_uses_them(tmp_path):
    """thumbs.npy holds what the explorer would draw of each map (the rebuilt map's thumbnail);
    the explorer then builds no map, and without the file it rebuilds the same tiles."""
    from sonargrid_cli.report.explorer import kept_thumbnails, tiles_of
    from sonargrid_cli.report.run import open_run

    room_log(tmp_path / "a.sonarlog", 40, seed=1, true_poses=True)
    room_log(tmp_path / "b.sonarlog", 40, seed=2, true_poses=True)
    (tmp_path / "room.yaml").write_text(ROOM_WORLD)
    (tmp_path / "sweep.yaml").write_text(CONFIG)
    api.sweep(tmp_path / "sweep.yaml", tmp_path / "run", save_maps=True)
    kept = np.load(tmp_path / "run" / "thumbs.npy")
    saved = np.load(tmp_path / "run" / "maps.npy")
    assert kept.dtype == np.uint8 and len(kept) == len(saved) >= 4
    np.testing.assert_array_equal(kept, thumbs.thumbnails(saved))  # float32 maps: the same levels
    run = open_run(tmp_path / "run")
    points = run.ok["point"].to_numpy()

    def no_maps(p):
        raise AssertionError(f"asked to build maps {p}")

    np.testing.assert_array_equal(tiles_of(points, no_maps, kept_thumbnails(run)), kept[points])
    partly = kept_thumbnails(run).copy()
    partly[points[1]] = thumbs.NOT_BUILT  # a point the sweep did not keep: only it is built
    asked = []
    tiles = tiles_of(points, lambda p: asked.append(list(p)) or saved[p], partly)
    assert asked == [[points[1]]]
    np.testing.assert_array_equal(tiles, kept[points])
    (tmp_path / "run" / "thumbs.npy").unlink()
    assert kept_thumbnails(open_run(tmp_path / "run")) is None
