"""Running sweeps: results, resume after a kill, refusals, failures, every backend gives the same results."""

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from sonargrid_cli.cli import main
from sonargrid_cli.geometry import sensor_readings
from sonargrid_cli.metrics import derivative_noise, map_agreement, vsdns
from sonargrid_cli.sweep import load_config, run_sweep

from .reference import proposed_p, reference_map
from .synthetic import ROOM_WORLD, room_log
from .conftest import one_line_error

METRIC_COLUMNS = ["vsdns", "noise_total", "noise_mean", "agree_positive", "agree_negative", "agreement",
                  "entropy", "half_agreement", "known_cells", "map_score", "baron", "occupied_f1"]


def make_config(directory: Path, p5="[6, 15, 40]", p2="[0.05, 0.2]", extra="", steps=80, true_poses=False) -> Path:
    room_log(directory / "a.sonarlog", steps, seed=1, true_poses=true_poses)
    room_log(directory / "b.sonarlog", steps, seed=2, true_poses=true_poses)
    (directory / "room.yaml").write_text(ROOM_WORLD)
    path = directory / "sweep.yaml"
    path.write_text(f"""name: t
logs: {{a: a.sonarlog, b: b.sonarlog}}
grid: {{resolution: 0.1}}
model: proposed
parameters:
  p4: [0.95, 0.98]
  p1: "1 - p4"
  p2: {p2}
  p3: [0.25, 1.5]
  p5: {p5}
truth: room.yaml
jobs: 2
{extra}""")
    return path


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    cfg = load_config(make_config(d))
    outcome = run_sweep(cfg, d / "run", save_maps=True, progress=False)
    return d, cfg, outcome, pd.read_parquet(d / "run" / "results.parquet")


def test_every_point_once_with_every_column(finished):
    _, cfg, outcome, frame = finished
    assert outcome.n_points == 24 and outcome.n_done == 24 and outcome.n_failed == 0
    assert frame["point"].tolist() == list(range(24))
    for column in ["point", "p1", "p2", "p3", "p4", "p5", *METRIC_COLUMNS, "build_ms", "error"]:
        assert column in frame.columns
    assert frame["error"].isna().all()
    points = cfg.points()
    np.testing.assert_allclose(frame[list(points.columns)].to_numpy(), points.to_numpy())


def test_results_equal_the_slow_reference(finished):
    """Point by point, the stored measures equal those of maps built by eq. 6 per reading."""
    d, cfg, _, frame = finished
    maps = np.load(d / "run" / "maps.npy")
    from sonargrid_cli.sweep.prepare import load_logs, sweep_grid

    logs = load_logs(cfg)
    grid = sweep_grid(cfg, logs)
    for point in (0, 7, 23):
        row = frame.iloc[point]
        kw = {k: row[k] for k in ("p1", "p2", "p3", "p4", "p5")}
        posts, samples_a = {}, None
        for key in ("a", "b"):
            rd = sensor_readings(logs[key])
            posts[key], samples = reference_map(rd.x, rd.y, rd.heading, rd.range_m, rd.no_echo, grid,
                                                lambda r, a, s, free: proposed_p(r, a, s, free=free, **kw))
            samples_a = samples if key == "a" else samples_a
        np.testing.assert_allclose(maps[point], posts["a"], atol=1e-6)  # float32 storage
        cells = np.concatenate([[c] * len(v) for c, v in samples_a.items()])
        values = np.concatenate(list(samples_a.values()))
        assert row["vsdns_seen"] == pytest.approx(vsdns(values, cells), rel=1e-9)
        total, mean = derivative_noise(posts["a"])
        assert row["noise_total"] == pytest.approx(total, rel=1e-9)
        agree = map_agreement(posts["a"], posts["b"])
        assert (row["agree_positive"], row["agree_negative"]) == (agree.positive, agree.negative)
        assert row["known_cells"] == int(np.sum(posts["a"] != 0.5))


def test_run_directory_holds_config_and_manifest(finished):
    d, _, _, _ = finished
    import json

    import yaml

    manifest = json.loads((d / "run" / "manifest.json").read_text())
    assert manifest["status"] == "complete" and manifest["done"] == 24
    assert set(manifest["fingerprint"]["logs"]) == {"a", "b", "truth"}
    assert "numpy" in manifest["versions"] and manifest["machine"]["cpus"] >= 1
    resolved = yaml.safe_load((d / "run" / "config.yaml").read_text())
    assert resolved["grid"]["resolution"] == 0.1 and len(resolved["grid"]["size"]) == 2


