"""The recommendation on a run without a ground map, from the study's evidence, by hand."""

import numpy as np
import pytest
import pandas as pd

from sonargrid_cli.study.recommendation import most_reliable, recommend, recommendation_text


def evidence():
    rows = []
    for judged, kind, within, worst, median in (("vsdns", "measure", 7, 0.30, 0.05), ("agreement_all", "measure", 8, 0.93, 0.047),
                                                ("heldout_ll", "measure", 8, 0.40, 0.03), ("map_score", "static", 15, 0.01, 0.001)):
        rows.append({"task": "loc_rms_mm", "judged": judged, "label": judged.upper(), "kind": kind, "origin": "x",
                     "cases": 15, "spearman_median": 0.5, "spearman_worst": 0.1, "pick_top_median": median,
                     "pick_top_worst": worst, "cases_within_top": within, "generalises": within == 15})
    rows.append({**rows[0], "task": "nav_success", "judged": "entropy", "cases_within_top": 15})
    return pd.DataFrame(rows)


def test_the_most_reliable_measure_is_most_often_in_the_best_five_percent_then_the_best_worst_case():
    # agreement_all and heldout_ll both reach 8 of 15; heldout_ll's worst pick (40%) beats 93%. The map
    # score is a truth, never a recommendation; another task's rows do not count.
    row = most_reliable(evidence(), ["vsdns", "agreement_all", "heldout_ll"])
    assert row["judged"] == "heldout_ll"
    assert most_reliable(evidence(), ["vsdns", "agreement_all"])["judged"] == "agreement_all"
    assert most_reliable(evidence(), ["vsdns"])["judged"] == "vsdns"
    assert most_reliable(evidence(), ["entropy"]) is None  # no evidence for it against localisation


def test_the_recommended_point_is_the_measures_pick_and_the_text_says_how_far_it_carries():
    results = pd.DataFrame({"point": [10, 11, 12, 13], "vsdns": [0.3, 0.1, np.nan, 0.2],
                            "heldout_ll": [-0.9, -0.2, -0.5, np.nan]})
    rec = recommend(results, evidence())
    assert rec["measure"] == "heldout_ll" and rec["point"] == 11 and rec["value"] == -0.2  # higher is better
    only_vsdns = recommend(results.drop(columns="heldout_ll"), evidence())
    assert only_vsdns["measure"] == "vsdns" and only_vsdns["point"] == 11  # lower is better
    text = recommendation_text(rec)
    assert "point 11" in text and "within the best 5% in 8 of its 15 simulated cases" in text
    assert "the best 40.0% at worst" in text and "simulated worlds, not from your robot" in text
    assert "No measure found good maps in every case" in text
    assert recommend(results, None) is None


@pytest.mark.slow
def test_a_report_without_a_ground_map_names_the_recommended_set(tmp_path):
    """A real sweep of two logs with no truth: the report's truth section names the pick of the
    measure the bundled study (configs/data/study/task.csv) found most reliable, and its map."""
    from sonargrid_cli.report import build_report
    from sonargrid_cli.study.recommendation import read_evidence
    from sonargrid_cli.sweep import load_config, run_sweep

    from .test_report import make_config

    config = make_config(tmp_path, steps=40)
    config.write_text(config.read_text().replace("truth: room.yaml\n", ""))
    run_sweep(load_config(config), tmp_path / "run", progress=False)
    outcome = build_report(tmp_path / "run", tmp_path / "report")
    rec = outcome.summary["recommendation"]
    frame = pd.read_parquet(tmp_path / "run" / "results.parquet")
    want = recommend(frame, read_evidence())  # the bundled evidence, the run's own results
    assert rec["measure"] == want["measure"] and rec["point"] == want["point"]
    assert set(rec["params"]) >= {"p1", "p2", "p3", "p4", "p5"}
    html = (tmp_path / "report" / "index.html").read_text()
    assert f"Recommended parameter set: point {rec['point']}" in html and "simulated worlds" in html
    assert (tmp_path / "report" / "figures" / "recommended.png").stat().st_size > 0


@pytest.mark.slow
def test_the_report_judges_the_measures_by_the_task_truth_where_the_run_has_it(tmp_path):
    from sonargrid_cli.report import build_report
    from sonargrid_cli.study.verdict import task_rows
    from sonargrid_cli.sweep import load_config, run_sweep

    from .test_sweep_run import make_config

    run_sweep(load_config(make_config(tmp_path, steps=40, true_poses=True)), tmp_path / "run", progress=False)
    outcome = build_report(tmp_path / "run", tmp_path / "report")
    frame = pd.read_parquet(tmp_path / "run" / "results.parquet")
    want = task_rows(frame, "this run")
    assert {r["task"] for r in want} == {"loc_rms_mm", "loc_lost", "nav_success"}
    got = outcome.summary["task"]
    assert [(r["task"], r["judged"], r["pick_rank"]) for r in got] == [(r["task"], r["judged"], r["pick_rank"])
                                                                        for r in want]
    assert "Judged by what a robot can do with the map" in (tmp_path / "report" / "index.html").read_text()
