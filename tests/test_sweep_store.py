"""The run directory under stress: interrupts and errors in prepare, --new, the lock, the
fingerprint, corrupt chunks, leftovers of a kill."""

import errno
import fcntl
import gc
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

import sonargrid_cli
from sonargrid_cli import __version__
from sonargrid_cli.cli import main
from sonargrid_cli.sweep import load_config, runner
from sonargrid_cli.sweep import store as run_store

from .test_sweep_run import make_config
from .conftest import one_line_error, run_cli

INTERRUPTED = "interrupted: run the same command again to finish the remaining points"


def sweep(cfg_path: Path, out: Path, *extra):
    return CliRunner().invoke(main, ["sweep", str(cfg_path), "--out", str(out), "-q", *extra])


def manifest(out: Path) -> dict:
    return json.loads((out / "manifest.json").read_text())


def assert_complete(out: Path, n=24):
    frame = pd.read_parquet(out / "results.parquet")
    assert frame["point"].tolist() == list(range(n))  # every point, once
    assert frame["error"].isna().all()
    assert manifest(out)["status"] == "complete"
    return frame


@pytest.fixture(scope="module")
def done_run(tmp_path_factory):
    """A directory with a config, its logs and a complete run of it in ``run/``."""
    d = tmp_path_factory.mktemp("done")
    cfg_path = make_config(d)
    result = sweep(cfg_path, d / "run")
    assert result.exit_code == 0, result.output
    return d


@pytest.fixture
def copy_of_done(done_run, tmp_path):
    """A private copy of ``done_run``: (config path, run directory)."""
    d = tmp_path / "copy"
    shutil.copytree(done_run, d)
    cfg_path, out = d / "sweep.yaml", d / "run"
    m = manifest(out)  # the config hash covers the logs' absolute paths: re-stamp the moved run
    m["fingerprint"] = runner.fingerprint(load_config(cfg_path))
    (out / "manifest.json").write_text(json.dumps(m))
    return cfg_path, out


# ------------------------------------------------------------ interrupts and errors in prepare
@pytest.mark.slow
def test_ctrl_c_in_prepare_exits_130_and_leaves_a_resumable_run(tmp_path, monkeypatch):
    cfg_path, out = make_config(tmp_path), tmp_path / "run"

    def interrupted(config, table_dir=None):
        assert manifest(out)["status"] == "preparing"  # written at open, before prepare
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "prepare", interrupted)
    result = sweep(cfg_path, out)
    assert result.exit_code == 130, result.output
    assert result.stderr.strip() == INTERRUPTED and "Aborted" not in result.output
    m = manifest(out)
    assert m["status"] == "interrupted" and m["sonargrid"] == run_store.FORMAT and "fingerprint" in m
    monkeypatch.undo()
    result = sweep(cfg_path, out)  # the same command finishes the run
    assert result.exit_code == 0, result.output
    assert_complete(out)
    assert manifest(out)["resumed"] == 1


@pytest.mark.slow
def test_error_in_prepare_leaves_a_run_to_resume_or_clear(tmp_path):
    cfg_path, out = make_config(tmp_path), tmp_path / "run"
    log_b = tmp_path / "b.sonarlog"
    good = log_b.read_bytes()
    log_b.write_text("this is not a sonar log\n")
    result = sweep(cfg_path, out)
    one_line_error(result, "b.sonarlog")
    assert manifest(out)["status"] == "failed"
    result = sweep(cfg_path, out)  # the same (still broken) log: the same one-line error, not "not a run"
    assert result.exit_code == 1 and "not a sonargrid run" not in result.output
    # and report calls it what it is: a run whose preparation did not finish, and how to resume it
    one_line_error(run_cli("report", out), str(out), "preparation did not finish", "status failed", "resume")
    log_b.write_bytes(good)  # fixed: the logs differ from the run's, so it says --new, and --new works
    result = sweep(cfg_path, out)
    assert result.exit_code == 1 and "different logs" in result.output and "--new" in result.output
    result = sweep(cfg_path, out, "--new")
    assert result.exit_code == 0, result.output
    assert_complete(out)


