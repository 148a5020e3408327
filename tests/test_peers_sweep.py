"""One sweep over models and fusion rules: the registry, a toy model end to end, mixed rows, resume."""

import numpy as np
import pandas as pd
import pytest

from sonargrid_cli import compiled_cache
from sonargrid_cli.errors import InputError, ParameterError
from sonargrid_cli.fusion.dempster import build_ds_map
from sonargrid_cli.fusion.himm import build_himm_map
from sonargrid_cli.geometry import build_table, sensor_readings
from sonargrid_cli.logs import read_log
from sonargrid_cli.fusion.bayes import build_map
from sonargrid_cli.models import make_model, registry
from sonargrid_cli.models.evaluate import evaluate
from sonargrid_cli.sweep import load_config, run_sweep
from sonargrid_cli.sweep.config import parse_config

from . import toy_model
from .synthetic import ROOM_WORLD, room_log

RUNS = """runs:
  - model: toy
    parameters: {half: [8, 12]}
  - model: toy
    fusion: dempster-shafer
    parameters: {half: [8, 12]}
  - model: standard
    parameters: {beta: [10, 15]}
  - model: proposed
    fusion: {rule: himm, gro: true}
"""


@pytest.fixture
def toy():
    registry.register(toy_model.ENTRY)
    yield toy_model.ENTRY
    registry.unregister("toy")


def write_config(d, runs=RUNS):
    room_log(d / "a.sonarlog", 40, seed=1)
    room_log(d / "b.sonarlog", 40, seed=2)
    (d / "room.yaml").write_text(ROOM_WORLD)
    path = d / "sweep.yaml"
    path.write_text(f"name: t\nlogs: {{a: a.sonarlog, b: b.sonarlog}}\ngrid: {{resolution: 0.1}}\n"
                    f"truth: room.yaml\njobs: 1\n{runs}")
    return path


@pytest.mark.slow
def test_a_toy_model_sweeps_end_to_end_with_every_rule(tmp_path, toy):
    cfg = load_config(write_config(tmp_path))
    outcome = run_sweep(cfg, tmp_path / "run", progress=False)
    assert outcome.n_failed == 0 and outcome.n_done == 7
    frame = pd.read_parquet(tmp_path / "run" / "results.parquet")
    assert frame["model"].tolist() == ["toy"] * 4 + ["standard"] * 2 + ["proposed"]
    assert frame["fusion"].tolist() == ["bayes"] * 2 + ["dempster-shafer"] * 2 + ["bayes"] * 2 + ["himm+gro"]
    # max_range came from the log for the standard rows only; other models' columns are NaN
    assert frame.loc[frame.model == "standard", "max_range"].notna().all()
    assert frame.loc[frame.model == "toy", "max_range"].isna().all()
    assert frame.loc[frame.fusion == "dempster-shafer", "ds_total_conflict"].gt(0).all()
    assert frame.loc[frame.fusion != "dempster-shafer", "ds_total_conflict"].isna().all()
    # each row is the map its model and rule build, by the rules' own builders
    table = build_table(sensor_readings(read_log(tmp_path / "a.sonarlog")), _grid(tmp_path), 15.0, 1.5)
    toy8 = make_model("toy", half=8)
    want_bayes = build_map(table, toy8).posterior()
    want_ds = build_ds_map(table, toy8)
    assert frame.at[0, "known_cells"] == np.count_nonzero(want_bayes != 0.5)
    assert frame.at[2, "ds_total_conflict"] == pytest.approx(want_ds.total_conflict, rel=1e-12)
    himm = build_himm_map(table, gro=True).posterior()
    assert frame.at[6, "known_cells"] == np.count_nonzero(himm != 0.5)
    # the toy's formula, evaluated directly
    assert evaluate("toy", np.array([8.0]), [2.0, 5.0, 5.0], [0.0, 0.0, 9.0], 5.0).tolist() == [0.2, 0.8, 0.5]


def _grid(d):
    from sonargrid_cli.sweep.prepare import load_logs, sweep_grid

    cfg = load_config(d / "sweep.yaml")
    return sweep_grid(cfg, load_logs(cfg))


@pytest.mark.slow
def test_mixed_rows_resume_after_a_lost_chunk(tmp_path):
    runs = """runs:
  - model: proposed
    parameters: {p5: [8, 15]}
  - model: elfes
    fusion: dempster-shafer
    parameters: {half_beam: [8, 15]}
  - model: ros
    parameters: {max_angle: [10]}
"""
    cfg = load_config(write_config(tmp_path, runs))
    run_sweep(cfg, tmp_path / "run", progress=False, task_size=1)
    first = pd.read_parquet(tmp_path / "run" / "results.parquet")
    assert first["ds_mean_conflict"].notna().tolist() == [False, False, True, True, False]
    assert first.loc[4, "resolution"] == 0.1  # ROS takes the grid's resolution
    chunks = sorted((tmp_path / "run" / "chunks").glob("chunk-*.parquet"))
    assert len(chunks) == 5
    chunks[2].unlink()
    again = run_sweep(cfg, tmp_path / "run", progress=False, task_size=1)
    assert again.n_computed == 1 and again.n_done == 5
    second = pd.read_parquet(tmp_path / "run" / "results.parquet")
    columns = [c for c in first.columns if c != "build_ms"]
    pd.testing.assert_frame_equal(first[columns], second[columns])