def test_rerun_of_a_complete_run_computes_nothing(finished):
    d, cfg, _, frame = finished
    again = run_sweep(cfg, d / "run", progress=False)
    assert again.n_computed == 0 and again.n_done == 24
    pd.testing.assert_frame_equal(pd.read_parquet(d / "run" / "results.parquet"), frame)


@pytest.mark.slow
def test_changed_config_is_refused_and_new_starts_over(tmp_path):
    cfg_path = make_config(tmp_path)
    result = CliRunner().invoke(main, ["sweep", str(cfg_path), "--out", str(tmp_path / "run"), "-q"])
    assert result.exit_code == 0, result.output
    cfg_path.write_text(cfg_path.read_text().replace("p5: [6, 15, 40]", "p5: [6, 15]"))
    result = CliRunner().invoke(main, ["sweep", str(cfg_path), "--out", str(tmp_path / "run"), "-q"])
    assert result.exit_code == 1
    assert "different config" in result.output and "--new" in result.output
    result = CliRunner().invoke(main, ["sweep", str(cfg_path), "--out", str(tmp_path / "run"), "-q", "--new"])
    assert result.exit_code == 0, result.output
    assert len(pd.read_parquet(tmp_path / "run" / "results.parquet")) == 16


def test_changed_log_is_refused(tmp_path):
    cfg_path = make_config(tmp_path)
    assert CliRunner().invoke(main, ["sweep", str(cfg_path), "--out", str(tmp_path / "run"), "-q"]).exit_code == 0
    room_log(tmp_path / "b.sonarlog", 80, seed=99)
    result = CliRunner().invoke(main, ["sweep", str(cfg_path), "--out", str(tmp_path / "run"), "-q"])
    assert result.exit_code == 1 and "different logs" in result.output


def test_not_a_run_directory_is_refused(tmp_path):
    cfg_path = make_config(tmp_path)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "thesis.tex").write_text("precious")
    result = CliRunner().invoke(main, ["sweep", str(cfg_path), "--out", str(tmp_path / "other"), "-q", "--new"])
    assert result.exit_code == 1 and "not a sonargrid run" in result.output
    assert (tmp_path / "other" / "thesis.tex").exists()


def test_a_failing_point_is_recorded_and_the_sweep_goes_on(tmp_path, monkeypatch):
    cfg = load_config(make_config(tmp_path))
    from sonargrid_cli.sweep import evaluate

    real = evaluate.make_model

    def flaky(model, **params):  # used by the batched and the per-point evaluation alike
        if params["p5"] == 15.0 and params["p2"] == 0.2:
            raise RuntimeError("boom")
        return real(model, **params)

    monkeypatch.setattr(evaluate, "make_model", flaky)
    from joblib import parallel_config

    with parallel_config(backend="sequential"):
        outcome = run_sweep(cfg, tmp_path / "run", jobs=1, backend="loky", progress=False)
    frame = pd.read_parquet(tmp_path / "run" / "results.parquet")
    failed = frame[frame["error"].notna()]
    assert outcome.n_failed == 4 == len(failed)
    assert set(failed["p5"]) == {15.0} and failed["error"].str.contains("boom").all()
    assert frame["vsdns"].notna().sum() == 20


def test_dry_run_prints_the_count_last(tmp_path):
    cfg_path = make_config(tmp_path)
    result = CliRunner().invoke(main, ["sweep", str(cfg_path), "--dry-run"])
    assert result.exit_code == 0, result.output
    assert result.output.strip().splitlines()[-1].endswith("24")
    assert not (tmp_path / "runs").exists()


def test_bad_config_is_one_line(tmp_path):
    cfg_path = make_config(tmp_path, p5="{min: 6, max: 10, step: 0}")
    result = CliRunner().invoke(main, ["sweep", str(cfg_path), "--dry-run"])
    one_line_error(result, "parameters.p5", "step")


