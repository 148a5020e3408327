"""``sonargrid report``: sections, figures, numbers equal to our own from results.parquet,
incomplete runs, non-runs, the standard model, and the page in a real browser."""

import json
import re
import shutil
import subprocess
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from scipy import stats

from sonargrid_cli.cli import main
from sonargrid_cli.errors import InputError
from sonargrid_cli.report import build, build_report, open_run
from sonargrid_cli.report.tables import vsdns_tables
from sonargrid_cli.sweep import load_config, run_sweep

from .synthetic import ROOM_WORLD, room_log
from .conftest import one_line_error
from .spoiled import lying_header_npy, torn_header_npy

PARAMS = ["p1", "p2", "p3", "p4", "p5"]
SECTIONS = ["1. The sensor models", "2. Standard against proposed (Figure 6)",
            "3. VSDNS over the sweep (Figures 7 and 8, Tables 1 and 2)",
            "4. The derivative and two-run measures (Figures 9 and 10)",
            "5. Against the true map: which measure finds good maps?", "6. Run facts"]
FIGURES = ["fig2_standard_model", "fig3_standard_axis", "fig5_proposed_model", "proposed_profiles",
           "fig6_standard_vs_proposed", "fig7_vsdns_histogram", "fig8_vsdns_choices", "vsdns_tendencies",
           "fig9_derivative_best", "fig10_agreement_best", "truth_best_and_picks", "truth_scatter",
           "truth_within_groups"]
MEASURES = {"vsdns": False, "noise_mean": False, "agreement": True, "entropy": False, "half_agreement": True}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def make_config(directory: Path, model="proposed", parameters=None, steps=60) -> Path:
    room_log(directory / "a.sonarlog", steps, seed=1)
    room_log(directory / "b.sonarlog", steps, seed=2)
    (directory / "room.yaml").write_text(ROOM_WORLD)
    parameters = parameters or """  p4: [0.95, 0.98]
  p1: "1 - p4"
  p2: [0.05, 0.2]
  p3: [0.25, 1.5]
  p5: [6, 15, 40]
"""
    path = directory / "sweep.yaml"
    path.write_text(f"""name: t
logs: {{a: a.sonarlog, b: b.sonarlog}}
grid: {{resolution: 0.1}}
model: {model}
parameters:
{parameters}truth: room.yaml
jobs: 2
""")
    return path


@pytest.fixture(scope="module")
def reported(tmp_path_factory):
    """A finished 24-point sweep (maps not saved: the report rebuilds them) and its report via the CLI."""
    d = tmp_path_factory.mktemp("report")
    run_sweep(load_config(make_config(d)), d / "run", progress=False)
    result = CliRunner().invoke(main, ["report", str(d / "run")])
    assert result.exit_code == 0, result.output
    out = d / "run" / "report"
    return d, out, json.loads((out / "summary.json").read_text()), pd.read_parquet(d / "run" / "results.parquet")


def lowest_bin_mean(frame, bins=14):
    v = frame["vsdns"].to_numpy(dtype=float)
    finite = np.isfinite(v)
    counts, edges = np.histogram(v[finite], bins=bins)
    low = finite & (v < edges[1])
    return counts, {p: frame.loc[low, p].mean() for p in PARAMS}, frame.loc[low, "point"].tolist()


