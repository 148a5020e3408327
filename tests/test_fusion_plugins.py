"""A fusion rule from another installed package (one module, batched, ``tests/toy_rule.py``) reaches
map, every sweep backend and the report, through the ``sonargrid.fusion`` entry point.

As for models (``test_model_plugins``): the package is a directory on PYTHONPATH with the rule's
module and a dist-info naming it, and the commands run as processes, so loky's workers find
the rule the same way.
"""

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sonargrid_cli.fusion import rules
from sonargrid_cli.geometry import Readings, build_table
from sonargrid_cli.models import ParameterizedModel

from . import plugin_site
from .synthetic import ROOM_WORLD, room_log
from .test_fusion_rules import ROW_GRID

TOY_SOURCE = Path(__file__).with_name("toy_rule.py")


def _install_toy(site: Path, value: str = "sonargrid_toy_rule:RULE") -> Path:
    return plugin_site.install(site, TOY_SOURCE, "sonargrid_toy_rule", "sonargrid.fusion", "toy-mean", value)



def test_discover_registers_a_rule_and_its_maps_are_the_mean_of_the_values(tmp_path, monkeypatch):
    site = _install_toy(tmp_path / "site")
    monkeypatch.syspath_prepend(str(site))
    try:
        assert rules.discover() == ("toy-mean",)
        assert rules.discover() == ()  # already there: left as it is
        rule = rules.get("toy-mean")
        readings = Readings(np.array([1.0, 1.1, 1.2]), np.array([1.3, 1.3, 1.25]), np.array([0.0, 10.0, -5.0]),
                            np.array([0.9, 1.0, 0.4]), np.zeros(3, bool))
        table = build_table(readings, ROW_GRID, 40.0, 2.0)
        models = [ParameterizedModel(p5=15.0), ParameterizedModel(p5=25.0, p3=1.5)]
        many = rule.build_many(table, models, parts=2)
        assert isinstance(many, rules.FusedMaps)
        for k, model in enumerate(models):
            one = rule.build(table, model, parts=2)
            assert isinstance(one, rules.FusedMap)
            np.testing.assert_array_equal(many.posteriors()[k], one.posterior())
            # the independent expectation: per cell, the mean of the model's values other than 0.5
            sums, counts = np.zeros(ROW_GRID.n_cells), np.zeros(ROW_GRID.n_cells)
            for i in range(table.n_readings):
                rows = slice(table.offsets[i], table.offsets[i + 1])
                p = model.p_occupied(table.r[rows], table.alpha[rows], table.s[i])
                keep = (table.alpha[rows] <= model.cone_deg) & (table.r[rows] <= table.s[i] + model.p3) & (p != 0.5)
                np.add.at(sums, table.cell[rows][keep], p[keep])
                np.add.at(counts, table.cell[rows][keep], 1)
            want = np.where(counts > 0, sums / np.maximum(counts, 1), 0.5).reshape(ROW_GRID.shape)
            np.testing.assert_allclose(one.posterior(), want, rtol=1e-12)
            assert one.measures()["toy_updates"] == counts.sum() > 0
    finally:
        rules.unregister("toy-mean")
    (site / "sonargrid_toy_rule-0.1.dist-info" / "entry_points.txt").write_text(
        "[sonargrid.fusion]\nbroken = sonargrid_no_such_module:RULE\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert rules.discover() == ()
    assert any("fusion rule plugin 'broken'" in str(w.message) for w in caught)


@pytest.mark.slow
def test_a_plugin_rule_maps_sweeps_under_threads_and_loky_and_reports(tmp_path):
    site = _install_toy(tmp_path / "site")
    room_log(tmp_path / "a.sonarlog", 40, seed=1)
    room_log(tmp_path / "b.sonarlog", 40, seed=2)
    (tmp_path / "room.yaml").write_text(ROOM_WORLD)
    made = plugin_site.run(site, tmp_path, "map", "a.sonarlog", "--fusion", "toy-mean", "--npy", "toy.npy")
    assert made.returncode == 0, made.stderr
    frames = {}
    for backend in ("threads", "loky"):
        (tmp_path / f"{backend}.yaml").write_text(
            "name: t\nlogs: {a: a.sonarlog, b: b.sonarlog}\ngrid: {resolution: 0.1}\ntruth: room.yaml\njobs: 2\n"
            f"backend: {backend}\nfusion: toy-mean\nparameters: {{p5: [6, 10, 15], p3: [0.5, 1.0]}}\n")
        swept = plugin_site.run(site, tmp_path, "sweep", f"{backend}.yaml", "--out", f"run-{backend}", "--quiet")
        assert swept.returncode == 0, swept.stderr
        frames[backend] = pd.read_parquet(tmp_path / f"run-{backend}" / "results.parquet")
        frame = frames[backend]
        assert frame["error"].isna().all() and (frame["fusion"] == "toy-mean").all()
        assert (frame["toy_updates"] > 0).all() and frame["toy_updates"].nunique() > 1  # the rule's own column
    measures = ["known_cells", "noise_total", "agreement", "map_score", "toy_updates"]
    pd.testing.assert_frame_equal(frames["threads"][measures], frames["loky"][measures])
    reported = plugin_site.run(site, tmp_path, "report", "run-loky")
    assert reported.returncode == 0, reported.stderr
    assert (tmp_path / "run-loky" / "report" / "index.html").stat().st_size > 0