PACKAGE_ROOT = str(Path(sonargrid_cli.__file__).resolve().parents[1])  # the script imports this sonargrid
SLOW_PREPARE = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from sonargrid_cli.sweep import runner

    def slow(config, table_dir=None):
        Path(sys.argv[1]).write_text("in prepare")
        time.sleep(60)
        raise SystemExit("not interrupted")

    runner.prepare = slow
    from sonargrid_cli.cli import main
    main(sys.argv[2:], prog_name="sonargrid")
""")


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_signal_in_prepare_then_the_same_command_finishes(tmp_path, sig):
    """The README's promise, for a signal that comes while the tables are being built."""
    cfg_path, out = make_config(tmp_path), tmp_path / "run"
    flag = tmp_path / "in-prepare"
    script = tmp_path / "slow_sweep.py"
    script.write_text(SLOW_PREPARE)
    proc = subprocess.Popen([sys.executable, str(script), str(flag), "sweep", str(cfg_path), "--out", str(out),
                             "-q", "--jobs", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=dict(os.environ, PYTHONUNBUFFERED="1", PYTHONPATH=PACKAGE_ROOT),
                            start_new_session=True)
    deadline = time.time() + 60
    while not flag.exists():
        if proc.poll() is not None or time.time() > deadline:
            proc.kill()
            pytest.fail(f"the sweep never reached prepare: {proc.stderr.read().decode()}")
        time.sleep(0.02)
    assert manifest(out)["status"] == "preparing"
    os.killpg(proc.pid, sig)
    _, stderr = proc.communicate(timeout=30)
    if sig == signal.SIGKILL:
        assert manifest(out)["status"] == "preparing"
    else:
        assert proc.returncode == 130, stderr.decode()
        assert stderr.decode().strip().splitlines()[-1] == INTERRUPTED
        assert manifest(out)["status"] == "interrupted"
    result = sweep(cfg_path, out)
    assert result.exit_code == 0, result.output
    assert_complete(out)


# ------------------------------------------------------------ --new
def test_new_refuses_a_directory_whose_manifest_is_not_sonargrids(tmp_path):
    cfg_path = make_config(tmp_path)
    other = tmp_path / "other"
    other.mkdir()
    (other / "manifest.json").write_text("{}")
    (other / "thesis.tex").write_text("precious")
    for extra in ((), ("--new",)):
        result = sweep(cfg_path, other, *extra)
        assert result.exit_code == 1 and "not a sonargrid run" in result.output
        assert len(result.output.strip().splitlines()) == 1
    assert (other / "thesis.tex").read_text() == "precious"
    assert sorted(p.name for p in other.iterdir()) == ["manifest.json", "thesis.tex"]  # not even a .lock
    (other / "manifest.json").write_text("not json")
    result = sweep(cfg_path, other, "--new")
    assert result.exit_code == 1 and "not a sonargrid run" in result.output
    assert (other / "thesis.tex").exists()


def test_new_clears_a_run_of_an_older_sonargrid(tmp_path):
    """Manifests from before the "sonargrid" key have a fingerprint: --new may clear them."""
    cfg_path = make_config(tmp_path)
    old = tmp_path / "old"
    (old / "chunks").mkdir(parents=True)
    (old / "manifest.json").write_text(json.dumps({"fingerprint": {"config": "x", "logs": {}}, "resumed": 0}))
    (old / "chunks" / "chunk-0000000-deadbeef.parquet").write_bytes(b"old results")
    result = sweep(cfg_path, old)
    assert result.exit_code == 1 and "version changed" in result.output and "--new" in result.output
    result = sweep(cfg_path, old, "--new")
    assert result.exit_code == 0, result.output
    assert_complete(old)
    assert not (old / "chunks" / "chunk-0000000-deadbeef.parquet").exists()


# ------------------------------------------------------------ the lock and the tables
@pytest.mark.slow
def test_a_second_sweep_into_a_running_directory_is_refused(copy_of_done):
    cfg_path, out = copy_of_done
    before = (out / "results.parquet").read_bytes()
    with open(out / ".lock", "a+") as held:  # what a running sweep holds
        fcntl.flock(held.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        for extra in ((), ("--new",)):
            result = sweep(cfg_path, out, *extra)
            assert result.exit_code == 1
            assert result.output.strip() == f"Error: another sweep is running in {out}"
    assert (out / "results.parquet").read_bytes() == before and (out / "chunks").exists()
    result = sweep(cfg_path, out)  # released: runs again
    assert result.exit_code == 0, result.output


def test_tables_are_replaced_whole_never_rewritten_in_place(copy_of_done):
    cfg_path, out = copy_of_done
    table = out / "tables" / "a"
    inodes = {p.name: p.stat().st_ino for p in table.iterdir()}
    mapped = np.load(table / "cell.npy", mmap_mode="r")  # as a worker of another sweep would hold it
    snapshot = np.array(mapped)
    result = sweep(cfg_path, out)
    assert result.exit_code == 0, result.output
    assert all(p.stat().st_ino != inodes[p.name] for p in table.iterdir())  # new files, renamed in
    np.testing.assert_array_equal(mapped, snapshot)
    assert not [p for p in out.iterdir() if p.name.startswith(".tables-")]


# ------------------------------------------------------------ the fingerprint
def test_a_new_code_version_refuses_to_resume(copy_of_done, monkeypatch):
    cfg_path, out = copy_of_done
    assert manifest(out)["fingerprint"]["version"] == __version__
    monkeypatch.setattr(runner, "__version__", "99.0")
    result = sweep(cfg_path, out)
    assert result.exit_code == 1
    assert "version changed" in result.output and __version__ in result.output and "--new" in result.output


def test_the_truth_rasters_yaml_is_in_the_fingerprint(tmp_path):
    cfg_path = make_config(tmp_path)
    cfg_path.write_text(cfg_path.read_text().replace("truth: room.yaml", "truth: truth.npy"))
    wall = np.zeros((40, 40), np.uint8)
    wall[20, 20:30] = 1  # a wall from (0.05, 0.05) to (1.05, 0.05) m, on the grid placed either way
    np.save(tmp_path / "truth.npy", wall)
    sidecar = tmp_path / "truth.yaml"
    sidecar.write_text("resolution: 0.1\norigin: [-2.0, -2.0]\n")
    assert sweep(cfg_path, tmp_path / "run").exit_code == 0
    assert set(manifest(tmp_path / "run")["fingerprint"]["logs"]) == {"a", "b", "truth"}
    sidecar.write_text("resolution: 0.1\norigin: [-1.0, -2.0]\n")  # the same raster, placed elsewhere
    result = sweep(cfg_path, tmp_path / "run")
    assert result.exit_code == 1
    assert "different truth raster .yaml" in result.output and "--new" in result.output


# ------------------------------------------------------------ what a kill or a bad disk leaves
def test_a_corrupt_chunk_is_moved_aside_and_its_points_recomputed(copy_of_done):
    cfg_path, out = copy_of_done
    expected = pd.read_parquet(out / "results.parquet")
    chunk = sorted((out / "chunks").glob("chunk-*.parquet"))[0]
    lost = set(pd.read_parquet(chunk)["point"])
    chunk.write_bytes(b"PAR1 torn")
    result = sweep(cfg_path, out)
    assert result.exit_code == 0, result.output
    assert "warning:" in result.stderr and "damaged result chunk (unreadable" in result.stderr
    assert f"({len(lost)} now" in result.output
    assert (out / "chunks" / f"corrupt-{chunk.name}").read_bytes() == b"PAR1 torn"
    frame = assert_complete(out)
    columns = [c for c in expected.columns if c != "build_ms"]
    pd.testing.assert_frame_equal(frame[columns], expected[columns])


def _flip_in_column(chunk: Path, column: str) -> None:
    """Flip one byte of ``column``'s last data page (its values, not the page header)."""
    import pyarrow.parquet as pq

    meta = pq.ParquetFile(chunk).metadata.row_group(0)
    col = next(meta.column(j) for j in range(meta.num_columns) if meta.column(j).path_in_schema == column)
    data = bytearray(chunk.read_bytes())
    data[col.data_page_offset + col.total_compressed_size - 2] ^= 0xFF
    chunk.write_bytes(bytes(data))


def _only_points(chunk: Path) -> None:
    pd.DataFrame({"point": pd.read_parquet(chunk)["point"]}).to_parquet(chunk, index=False)


def _nan_vsdns(chunk: Path) -> None:
    frame = pd.read_parquet(chunk)
    frame["vsdns"] = np.nan
    frame.to_parquet(chunk, index=False)


def _truncated(chunk: Path) -> None:
    chunk.write_bytes(chunk.read_bytes()[: chunk.stat().st_size // 2])


def _without_a_measure(chunk: Path) -> None:
    """A chunk written by this sonargrid's writer, but without a column the evaluator writes."""
    run_store.chunks.write(chunk, pd.read_parquet(chunk).drop(columns=["baron"]))


def _params_of_another_point(chunk: Path) -> None:
    frame = pd.read_parquet(chunk)
    frame["p5"] = frame["p5"].iloc[::-1].to_numpy() * 2
    run_store.chunks.write(chunk, frame)


@pytest.mark.parametrize("damage", [_truncated, lambda c: _flip_in_column(c, "vsdns"), _only_points, _nan_vsdns,
                                    _without_a_measure, _params_of_another_point],
                         ids=["truncated", "flipped-vsdns-page", "only-point", "nan-vsdns", "no-baron",
                              "foreign-parameters"])
@pytest.mark.slow
def test_a_damaged_chunk_is_set_aside_and_recomputed_in_the_same_run(copy_of_done, damage):
    """Resume checks every column of a chunk, not only 'point', before counting it done."""
    cfg_path, out = copy_of_done
    expected = pd.read_parquet(out / "results.parquet")
    chunk = sorted((out / "chunks").glob("chunk-*.parquet"))[1]
    lost = set(pd.read_parquet(chunk, columns=["point"])["point"])
    damage(chunk)
    result = sweep(cfg_path, out)
    assert result.exit_code == 0, result.output
    assert "damaged result chunk" in result.stderr, result.stderr
    assert f"({len(lost)} now" in result.output
    assert (out / "chunks" / f"corrupt-{chunk.name}").exists()
    frame = assert_complete(out)
    columns = [c for c in expected.columns if c != "build_ms"]
    pd.testing.assert_frame_equal(frame[columns], expected[columns])


@pytest.mark.slow
def test_a_chunk_damaged_during_the_run_makes_it_incomplete_and_exit_non_zero(copy_of_done, monkeypatch):
    cfg_path, out = copy_of_done
    chunk = sorted((out / "chunks").glob("chunk-*.parquet"))[0]
    n_lost = len(pd.read_parquet(chunk))
    chunk.unlink()
    write = run_store.chunks.write
    monkeypatch.setattr(run_store.chunks, "write", lambda path, frame: write(path, frame[["point", "error"]]))
    result = sweep(cfg_path, out)
    assert result.exit_code == 4, result.output
    line = result.stderr.strip().splitlines()[-1]
    assert line.startswith("Error: ") and f"{n_lost} of 24 points are missing" in line and "set aside" in line
    assert manifest(out)["status"] == "incomplete" and manifest(out)["missing"] == n_lost
    monkeypatch.undo()
    assert sweep(cfg_path, out).exit_code == 0
    assert_complete(out)


def _disk_full(path):
    raise OSError(errno.ENOSPC, "No space left on device", str(path))


@pytest.mark.slow
def test_a_full_disk_is_one_line_and_the_run_failed(copy_of_done, monkeypatch):
    cfg_path, out = copy_of_done
    for chunk in sorted((out / "chunks").glob("chunk-*.parquet"))[:2]:
        chunk.unlink()
    full = []
    atomic = run_store._atomic_write

    def write_chunk(path, frame):  # the disk fills up on the first chunk; nothing can be written after
        full.append(path)
        _disk_full(path)

    def atomic_write(path, write):
        if full:
            raise run_store.RunWriteError(path, OSError(errno.ENOSPC, "No space left on device"))
        atomic(path, write)

    monkeypatch.setattr(run_store.chunks, "write", write_chunk)
    monkeypatch.setattr(run_store, "_atomic_write", atomic_write)
    with warnings.catch_warnings(record=True) as caught:  # the workers stop quietly, then or later
        warnings.simplefilter("always")
        one_line_error(sweep(cfg_path, out), "chunks/chunk-", "No space left on device", "run the same command again")
        gc.collect()  # the result (and its traceback, which holds joblib's generator) is gone
    assert not [w for w in caught if "joblib" in w.filename], [str(w.message) for w in caught]
    m = manifest(out)  # written in place: no room for a temporary copy
    assert m["status"] == "failed" and "No space left on device" in m["error"]
    monkeypatch.undo()
    result = sweep(cfg_path, out)
    assert result.exit_code == 0, result.output
    assert_complete(out)


def test_leftovers_of_a_kill_are_removed_at_open(copy_of_done):
    cfg_path, out = copy_of_done
    stale = [out / "chunks" / ".chunk-0000004-0123abcd.parquet.5f3e.tmp", out / ".manifest.json.77aa.tmp",
             out / ".results.parquet.99bb.tmp"]
    for path in stale:
        path.write_bytes(b"half written")
    (out / ".tables-0a1b2c.tmp" / "a").mkdir(parents=True)
    result = sweep(cfg_path, out)
    assert result.exit_code == 0, result.output
    assert not any(p.exists() for p in stale) and not (out / ".tables-0a1b2c.tmp").exists()
    assert_complete(out)


@pytest.mark.slow
def test_workers_never_use_tables_cached_from_an_earlier_build(tmp_path):
    """In-process (and reused loky) workers cache tables by path; --new on other logs rebuilds them."""
    from joblib import parallel_config

    from sonargrid_cli.sweep import run_sweep

    from .synthetic import room_log

    cfg_path = make_config(tmp_path)
    with parallel_config(backend="sequential"):
        run_sweep(load_config(cfg_path), tmp_path / "run", jobs=1, progress=False)
        room_log(tmp_path / "a.sonarlog", 120, seed=7)
        run_sweep(load_config(cfg_path), tmp_path / "run", jobs=1, progress=False, new=True)
        run_sweep(load_config(cfg_path), tmp_path / "fresh", jobs=1, progress=False)
    columns = ["point", "vsdns", "noise_total", "entropy", "known_cells", "agreement"]
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "run" / "results.parquet")[columns],
                                  pd.read_parquet(tmp_path / "fresh" / "results.parquet")[columns])


def test_a_sweep_starting_in_a_fresh_directory_makes_the_others_busy_not_foreign(tmp_path):
    """The three-way race: the winner holds the lock and has not written its manifest yet."""
    cfg_path, out = make_config(tmp_path), tmp_path / "run"
    out.mkdir()
    with open(out / ".lock", "a+") as winner:
        fcntl.flock(winner.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        (out / ".manifest.json.0a1b.tmp").write_text("{")  # being written
        one_line_error(sweep(cfg_path, out), "another sweep is running", str(out))
    assert sorted(p.name for p in out.iterdir()) == [".lock", ".manifest.json.0a1b.tmp"]


def test_an_oversize_grid_is_refused_before_the_run_directory_is_made(tmp_path):
    cfg_path, out = make_config(tmp_path, extra="grid: {resolution: 0.00001}\n"), tmp_path / "run"
    cfg_path.write_text(cfg_path.read_text().replace("grid: {resolution: 0.1}\n", ""))
    one_line_error(sweep(cfg_path, out), str(cfg_path), "grid.resolution", "too large")
    assert not out.exists()


@pytest.mark.parametrize("options, words, code", [
    (["--scheduler", "garbage", "--backend", "dask"], ["--scheduler", "tcp://HOST:PORT", "'garbage'"], 2),
    (["--scheduler", "tcp://127.0.0.1:8786"], ["scheduler", "dask backend", "--backend dask"], 1),
    (["--jobs", "100000000000000000000"], ["--jobs", "more than 1024"], 2),
])
def test_bad_run_options_are_one_line_before_anything_is_made(tmp_path, options, words, code):
    cfg_path, out = make_config(tmp_path), tmp_path / "run"
    one_line_error(sweep(cfg_path, out, *options), *words, code=code)
    assert not out.exists()


DISK_FULL = textwrap.dedent("""
    import errno, sys
    from sonargrid_cli.sweep import chunks

    real, written = chunks.write, []

    def write(path, frame):  # the disk fills up after the first chunk
        if written:
            raise OSError(errno.ENOSPC, "No space left on device")
        written.append(path)
        real(path, frame)

    chunks.write = write
    from sonargrid_cli.cli import main
    main(sys.argv[1:], prog_name="sonargrid")
""")


@pytest.mark.realtime  # about 8 s: a sweep process with two workers
@pytest.mark.parametrize("backend", ["threads", "loky"])
def test_a_full_disk_with_real_workers_is_one_line_on_stderr(tmp_path, backend):
    cfg_path, out = make_config(tmp_path), tmp_path / "run"
    script = tmp_path / "disk_full.py"
    script.write_text(DISK_FULL)
    proc = subprocess.run([sys.executable, str(script), "sweep", str(cfg_path), "--out", str(out), "-q",
                           "--jobs", "2", "--task-size", "2", "--backend", backend], capture_output=True, text=True,
                          timeout=120,
                          env=dict(os.environ, PYTHONPATH=PACKAGE_ROOT))
    assert proc.returncode == 1, proc.stderr
    lines = [line for line in proc.stderr.strip().splitlines() if not line.startswith("warning: ")]
    assert len(lines) == 1 and lines[0].startswith("Error: ") and "No space left on device" in lines[0], lines
    assert "chunks/chunk-" in lines[0] and "internal error" not in lines[0]
    assert manifest(out)["status"] == "failed"


@pytest.mark.parametrize("extra", ["empty", "duplicate", "foreign"])
def test_checking_the_chunks_as_one_table_sets_aside_what_checking_each_does(copy_of_done, extra):
    """The consolidation checks chunks of one schema as one table; a chunk the per-chunk check
    refuses (an empty one, another point's parameters) is still set aside, and a point in
    two valid chunks is kept once."""
    cfg_path, out = copy_of_done
    expected = pd.read_parquet(out / "results.parquet")
    first = sorted((out / "chunks").glob("chunk-*.parquet"))[0]
    frame = pd.read_parquet(first)
    added = out / "chunks" / "chunk-9999999-added.parquet"
    if extra == "empty":
        run_store.chunks.write(added, frame.iloc[:0])
    elif extra == "duplicate":
        run_store.chunks.write(added, frame.iloc[:2])
    else:
        foreign = frame.copy()
        foreign["p5"] = foreign["p5"] * 2
        run_store.chunks.write(added, foreign)
    result = sweep(cfg_path, out)
    assert result.exit_code == 0, result.output
    set_aside = (out / "chunks" / f"corrupt-{added.name}").exists()
    assert set_aside == (extra != "duplicate"), result.stderr
    frame = assert_complete(out)
    columns = [c for c in expected.columns if c != "build_ms"]
    pd.testing.assert_frame_equal(frame[columns], expected[columns])