def check_numbers(summary, frame):
    """summary.json's table numbers equal those computed here from results.parquet."""
    counts, optimum, low_points = lowest_bin_mean(frame)
    assert [b["count"] for b in summary["vsdns"]["histogram"]] == counts.tolist()
    v = frame["vsdns"].to_numpy(dtype=float)
    i_min = int(np.nanargmin(v))
    i_mean = int(np.nanargmin(np.abs(v - np.nanmean(v))))
    table1 = {r["parameter"]: r for r in summary["vsdns"]["table1"]}
    assert list(table1) == PARAMS
    for p in PARAMS:
        assert table1[p]["histogram"] == pytest.approx(optimum[p], rel=1e-12)
        assert table1[p]["minimum"] == pytest.approx(frame[p].iloc[i_min])
        assert table1[p]["mean"] == pytest.approx(frame[p].iloc[i_mean])
        assert table1[p]["min"] == pytest.approx(frame[p].min()) and table1[p]["max"] == pytest.approx(frame[p].max())
    assert sorted(r["point"] for r in summary["vsdns"]["table2"]) == sorted(low_points)
    assert summary["vsdns"]["choices"]["minimum"]["vsdns"] == pytest.approx(v[i_min])
    scores = frame["map_score"].to_numpy(dtype=float)
    rows = {r["measure"]: r for r in summary["truth"]["measures"]}
    assert set(rows) == set(MEASURES)
    for column, higher in MEASURES.items():
        m = frame[column].to_numpy(dtype=float)
        keep = np.isfinite(m) & np.isfinite(scores)
        rho = stats.spearmanr(m[keep], scores[keep]).statistic
        assert rows[column]["spearman"] == pytest.approx(rho, abs=1e-12)
        pick = int(np.nanargmax(m) if higher else np.nanargmin(m))
        assert rows[column]["picked_point"] == int(frame["point"].iloc[pick])
        assert rows[column]["regret"] == pytest.approx(np.nanmax(scores) - scores[pick])
    assert summary["truth"]["best"]["point"] == int(frame["point"].iloc[int(np.nanargmax(scores))])


@pytest.mark.slow
def test_every_section_and_figure(reported):
    _, out, summary, _ = reported
    html = (out / "index.html").read_text()
    for heading in SECTIONS:
        assert f"<h2>{heading}</h2>" in html
        assert f"## {heading}" in (out / "summary.md").read_text()
    for name in FIGURES:
        path = out / "figures" / f"{name}.png"
        assert path.exists(), name
        assert path.read_bytes()[:8] == PNG_MAGIC
        assert f"figures/{name}.png" in summary["figures"]
    assert html.count('<img src="data:image/png;base64,') == len(FIGURES) == len(summary["figures"])
    assert "src=\"http" not in html and "href=\"http" not in html  # readable offline
    assert "Verdict:" in html and summary["truth"]["verdict"] in html


@pytest.mark.slow
@pytest.mark.parametrize("cache", ["kept", "unwritable"])
def test_the_model_figures_from_the_cache_or_without_one_make_the_same_report(reported, tmp_path, monkeypatch,
                                                                              cache):
    """The fixture's report kept the model figures in the session's cache (``conftest``): copied from
    there, or drawn again where no cache can be written, the report is the same to the byte."""
    from sonargrid_cli.report import figure_cache

    d, out, _, _ = reported
    if cache == "unwritable":
        (tmp_path / "file").write_text("not a directory")
        monkeypatch.setenv(figure_cache.ENV_VAR, str(tmp_path / "file" / "cache"))
    again = build_report(d / "run", tmp_path / "again")
    models = FIGURES[:4]
    assert again.cached_figures == (tuple(models) if cache == "kept" else ())
    assert set(again.figure_seconds).isdisjoint(models) == (cache == "kept")
    for name in ("index.html", "summary.json", "summary.md", *[f"figures/{f}.png" for f in FIGURES]):
        assert (tmp_path / "again" / name).read_bytes() == (out / name).read_bytes(), name


@pytest.mark.slow
def test_summary_numbers_equal_our_own(reported):
    _, _, summary, frame = reported
    check_numbers(summary, frame)
    assert summary["run"]["complete"] is True and summary["run"]["done"] == 24
    assert summary["facts"]["maps_saved"] is False and summary["facts"]["maps_rebuilt"] >= 4
    assert summary["figure6"]["standard"]["params"]["beta"] == 15.0


# The documented verdict rule (metrics.md, docs/paper-report), stated here independently of the code.
GOOD_RHO, WEAK_RHO, GOOD_TOP, FAIR_TOP = 0.5, 0.2, 0.10, 0.25


def expected_verdict(frame, column, higher):
    """Oriented Spearman, the pick's rank by true score and the verdict, computed from results.parquet."""
    m = frame[column].to_numpy(dtype=float)
    scores = frame["map_score"].to_numpy(dtype=float)
    keep = np.isfinite(m) & np.isfinite(scores)
    rho = stats.spearmanr(m[keep], scores[keep]).statistic * (1 if higher else -1)
    pick = int(np.nanargmax(m) if higher else np.nanargmin(m))
    scored = scores[np.isfinite(scores)]
    rank = 1 + int(np.sum(scored > scores[pick]))  # 1 = the best map
    top = rank / scored.size
    if rho >= GOOD_RHO and top <= GOOD_TOP:
        verdict = "finds good maps"
    elif rho >= WEAK_RHO or top <= FAIR_TOP:
        verdict = "partly"
    else:
        verdict = "does not find good maps"
    return rho, rank, verdict


