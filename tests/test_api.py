"""``sonargrid_cli.api``: the same maps and numbers as the command line and the sweep, and the
commands running through it."""

import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from sonargrid_cli import api
from sonargrid_cli.cli import main
from sonargrid_cli.errors import InputError, ParameterError
from sonargrid_cli.metrics import FREE, OCCUPIED, UNOBSERVABLE

from .conftest import one_line_error
from .synthetic import ROOM_WORLD, room_log

CONFIG = """name: api
logs: {a: a.sonarlog, b: b.sonarlog}
grid: {resolution: 0.1}
model: proposed
parameters:
  p4: [0.98]
  p1: "1 - p4"
  p2: [0.05, 0.2]
  p3: [1.0]
  p5: [6, 25]
truth: room.yaml
jobs: 1
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A 4-point sweep of two synthetic runs with a world, its maps kept."""
    d = tmp_path_factory.mktemp("api")
    room_log(d / "a.sonarlog", 60, seed=1, true_poses=True)
    room_log(d / "b.sonarlog", 60, seed=2, true_poses=True)
    (d / "room.yaml").write_text(ROOM_WORLD)
    (d / "sweep.yaml").write_text(CONFIG)
    outcome = api.sweep(d / "sweep.yaml", d / "run", save_maps=True)
    assert outcome.n_done == 4 and outcome.n_failed == 0
    return d


def test_build_map_is_the_map_command_s_map(swept, tmp_path):
    out = tmp_path / "map.npy"
    result = CliRunner().invoke(main, ["map", str(swept / "a.sonarlog"), "--set", "p5=12", "--set", "p3=0.5",
                                       "--fusion", "dempster-shafer", "--npy", str(out)])
    assert result.exit_code == 0, result.output
    m = api.build_map(api.read_log(swept / "a.sonarlog"), "proposed", {"p5": 12, "p3": 0.5}, "dempster-shafer")
    np.testing.assert_array_equal(m.posterior, np.load(out))
    assert m.params == {"p1": 0.02, "p2": 0.15, "p3": 0.5, "p4": 0.98, "p5": 12.0}  # the defaults filled in
    assert m.posterior.shape == m.grid.shape


def test_score_is_the_sweep_s_row_for_the_same_map(swept):
    run = api.open_run(swept / "run")
    log_a, log_b = api.read_log(swept / "a.sonarlog"), api.read_log(swept / "b.sonarlog")
    row = run.results.iloc[3]
    model, fusion, params = run.point_setup(int(row["point"]))
    assert (model, fusion) == ("proposed", "bayes") and params["p5"] == row["p5"]
    m = api.build_map(log_a, model, params, fusion, grid=run.grid)
    np.testing.assert_allclose(m.posterior, run.map(int(row["point"])), atol=1e-6)  # maps.npy is float32
    scores = api.score(m, log_b=log_b, truth=run.truth)
    compared = [c for c in scores if c in row.index and c not in ("build_ms", "error")]
    assert {"vsdns", "agreement", "map_score", "heldout_auc", "loc_rms_mm", "nav_success"} <= set(compared)
    for column in compared:
        assert scores[column] == pytest.approx(float(row[column]), rel=1e-9, abs=1e-12, nan_ok=True), column
    alone = api.score(m)  # one log, no truth: the columns that need neither
    assert "vsdns" in alone and "agreement" not in alone and "map_score" not in alone


def test_truth_for_is_the_sweep_s_truth(swept):
    run = api.open_run(swept / "run")
    log = api.read_log(swept / "a.sonarlog")
    truth = api.truth_for(swept / "room.yaml", log, run.grid, 25.0)  # the sweep's widest cone
    np.testing.assert_array_equal(truth, run.truth)
    narrow = api.truth_for(swept / "room.yaml", log, run.grid, 6.0)
    assert set(np.unique(truth)) <= {OCCUPIED, FREE, UNOBSERVABLE}
    assert np.count_nonzero(narrow != UNOBSERVABLE) < np.count_nonzero(truth != UNOBSERVABLE)


def test_maps_rebuilt_in_batches_equal_the_saved_ones(swept, tmp_path):
    bare = tmp_path / "run"
    shutil.copytree(swept / "run", bare, ignore=shutil.ignore_patterns("maps.npy"))
    saved = api.open_run(swept / "run")
    rebuilt = api.open_run(bare)
    stack = rebuilt.maps()
    assert stack.shape == (4, *rebuilt.grid.shape) and rebuilt.source.rebuilt == 4
    np.testing.assert_allclose(stack, np.load(swept / "run" / "maps.npy"), atol=1e-6)
    np.testing.assert_allclose(saved.maps([2, 0]), stack[[2, 0]], atol=1e-6)
    np.testing.assert_allclose(rebuilt.map(1), stack[1])
    with pytest.raises(ParameterError, match="point 9 is not in the results"):
        rebuilt.point_setup(9)


def test_bad_inputs_are_named(swept, tmp_path):
    log = api.read_log(swept / "a.sonarlog")
    with pytest.raises(ParameterError, match="unknown parameter 'p9'"):
        api.build_map(log, params={"p9": 1})
    with pytest.raises(ParameterError, match="unknown fusion rule 'median'"):
        api.build_map(log, fusion="median")
    m = api.build_map(log)
    with pytest.raises(ParameterError, match="truth of shape"):
        api.score(m, truth=np.zeros((3, 3), np.int8))
    other = room_log(tmp_path / "elsewhere.sonarlog", 60, seed=3)
    text = other.read_text().replace("start_pose: [0.0, 0.0, 0.0]", "start_pose: [1.0, 0.0, 0.0]")
    other.write_text(text)
    with pytest.raises(ParameterError, match="same start"):
        api.score(m, log_b=api.read_log(other))
    with pytest.raises(InputError, match="not a sonargrid run directory"):
        api.open_run(tmp_path)


def test_the_commands_run_through_the_api(swept, monkeypatch):
    """sweep and report are the api's functions behind a command line."""
    calls = []

    def stub(name):
        def called(first, out=None, *args, **kwargs):
            calls.append((name, first, out))
            raise InputError(swept, "stopped here")
        return called

    monkeypatch.setattr(api, "sweep", stub("sweep"))
    monkeypatch.setattr(api, "report", stub("report"))
    one_line_error(CliRunner().invoke(main, ["sweep", str(swept / "sweep.yaml"), "--out", str(swept / "x")]),
                   "stopped here")
    one_line_error(CliRunner().invoke(main, ["report", str(swept / "run"), "--out", str(swept / "y")]),
                   "stopped here")
    (_, config, out), report_call = calls
    assert config.name == "api" and config.source == swept / "sweep.yaml" and out == swept / "x"
    assert report_call == ("report", swept / "run", swept / "y")
