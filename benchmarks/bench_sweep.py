"""Benchmark the sweep on the bundled paper logs; prints its figures.

    python benchmarks/bench_sweep.py [--config configs/paper.yaml] [--skip-full]

Figures: readings, table rows and build time, ms per map (compiled kernel: one set per
pass, and the K sets of one extent per pass as the sweep batches them), maps per second,
the full sweep's wall time (2 maps per point: logs a and b) with 1 and 2 workers of the
default backend (threads), with 2 loky worker processes, then on a Dask cluster of 2
worker processes over TCP on the loopback (``dask scheduler`` and two ``dask worker
--nthreads 1``, as the README shows), with the cluster's start-up and the overhead against
loky's processes and the threads; the cold sweep (a new process, an empty numba cache, from
the command to its exit); peak memory of the whole process tree; and the speed ratio
against the straightforward reference of tests/reference.py (its ms per map x the sweep's
maps / the sweep's wall ms), run in this process on the same log.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from machine import print_machine  # noqa: E402  (benchmarks/machine.py)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sonargrid_cli.geometry import sensor_readings  # noqa: E402
from sonargrid_cli.fusion.bayes import batch_size, build_map, build_maps  # noqa: E402
from sonargrid_cli.models import make_model, registry  # noqa: E402
from sonargrid_cli.sweep import load_config, run_sweep  # noqa: E402
from sonargrid_cli.sweep.prepare import prepare  # noqa: E402
from tests.reference import proposed_p, reference_map_vectorised_cone  # noqa: E402


class TreeMemory:
    """Samples the memory of this process and all its descendants (the workers).

    PSS (proportional set size): pages the workers share, such as the memory-mapped
    tables, count once in the total, not once per process.
    """

    def __init__(self, interval_s: float = 0.1):
        import psutil

        self._process = psutil.Process()
        self._interval = interval_s
        self.peak_mib = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        import psutil

        while not self._stop.is_set():
            total = 0
            for proc in [self._process, *self._process.children(recursive=True)]:
                try:
                    total += proc.memory_full_info().pss
                except psutil.Error:
                    pass
            self.peak_mib = max(self.peak_mib, total / 2**20)
            time.sleep(self._interval)

    def __enter__(self) -> "TreeMemory":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()



def main() -> None:
    print_machine()
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default=str(ROOT / "configs" / "paper.yaml"))
    parser.add_argument("--skip-full", action="store_true", help="skip the full sweeps")
    parser.add_argument("--skip-dask", action="store_true", help="skip the sweep on a local Dask cluster")
    args = parser.parse_args()
    config = load_config(args.config)

    t0 = time.perf_counter()
    inputs = prepare(config)
    prepare_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    inputs = prepare(config)  # again, with the kernels compiled and cached
    prepare_warm_s = time.perf_counter() - t0
    table = inputs.tables["a"]
    print(f"config: {args.config} ({len(inputs.points)} points, grid {inputs.grid.nx}x{inputs.grid.ny} "
          f"at {inputs.grid.resolution} m)")
    for key, log in inputs.logs.items():
        print(f"log {key}: {len(log)} readings, table {inputs.tables[key].n_rows:,} rows "
              f"({inputs.tables[key].nbytes / 2**20:.0f} MiB)")
    print(f"prepare (logs, grid, both tables, truth): {prepare_s:.2f} s cold, {prepare_warm_s:.2f} s warm")

    names = list(inputs.points.columns)
    rows = inputs.points.to_numpy()
    build_map(table, make_model(config.model, **dict(zip(names, rows[0]))))  # compile / load cache
    sample = rows[np.linspace(0, len(rows) - 1, min(len(rows), 120)).astype(int)]
    t0 = time.perf_counter()
    for values in sample:
        build_map(table, make_model(config.model, **dict(zip(names, values))), parts=2).posterior()
    per_map = (time.perf_counter() - t0) / len(sample)
    print(f"kernel: {per_map * 1e3:.1f} ms per map (mean over {len(sample)} parameter sets), "
          f"{1 / per_map:.0f} maps/s on one core")

    # Per set against batched, over every set of three cones (narrowest, middle, widest),
    # in batches as the sweep's tasks make them (at most 32 points per task, one pass per extent).
    cone_of = np.asarray(registry.get(config.model).extent(
        {n: inputs.points[n].to_numpy(float) for n in registry.get(config.model).parameters})[0], float)
    cone_of = np.broadcast_to(cone_of, len(rows))
    unique = np.unique(cone_of)
    chosen = unique[[0, len(unique) // 2, -1]]
    models = {c: sorted((make_model(config.model, **dict(zip(names, v))) for v in rows[cone_of == c]),
                        key=lambda m: m.region1_halfwidth) for c in chosen}  # as the sweep orders them
    size = min(32, batch_size(table.grid.n_cells))
    build_maps(table, models[chosen[0]][:2], parts=2).posteriors()  # compile / load cache
    t0 = time.perf_counter()
    for ms in models.values():
        for m in ms:
            build_map(table, m, parts=2).posterior()
    one = time.perf_counter() - t0
    t0 = time.perf_counter()
    for ms in models.values():
        for i in range(0, len(ms), size):
            build_maps(table, ms[i:i + size], parts=2).posteriors()
    many = time.perf_counter() - t0
    n_sets = sum(len(ms) for ms in models.values())
    print(f"kernel over the {n_sets} sets of cones {', '.join(f'{c:g}' for c in chosen)}: "
          f"{one / n_sets * 1e3:.2f} ms per map one set per pass, {many / n_sets * 1e3:.2f} ms batched "
          f"(K <= {size}): {one / many:.2f}x")

    fig6 = make_model("proposed", p1=0.02, p2=0.15, p3=1.0, p4=0.98, p5=15)
    t0 = time.perf_counter()
    build_map(table, fig6).posterior()
    fast = time.perf_counter() - t0
    rd = sensor_readings(inputs.logs["a"])
    t0 = time.perf_counter()
    reference_map_vectorised_cone(rd.x, rd.y, rd.heading, rd.range_m, rd.no_echo, inputs.grid,
                                  lambda r, a, s, free: proposed_p(r, a, s, 0.02, 0.15, 1.0, 0.98, 15, free),
                                  15.0, 1.0, config.max_range_policy)
    slow = time.perf_counter() - t0
    print(f"reference (per reading: numpy cone, Python eq. 6 per cell), Figure 6 set: {slow:.2f} s per map; "
          f"fast path {fast * 1e3:.1f} ms: {slow / fast:.0f}x")

    del inputs, table, rd  # the sweeps below prepare their own
    if args.skip_full:
        return
    walls = {}
    for backend, jobs in (("threads", 1), ("threads", 2), ("loky", 2)):
        with tempfile.TemporaryDirectory() as tmp, TreeMemory() as memory:
            outcome = run_sweep(config, Path(tmp) / "run", jobs=jobs, backend=backend, progress=False)
        walls[backend, jobs] = outcome.wall_s
        print(f"full sweep, {jobs} {backend} worker(s): {outcome.n_done} points ({2 * outcome.n_done} maps + "
              f"measures) in {outcome.wall_s:.2f} s wall, {outcome.n_failed} failed; "
              f"peak memory {memory.peak_mib:.0f} MiB (PSS of this process and its workers); "
              f"{slow * 1e3 * 2 * outcome.n_done / (outcome.wall_s * 1e3):.0f}x the reference"
              + (TARGET_WARM if (backend, jobs) == ("threads", 2) else ""))
    cold_sweep(args.config)
    if not args.skip_dask:
        dask_sweep(config, walls["loky", 2], walls["threads", 2])


#: Issue 18's target for the warm paper sweep on 2 threads, printed beside the figure.
TARGET_WARM = " (issue 18's target: at most 3 s warm, 4.5 s with the task-truth columns, which this sweep has)"


def cold_sweep(config_path: str) -> None:
    """``sonargrid sweep`` in a new process with an empty numba cache, as right after ``pip install``."""
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba-cache")}
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "sonargrid_cli", "sweep", config_path, "--out",
                               str(Path(tmp) / "run"), "--jobs", "2", "--quiet"], env=env,
                              capture_output=True, text=True)
        wall = time.perf_counter() - t0
    status = "ok" if done.returncode == 0 else f"exit {done.returncode}: {done.stderr.strip()[-200:]}"
    print(f"cold sweep (new process, empty numba cache, 2 workers): {wall:.1f} s wall, from the command "
          f"to its exit ({status}; issue 18's target: at most 6 s)")


def dask_sweep(config, loky_wall_s: float, threads_wall_s: float) -> None:
    """The same sweep on a Dask cluster of two worker processes over TCP, on the loopback."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        print("dask cluster: skipped (pip install -e '.[dask]')")
        return
    t0 = time.perf_counter()
    procs = []
    try:
        scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                      "--port", "0", "--no-dashboard"], stderr=subprocess.PIPE, text=True)
        procs.append(scheduler)
        address = None
        for line in scheduler.stderr:
            found = re.search(r"Scheduler at:\s+(tcp://127\.0\.0\.1:\d+)", line)
            if found:
                address = found.group(1)
                break
        if address is None:
            print("dask cluster: the scheduler did not start")
            return
        threading.Thread(target=scheduler.stderr.read, daemon=True).start()  # keep its pipe drained
        for _ in range(2):
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                                           "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        started = time.perf_counter() - t0
        with tempfile.TemporaryDirectory() as tmp, TreeMemory() as memory:
            outcome = run_sweep(config, Path(tmp) / "run", jobs=2, backend="dask", scheduler=address,
                                progress=False)
        tasks = -(-outcome.n_done // 32)
        print(f"dask cluster ({address}, 2 worker processes over TCP): {outcome.n_done} points in "
              f"{outcome.wall_s:.1f} s wall, {outcome.n_failed} failed; peak memory {memory.peak_mib:.0f} MiB; "
              f"cluster start-up {started:.1f} s (not in the wall); overhead against loky's 2 worker processes "
              f"{outcome.wall_s - loky_wall_s:+.1f} s ({(outcome.wall_s / loky_wall_s - 1) * 100:+.0f}%, "
              f"{(outcome.wall_s - loky_wall_s) / max(tasks, 1) * 1e3:+.0f} ms per task of up to 32 points), "
              f"against 2 threads {outcome.wall_s - threads_wall_s:+.1f} s "
              f"({(outcome.wall_s / threads_wall_s - 1) * 100:+.0f}%; issue 18's target for a study: at most +15%)")
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()


if __name__ == "__main__":
    main()