@pytest.mark.slow
def test_verdict_follows_the_numbers(reported):
    _, _, summary, frame = reported
    rows = {r["measure"]: r for r in summary["truth"]["measures"]}
    assert set(rows) == set(MEASURES)
    for column, higher in MEASURES.items():
        rho, rank, verdict = expected_verdict(frame, column, higher)
        row = rows[column]
        assert row["spearman_oriented"] == pytest.approx(rho, abs=1e-12), column
        assert row["picked_rank"] == rank and row["n_scored"] == len(frame), column
        assert row["verdict"] == verdict, (column, rho, rank)
        assert row["name"] in summary["truth"]["verdict"]
    assert summary["truth"]["thresholds"] == {"good_rho": GOOD_RHO, "weak_rho": WEAK_RHO, "good_top": GOOD_TOP,
                                              "fair_top": FAIR_TOP, "confound_fraction": 0.5}


@pytest.mark.slow
def test_verdict_rule_on_made_up_rows(reported):
    """The rule's edges, and the wording of the coverage caveat, on rows made up here."""
    from sonargrid_cli.report.truth_analysis import confounded, judge, verdict_text

    assert judge({"spearman_oriented": 0.5, "picked_top_fraction": 0.10}) == "finds good maps"
    assert judge({"spearman_oriented": 0.49, "picked_top_fraction": 0.01}) == "partly"
    assert judge({"spearman_oriented": 0.9, "picked_top_fraction": 0.11}) == "partly"
    assert judge({"spearman_oriented": 0.19, "picked_top_fraction": 0.25}) == "partly"
    assert judge({"spearman_oriented": 0.19, "picked_top_fraction": 0.26}) == "does not find good maps"
    assert judge({"spearman_oriented": None, "picked_top_fraction": None}) == "does not find good maps"
    # the three truth scores must agree in sign: Baron against the map score leaves no verdict
    split = {"spearman_oriented": 0.7, "picked_top_fraction": 0.02,
             "oriented_spearman_other_truths": {"baron": -0.3, "occupied_f1": 0.5}}
    assert judge(split) == "truth scores disagree"
    assert judge({**split, "oriented_spearman_other_truths": {"baron": 0.2, "occupied_f1": 0.5}}) == "finds good maps"
    assert judge({**split, "spearman_oriented": 0.1, "picked_top_fraction": 0.9}) == "does not find good maps"
    split_text = verdict_text([{**split, "name": "two-run agreement", "verdict": "truth scores disagree",
                                "picked_rank": 3, "n_scored": 1440}])
    assert split_text.startswith("No ground-free measure finds good maps by all three truth scores.")
    assert ("The truth scores disagree, so no verdict for: two-run agreement (map score +0.70; Baron correlation "
            "-0.30, occupied F1 +0.50): the map score ranks its maps one way and Baron correlation the other.") \
        in split_text
    assert confounded(0.69, 0.1) and confounded(0.3, 0.19) and confounded(0.9, 0.44)
    assert not confounded(0.9, 0.86) and not confounded(0.69, 0.5) and not confounded(0.1, -0.3)
    row = {"name": "derivative noise", "verdict": "finds good maps", "spearman_oriented": 0.69, "picked_rank": 5,
           "n_scored": 1440, "partial_spearman_oriented": 0.1, "spearman_known_cells_oriented": -0.92,
           "coverage_confounded": True,
           "within_group": {"parameter": "p5", "median_oriented": 0.3, "min_oriented": 0.0, "max_oriented": 0.6}}
    text = verdict_text([row])
    assert ("derivative noise (rank correlation with the truth +0.69, but mostly because it prefers maps with "
            "fewer known cells (partial +0.10); within groups of equal P5 from +0.00 to +0.60, median +0.30") in text
    assert "Caution: unknown cells score 0" in text
    clean = verdict_text([{**row, "partial_spearman_oriented": 0.6, "coverage_confounded": False,
                           "within_group": {**row["within_group"], "min_oriented": 0.4}}])
    assert "mostly because" not in clean and "partial +0.60; its pick" in clean and "Caution" not in clean


