"""The bundled example: a bundled log swept against the paper room's map_server map, and the report
of that run (its truth section, and its best maps as map_server pairs)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sonargrid_cli.report.run import MapSource, open_run
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.sweep.truth import truth_on_grid

from .test_rosmap import map_server_read


@pytest.mark.slow
def test_the_bundled_log_sweeps_against_the_bundled_map_server_map(tmp_path, cli):
    run_dir = tmp_path / "run"
    result = cli("sweep", CONFIGS_DIR / "rosmap-truth.yaml", "--out", run_dir, "--quiet")
    assert result.exit_code == 0, result.output
    truth = np.load(run_dir / "truth.npy")
    grid = MapSource(open_run(run_dir)).grid()
    on_grid = truth_on_grid(CONFIGS_DIR / "data" / "paper-room" / "map.yaml", {}, grid, (1.0, 2.0, 0.0))
    assert (truth[on_grid == -1] == -1).all()  # the map's unknown cells are unobservable
    assert (truth == 1).sum() > 100 and (truth == 0).sum() > 1000

    report = cli("report", run_dir)
    assert report.exit_code == 0, report.output
    html = (run_dir / "report" / "index.html").read_text()
    assert '<section id="truth">' in html and "5. Against the true map" in html and "The true map is not known" not in html
    summary = json.loads((run_dir / "report" / "summary.json").read_text())
    assert summary["truth"]["best"]["point"] is not None
    exported = {m["name"]: m for m in summary["ros_maps"]}
    assert set(exported) == {"truly_best", "derivative_best", "agreement_best"}
    best = exported["truly_best"]
    assert best["point"] == summary["truth"]["best"]["point"]
    data, resolution, origin = map_server_read(run_dir / "report" / best["yaml"])
    assert data.shape == (grid.ny, grid.nx) and resolution == grid.resolution
    assert origin == [grid.x0, grid.y0, 0.0]
    assert (data == 100).sum() > 50 and (data == 0).sum() > 500


@pytest.mark.slow
def test_a_log_without_true_poses_sweeps_against_the_map_with_its_odometry(tmp_path, cli):
    """As a real log would: the bundled run with its true_* columns taken out; the observable cells
    then come from its odometry, and the command says so."""
    import yaml

    from sonargrid_cli.logs import read_log, write_log

    log = read_log(CONFIGS_DIR / "data" / "paper-room" / "run-1.sonarlog")
    write_log(tmp_path / "real.sonarlog", log.header,
              log.frame[["t_s", "x_mm", "y_mm", "th_deg", "sonar", "range_mm"]])
    config = yaml.safe_load((CONFIGS_DIR / "rosmap-truth.yaml").read_text())
    config.update(logs={"a": "real.sonarlog"}, truth=str(CONFIGS_DIR / "data" / "paper-room" / "map.yaml"),
                  parameters={"p4": 0.98, "p1": "1 - p4", "p2": 0.05, "p3": 0.25, "p5": [6, 15]})
    (tmp_path / "real.yaml").write_text(yaml.safe_dump(config))
    result = cli("sweep", tmp_path / "real.yaml", "--out", tmp_path / "run", "--quiet")
    assert result.exit_code == 0, result.output
    assert "no true poses in the log" in result.output
    report = cli("report", tmp_path / "run")
    assert report.exit_code == 0, report.output
    html = (tmp_path / "run" / "report" / "index.html").read_text()
    assert '<section id="truth">' in html and "The true map is not known" not in html
