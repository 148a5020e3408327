"""Project a study's wall time onto 8, 32 and 128 workers from its own measured task times.

    python benchmarks/project_study.py runs/study [--overhead-ms 5] [--measure-overhead]

The study run directory holds what the projection needs: ``study.json``'s ``case_seconds``
(each case's wall time and the simulation phase's) and each case's
``sweep/results.parquet``, whose ``build_ms`` is a batch's time shared evenly among its
points (so the points of one batch share one value: a batch's cost is that value times
its points). The study is then a graph of tasks: simulate each run (the phase's
CPU time, shared among the runs in proportion to the per-world simulation times of
``benchmarks/bench_study.py``'s profile), then per case a serial preparation (logs, grid,
tables: the case's wall time less its batches' time over the two threads it ran on)
followed by its sweep batches, all independent. A list scheduler (longest ready task
first, on the earliest free worker, each task paying the scheduler's per-task overhead)
gives the wall time on N workers. The projection on the measured study's own machine
(2 workers) is printed beside its measured wall time: the model's check. Then the same
tasks as ``sonargrid study --backend dask --cases-at-once K`` runs them (:func:`schedule_tool`).

``--measure-overhead`` times 400 empty tasks on a local Dask cluster of two worker
processes on the loopback (127.0.0.1) and uses that overhead per task.
"""

from __future__ import annotations

import argparse
import heapq
import json
import time
from pathlib import Path

import pandas as pd
from machine import print_machine

#: Seconds per simulated run, by world, from bench_study.py's profile (AMD EPYC, AVX2, 2 cores):
#: only their proportions are used (the phase's measured time is shared out by them).
SIMULATION_SHARE = {"paper-room": 2.0, "corridor": 1.9, "office": 5.15, "lab": 25.8, "hall": 1.3}
WORKERS = (1, 2, 8, 32, 128)
CASES_AT_ONCE = (1, 2, 4, 8, 15)


def tasks_of(run_dir: Path):
    """(simulation tasks [(name, s)], cases [(name, prep_s, [batch_s, ...])], measured wall s)."""
    meta = json.loads((run_dir / "study.json").read_text())
    seconds = meta["case_seconds"]
    cases = [c for c in seconds if c != "simulation"]
    runs = [(f"{case}/run-{i}", SIMULATION_SHARE.get(case.split("/")[0], 1.0)) for case in cases for i in (1, 2)]
    cpu = 2.0 * seconds.get("simulation", 0.0)  # the phase ran on both cores
    simulation = [(name, cpu * share / sum(w for _, w in runs)) for name, share in runs]
    out = []
    for case in cases:
        frame = pd.read_parquet(run_dir / case / "sweep" / "results.parquet", columns=["fusion", "model", "build_ms"])
        batches = (frame.groupby(["fusion", "model", "build_ms"]).size().reset_index(name="n"))
        costs = list(batches["build_ms"] * batches["n"] / 1000.0)
        prep = max(0.0, seconds[case] - sum(costs) / 2.0)
        out.append((case, prep, costs))
    measured = sum(seconds.values())
    return simulation, out, measured


def schedule(simulation, cases, workers: int, overhead_s: float) -> float:
    """The wall time of the task graph on ``workers`` (longest ready task first)."""
    free = [0.0] * workers
    heapq.heapify(free)
    done_run: dict[str, float] = {}

    def run(cost: float, ready: float) -> float:
        start = max(heapq.heappop(free), ready)
        end = start + cost + overhead_s
        heapq.heappush(free, end)
        return end

    for name, cost in sorted(simulation, key=lambda t: -t[1]):
        done_run[name] = run(cost, 0.0)
    end = max(done_run.values(), default=0.0)
    # each case's preparation once both its runs exist, then its batches, longest first
    pending = []
    for case, prep, costs in cases:
        ready = max(done_run.get(f"{case}/run-1", 0.0), done_run.get(f"{case}/run-2", 0.0))
        pending.append((ready, case, prep, costs))
    prepared = []
    for ready, case, prep, costs in sorted(pending, key=lambda t: (t[0], -t[2] - sum(t[3]))):
        prepared.append((run(prep, ready), costs))
    batches = sorted(((ready, c) for ready, costs in prepared for c in costs), key=lambda t: (t[0], -t[1]))
    for ready, cost in batches:
        end = max(end, run(cost, ready))
    return max(end, max((r for r, _ in prepared), default=0.0))


