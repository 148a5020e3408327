"""A sensor model from another installed package reaches map, every sweep backend and the report.

The package is a directory on PYTHONPATH holding the toy model's module and a dist-info
whose entry_points.txt names it under ``sonargrid.models``, as ``pip install`` would leave
it; the commands run as processes, so loky's workers find the model the same way.
"""

import warnings
from pathlib import Path

import pandas as pd
import pytest

from sonargrid_cli.models import registry

from . import plugin_site
from .synthetic import ROOM_WORLD, room_log

TOY_SOURCE = Path(__file__).with_name("toy_model.py")


def _install_toy(site: Path, value: str = "sonargrid_toy:ENTRY") -> Path:
    return plugin_site.install(site, TOY_SOURCE, "sonargrid_toy", "sonargrid.models", "toy", value)



def test_discover_registers_an_entry_point_and_warns_on_a_broken_one(tmp_path, monkeypatch):
    site = _install_toy(tmp_path / "site")
    monkeypatch.syspath_prepend(str(site))
    try:
        assert registry.discover() == ("toy",)
        assert registry.get("toy").builtin is False  # another package's: compiled per process
        assert registry.discover() == ()  # already there: left as it is
    finally:
        registry.unregister("toy")
    (site / "sonargrid_toy-0.1.dist-info" / "entry_points.txt").write_text(
        "[sonargrid.models]\nbroken = sonargrid_no_such_module:ENTRY\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert registry.discover() == ()
    assert any("model plugin 'broken'" in str(w.message) for w in caught)


@pytest.mark.slow
def test_a_plugin_model_maps_sweeps_under_threads_and_loky_and_reports(tmp_path):
    site = _install_toy(tmp_path / "site")
    room_log(tmp_path / "a.sonarlog", 40, seed=1)
    room_log(tmp_path / "b.sonarlog", 40, seed=2)
    (tmp_path / "room.yaml").write_text(ROOM_WORLD)
    made = plugin_site.run(site, tmp_path, "map", "a.sonarlog", "--model", "toy", "--set", "half=8", "--npy", "toy.npy")
    assert made.returncode == 0, made.stderr
    frames = {}
    for backend in ("threads", "loky"):
        (tmp_path / f"{backend}.yaml").write_text(
            "name: t\nlogs: {a: a.sonarlog, b: b.sonarlog}\ngrid: {resolution: 0.1}\ntruth: room.yaml\njobs: 2\n"
            f"backend: {backend}\nmodel: toy\nparameters: {{half: [6, 8, 10, 12]}}\n")
        swept = plugin_site.run(site, tmp_path, "sweep", f"{backend}.yaml", "--out", f"run-{backend}", "--quiet")
        assert swept.returncode == 0, swept.stderr
        frames[backend] = pd.read_parquet(tmp_path / f"run-{backend}" / "results.parquet")
        assert frames[backend]["error"].isna().all() and (frames[backend]["model"] == "toy").all()
    measures = ["known_cells", "noise_total", "agreement", "map_score"]
    pd.testing.assert_frame_equal(frames["threads"][measures], frames["loky"][measures])
    reported = plugin_site.run(site, tmp_path, "report", "run-loky")
    assert reported.returncode == 0, reported.stderr
    assert (tmp_path / "run-loky" / "report" / "index.html").stat().st_size > 0