def partial_by_lstsq(x, y, z):
    """Rank all three, regress the ranks of z (with an intercept) out of those of x and y, correlate."""
    rx, ry, rz = (stats.rankdata(v) for v in (x, y, z))
    design = np.column_stack([np.ones_like(rz), rz])
    ex = rx - design @ np.linalg.lstsq(design, rx, rcond=None)[0]
    ey = ry - design @ np.linalg.lstsq(design, ry, rcond=None)[0]
    return float(np.corrcoef(ex, ey)[0, 1])


@pytest.mark.slow
def test_coverage_confound_numbers_equal_our_own(reported):
    _, out, summary, frame = reported
    scores = frame["map_score"].to_numpy(dtype=float)
    known = frame["known_cells"].to_numpy(dtype=float)
    assert np.unique(known).size > 3  # the synthetic sweep's maps differ in coverage
    truth = summary["truth"]
    assert truth["control"]["column"] == "known_cells" and truth["control"]["group_parameter"] == "p5"
    assert truth["control"]["map_score_spearman"] == pytest.approx(stats.spearmanr(known, scores).statistic,
                                                                   abs=1e-12)
    rows = {r["measure"]: r for r in truth["measures"]}
    table = (out / "summary.md").read_text()
    assert "partial (known cells controlled)" in table and "median within P5" in table
    for column, higher in MEASURES.items():
        sign = 1 if higher else -1
        m = frame[column].to_numpy(dtype=float)
        row = rows[column]
        assert row["spearman_known_cells"] == pytest.approx(stats.spearmanr(m, known).statistic, abs=1e-12)
        assert row["spearman_known_cells_oriented"] == pytest.approx(sign * row["spearman_known_cells"])
        partial = partial_by_lstsq(m, scores, known)
        assert row["partial_spearman"] == pytest.approx(partial, abs=1e-9), column
        assert row["partial_spearman_oriented"] == pytest.approx(sign * partial, abs=1e-9)
        within = []
        for value in sorted(frame["p5"].unique()):
            g = frame[frame["p5"] == value]
            within.append(sign * stats.spearmanr(g[column], g["map_score"]).statistic)
        w = row["within_group"]
        assert w["parameter"] == "p5" and [g["value"] for g in w["groups"]] == sorted(frame["p5"].unique())
        assert [g["spearman_oriented"] for g in w["groups"]] == pytest.approx(within, abs=1e-12)
        assert w["median_oriented"] == pytest.approx(float(np.median(within)), abs=1e-12)
        raw = row["spearman_oriented"]
        flagged = raw >= 0.2 and (sign * partial < 0.5 * raw or sign * partial < 0.2)
        assert row["coverage_confounded"] is flagged, column
        assert (f"{row['name']} (rank correlation with the truth {raw:+.2f}, but mostly because" in truth["verdict"]) \
            is flagged


@pytest.mark.slow
def test_incomplete_run_with_a_failed_point(reported, tmp_path):
    """Fewer points than asked, one failed (NaN measures): a prominent warning, numbers over what exists."""
    d, _, _, frame = reported
    run = tmp_path / "run"
    shutil.copytree(d / "run", run, ignore=shutil.ignore_patterns("report", "chunks", "tables"))
    part = frame.iloc[:15].copy()
    part.loc[3, ["vsdns", "noise_mean", "map_score", "agreement", "entropy", "half_agreement"]] = np.nan
    part.loc[3, "error"] = "RuntimeError: boom"
    part.to_parquet(run / "results.parquet", index=False)
    manifest = json.loads((run / "manifest.json").read_text())
    manifest.update(status="interrupted", done=15)
    (run / "manifest.json").write_text(json.dumps(manifest))
    outcome = build_report(run, tmp_path / "rep")
    assert not outcome.complete and outcome.status == "interrupted"
    html = (tmp_path / "rep" / "index.html").read_text()
    assert "This run is INTERRUPTED: 15 of 24 points have results" in html
    assert "1 of 15 points failed" in html
    assert outcome.summary["run"]["done"] == 15 and outcome.summary["vsdns"]["n_missing"] == 1
    check_numbers(outcome.summary, part)
    result = CliRunner().invoke(main, ["report", str(run), "--out", str(tmp_path / "rep2")])
    assert result.exit_code == 0 and "warning: the run is interrupted" in result.stderr