def _sweep_process(cfg_path, out, *extra):
    """The sweep in its own process group; its output goes to a file (a pipe nobody reads could fill)."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    log = open(Path(out).parent / f"{Path(out).name}.stderr", "ab")
    proc = subprocess.Popen([sys.executable, "-m", "sonargrid_cli", "sweep", str(cfg_path), "--out", str(out),
                             "-q", "--jobs", "1", "--task-size", "2", *extra],
                            stdout=subprocess.DEVNULL, stderr=log, env=env, start_new_session=True)
    log.close()
    proc.output = lambda: (Path(out).parent / f"{Path(out).name}.stderr").read_text()
    return proc


def _wait_for_chunks(out: Path, n: int, proc, timeout=120):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if len(list((out / "chunks").glob("chunk-*.parquet"))) >= n:
            return
        if proc.poll() is not None:
            pytest.fail(f"sweep ended early: {proc.output()}")
        time.sleep(0.05)
    pytest.fail("no chunks appeared")


@pytest.mark.parametrize("sig, backend", [(signal.SIGKILL, "threads"), (signal.SIGINT, "threads"),
                                          (signal.SIGKILL, "loky"), (signal.SIGINT, "loky")])
@pytest.mark.slow
def test_resume_after_kill_loses_and_duplicates_nothing(tmp_path, finished, sig, backend):
    # a bigger sweep (96 points) on the same logs as the module's finished run
    cfg_path = make_config(tmp_path, p5="[6, 8, 10, 15, 20, 25, 30, 40]", p2="[0.05, 0.1, 0.15]", steps=400)
    out = tmp_path / "run"
    proc = _sweep_process(cfg_path, out, "--backend", backend)
    _wait_for_chunks(out, 1, proc)  # the first of 48 chunks: early, so that a loaded machine still kills mid-run
    os.killpg(proc.pid, sig)
    proc.wait(timeout=60)
    partial = {int(p) for c in (out / "chunks").glob("chunk-*.parquet")
               for p in pd.read_parquet(c)["point"]}
    assert 0 < len(partial) < 96, "the kill came too late to test a resume"
    if sig == signal.SIGINT:
        assert proc.returncode == 130, proc.output()
    proc = _sweep_process(cfg_path, out)
    assert proc.wait(timeout=300) == 0, proc.output()
    frame = pd.read_parquet(out / "results.parquet")
    assert frame["point"].tolist() == list(range(96))
    fresh = run_sweep(load_config(cfg_path), tmp_path / "fresh", progress=False)
    assert fresh.n_done == 96
    expected = pd.read_parquet(tmp_path / "fresh" / "results.parquet")
    pd.testing.assert_frame_equal(frame[METRIC_COLUMNS], expected[METRIC_COLUMNS])


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["loky", "dask"])
def test_every_backend_gives_the_threads_results(finished, tmp_path, backend):
    if backend == "dask":
        pytest.importorskip("distributed")
    _, cfg, _, threads_frame = finished  # the default backend: threads
    outcome = run_sweep(cfg, tmp_path / backend, jobs=2, backend=backend, progress=False)
    assert outcome.n_done == 24
    frame = pd.read_parquet(tmp_path / backend / "results.parquet")
    pd.testing.assert_frame_equal(frame[["point", *METRIC_COLUMNS]], threads_frame[["point", *METRIC_COLUMNS]])


def test_a_threads_sweep_leaves_no_tables_mapped_in_this_process(finished):
    from sonargrid_cli.sweep import evaluate

    d, _, _, _ = finished
    assert not [key for key in evaluate._TABLES if key.startswith(str(d / "run"))]


def test_dry_run_of_the_bundled_paper_config_says_1440():
    result = CliRunner().invoke(main, ["sweep", "--dry-run"])  # default: configs/paper.yaml
    assert result.exit_code == 0, result.output
    assert result.output.strip().splitlines()[-1] == "points: 1440"


def test_truth_from_a_world_is_placed_by_the_start_pose(tmp_path):
    """The room in the robot's start frame, written in world coordinates from a start pose
    (2 m, 1 m, 30 deg), must come back in the log's frame exactly where it is."""
    from sonargrid_cli.geometry import Grid
    from sonargrid_cli.formats.world import load_world, rasterize
    from sonargrid_cli.sweep.truth import truth_on_grid

    corners = [(-1.0, -1.5), (3.0, -1.5), (3.0, 1.5), (-1.0, 1.5), (-1.0, -1.5)]
    x0, y0, th = 2.0, 1.0, math.radians(30)
    world = [(x0 + math.cos(th) * x - math.sin(th) * y, y0 + math.sin(th) * x + math.cos(th) * y) for x, y in corners]
    (tmp_path / "world.yaml").write_text("walls:\n  - {points: %s}\n" % [list(p) for p in world])
    (tmp_path / "start.yaml").write_text("walls:\n  - {points: %s}\n" % [list(p) for p in corners])
    grid = Grid(0.1, 50, 40, -1.27, -1.73)  # walls fall mid-cell: no rounding at cell edges
    got = truth_on_grid(tmp_path / "world.yaml", {"start_pose": [2.0, 1.0, 30.0]}, grid)
    expected = rasterize(load_world(tmp_path / "start.yaml"), 0.1, (-1.27, -1.73), (50, 40))
    assert expected.sum() > 100
    np.testing.assert_array_equal(got, expected)


