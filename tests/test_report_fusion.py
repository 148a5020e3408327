"""The report's maps of a Dempster-Shafer or HIMM sweep are that rule's maps, not Bayes'."""

import numpy as np
import pytest

from sonargrid_cli.fusion.dempster import build_ds_map
from sonargrid_cli.fusion.himm import build_himm_map
from sonargrid_cli.geometry import build_table, sensor_readings
from sonargrid_cli.logs import read_log
from sonargrid_cli.fusion.bayes import build_map
from sonargrid_cli.metrics import map_score, split_truth
from sonargrid_cli.models import make_model
from sonargrid_cli.report import MapSource, build_report, open_run
from sonargrid_cli.sweep import load_config, run_sweep

from .synthetic import ROOM_WORLD, room_log

FUSIONS = {"dempster-shafer": "dempster-shafer", "himm": "{rule: himm, gro: true}"}


def _config(d, fusion):
    room_log(d / "a.sonarlog", 36, seed=1)
    room_log(d / "b.sonarlog", 36, seed=2)
    (d / "room.yaml").write_text(ROOM_WORLD)
    path = d / "sweep.yaml"
    path.write_text(f"""name: t
logs: {{a: a.sonarlog, b: b.sonarlog}}
grid: {{resolution: 0.1}}
model: proposed
fusion: {FUSIONS[fusion]}
parameters:
  p4: 0.98
  p1: "1 - p4"
  p2: [0.05, 0.2]
  p3: 1.0
  p5: [8, 15]
truth: room.yaml
jobs: 1
""")
    return path


def _direct(d, fusion, params):
    """The map of ``params`` built here, from the log, by the rule's own builder (and Bayes')."""
    from sonargrid_cli.sweep.prepare import load_logs, sweep_grid

    cfg = load_config(d / "sweep.yaml")
    table = build_table(sensor_readings(read_log(d / "a.sonarlog")), sweep_grid(cfg, load_logs(cfg)), 40.0, 2.0)
    model = make_model("proposed", **params)
    rule = build_ds_map(table, model) if fusion == "dempster-shafer" else build_himm_map(table, gro=True)
    return rule.posterior(), build_map(table, model).posterior()


@pytest.mark.slow
@pytest.mark.parametrize("fusion", list(FUSIONS))
def test_report_maps_are_the_rules_maps(tmp_path, fusion):
    cfg = load_config(_config(tmp_path, fusion))
    run_sweep(cfg, tmp_path / "run", progress=False)  # maps not saved: the report rebuilds them
    run_sweep(cfg, tmp_path / "saved", progress=False, save_maps=True)  # the sweep's own maps
    saved = np.load(tmp_path / "saved" / "maps.npy")
    run = open_run(tmp_path / "run")
    source = MapSource(run)
    frame = run.results
    assert len(frame) == 4
    for _, row in frame.iterrows():
        params = {p: float(row[p]) for p in ("p1", "p2", "p3", "p4", "p5")}
        want, bayes = _direct(tmp_path, fusion, params)
        got = source.for_point(int(row["point"]))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got, saved[int(row["point"])], rtol=0, atol=1e-6)
        assert np.abs(got - bayes).max() > 0.01  # a Bayes map is another map
        # the same set through for_params (Table 1's mean set): the run's own rule by default
        np.testing.assert_allclose(source.for_params(params), want, rtol=0, atol=1e-12)
    # end to end: the true score the report gives the map it draws is the sweep's score of that point
    outcome = build_report(tmp_path / "run", tmp_path / "rep")
    assert outcome.warnings == ()  # VSDNS is NaN under this rule, by design: no warning for it
    best = outcome.summary["derivative_best"]
    sweep_score = frame.loc[frame["point"] == best["point"], "map_score"].iloc[0]
    assert best["map_score"] == pytest.approx(sweep_score, rel=1e-9)
    occupied, observable = split_truth(run.truth)
    bayes_score = map_score(_direct(tmp_path, fusion, best["params"])[1], occupied, observable)
    assert best["map_score"] != pytest.approx(bayes_score, rel=1e-6)


def test_cache_keys_on_the_rule(tmp_path):
    """One parameter set under two rules: two maps (the cache does not hand Bayes' map to DS)."""
    cfg = load_config(_config(tmp_path, "dempster-shafer"))
    run_sweep(cfg, tmp_path / "run", progress=False)
    source = MapSource(open_run(tmp_path / "run"))
    params = {"p1": 0.02, "p2": 0.05, "p3": 1.0, "p4": 0.98, "p5": 8.0}
    ds = source.for_params(params, "proposed", "dempster-shafer")
    bayes = source.for_params(params, "proposed", "bayes")
    want_ds, want_bayes = _direct(tmp_path, "dempster-shafer", params)
    np.testing.assert_allclose(ds, want_ds, atol=1e-12)
    np.testing.assert_allclose(bayes, want_bayes, atol=1e-12)
    assert source.rebuilt == 2


@pytest.mark.slow
def test_mixed_sweep_each_row_its_own_model_and_rule(tmp_path):
    """A sweep of several model x rule runs: each row's map is built by its own model and rule,
    and the report (with its Peers section) is written."""
    path = _config(tmp_path, "dempster-shafer")
    text = path.read_text().split("model: proposed")[0]
    path.write_text(text + """truth: room.yaml
runs:
  - model: proposed
    parameters: {p5: [8, 15]}
  - model: standard
    fusion: dempster-shafer
    parameters: {beta: [10, 15]}
  - model: proposed
    fusion: {rule: himm, gro: true}
""")
    cfg = load_config(path)
    run_sweep(cfg, tmp_path / "run", progress=False)
    run = open_run(tmp_path / "run")
    source = MapSource(run)
    from sonargrid_cli.models import MODELS
    from sonargrid_cli.sweep.prepare import load_logs, sweep_grid

    table = build_table(sensor_readings(read_log(tmp_path / "a.sonarlog")), sweep_grid(cfg, load_logs(cfg)),
                        40.0, 2.0)
    assert run.results["fusion"].tolist() == ["bayes"] * 2 + ["dempster-shafer"] * 2 + ["himm+gro"]
    for _, row in run.results.iterrows():
        params = {p: float(row[p]) for p in MODELS[row["model"]].parameters if row[p] == row[p]}
        model = make_model(row["model"], **params)
        want = {"bayes": lambda: build_map(table, model), "dempster-shafer": lambda: build_ds_map(table, model),
                "himm+gro": lambda: build_himm_map(table, gro=True)}[row["fusion"]]().posterior()
        np.testing.assert_allclose(source.for_point(int(row["point"])), want, rtol=0, atol=1e-12)
    outcome = build_report(tmp_path / "run", tmp_path / "rep")
    assert "figures/peers_best_maps.png" in outcome.summary["figures"]