@pytest.mark.parametrize("cone", [40.0, 6.0])
def test_figure6_maps_walk_log_as_table_when_it_serves_them(tmp_path, cone):
    """Figure 6's two maps come from log a's table (the other maps'), or, where the sweep's cones are
    all narrower than Figure 6's, from one table of their own: the maps of ``map_log`` either way."""
    from sonargrid_cli.geometry import build_table, sensor_readings
    from sonargrid_cli.logs import read_log
    from sonargrid_cli.mapping import grid_for_log, map_log
    from sonargrid_cli.models import ParameterizedModel, StandardModel

    room_log(tmp_path / "a.sonarlog", 30, seed=1)
    log = read_log(tmp_path / "a.sonarlog")
    grid = grid_for_log(log, 0.1)
    table_a = build_table(sensor_readings(log), grid, cone, 1.5)
    source = SimpleNamespace(table=lambda: table_a, config=lambda: SimpleNamespace(max_range_policy="drop"))
    models = (StandardModel(beta=15.0, tolerance=1.0, max_occupied=0.98, max_range=50.0),
              ParameterizedModel(**build.FIG6_PROPOSED))
    maps = build._Builder.figure6_maps(SimpleNamespace(source=source), log, grid, models)
    for model, got in zip(models, maps):
        np.testing.assert_array_equal(got, map_log(log, model, grid).posterior)


@pytest.mark.parametrize("make", ["missing", "empty", "file"])
def test_not_a_run_is_one_clear_line(tmp_path, make):
    target = tmp_path / "x"
    if make == "empty":
        target.mkdir()
    elif make == "file":
        target.write_text("hello")
    result = CliRunner().invoke(main, ["report", str(target)])
    assert one_line_error(result, target).startswith(f"Error: {target}: ")
    with pytest.raises(InputError):
        open_run(target)


@pytest.mark.slow
def test_standard_model_optimum_is_over_its_own_parameters(tmp_path):
    params = "  beta: [10, 20]\n  tolerance: [0.5, 1.0, 1.5]\n  max_occupied: 0.98\n"
    run_sweep(load_config(make_config(tmp_path, "standard", params, steps=30)), tmp_path / "run", progress=False)
    run = open_run(tmp_path / "run")
    tables = vsdns_tables(run, 14)
    assert [r["parameter"] for r in tables["table1"]] == ["beta", "tolerance", "max_occupied", "max_range"]
    frame = run.results
    i_min = int(np.nanargmin(frame["vsdns"]))
    assert tables["choices"]["minimum"]["params"]["beta"] == frame["beta"].iloc[i_min]
    assert run.free_parameters == ("beta", "tolerance")
    from sonargrid_cli.report.truth_analysis import truth_analysis

    analysis = truth_analysis(run)  # within-group Spearman over the standard model's cone width
    assert analysis["control"]["group_parameter"] == "beta"
    for row in analysis["measures"]:
        w = row["within_group"]
        assert w["parameter"] == "beta" and [g["value"] for g in w["groups"]] == [10.0, 20.0]
        assert all(g["n"] == 3 for g in w["groups"])
        sign = 1 if row["higher_is_better"] else -1
        expect = []
        for beta in (10, 20):
            g = frame[frame["beta"] == beta]
            rho = stats.spearmanr(g[row["measure"]], g["map_score"]).statistic
            expect.append(None if np.isnan(rho) else sign * rho)
        got = [g["spearman_oriented"] for g in w["groups"]]
        assert [e is None for e in expect] == [x is None for x in got]
        assert [x for x in got if x is not None] == pytest.approx([e for e in expect if e is not None], abs=1e-12)


def _chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None


