"""The study: its verdict from hand-made results, its config errors, and one tiny study end to end."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from sonargrid_cli.errors import InputError
from sonargrid_cli.resources import CONFIGS_DIR, PAPER_RUN_DIR
from sonargrid_cli.study import load_study
from sonargrid_cli.study.verdict import across, case_rows, true_rank

from .conftest import one_line_error, run_cli


def results(scores, **measures):
    frame = pd.DataFrame({"point": np.arange(len(scores)), "map_score": np.asarray(scores, dtype=float)})
    for k, v in measures.items():
        frame[k] = np.asarray(v, dtype=float)
    return frame


def test_true_rank_counts_strictly_better_maps():
    s = np.array([3.0, 1.0, 3.0, np.nan, 5.0])
    assert [true_rank(s, i) for i in (4, 0, 2, 1)] == [1, 2, 2, 4]


def test_case_rows_by_hand():
    # map scores: point 2 best, then 0, 3, 1. vsdns (lower better) picks point 2 and ranks exactly like the truth;
    # agreement (higher better) picks point 1 (the worst map) and ranks exactly against it.
    frame = results([2.0, 0.0, 3.0, 1.0], vsdns=[0.2, 0.4, 0.1, 0.3], agreement=[0.1, 0.9, 0.0, 0.5])
    rows = {r["measure"]: r for r in case_rows(frame, "w/seed-1")}
    assert set(rows) == {"vsdns", "agreement"}
    assert rows["vsdns"]["spearman"] == pytest.approx(1.0) and rows["vsdns"]["pick_rank"] == 1
    assert rows["vsdns"]["regret"] == 0.0 and rows["vsdns"]["pick_top_fraction"] == 0.25
    assert rows["agreement"]["spearman"] == pytest.approx(-1.0) and rows["agreement"]["pick_rank"] == 4
    assert rows["agreement"]["regret"] == 3.0


def test_across_takes_median_and_worst_and_says_who_generalises():
    rows = []
    for case, picks in (("a/seed-1", [0, 3]), ("a/seed-2", [0, 2]), ("b/seed-1", [1, 0])):
        scores = np.arange(40.0)[::-1]  # point 0 best ... 39 worst
        v = np.zeros(40)
        v[picks[0]] = -1.0  # vsdns (lower better) picks picks[0]
        a = np.zeros(40)
        a[picks[1]] = 1.0  # agreement picks picks[1]
        rows += case_rows(results(scores, vsdns=v, agreement=a), case)
    table = across(rows, top=0.05).set_index("measure")
    # vsdns picks true ranks 1, 1, 2 of 40: all within the best 5% (2 maps)
    assert table.loc["vsdns", "generalises"] and table.loc["vsdns", "cases_within_top"] == 3
    assert table.loc["vsdns", "pick_top_worst"] == pytest.approx(2 / 40)
    # agreement picks ranks 4, 3, 1: only one case within the best 5%
    assert not table.loc["agreement", "generalises"] and table.loc["agreement", "cases_within_top"] == 1
    assert table.loc["agreement", "pick_top_median"] == pytest.approx(3 / 40)


def test_task_rows_judge_measures_and_static_scores_against_the_task_by_hand():
    from sonargrid_cli.study.verdict import across_task, task_rows

    # localisation error (lower better): point 1 best, then 3, 0, 2; navigation success: point 2 best, 0, 3, 1
    frame = results([3.0, 2.0, 1.0, 0.0], vsdns=[0.3, 0.1, 0.4, 0.2], agreement=[0.1, 0.2, 0.9, 0.5],
                    loc_rms_mm=[300.0, 100.0, 400.0, 200.0], nav_success=[0.8, 0.2, 1.0, 0.5])
    rows = {(r["task"], r["judged"]): r for r in task_rows(frame, "w/seed-1")}
    assert set(rows) == {(t, j) for t in ("loc_rms_mm", "nav_success") for j in ("vsdns", "agreement", "map_score")}
    loc_vsdns = rows[("loc_rms_mm", "vsdns")]  # vsdns ranks 1, 3, 0, 2: exactly as the localisation does
    assert loc_vsdns["spearman"] == pytest.approx(1.0) and loc_vsdns["pick_rank"] == 1
    assert loc_vsdns["kind"] == "measure" and loc_vsdns["pick_top_fraction"] == 0.25
    nav_agree = rows[("nav_success", "agreement")]  # agreement ranks 2, 3, 1, 0; navigation 2, 0, 3, 1
    assert nav_agree["spearman"] == pytest.approx(0.4) and nav_agree["pick_rank"] == 1
    static = rows[("loc_rms_mm", "map_score")]  # the map score picks point 0, third by localisation
    assert static["kind"] == "static" and static["pick_rank"] == 3
    assert static["spearman"] == pytest.approx(0.0)  # ranks 4 3 2 1 against 2 4 1 3
    table = across_task(task_rows(frame, "w/seed-1") + task_rows(frame, "w/seed-2"), top=0.25)
    row = table.set_index(["task", "judged"]).loc[("loc_rms_mm", "vsdns")]
    assert row["generalises"] and row["cases"] == 2 and row["cases_within_top"] == 2
    assert not table.set_index(["task", "judged"]).loc[("loc_rms_mm", "map_score"), "generalises"]


def test_the_verdict_against_the_task_truth_leads_the_written_study(tmp_path):
    from sonargrid_cli.study.verdict import across_task, task_rows
    from sonargrid_cli.study.write import write_study

    frame = results([3.0, 2.0, 1.0, 0.0], vsdns=[0.3, 0.1, 0.4, 0.2], loc_rms_mm=[300.0, 100.0, 400.0, 200.0])
    rows = case_rows(frame, "w/seed-1")
    task = task_rows(frame, "w/seed-1")
    paths = write_study(tmp_path, across(rows), pd.DataFrame(rows), across_task(task), pd.DataFrame(task))
    text = paths["markdown"].read_text()
    assert text.startswith("## Against the task truth") and "## Against the static truth" in text
    assert "Of the static truth scores, map score predicts localisation RMS error best" in text
    # its pick is the best of 4 maps by localisation, but 1 of 4 is not within the best 5%
    assert "the closest, VSDNS (paper, literal), does so in 0 of 1 (worst pick in the best 25%)" in text
    assert pd.read_csv(paths["task"])["judged"].tolist() == ["vsdns", "map_score"]
    (tmp_path / "plain").mkdir()
    plain = write_study(tmp_path / "plain", across(rows), pd.DataFrame(rows))
    assert not plain["markdown"].read_text().startswith("## Against the task truth") and "task" not in plain


def test_study_config_errors_name_file_line_and_key(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("name: s\nworlds:\n  - {world: nowhere.yaml, drive: x.yaml}\nsweep: x.yaml\n")
    with pytest.raises(InputError) as info:
        load_study(path)
    assert str(info.value).startswith(f"{path}:3: worlds[0].world: file not found")
    path.write_text(f"worlds:\n  - {{world: {CONFIGS_DIR / 'worlds/paper-room.yaml'}, "
                    f"drive: {CONFIGS_DIR / 'drives/uturn.yaml'}}}\nseeds: [1, 1]\nsweep: {CONFIGS_DIR / 'smoke.yaml'}\n")
    with pytest.raises(InputError, match=r"s.yaml:3: seeds: must be a list of distinct"):
        load_study(path)


@pytest.mark.slow
def test_a_tiny_study_end_to_end_and_resumes(tmp_path, monkeypatch):
    drive = tmp_path / "short.yaml"
    drive.write_text("start_pose: [1.0, 2.0, 0.0]\nsegments:\n  - {forward_mm: 1500, speed_mm_s: 300}\n"
                     "  - {turn_deg: 180, rate_deg_s: 60}\n  - {forward_mm: 1500, speed_mm_s: 300}\n")
    (tmp_path / "configs").mkdir()
    sweep = tmp_path / "configs" / "sweep.yaml"  # not in the working directory: paths must not be relative to it
    sweep.write_text("model: proposed\ngrid: {resolution: 0.1}\nparameters:\n  p4: 0.98\n  p1: '1 - p4'\n"
                     "  p2: [0.05, 0.2]\n  p3: 0.5\n  p5: [6, 20, 40]\n")
    study = tmp_path / "study.yaml"
    study.write_text(f"name: tiny\nworlds:\n  - {{world: {PAPER_RUN_DIR / 'world.yaml'}, drive: short.yaml, "
                     f"name: room}}\nseeds: [4]\nsweep: configs/sweep.yaml\njobs: 1\n")
    monkeypatch.chdir(tmp_path)  # a relative --out, as a user types it
    out = tmp_path / "out"
    result = run_cli("study", study, "--out", "out", "--quiet")
    assert result.exit_code == 0, result.output
    cases = pd.read_csv(out / "cases.csv")
    assert set(cases["case"]) == {"room/seed-4"} and (cases["n_maps"] == 6).all()
    assert (out / "verdict.md").read_text().count("| room/seed-4 |") == 1 and (out / "picks.png").stat().st_size
    again = run_cli("study", study, "--out", out, "--quiet")  # resumes: nothing to simulate or sweep
    assert again.exit_code == 0 and pd.read_csv(out / "cases.csv").equals(cases)
    study.write_text(study.read_text().replace("seeds: [4]", "seeds: [5]"))
    one_line_error(run_cli("study", study, "--out", out), str(out), "different study config")


def test_a_measure_the_truth_scores_disagree_on_does_not_generalise():
    rows = []
    for case in ("a/seed-1", "b/seed-1"):
        scores = np.arange(40.0)[::-1]
        v = -scores  # vsdns (lower better) ranks exactly like the map score and picks the best map ...
        baron = -scores  # ... but Baron's correlation ranks the maps the other way round
        frame = results(scores, vsdns=v)
        frame["baron"] = baron
        rows += case_rows(frame, case)
    row = rows[0]
    assert row["spearman"] == pytest.approx(1.0) and row["spearman_baron"] == pytest.approx(-1.0)
    assert row["pick_rank"] == 1 and row["pick_rank_baron"] == 40
    table = across(rows).set_index("measure")
    assert table.loc["vsdns", "cases_within_top"] == 2 and table.loc["vsdns", "cases_truths_agree"] == 0
    assert not table.loc["vsdns", "generalises"]
    assert table.loc["vsdns", "spearman_baron_median"] == pytest.approx(-1.0)


@pytest.mark.slow
def test_runs_simulated_in_parallel_equal_those_simulated_one_by_one(tmp_path):
    """The simulation of a study's runs is shared out to worker processes: each run is the
    same, byte for byte, as when simulated alone (a run depends on its seed and number only)."""
    from sonargrid_cli.logs import load_robot
    from sonargrid_cli.study.config import StudyCase
    from sonargrid_cli.study.runner import simulate_cases

    drive = tmp_path / "short.yaml"
    drive.write_text("start_pose: [1.0, 2.0, 0.0]\nsegments:\n  - {forward_mm: 600, speed_mm_s: 300}\n")
    cases = [StudyCase("room", PAPER_RUN_DIR / "world.yaml", drive, seed) for seed in (4, 5)]
    robot = load_robot("amigo-sh")
    messages = []
    assert simulate_cases(cases, tmp_path / "parallel", robot, 2, messages.append) > 0
    assert messages[0] == "simulating 4 runs on 2 worker processes"
    simulate_cases(cases, tmp_path / "serial", robot, 1, messages.append)
    for seed in (4, 5):
        for run in (1, 2):
            name = f"room/seed-{seed}/run-{run}.sonarlog"
            parallel, serial = (tmp_path / d / name for d in ("parallel", "serial"))
            strip = lambda text: [line for line in text.splitlines() if not line.startswith("# created:")]  # noqa: E731
            assert strip(parallel.read_text()) == strip(serial.read_text())
    assert simulate_cases(cases, tmp_path / "parallel", robot, 2, messages.append) == 0.0  # all there: nothing to do
    assert (tmp_path / "room" / "seed-4").exists() is False
    assert (tmp_path / "parallel" / "room" / "seed-4" / "world.yaml").is_file()


def test_a_scheduler_without_the_dask_backend_is_refused_before_any_work(tmp_path):
    result = run_cli("study", "--scheduler", "tcp://127.0.0.1:8786", "--out", tmp_path / "out")
    assert result.exit_code == 2 and "only applies to --backend dask" in result.output
    assert not (tmp_path / "out").exists()


def _tiny_study(tmp_path, seeds=(4,), p5="[6, 20]", p2="[0.05, 0.2]"):
    """A study of the bundled room with a short drive and a small sweep, in ``tmp_path``."""
    drive = tmp_path / "short.yaml"
    drive.write_text("start_pose: [1.0, 2.0, 0.0]\nsegments:\n  - {forward_mm: 1200, speed_mm_s: 300}\n")
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"model: proposed\ngrid: {{resolution: 0.1}}\nparameters:\n  p4: 0.98\n  p1: '1 - p4'\n"
                     f"  p2: {p2}\n  p3: 0.5\n  p5: {p5}\n")
    study = tmp_path / "study.yaml"
    study.write_text(f"name: tiny\nworlds:\n  - {{world: {PAPER_RUN_DIR / 'world.yaml'}, drive: short.yaml, "
                     f"name: room}}\nseeds: {list(seeds)}\nsweep: sweep.yaml\njobs: 1\n")
    return study


@pytest.mark.slow
def test_a_study_on_a_loopback_dask_cluster_gives_the_threads_study(tmp_path, monkeypatch):
    """Two cases at once on one client of a loopback cluster: the rows of the cases one by one on threads."""
    distributed = pytest.importorskip("distributed")
    study = _tiny_study(tmp_path, seeds=(4, 5))
    monkeypatch.chdir(tmp_path)
    assert run_cli("study", study, "--out", "threads", "--quiet").exit_code == 0
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        result = run_cli("study", study, "--out", "dask", "--quiet", "--backend", "dask",
                         "--scheduler", cluster.scheduler_address, "--cases-at-once", "2")
    assert result.exit_code == 0, result.output
    assert "sweeping 2 cases, 2 at once" in result.output
    got, want = pd.read_csv(tmp_path / "dask" / "cases.csv"), pd.read_csv(tmp_path / "threads" / "cases.csv")
    assert set(got["case"]) == {"room/seed-4", "room/seed-5"}
    for seed in (4, 5):
        manifest = json.loads((tmp_path / "dask" / "room" / f"seed-{seed}" / "sweep" / "manifest.json").read_text())
        assert manifest["backend"] == "dask"  # the case's sweep ran its batches on the cluster
    pd.testing.assert_frame_equal(got, want)


@pytest.mark.slow
def test_cases_at_once_on_threads_give_the_cases_one_by_one(tmp_path, monkeypatch):
    study = _tiny_study(tmp_path, seeds=(4, 5, 6))
    monkeypatch.chdir(tmp_path)
    assert run_cli("study", study, "--out", "one", "--quiet").exit_code == 0
    result = run_cli("study", study, "--out", "three", "--quiet", "--cases-at-once", "3")
    assert result.exit_code == 0, result.output
    assert sorted(line.split(":")[0].split("] ")[1] for line in result.output.splitlines()
                  if line.startswith("[")) == ["room/seed-4", "room/seed-5", "room/seed-6"]
    for name in ("cases.csv", "task_cases.csv"):
        pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "three" / name), pd.read_csv(tmp_path / "one" / name))


@pytest.mark.slow
def test_cases_at_once_interrupted_keep_their_chunks_and_resume_to_the_same_study(tmp_path):
    """SIGINT while two cases sweep side by side: exit 130, both sweeps stop (marked interrupted, their
    chunks kept); the same command finishes the study, whose rows equal a study run in one go."""
    study = _tiny_study(tmp_path, seeds=(4, 5, 6), p5="[6, 10, 15, 20, 30, 40]", p2="[0.05, 0.1, 0.15, 0.2]")
    assert run_cli("study", study, "--out", tmp_path / "whole", "--quiet").exit_code == 0
    out = tmp_path / "cut"
    command = [sys.executable, "-m", "sonargrid_cli", "study", str(study), "--out", str(out), "--quiet",
               "--cases-at-once", "2"]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 120
    while not list(out.glob("room/seed-*/sweep/chunks/*.parquet")) and proc.poll() is None:
        assert time.monotonic() < deadline, "no chunk written"
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    output, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, output
    assert "interrupted: run the same command again" in output
    statuses = {json.loads(m.read_text())["status"] for m in out.glob("room/seed-*/sweep/manifest.json")}
    assert "interrupted" in statuses and not (out / "cases.csv").exists()
    again = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stdout + again.stderr
    for name in ("cases.csv", "task_cases.csv"):
        pd.testing.assert_frame_equal(pd.read_csv(out / name), pd.read_csv(tmp_path / "whole" / name))
