"""The peers' comparison: best and default scores per model x rule, picks with their true rank, the verdict."""

import math

import pandas as pd

from sonargrid_cli.report.peers import combinations, compare, truth_tables, verdict


def results():
    rows = [  # proposed under bayes: three points, the default set (Figure 6) scores 5
        dict(point=0, model="proposed", fusion="bayes", p1=0.02, p2=0.15, p3=1.0, p4=0.98, p5=15.0,
             map_score=5.0, vsdns=0.3, agreement_all=0.7, heldout_ll=-1.0, loc_rms_mm=300.0),
        dict(point=1, model="proposed", fusion="bayes", p1=0.05, p2=0.15, p3=1.0, p4=0.95, p5=15.0,
             map_score=9.0, vsdns=0.2, agreement_all=0.6, heldout_ll=-3.0, loc_rms_mm=200.0),
        dict(point=2, model="proposed", fusion="bayes", p1=0.05, p2=0.15, p3=1.0, p4=0.95, p5=8.0,
             map_score=7.0, vsdns=0.1, agreement_all=0.8, heldout_ll=-2.0, loc_rms_mm=400.0),
        # standard: max_range came from the log (no default), so beta 15, tolerance 1, 0.98 is its default
        dict(point=3, model="standard", fusion="bayes", beta=15.0, tolerance=1.0, max_occupied=0.98,
             max_range=50.0, map_score=-4.0, vsdns=0.5, agreement_all=0.5, heldout_ll=-4.0, loc_rms_mm=900.0),
        dict(point=4, model="standard", fusion="bayes", beta=10.0, tolerance=1.0, max_occupied=0.98,
             max_range=50.0, map_score=2.0, vsdns=0.6, agreement_all=0.4, heldout_ll=-6.0, loc_rms_mm=700.0),
        dict(point=5, model="ros", fusion="himm+gro", max_angle=15.0, phi_v=1.2, resolution=0.1,
             max_range=50.0, map_score=12.0, vsdns=math.nan, agreement_all=0.9, heldout_ll=-5.0,
             loc_rms_mm=250.0),
    ]
    frame = pd.DataFrame(rows)
    frame["error"] = None
    return frame


def test_best_default_and_picks_with_true_ranks():
    entries = {(e["model"], e["fusion"]): e for e in compare(results())}
    assert combinations(results()) == [("proposed", "bayes"), ("standard", "bayes"), ("ros", "himm+gro")]
    p = entries[("proposed", "bayes")]
    assert (p["best_point"], p["best_score"], p["default_score"]) == (1, 9.0, 5.0)
    assert p["picks"]["vsdns"] == {"point": 2, "rank": 2, "map_score": 7.0}  # lowest VSDNS: 2nd best map
    assert p["picks"]["agreement_all"] == {"point": 2, "rank": 2, "map_score": 7.0}
    # the recommended measure (the bundled study's: held-out log-likelihood) picks the 3rd best map
    assert p["picks"]["heldout_ll"] == {"point": 0, "rank": 3, "map_score": 5.0}
    s = entries[("standard", "bayes")]
    assert (s["best_score"], s["default_score"]) == (2.0, -4.0)
    assert "vsdns" not in entries[("ros", "himm+gro")]["picks"]  # all NaN: no pick


def test_each_combinations_best_and_picks_by_every_truth_the_results_hold():
    tables = {t.caption.split(" ")[5] if "measure" in t.caption else "best": t for t in truth_tables(results())}
    assert set(tables) == {"best", "heldout_ll", "vsdns", "agreement_all"}
    best = {row[0]: row[1:] for row in tables["best"].rows}
    assert tables["best"].columns == ("combination", "loc_rms_mm", "map_score")  # the task truth first
    assert best["proposed/bayes"] == ("200", "9.0") and best["standard/bayes"] == ("700", "2.0")
    pick = {row[0]: row[1:] for row in tables["heldout_ll"].rows}
    assert pick["proposed/bayes"] == ("300 (#2)", "5.0 (#3)") and pick["standard/bayes"] == ("900 (#2)", "-4.0 (#2)")
    assert pick["ros/himm+gro"] == ("250 (#1)", "12.0 (#1)")
    assert {row[0]: row[1:] for row in tables["vsdns"].rows}["ros/himm+gro"] == ("", "")  # no VSDNS: no pick
    assert truth_tables(results().drop(columns="loc_rms_mm")) == []  # the map score alone: the first table has it


def test_the_verdict_is_computed_from_the_numbers():
    text = verdict(compare(results()))
    assert text.startswith("Best map over all: ros under himm+gro (observable map score 12, 3 above the "
                           "runner-up, proposed under bayes, 9).")
    assert "Under bayes, proposed beats standard (9 against 2 at their best; 5 against -4 at their defaults) " \
           "and ranks 1 of 2 models." in text
    assert text.endswith("names the ties.")  # one run: no claim


def test_the_section_says_where_each_models_defaults_come_from(tmp_path):
    from types import SimpleNamespace

    import numpy as np

    from sonargrid_cli.geometry import Grid
    from sonargrid_cli.report.document import Table
    from sonargrid_cli.report.drawing import Drawer
    from sonargrid_cli.report.peers import peers_section

    grid = Grid(0.1, 4, 3)
    source = SimpleNamespace(for_params=lambda *a: np.full(grid.shape, 0.5), grid=lambda: grid)
    section = peers_section(SimpleNamespace(results=results()), source, lambda name: tmp_path / f"{name}.png",
                            Drawer(workers=0).draw)
    tables = {b.caption: b for b in section.blocks if isinstance(b, Table)}
    sources = dict(tables["Where each model's default parameters come from (the 'default' column)"].rows)
    assert set(sources) == {"proposed", "standard", "ros"}
    assert sources["proposed"].startswith("p1, p2, p3, p4, p5: authors: the paper's Figure 6")  # one clause, every parameter
    assert "Figure 6, left" in sources["standard"] and "max_range" not in sources["standard"]  # from the log: no default
    assert "RangeSensorLayer" in sources["ros"] and "ours" in sources["ros"]