def test_an_edited_formula_refuses_to_resume_the_run(tmp_path, monkeypatch):
    import shutil

    cfg = load_config(write_config(tmp_path, "model: proposed\nparameters: {p5: [8]}\n"))
    run_sweep(cfg, tmp_path / "run", progress=False)
    copy = tmp_path / "pkg"
    shutil.copytree(compiled_cache.PACKAGE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(compiled_cache, "PACKAGE_DIR", copy)
    run_sweep(cfg, tmp_path / "run", progress=False)  # unchanged code: resumes (nothing to do)
    with open(copy / "models" / "proposed.py", "a") as f:
        f.write("\n# p4 changed\n")
    with pytest.raises(InputError, match="other compiled code"):
        run_sweep(cfg, tmp_path / "run", progress=False)


def test_an_unknown_model_is_an_error_never_the_standard_model():
    with pytest.raises(ParameterError, match="unknown model 'zorg'"):
        evaluate("zorg", np.array([15.0, 1.0, 0.98, 50.0]), 1.0, 0.0, 5.0)


def test_map_and_sweep_fill_log_facts_alike(tmp_path):
    from sonargrid_cli.mapping import model_for_log
    from sonargrid_cli.sweep.prepare import prepare

    cfg = load_config(write_config(tmp_path, "runs:\n  - model: ros\n  - model: standard\n"))
    inputs = prepare(cfg)
    log = inputs.logs["a"]
    ros = model_for_log("ros", {}, log, 0.1)
    std = model_for_log("standard", {}, log, 0.1)
    assert inputs.points.loc[0, ["resolution", "max_range"]].tolist() == [ros.resolution, ros.max_range]
    assert inputs.points.loc[1, "max_range"] == std.max_range == log.max_range_mm / 100.0


@pytest.mark.parametrize("runs, words", [
    ("runs: []\n", ["runs", "must not be empty"]),
    ("runs:\n  - model: ros\n    fusion: kalman\n", ["runs[0].fusion", "kalman"]),
    ("runs:\n  - model: ros\n    fusion: {rule: himm, grow: true}\n", ["grow", "option"]),
    ("runs:\n  - model: ros\n    fusion: {rule: himm, gro: 1}\n", ["gro", "true or false"]),
    ("runs:\n  - model: ros\n  - model: ros\n", ["runs[1]", "repeats"]),
    ("model: ros\nruns:\n  - model: ros\n", ["model", "inside each entry"]),
    ("runs:\n  - model: mrpt\n    parameters: {half_aperture: [95]}\n", ["half_aperture", "< 90"]),
])
def test_config_errors_name_the_run_and_key(runs, words):
    base = {"name": "t", "logs": {"a": "a.sonarlog"}}
    import yaml

    with pytest.raises(InputError) as info:
        parse_config({**base, **yaml.safe_load(runs)}, check_files=False)
    for w in words:
        assert w in str(info.value)


def test_a_multi_run_config_round_trips():
    import yaml

    data = {"name": "t", "logs": {"a": "/x/a.sonarlog"}, **yaml.safe_load(RUNS.replace("toy", "elfes")
                                                                        .replace("half:", "half_beam:"))}
    cfg = parse_config(data, check_files=False)
    again = parse_config(cfg.to_dict(), check_files=False)
    assert again.to_dict() == cfg.to_dict()
    assert again.labels().equals(cfg.labels()) and again.points().equals(cfg.points())


def test_map_builds_any_model_under_any_rule(tmp_path):
    from .conftest import run_cli

    room_log(tmp_path / "a.sonarlog", 40, seed=1)
    result = run_cli("map", str(tmp_path / "a.sonarlog"), "--model", "ros", "--fusion", "dempster-shafer",
                     "--npy", str(tmp_path / "m.npy"))
    assert result.exit_code == 0, result.output
    assert "ros model (max_angle=15, phi_v=1.2, resolution=0.1, max_range=" in result.output
    assert "dempster-shafer fusion" in result.output and "ds_total_conflict" in result.output
    result = run_cli("map", str(tmp_path / "a.sonarlog"), "--fusion", "himm", "--gro",
                     "--npy", str(tmp_path / "h.npy"))
    assert result.exit_code == 0, result.output
    himm = np.load(tmp_path / "h.npy")
    assert himm.min() == 0 and 0 < himm.max() <= 1  # CV / 15, unseen cells 0


def test_map_help_reads_the_registry():
    from .conftest import run_cli

    out = run_cli("map", "--help").output
    for word in ("elfes", "mrpt", "half_aperture", "phi_v (1.2 m)", "dempster-shafer", "himm"):
        assert word in out


@pytest.mark.parametrize("args, words, code", [
    (["--gro"], ["--gro", "himm"], 2),
    (["--model", "ros", "--set", "beta=3"], ["beta", "ros"], 1),
    (["--model", "mrpt", "--set", "half_aperture=95"], ["half_aperture", "90"], 1),
])
def test_map_errors_are_one_line(tmp_path, args, words, code):
    from .conftest import one_line_error, run_cli

    room_log(tmp_path / "a.sonarlog", 10, seed=1)
    one_line_error(run_cli("map", str(tmp_path / "a.sonarlog"), *args), *words, code=code)
