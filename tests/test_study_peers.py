"""The peers across worlds: each combination's best map and picks on hand-made frames, the sign test
by hand, the leader and its ties, where the paper's claim stands, and a tiny peers study end to end."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from sonargrid_cli.resources import PAPER_RUN_DIR
from sonargrid_cli.study.peers import (BEST, Selector, across, case_rows, claim, paired, selectors, sign_test,
                                       worlds)
from sonargrid_cli.study.verdict import MEASURES

from .conftest import run_cli

MEASURE = {m.key: m for m in MEASURES}
CHOSEN = (Selector(BEST, "best map", "best"),
          Selector("heldout_ll", "pick", "recommended", MEASURE["heldout_ll"]),
          Selector("vsdns", "pick", "paper", MEASURE["vsdns"]))


def test_sign_test_by_hand():
    # n = 15: P(X >= 12) = (C(15,12) + C(15,13) + C(15,14) + C(15,15)) / 2^15 = (455 + 105 + 15 + 1) / 32768
    assert sign_test(12, 3) == pytest.approx(2 * 576 / 32768)  # 0.0352: a difference
    assert sign_test(3, 12) == sign_test(12, 3)
    assert sign_test(11, 4) == pytest.approx(2 * 1941 / 32768)  # 0.118: a tie
    assert sign_test(5, 0) == pytest.approx(2 / 32)  # five of five is still not p < 0.05
    assert sign_test(3, 3) == 1.0 and sign_test(0, 0) == 1.0


def test_paired_leaves_out_missing_and_equal_cases_and_orients_by_the_truth():
    a = np.array([1.0, 2.0, 3.0, np.nan, 5.0, 6.0])
    b = np.array([0.0, 2.0, 1.0, 1.0, 4.0, np.nan])
    assert paired(a, b, True) == {"wins": 3, "losses": 0, "equal": 1, "p": 0.25, "verdict": "tie"}
    assert paired(a, b, False)["losses"] == 3  # lower is better: a's larger values are losses


def test_worlds_count_those_where_every_seed_agrees():
    a = np.array([2.0, 2.0, 2.0, 0.0, 0.0, 1.0, np.nan, 1.0, 3.0, 0.0])
    b = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0])
    labels = ["x", "x", "x", "y", "y", "z", "z", "w", "v", "v"]
    # x: all for a; y: all for b; z: its one seed with both values for a; w: equal; v: one each way
    assert worlds(a, b, labels, True) == (2, 1)
    assert worlds(a, b, labels, False) == (1, 2)


def frame_of_one_case():
    """proposed/bayes: three maps; standard/bayes: two; every value by hand."""
    return pd.DataFrame({
        "point": [0, 1, 2, 3, 4],
        "model": ["proposed"] * 3 + ["standard"] * 2,
        "fusion": ["bayes"] * 5,
        "error": [None] * 5,
        "map_score": [5.0, 9.0, 7.0, -4.0, 2.0],
        "loc_rms_mm": [300.0, 500.0, 100.0, 800.0, 900.0],
        "heldout_ll": [-1.0, -3.0, -2.0, -5.0, np.nan],  # the pick: point 0 (proposed), point 3 (standard)
        "vsdns": [0.3, 0.2, 0.1, 0.6, 0.5],  # lower is better: point 2, point 4
    })


def test_case_rows_give_each_combinations_best_and_picks_by_hand():
    rows = {(r["combination"], r["truth"], r["selector"]): r
            for r in case_rows(frame_of_one_case(), "w/seed-1", CHOSEN)}
    assert len(rows) == 2 * 2 * 3
    best = rows[("proposed/bayes", "map_score", BEST)]
    assert (best["point"], best["value"], best["rank_in_combination"], best["n_maps"]) == (1, 9.0, 1, 3)
    assert rows[("proposed/bayes", "loc_rms_mm", BEST)]["point"] == 2  # lower is better
    pick = rows[("proposed/bayes", "map_score", "heldout_ll")]
    assert (pick["point"], pick["value"], pick["rank_in_combination"]) == (0, 5.0, 3)
    assert rows[("proposed/bayes", "loc_rms_mm", "heldout_ll")]["rank_in_combination"] == 2
    assert rows[("proposed/bayes", "loc_rms_mm", "vsdns")]["value"] == 100.0
    std = rows[("standard/bayes", "map_score", "heldout_ll")]  # the NaN is passed over, not picked
    assert (std["point"], std["value"], std["rank_in_combination"]) == (3, -4.0, 2)
    assert rows[("standard/bayes", "map_score", "vsdns")]["point"] == 4
    assert {r["selector_kind"] for r in rows.values()} == {"best", "recommended", "paper"}


def test_selectors_put_the_recommended_measure_first_and_the_papers_after():
    cols = ["vsdns", "noise_known", "agreement_all", "heldout_ll", "map_score"]
    keys = [(s.key, s.kind) for s in selectors(cols)]
    # the bundled study's evidence recommends the held-out log-likelihood (study/recommendation.py)
    assert keys == [(BEST, "best"), ("heldout_ll", "recommended"), ("vsdns", "paper"), ("noise_known", "paper"),
                    ("agreement_all", "paper")]
    assert [s.key for s in selectors(["vsdns"])] == [BEST, "vsdns"]


def long_rows(values: dict[str, list[float]], truth="map_score", selector=BEST):
    return [{"case": f"w/seed-{i}", "combination": c, "truth": truth, "selector": selector, "selector_kind": "best",
             "value": v} for c, vs in values.items() for i, v in enumerate(vs)]


# A: 10 everywhere; B better than A in 3 cases (12-3 for A: p 0.035), C in 4 (11-4: p 0.118)
A, B, C = [10.0] * 15, [11.0] * 3 + [9.0] * 12, [11.0] * 4 + [9.0] * 11


def test_the_leader_is_the_lowest_mean_rank_and_a_tie_is_named_by_the_sign_test():
    table, pairs = across(long_rows({"A": A, "B": B, "C": C}))
    t = table.set_index("combination")
    # ranks per case, by hand: cases 0-2 B = C = 1.5, A 3; case 3 C 1, A 2, B 3; cases 4-14 A 1, B = C = 2.5
    assert t.loc["A", "mean_rank"] == pytest.approx(22 / 15)
    assert t.loc["B", "mean_rank"] == pytest.approx(35 / 15) and t.loc["C", "mean_rank"] == pytest.approx(33 / 15)
    assert list(t["group"]) == ["leader", "behind", "tie"] and set(t["leader"]) == {"A"}
    assert (t.loc["B", "wins_vs_leader"], t.loc["B", "losses_vs_leader"]) == (3, 12)
    assert t.loc["B", "p_vs_leader"] == pytest.approx(2 * 576 / 32768)
    assert t.loc["C", "p_vs_leader"] == pytest.approx(2 * 1941 / 32768)
    assert (t.loc["A", "median"], t.loc["B", "median"], t.loc["B", "worst"]) == (10.0, 9.0, 9.0)
    bc = pairs[(pairs["a"] == "B") & (pairs["b"] == "C")].iloc[0]
    assert (bc["wins"], bc["losses"], bc["equal"], bc["verdict"]) == (0, 1, 14, "tie")
    assert pairs[(pairs["a"] == "A") & (pairs["b"] == "B")].iloc[0]["verdict"] == "A"


def test_a_lower_is_better_truth_orders_and_takes_the_worst_the_other_way():
    table, _ = across(long_rows({"A": [-v for v in A], "B": [-v for v in B], "C": [-v for v in C]},
                                truth="loc_rms_mm"))
    t = table.set_index("combination")
    assert list(t["group"]) == ["leader", "behind", "tie"]
    assert t.loc["B", "worst"] == -9.0 and t.loc["C", "median"] == -9.0  # the largest error is the worst


def test_where_the_papers_claim_stands_under_each_rule():
    # listed standard first: proposed is the pair's second side, so its wins are the pair's losses
    values = {"standard/bayes": [0.0] * 15, "proposed/bayes": [1.0] * 15,  # proposed wins 15-0
              "standard/dempster-shafer": [1.0] * 13 + [0.0] * 2,  # standard wins 13-2
              "proposed/dempster-shafer": [0.0] * 13 + [1.0] * 2,
              "standard/himm": [0.0] * 15, "proposed/himm": [0.0] * 8 + [1.0] * 7}  # 7-0, 8 equal: p 2/128
    _, pairs = across(long_rows(values))
    c = claim(pairs).set_index("fusion")
    assert (c.loc["bayes", "wins"], c.loc["bayes", "losses"], c.loc["bayes", "claim"]) == (15, 0, "holds")
    assert c.loc["bayes", "p"] == pytest.approx(2 / 32768)
    ds = c.loc["dempster-shafer"]
    assert (ds["wins"], ds["losses"], ds["claim"]) == (2, 13, "reversed")
    assert ds["p"] == pytest.approx(2 * (105 + 15 + 1) / 32768)
    assert (c.loc["himm", "equal"], c.loc["himm", "claim"]) == (8, "holds")
    assert (c.loc["bayes", "worlds_for"], c.loc["bayes", "worlds_against"]) == (1, 0)  # one world, every seed
    assert (ds["worlds_for"], ds["worlds_against"]) == (0, 0)
    assert c.loc["himm", "p"] == pytest.approx(2 / 128)
    assert len(c) == 3  # only proposed against standard under the same rule


def test_the_written_comparison_names_ties_and_the_claim(tmp_path):
    from sonargrid_cli.study.write import peers_markdown

    rows = long_rows({"proposed/bayes": A, "standard/bayes": B, "elfes/bayes": C})
    table, pairs = across(rows)
    text = peers_markdown(table, claim(pairs), pd.DataFrame(rows))
    assert "| map score | bayes | **holds** (12-3, p 0.04; worlds 0-0) |" in text  # one world, its seeds split
    assert "| map score | proposed/bayes | elfes/bayes |" in text  # the leader, and the one tied with it
    assert "| standard/bayes | 9 / 9 | 2.3 | behind (3-12, p 0.04; worlds 0-0) |" in text
    assert "| elfes/bayes | 9 / 9 | 2.2 | tie (4-11, p 0.12; worlds 0-0) |" in text


@pytest.mark.slow
def test_a_tiny_peers_study_end_to_end(tmp_path, monkeypatch):
    drive = tmp_path / "short.yaml"
    drive.write_text("start_pose: [1.0, 2.0, 0.0]\nsegments:\n  - {forward_mm: 1500, speed_mm_s: 300}\n"
                     "  - {turn_deg: 180, rate_deg_s: 60}\n  - {forward_mm: 1500, speed_mm_s: 300}\n")
    sweep = tmp_path / "peers.yaml"
    sweep.write_text("grid: {resolution: 0.1}\nruns:\n"
                     "  - {model: proposed, fusion: bayes, parameters: {p5: [8, 15]}}\n"
                     "  - {model: standard, fusion: bayes, parameters: {beta: [8, 15]}}\n"
                     "  - {model: proposed, fusion: himm}\n")
    study = tmp_path / "study.yaml"
    study.write_text(f"name: tiny\nworlds:\n  - {{world: {PAPER_RUN_DIR / 'world.yaml'}, drive: short.yaml, "
                     f"name: room}}\nseeds: [4, 5]\nsweep: peers.yaml\njobs: 1\n")
    monkeypatch.chdir(tmp_path)
    result = run_cli("study", study, "--out", "out", "--quiet")
    assert result.exit_code == 0, result.output
    assert "peers' comparison in" in result.output
    out = tmp_path / "out"
    cases = pd.read_csv(out / "peers_cases.csv")
    assert set(cases["case"]) == {"room/seed-4", "room/seed-5"}
    assert set(cases["combination"]) == {"proposed/bayes", "standard/bayes", "proposed/himm"}
    best = cases[(cases["selector"] == BEST) & (cases["truth"] == "map_score")].set_index(["case", "combination"])
    for case in ("room/seed-4", "room/seed-5"):  # the best map is the best of the case's own results
        results = pd.read_parquet(out / case / "sweep" / "results.parquet")
        for (model, fusion), g in results.groupby(["model", "fusion"]):
            assert best.loc[(case, f"{model}/{fusion}"), "value"] == g["map_score"].max()
    assert {"loc_rms_mm", "nav_success", "baron", "occupied_f1"} <= set(cases["truth"])
    table = pd.read_csv(out / "peers.csv")
    assert (table["cases"] <= 2).all() and set(table["group"]) <= {"leader", "tie", "ahead", "behind"}
    # two cases cannot separate anything at p < 0.05 (two of two: p 0.5)
    assert set(table["group"]) <= {"leader", "tie"}
    text = (out / "peers.md").read_text()
    assert "### The paper's claim: proposed beats standard" in text and "tie (" in text
    assert (out / "peers.png").stat().st_size and (out / "peers_claim.csv").is_file()
    assert math.isfinite(table["mean_rank"].max())
