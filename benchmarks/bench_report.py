"""Benchmark ``sonargrid report`` on the paper sweep; prints its figures.

    python benchmarks/bench_report.py [--run DIR] [--runs 5]

Without ``--run`` it first makes the paper run (``sonargrid sweep configs/paper.yaml``,
a minute or more) in a temporary directory. Figures, each the median (and range) of
``--runs`` runs, beside the target (:data:`TARGET_S` of wall on two cores) and the load
average (the machine may be shared): the report as a whole process, from the command to its
exit, wall and CPU seconds (user + system of the process and of the drawing workers it waited
for), with the model figures in the figure cache (the benchmark's own, filled by a first,
untimed report: every report after an installation's first) and with the cache off (every
figure drawn); then, from as many runs of a driver that times itself, the imports and each
phase of the build in the report's process, and each figure's seconds where it was drawn (a
worker process); and ``sonargrid --help`` and ``sonargrid report --help``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import print_machine  # benchmarks/machine.py

ROOT = Path(__file__).resolve().parents[1]
#: What issue 18 asks of the report on the paper run: at most this many seconds of wall on two cores.
TARGET_S = 5.0

#: Run in a new interpreter: times its imports, builds the report, prints the outcome's seconds.
DRIVER = """
import json, sys, time
wall, cpu = time.perf_counter(), time.process_time()
from sonargrid_cli.report import build
imports = (time.perf_counter() - wall, time.process_time() - cpu)
wall, cpu = time.perf_counter(), time.process_time()
outcome = build.build_report(sys.argv[1], sys.argv[2], force=True)
total = (time.perf_counter() - wall, time.process_time() - cpu)
print(json.dumps({"imports": imports, "build": total, "phases": outcome.seconds,
                  "figures": outcome.figure_seconds, "cached": outcome.cached_figures}))
"""


def timed_process(command: list[str], env: dict | None = None) -> tuple[float, float, float]:
    """Wall and CPU seconds (user + system, its waited-for children included) of ``command``,
    and the load average (1 minute) at its end."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, cwd=ROOT, env=env or _env())
    wall = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), os.getloadavg()[0]


def _env(**extra) -> dict:
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return {**os.environ, "PYTHONPATH": path, **extra}


def spread(values: list[float]) -> str:
    return f"{statistics.median(values):.2f} s ({min(values):.2f}-{max(values):.2f})"


def timings(label: str, runs: list[tuple[float, float, float]], target: bool = False) -> str:
    """One line: wall and CPU (median, range), the target beside the wall, the load averages."""
    walls, cpus, loads = zip(*runs)
    goal = f" [target {TARGET_S:g} s on 2 cores]" if target else ""
    return (f"{label}: wall {spread(list(walls))}{goal}, CPU {spread(list(cpus))}; "
            f"load average {min(loads):.1f}-{max(loads):.1f}")


def paper_run(directory: Path) -> Path:
    """Make the paper sweep's run in ``directory`` (its thumbnails kept, as the sweep keeps them)."""
    run = directory / "paper"
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sonargrid_cli", "sweep", str(ROOT / "configs" / "paper.yaml"), "--out",
                    str(run), "--quiet"], check=True, cwd=ROOT, env=_env())
    print(f"paper run made in {time.perf_counter() - t0:.0f} s: {run}")
    return run


def main() -> None:
    print_machine()
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run", type=Path, help="an existing run of configs/paper.yaml (default: make one)")
    parser.add_argument("--runs", type=int, default=5, help="runs per figure (median and range)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run = args.run.resolve() if args.run else paper_run(tmp)
        n_points = json.loads((run / "manifest.json").read_text()).get("n_points")
        print(f"run: {run} ({n_points} points)")
        report = [sys.executable, "-m", "sonargrid_cli", "report", str(run), "--out", str(tmp / "report"), "--force"]
        cached = _env(SONARGRID_FIGURE_CACHE=str(tmp / "figure-cache"))  # the benchmark's own, not the user's
        timed_process(report, cached)  # warm: the numba cache, the page cache, the figure cache
        whole = [timed_process(report, cached) for _ in range(args.runs)]
        print(timings(f"report, whole process, model figures from the cache, {args.runs} runs", whole, target=True))
        drawn = [timed_process(report, _env(SONARGRID_FIGURE_CACHE="off")) for _ in range(args.runs)]
        print(timings(f"report, whole process, figure cache off (every figure drawn), {args.runs} runs", drawn))
        driven = [json.loads(subprocess.run([sys.executable, "-c", DRIVER, str(run), str(tmp / "driven")],
                                            check=True, capture_output=True, text=True, cwd=ROOT,
                                            env=cached).stdout.splitlines()[-1]) for _ in range(args.runs)]
        print_phases(driven)
        for command in (["--help"], ["report", "--help"]):
            times = [timed_process([sys.executable, "-m", "sonargrid_cli", *command]) for _ in range(args.runs)]
            print(timings(f"sonargrid {' '.join(command)}", times))


def print_phases(driven: list[dict]) -> None:
    """The medians over the driver's runs: imports, the build, its phases, then each figure."""
    def row(label: str, pairs: list) -> str:
        return (f"  {label:28s} wall {statistics.median(p[0] for p in pairs):5.2f} s, "
                f"CPU {statistics.median(p[1] for p in pairs):5.2f} s")

    print("in the report's process (medians):")
    print(row("imports", [d["imports"] for d in driven]))
    print(row("build_report", [d["build"] for d in driven]))
    for phase in driven[0]["phases"]:
        print(row(f"  {phase}", [d["phases"][phase] for d in driven]))
    cpu = [sum(c for _, c in d["figures"].values()) for d in driven]
    if driven[0]["cached"]:
        print(f"figures copied from the figure cache: {', '.join(driven[0]['cached'])}")
    print(f"figures, where drawn (medians; their CPU summed: {statistics.median(cpu):.2f} s):")
    for name in driven[0]["figures"]:
        print(row(name, [d["figures"][name] for d in driven]))


if __name__ == "__main__":
    main()