@pytest.mark.slow
def test_page_opens_in_headless_chromium_with_every_image(reported, tmp_path):
    browser = _chromium()
    if browser is None:
        pytest.skip("chromium is not installed (Debian: apt-get install chromium); browser check skipped")
    _, out, summary, _ = reported
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path}",
           "--virtual-time-budget=5000", "--dump-dom", (out / "index.html").as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=90).stdout
    match = re.search(r'data-images-ok="(\d+)/(\d+)"', dom)
    assert match, "the page's load script did not run"
    assert match.group(1) == match.group(2) == str(len(summary["figures"]))


def _bare_copy(reported, tmp_path) -> Path:
    d = reported[0]
    run = tmp_path / "run"
    shutil.copytree(d / "run", run, ignore=shutil.ignore_patterns("report"))
    return run


@pytest.mark.slow
def test_out_that_is_not_a_report_is_kept_unless_forced(reported, tmp_path, monkeypatch):
    run = _bare_copy(reported, tmp_path)
    out = tmp_path / "mine"
    (out / "figures").mkdir(parents=True)
    (out / "figures" / "holiday.png").write_bytes(PNG_MAGIC)
    (out / "index.html").write_text("my page")
    line = one_line_error(CliRunner().invoke(main, ["report", str(run), "--out", str(out)]), out, "--force")
    assert "not a report" in line
    assert (out / "figures" / "holiday.png").exists() and (out / "index.html").read_text() == "my page"
    # which directories may be written (drawing the report itself is tested above, and slow)
    written = []
    monkeypatch.setattr(build, "_Builder", lambda run, out, bins: SimpleNamespace(build=lambda: written.append(out)))
    build_report(run, out, force=True)
    assert (out / build.REPORT_MARKER).exists()
    build_report(run, out)  # a directory this command wrote: replaced without --force
    shutil.rmtree(run / "report", ignore_errors=True)
    (run / "report").mkdir()
    (run / "report" / "index.html").write_text("a report from before the marker")
    build_report(run)  # the run's own default report directory, even without the marker
    assert written == [out, out, run / "report"]


@pytest.mark.slow
def test_corrupt_chunk_without_results_is_one_line(reported, tmp_path):
    run = _bare_copy(reported, tmp_path)
    (run / "results.parquet").unlink()
    chunk = run / "chunks" / "chunk-000000.parquet"
    chunk.parent.mkdir(exist_ok=True)
    chunk.write_bytes(b"PAR1 not really parquet PAR1")
    line = one_line_error(CliRunner().invoke(main, ["report", str(run), "--out", str(tmp_path / "rep")]), chunk)
    assert "unreadable chunk" in line


@pytest.mark.slow
@pytest.mark.parametrize("content", [b"", b"\x93NUMPY garbage", None, torn_header_npy(), lying_header_npy()])
def test_corrupt_run_truth_is_one_line(reported, tmp_path, content):
    run = _bare_copy(reported, tmp_path)
    if content is None:
        np.save(run / "truth.npy", np.zeros(5))  # a valid .npy, but not a grid
    else:
        (run / "truth.npy").write_bytes(content)
    line = one_line_error(CliRunner().invoke(main, ["report", str(run), "--out", str(tmp_path / "rep")]),
                          run / "truth.npy")
    assert "true map" in line


@pytest.mark.slow
def test_bins_beyond_the_configs_bound_are_refused_before_writing(reported, tmp_path):
    from sonargrid_cli.errors import ParameterError, SonargridError
    from sonargrid_cli.sweep.config import MAX_BINS

    run = _bare_copy(reported, tmp_path)
    (tmp_path / "cfg").mkdir()
    config = make_config(tmp_path / "cfg")
    config.write_text(config.read_text().replace("jobs: 2", f"metrics: {{bins: {MAX_BINS + 1}}}"))
    with pytest.raises(SonargridError, match="bins"):  # the config's own bound
        load_config(config)
    config.write_text(config.read_text().replace(f"bins: {MAX_BINS + 1}", f"bins: {MAX_BINS}"))
    assert load_config(config).metrics.bins == MAX_BINS
    with pytest.raises(ParameterError, match=f"1..{MAX_BINS}"):
        build_report(run, tmp_path / "rep", bins=MAX_BINS + 1)
    assert not (tmp_path / "rep").exists()


# ------------------------------------------------------------ hardening (issue 20)

