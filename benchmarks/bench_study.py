"""Where a study case's time goes, per world: ``python benchmarks/bench_study.py [--seed 1]``.

For each world of the bundled study (configs/study.yaml) and one seed: simulating its two
runs (each timed alone, one core each), the sweep's preparation (logs, grid, both tables,
truth and its observable cells), and the sweep of the paper's 1440 points with the default
backend (2 worker threads), from the sweep's own clock. Then the study's whole cost as the
runner spends it: every case's runs simulated at once on the cores, then the sweeps in turn,
beside issue 18's targets. Prints the CPU first (benchmarks/machine.py).

With ``--profile`` each world's sweep runs on one thread under cProfile instead, and the
benchmark prints where a case's time goes: simulating each run, the sweep's preparation (logs,
grid, tables, truth and observable cells, the measures' inputs), the maps of both logs, the
paper's measures, each measure family (the held-out halves and log b, localisation, the truth's
scores, navigation), the thumbnails, and the rest (tasks, chunks, results: bookkeeping).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sonargrid_cli.logs import load_robot, write_log  # noqa: E402
from sonargrid_cli.study import load_study  # noqa: E402
from sonargrid_cli.study.runner import sweep_config_for  # noqa: E402
from sonargrid_cli.formats.drive import load_drive  # noqa: E402
from sonargrid_cli.formats.world import load_world  # noqa: E402
from sonargrid_cli.sim.experiment import simulate_run  # noqa: E402
from sonargrid_cli.sweep import run_sweep  # noqa: E402
from sonargrid_cli.sweep.prepare import prepare  # noqa: E402
from machine import print_machine  # noqa: E402  (benchmarks/machine.py)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "study.yaml")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--profile", action="store_true",
                        help="each sweep on one thread under cProfile: where a case's time goes")
    args = parser.parse_args()
    print_machine()
    study = load_study(args.config)
    robot = load_robot(study.robot)
    cases = [c for c in study.cases() if c.seed == args.seed] or study.cases()[:len(study.worlds)]
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for case in cases:
            case_dir = Path(scratch) / case.world_name
            case_dir.mkdir()
            (case_dir / "world.yaml").write_bytes(case.world.read_bytes())
            world, drive = load_world(case.world), load_drive(case.drive)
            sim_s = []
            for run in (1, 2):
                started = time.perf_counter()
                header, frame = simulate_run(world, drive, robot, seed=case.seed, run=run)
                header.update(world="world.yaml")
                write_log(case_dir / f"run-{run}.sonarlog", header, frame)
                sim_s.append(time.perf_counter() - started)
            config = sweep_config_for(study.sweep, case_dir, case)
            if args.profile:
                print_profile(case.world_name, sim_s, profiled_sweep(config, case_dir / "sweep"))
                continue
            started = time.perf_counter()
            inputs = prepare(config)
            prepare_s = time.perf_counter() - started
            outcome = run_sweep(config, case_dir / "sweep", progress=False)
            rows.append((case.world_name, len(frame), inputs.grid, sim_s, prepare_s, outcome.wall_s))
            print(f"{case.world_name:<11} simulate {sim_s[0]:5.1f} + {sim_s[1]:5.1f} s ({len(frame)} readings a run), "
                  f"grid {inputs.grid.nx} x {inputs.grid.ny}, prepare {prepare_s:4.1f} s, "
                  f"sweep {outcome.wall_s:5.1f} s ({outcome.n_done} points)", flush=True)
    if args.profile:
        return
    sims = [s for row in rows for s in row[3]]
    sweeps = sum(row[5] for row in rows)
    cores = os.cpu_count() or 1
    print(f"one seed of {len(rows)} worlds: simulation {sum(sims):.0f} s one run after another "
          f"({max(sum(sims) / cores, max(sims)):.0f} s at best on {cores} cores, as the runner shares the runs out), "
          f"sweeps {sweeps:.0f} s; simulation is {sum(sims) / (sum(sims) + sweeps):.0%} of the serial total")
    n_seeds = len(study.seeds)
    print(f"the study ({len(study.cases())} cases) from these: about {n_seeds * (sum(sims) + sweeps):.0f} s with every "
          f"run simulated in turn, about {n_seeds * (max(sum(sims) / cores, max(sims)) + sweeps):.0f} s as run now "
          f"(issue 18's targets on 2 cores: 180 s, 240 s with the task-truth columns, which this sweep has)")


#: Where a case's sweep spends its time: phase -> the functions (file suffix, name) whose
#: cumulative time it is. The maps of logs a and b are one call site (``rule.build_many``).
PHASES = {
    "preparation": [("sweep/prepare.py", "prepare")],
    "maps a + b": [("fusion/bayes.py", "build_maps")],
    "paper measures": [("metrics/batched.py", name) for name in (
        "vsdns_pair_many", "derivative_noise_many", "map_agreement_many", "both_agreements_many",
        "mean_entropy_many", "map_score_many", "baron_correlation_many", "occupied_f1_many")]
    + [("fusion/bayes.py", "posteriors"), ("fusion/bayes.py", "part_posteriors")],
    "held-out halves": [("sweep/measures.py", "_halves_many")],
    "held-out log b": [("sweep/measures.py", "_heldout_many")],
    "localisation": [("sweep/measures.py", "_localisation_many")],
    "truth ranks": [("sweep/measures.py", "_truth_many")],
    "navigation": [("sweep/measures.py", "_navigation_many")],
    "thumbnails": [("render/thumbnails.py", "thumbnails")],
}


def profiled_sweep(config, out_dir: Path) -> dict[str, float]:
    """The sweep of ``config`` on one thread (joblib runs its tasks in this thread) under cProfile:
    seconds per phase of :data:`PHASES`, ``bookkeeping`` (the rest) and ``total``."""
    profiler = cProfile.Profile()
    profiler.enable()
    started = time.perf_counter()
    run_sweep(config, out_dir, jobs=1, backend="threads", progress=False)
    total = time.perf_counter() - started
    profiler.disable()
    stats = pstats.Stats(profiler).stats
    seconds = {}
    for phase, functions in PHASES.items():
        seconds[phase] = sum(ct for (path, _, name), (_, _, _, ct, _) in stats.items()
                             if any(path.endswith(suffix) and name == fn for suffix, fn in functions))
    seconds["bookkeeping"] = total - sum(seconds.values())
    seconds["total"] = total
    return seconds


def print_profile(world: str, sim_s: list[float], seconds: dict[str, float]) -> None:
    total = seconds["total"] + sum(sim_s)
    parts = [f"simulate {sim_s[0]:.1f} + {sim_s[1]:.1f} s ({sum(sim_s) / total:.0%})"]
    parts += [f"{phase} {value:.1f} s ({value / total:.0%})" for phase, value in seconds.items() if phase != "total"]
    print(f"{world}: case {total:.1f} s on one thread: " + ", ".join(parts), flush=True)


if __name__ == "__main__":
    main()