def test_world_truth_without_start_pose_is_refused(tmp_path):
    from sonargrid_cli.errors import InputError
    from sonargrid_cli.geometry import Grid
    from sonargrid_cli.sweep.truth import truth_on_grid

    (tmp_path / "room.yaml").write_text(ROOM_WORLD)
    with pytest.raises(InputError, match="start_pose"):
        truth_on_grid(tmp_path / "room.yaml", {"robot": "amigo-sh"}, Grid(0.1, 10, 10))


def test_standard_model_sweep_near_max_range_has_no_failures(tmp_path):
    """Murphy's model with wide cones and Region 1 reaching past max range (configs/standard.yaml's corner)."""
    cfg_path = make_config(tmp_path)
    text = cfg_path.read_text().split("parameters:")[0] + """parameters:
  beta: [15, 40]
  tolerance: [0.5, 1.5]
  max_occupied: [0.98]
  max_range: [25, 50]
truth: room.yaml
"""
    cfg_path.write_text(text.replace("model: proposed", "model: standard"))
    outcome = run_sweep(load_config(cfg_path), tmp_path / "run", jobs=1, progress=False)
    frame = pd.read_parquet(tmp_path / "run" / "results.parquet")
    assert outcome.n_failed == 0 and frame["error"].isna().all(), frame["error"].dropna().tolist()
    assert np.isfinite(frame[["vsdns", "noise_mean", "map_score", "agreement"]].to_numpy()).all()


def test_logs_from_different_starts_are_refused(tmp_path):
    cfg_path = make_config(tmp_path)
    text = (tmp_path / "b.sonarlog").read_text().replace("start_pose: [0.0, 0.0, 0.0]", "start_pose: [1.0, 0.0, 0.0]")
    (tmp_path / "b.sonarlog").write_text(text)
    result = CliRunner().invoke(main, ["sweep", str(cfg_path), "--out", str(tmp_path / "run"), "-q"])
    assert result.exit_code == 1 and "differs from log a's" in result.output


def test_a_log_without_readings_is_refused(tmp_path):
    cfg_path = make_config(tmp_path)
    text = (tmp_path / "a.sonarlog").read_text()
    (tmp_path / "a.sonarlog").write_text(text[: text.index("t_s,")] + "t_s,x_mm,y_mm,th_deg,sonar,range_mm\n")
    result = CliRunner().invoke(main, ["sweep", str(cfg_path), "--out", str(tmp_path / "run"), "-q"])
    assert result.exit_code == 1 and "no readings" in result.output


def _children(pid: int) -> list[int]:
    """Pids of the loky workers whose parent is ``pid``."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes()
        except OSError:
            continue
        if int(fields[1]) == pid and b"popen_loky" in cmdline:
            found.append(int(stat.parent.name))
    return found


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.slow
@pytest.mark.realtime  # about 12 s: a sweep process, its workers' start-up, a first chunk
def test_workers_end_when_the_sweep_alone_is_killed(tmp_path):
    """SIGKILL of the sweep's process only (not its group): its loky workers follow within a second."""
    cfg_path = make_config(tmp_path, p5="[6, 8, 10, 15, 20, 25, 30, 40]", p2="[0.05, 0.1, 0.15]")
    out = tmp_path / "run"
    proc = _sweep_process(cfg_path, out, "--jobs", "2", "--backend", "loky")
    try:
        _wait_for_chunks(out, 1, proc)
        workers = _children(proc.pid)
        assert len(workers) == 2, proc.output()
        proc.kill()
        proc.wait(timeout=10)
        deadline = time.time() + 3
        while any(_alive(w) for w in workers) and time.time() < deadline:
            time.sleep(0.05)
        assert not any(_alive(w) for w in workers), "workers outlived their sweep"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # whatever is left of this test's process group


@pytest.mark.parametrize("warm", [True, False])
def test_threads_compile_in_worker_processes_only_when_the_cache_is_cold(tmp_path, finished, monkeypatch, warm):
    from sonargrid_cli import compiled_cache
    from sonargrid_cli.sweep import runner

    entered = []
    backend = runner._backend

    def recording(name, scheduler, jobs, client=None):
        entered.append(name)
        return backend(name, scheduler, jobs, client)

    monkeypatch.setattr(runner, "_backend", recording)
    monkeypatch.setattr(compiled_cache, "is_warm", lambda names: warm)
    _, cfg, _, threads_frame = finished
    outcome = run_sweep(cfg, tmp_path / "run", jobs=2, backend="threads", progress=False)
    assert outcome.n_done == 24
    assert entered == (["threads"] if warm else ["threads", "loky"])
    frame = pd.read_parquet(tmp_path / "run" / "results.parquet")
    pd.testing.assert_frame_equal(frame[["point", *METRIC_COLUMNS]], threads_frame[["point", *METRIC_COLUMNS]])