def _report_error(run, tmp_path, *words):
    return one_line_error(CliRunner().invoke(main, ["report", str(run), "--out", str(tmp_path / "rep")]), *words)


def _rewrite(run, frame):
    frame.to_parquet(run / "results.parquet", index=False)
    return run / "results.parquet"


@pytest.mark.slow
def test_results_holding_every_point_twice_are_refused(reported, tmp_path):
    run = _bare_copy(reported, tmp_path)
    frame = reported[3]
    path = _rewrite(run, pd.concat([frame, frame.iloc[::-1]], ignore_index=True))
    first = int(frame["point"].iloc[0])
    _report_error(run, tmp_path, path, f"holds point {first} 2 times", f"{2 * len(frame)} rows, {len(frame)} points")
    path = _rewrite(run, pd.concat([frame, frame.iloc[[5]]], ignore_index=True))  # one point twice
    _report_error(run, tmp_path, path, f"holds point {int(frame['point'].iloc[5])} 2 times")
    assert not (tmp_path / "rep").exists()


@pytest.mark.slow
def test_results_without_measures_or_a_directory_are_refused(reported, tmp_path):
    run = _bare_copy(reported, tmp_path)
    frame = reported[3]
    kept = ["point", "model", "fusion", *PARAMS, "error"]
    path = _rewrite(run, frame[kept])
    _report_error(run, tmp_path, path, "no measure column", f"for its {len(frame)} points")
    failed = frame[kept].assign(error="RuntimeError: boom")  # every point failed: no measures, and rightly so
    _rewrite(run, failed)
    assert open_run(run).ok.empty
    path.unlink()
    path.mkdir()
    _report_error(run, tmp_path, path, "is a directory, not a results file")
    assert not (tmp_path / "rep").exists()


@pytest.mark.parametrize("column, value, word", [
    ("vsdns", np.inf, "is inf"), ("map_score", -np.inf, "is -inf"),
    ("known_cells", np.nan, "has no value, though the point did not fail"),
])
@pytest.mark.slow
def test_an_impossible_measure_value_names_its_column_and_point(reported, tmp_path, column, value, word):
    run = _bare_copy(reported, tmp_path)
    frame = reported[3].copy()
    frame[column] = frame[column].astype(float)
    frame.loc[7, column] = value
    path = _rewrite(run, frame)
    _report_error(run, tmp_path, path, f"column {column!r}, point {int(frame['point'].iloc[7])}", word)


@pytest.mark.slow
def test_all_nan_measures_are_named_in_a_warning(reported, tmp_path):
    run = _bare_copy(reported, tmp_path)
    frame = reported[3].copy()
    frame["noise_mean"] = np.nan
    frame["agreement"] = np.nan
    path = _rewrite(run, frame)
    result = CliRunner().invoke(main, ["report", str(run), "--out", str(tmp_path / "rep")])
    assert result.exit_code == 0, result.output
    warnings = [line for line in result.stderr.splitlines() if str(path) in line]
    assert len(warnings) == 1 and warnings[0].startswith("warning: ")
    assert "noise_mean, agreement" in warnings[0] and "no finite value" in warnings[0]
    summary = json.loads((tmp_path / "rep" / "summary.json").read_text())
    assert summary["warnings"] == [warnings[0].removeprefix("warning: ")]
    assert "derivative_best" in summary and summary["derivative_best"] is None


@pytest.mark.slow
def test_a_truth_of_another_shape_than_the_grid_is_refused(reported, tmp_path):
    import yaml

    run = _bare_copy(reported, tmp_path)
    nx, ny = yaml.safe_load((run / "config.yaml").read_text())["grid"]["size"]
    np.save(run / "truth.npy", np.zeros((ny + 1, nx)))
    _report_error(run, tmp_path, run / "truth.npy", f"a {ny + 1} x {nx} true map", f"is {ny} x {nx} cells")


@pytest.mark.slow
def test_a_finished_run_without_its_config_says_config_yaml_is_missing(reported, tmp_path):
    run = _bare_copy(reported, tmp_path)
    (run / "config.yaml").unlink()
    line = _report_error(run, tmp_path, run / "config.yaml", "missing", "the run is complete")
    assert "preparation" not in line
