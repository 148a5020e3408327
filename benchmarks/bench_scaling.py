"""How the sweep's cost grows: wall time and peak memory along three axes, with fitted exponents.

    python benchmarks/bench_scaling.py [--quick] [--jobs 2] [--backend threads] [--plot docs/scaling.png]

Each level is a whole ``run_sweep`` (preparation, both logs' tables, every measure) of a
variant of configs/paper.yaml into a temporary directory, after one warm-up sweep so the
compiled kernels come from the cache. Axes:

(a) readings per log: both bundled logs repeated 1x, 2x, 4x, 8x (the drive driven again
    from its start, times shifted by the log's length);
(b) grid cells: 100 x 100 at 10 cm, 200 x 200 at 5 cm, 400 x 400 at 2.5 cm (the same room);
(c) parameter sets: 90, 360, 1440 (the paper's) and 5760 (p4 and p2 at half the paper's steps).

Full mode sweeps (a) and (b) at 360 sets (the paper's with p4 = 0.98), which takes tens of
minutes. ``--quick`` checks the script in about a minute: (a) 1x, 2x, 4x and (b) the two
smaller grids at 30 sets, (c) 15, 30, 60 sets. Printed per level: sweep wall time, the
table build inside it, maps, ms per map and peak memory (PSS of this process and all its
workers, sampled every 0.1 s; the default backend's workers are threads of this process;
with ``--backend loky`` each level starts fresh worker processes, as a new
``sonargrid sweep`` does); per axis the exponent b of ``time ~ size^b`` (least squares
on log-log). Only public APIs are used (parse_config, run_sweep, the log reader/writer).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from machine import print_machine  # noqa: E402  (benchmarks/machine.py)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_sweep import TreeMemory  # noqa: E402

from sonargrid_cli.logs import read_log  # noqa: E402
from sonargrid_cli.logs.sonarlog import write_log  # noqa: E402
from sonargrid_cli.sweep import parse_config, run_sweep  # noqa: E402

PAPER = ROOT / "configs" / "paper.yaml"
P5 = [6, 7, 8, 10, 13, 14, 15, 16, 17, 18, 20, 25, 27, 35, 40]  # configs/paper.yaml


def parameter_sets(n: int) -> dict:
    """The ``parameters`` of configs/paper.yaml cut down or refined to ``n`` sets.

    Every variant keeps the widest cone (p5 = 40) and Region 1 (p3 = 1.5), so the
    geometry tables are the same size whatever ``n``.
    """
    p3 = {15: [1.5], 30: [1.0, 1.5], 60: [0.5, 0.75, 1.0, 1.5]}
    if n in p3:
        return {"p4": [0.98], "p1": "1 - p4", "p2": [0.15], "p3": p3[n], "p5": P5}
    full_p3 = {"min": 0.25, "max": 1.5, "step": 0.25}
    sets = {
        90: {"p4": [0.98], "p2": [0.15]},
        360: {"p4": [0.98], "p2": {"min": 0.05, "max": 0.20, "step": 0.05}},
        1440: {"p4": {"min": 0.95, "max": 0.98, "step": 0.01}, "p2": {"min": 0.05, "max": 0.20, "step": 0.05}},
        5760: {"p4": {"min": 0.95, "max": 0.985, "step": 0.005}, "p2": {"min": 0.025, "max": 0.20, "step": 0.025}},
    }
    return {**sets[n], "p1": "1 - p4", "p3": full_p3, "p5": P5}


def longer_log(src: Path, dst: Path, times: int) -> Path:
    """``src`` with its readings repeated ``times`` times, each copy after the last in time."""
    log = read_log(src)
    frame = log.frame
    period = float(frame["t_s"].iloc[-1] - frame["t_s"].iloc[0]) + float(log.header.get("sonar_cycle_ms", 40)) / 1e3
    copies = []
    for i in range(times):
        copy = frame.copy()
        copy["t_s"] = np.round(copy["t_s"] + i * period, 6)
        copies.append(copy)
    write_log(dst, log.header, pd.concat(copies, ignore_index=True))
    return dst


@dataclass(frozen=True)
class Level:
    axis: str
    size: float  # readings factor, cells, or parameter sets
    label: str
    wall_s: float
    table_s: float
    maps: int
    peak_mib: float


def run_level(data: dict, work: Path, jobs: int, backend: str) -> tuple[float, float, int, float]:
    """One sweep of the config ``data``: wall s, table build s, maps, peak PSS MiB."""
    from joblib.externals.loky import get_reusable_executor

    config = parse_config(data, source=PAPER)
    out = Path(tempfile.mkdtemp(dir=work))
    get_reusable_executor().shutdown(wait=True)  # fresh workers: none holds an earlier level's tables
    with TreeMemory() as memory:
        outcome = run_sweep(config, out / "run", jobs=jobs, backend=backend, progress=False, new=True)
    if outcome.n_failed or outcome.n_done != outcome.n_points:
        raise SystemExit(f"sweep {config.name}: {outcome.n_failed} failed, {outcome.n_done}/{outcome.n_points} done")
    manifest = json.loads((out / "run" / "manifest.json").read_text())
    maps = outcome.n_done * (2 if config.logs.b is not None else 1)
    return outcome.wall_s, float(manifest.get("table_build_s", float("nan"))), maps, memory.peak_mib


def plan(quick: bool) -> tuple[list[int], list[tuple[int, float]], list[int], int]:
    """Readings factors, (cells per side, resolution) pairs, parameter-set counts, sets for (a) and (b)."""
    if quick:
        return [1, 2, 4], [(100, 0.1), (200, 0.05)], [15, 30, 60], 30
    return [1, 2, 4, 8], [(100, 0.1), (200, 0.05), (400, 0.025)], [90, 360, 1440, 5760], 360


def exponent(levels: list[Level]) -> float:
    """b in time ~ size^b, least squares on log-log."""
    x = np.log([lv.size for lv in levels])
    y = np.log([lv.wall_s for lv in levels])
    return float(np.polyfit(x, y, 1)[0])


def sweep_levels(quick: bool, jobs: int, work: Path, backend: str) -> list[Level]:
    base = yaml.safe_load(PAPER.read_text())
    factors, grids, set_counts, fixed_sets = plan(quick)

    def config(name: str, **changes) -> dict:
        data = {**base, "name": name, "parameters": parameter_sets(fixed_sets), "jobs": jobs}
        data["logs"] = {k: str((PAPER.parent / v).resolve()) for k, v in base["logs"].items()}
        data["truth"] = str((PAPER.parent / base["truth"]).resolve())
        data.update(changes)
        return data

    run_level(config("warmup", parameters=parameter_sets(15)), work, jobs, backend)  # compile or load the kernels
    levels = []

    def record(axis, size, label, data):
        wall, table, maps, peak = run_level(data, work, jobs, backend)
        levels.append(Level(axis, size, label, wall, table, maps, peak))
        print(f"  {axis:<10} {label:<22} {wall:7.2f} s", flush=True)

    for times in factors:
        logs = {k: str(longer_log(PAPER.parent / v, work / f"{k}-x{times}.sonarlog", times))
                for k, v in base["logs"].items()}
        record("readings", times, f"{times}x readings", config(f"readings-{times}", logs=logs))
    for side, resolution in grids:
        record("cells", side * side, f"{side}x{side} at {resolution * 100:g} cm",
               config(f"cells-{side}", grid={"resolution": resolution, "size": [side, side]}))
    for n in set_counts:
        record("sets", n, f"{n} sets", config(f"sets-{n}", parameters=parameter_sets(n)))
    return levels


def table(levels: list[Level]) -> str:
    lines = [f"{'axis':<10} {'level':<22} {'wall s':>8} {'tables s':>9} {'maps':>6} {'ms/map':>7} "
             f"{'peak MiB':>9}"]
    for lv in levels:
        per_map = (lv.wall_s - lv.table_s) / lv.maps * 1e3
        lines.append(f"{lv.axis:<10} {lv.label:<22} {lv.wall_s:8.2f} {lv.table_s:9.2f} {lv.maps:6d} "
                     f"{per_map:7.1f} {lv.peak_mib:9.0f}")
    lines.append("fitted exponent b (wall ~ size^b, log-log least squares): " + ", ".join(
        f"{axis} {exponent([lv for lv in levels if lv.axis == axis]):.2f}"
        for axis in dict.fromkeys(lv.axis for lv in levels)))
    return "\n".join(lines)


def plot(levels: list[Level], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(10, 4))
    for axis in dict.fromkeys(lv.axis for lv in levels):
        own = [lv for lv in levels if lv.axis == axis]
        rel = np.array([lv.size for lv in own]) / own[0].size
        label = f"{axis} (b = {exponent(own):.2f})"
        ax_t.loglog(rel, [lv.wall_s for lv in own], "o-", label=label)
        ax_m.loglog(rel, [lv.peak_mib for lv in own], "o-", label=axis)
    ax_t.set(xlabel="size / smallest level", ylabel="sweep wall time, s", title="time")
    ax_m.set(xlabel="size / smallest level", ylabel="peak PSS of the process tree, MiB", title="memory")
    for ax in (ax_t, ax_m):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)



def main() -> None:
    print_machine()
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a reduced run (about a minute) to check the script")
    parser.add_argument("--jobs", type=int, default=2, help="workers per sweep (default 2)")
    parser.add_argument("--backend", choices=("threads", "loky"), default="threads",
                        help="the sweeps' backend (default threads, the sweep's default)")
    parser.add_argument("--plot", type=Path, help="save the log-log plot here (PNG)")
    args = parser.parse_args()
    if args.jobs < 1:
        parser.error("--jobs must be >= 1")
    mode = "quick" if args.quick else "full"
    print(f"scaling ({mode} mode, {args.jobs} {args.backend} workers): one sweep per level", flush=True)
    with tempfile.TemporaryDirectory(prefix="sonargrid-scaling-") as tmp:
        levels = sweep_levels(args.quick, args.jobs, Path(tmp), args.backend)
    print(table(levels))
    if args.plot is not None:
        plot(levels, args.plot, f"sonargrid sweep scaling ({mode} mode, {args.jobs} {args.backend} workers)")
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
