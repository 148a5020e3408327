"""Where a study case's time goes, per world: ``python benchmarks/bench_study.py [--seed 1]``.

For each world of the bundled study (configs/study.yaml) and one seed: simulating its two
runs (each timed alone, one core each), the sweep's preparation (logs, grid, both tables,
truth and its observable cells), and the sweep of the paper's 1440 points with the default
backend (2 worker threads), from the sweep's own clock. Then the study's whole cost as the
runner spends it: every case's runs simulated at once on the cores, then the sweeps in turn.
Prints the CPU first (benchmarks/machine.py).
"""

from __future__ import annotations

import argparse
import os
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
            started = time.perf_counter()
            inputs = prepare(config)
            prepare_s = time.perf_counter() - started
            outcome = run_sweep(config, case_dir / "sweep", progress=False)
            rows.append((case.world_name, len(frame), inputs.grid, sim_s, prepare_s, outcome.wall_s))
            print(f"{case.world_name:<11} simulate {sim_s[0]:5.1f} + {sim_s[1]:5.1f} s ({len(frame)} readings a run), "
                  f"grid {inputs.grid.nx} x {inputs.grid.ny}, prepare {prepare_s:4.1f} s, "
                  f"sweep {outcome.wall_s:5.1f} s ({outcome.n_done} points)", flush=True)
    sims = [s for row in rows for s in row[3]]
    sweeps = sum(row[5] for row in rows)
    cores = os.cpu_count() or 1
    print(f"one seed of {len(rows)} worlds: simulation {sum(sims):.0f} s one run after another "
          f"({max(sum(sims) / cores, max(sims)):.0f} s at best on {cores} cores, as the runner shares the runs out), "
          f"sweeps {sweeps:.0f} s; simulation is {sum(sims) / (sum(sims) + sweeps):.0%} of the serial total")
    n_seeds = len(study.seeds)
    print(f"the study ({len(study.cases())} cases) from these: about {n_seeds * (sum(sims) + sweeps):.0f} s with every "
          f"run simulated in turn, about {n_seeds * (max(sum(sims) / cores, max(sims)) + sweeps):.0f} s as run now")


if __name__ == "__main__":
    main()