def schedule_tool(simulation, cases, workers: int, overhead_s: float, cases_at_once: int) -> float:
    """The wall time as ``sonargrid study --backend dask --cases-at-once K`` runs the graph: every run
    simulated first, on the cluster's ``workers``; then at most K cases at a time, in the study's
    order, each prepared in the client process (off the cluster) and its batches queued to the
    workers in the order they are submitted; a case's slot frees when its last batch ends."""
    free = [0.0] * workers
    for _, cost in sorted(simulation, key=lambda t: -t[1]):
        heapq.heappush(free, heapq.heappop(free) + cost + overhead_s)
    simulated = max(free)
    free = [simulated] * workers
    slots = [simulated] * cases_at_once  # when each of the K case slots is next free
    end = simulated
    for _, prep, costs in cases:
        ready = heapq.heappop(slots) + prep
        finish = ready
        for cost in sorted(costs, reverse=True):
            begin = max(heapq.heappop(free), ready)
            heapq.heappush(free, begin + cost + overhead_s)
            finish = max(finish, begin + cost + overhead_s)
        heapq.heappush(slots, finish)
        end = max(end, finish)
    return end


def measure_overhead(n_tasks: int = 400) -> float:
    """Seconds of scheduling per task on a loopback cluster of two worker processes."""
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.submit(int, 0).result()
        t0 = time.perf_counter()
        client.gather(client.map(int, range(n_tasks), pure=False))
        wall = time.perf_counter() - t0
    return wall * 2 / n_tasks  # two workers ran them


def main() -> None:
    print_machine()
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir", type=Path, help="a finished study run directory (runs/study)")
    parser.add_argument("--overhead-ms", type=float, default=5.0, help="scheduler overhead per task (ms)")
    parser.add_argument("--measure-overhead", action="store_true", help="measure it on a loopback Dask cluster")
    args = parser.parse_args()
    overhead = measure_overhead() if args.measure_overhead else args.overhead_ms / 1000.0
    simulation, cases, measured = tasks_of(args.run_dir)
    n_batches = sum(len(c) for _, _, c in cases)
    work = sum(s for _, s in simulation) + sum(p + sum(c) for _, p, c in cases)
    print(f"study: {args.run_dir} ({len(cases)} cases, {len(simulation)} simulated runs, {n_batches} sweep batches; "
          f"{work:.0f} s of task time); overhead {overhead * 1000:.1f} ms per task"
          f"{' (measured on a loopback Dask cluster)' if args.measure_overhead else ''}")
    longest = max([s for _, s in simulation] + [p + max(c, default=0.0) for _, p, c in cases])
    print("one pool for every task (the runs simulated on the workers too):")
    for n in WORKERS:
        wall = schedule(simulation, cases, n, overhead)
        note = f"  (measured on this study's machine: {measured:.0f} s)" if n == 2 else ""
        print(f"{n:>4} workers: {wall:7.1f} s wall, {work / (n * wall):.0%} busy{note}")
    print(f"as sonargrid study --backend dask runs it (all runs simulated before the sweeps, cases prepared "
          f"by the client), wall s by --cases-at-once {', '.join(map(str, CASES_AT_ONCE))}:")
    for n in WORKERS[2:]:
        walls = [schedule_tool(simulation, cases, n, overhead, k) for k in CASES_AT_ONCE]
        print(f"{n:>4} workers: " + "  ".join(f"{w:7.1f}" for w in walls))
    print(f"critical path (the longest simulated run, or a case's preparation and its longest batch): {longest:.1f} s")


if __name__ == "__main__":
    main()
