"""Time one 5-minute simulated run of the paper room (``python benchmarks/bench_simulate.py``)."""

from __future__ import annotations

import time

from sonargrid_cli.logs import load_robot
from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.formats.drive import load_drive
from sonargrid_cli.sim.experiment import simulate_run
from sonargrid_cli.formats.world import load_world
from machine import print_machine  # noqa: E402  (benchmarks/machine.py)



def main() -> None:
    print_machine()
    world = load_world(CONFIGS_DIR / "worlds" / "paper-room.yaml")
    drive = load_drive(CONFIGS_DIR / "drives" / "uturn.yaml")
    robot = load_robot("amigo-sh")
    best = float("inf")
    for _ in range(3):
        started = time.perf_counter()
        _, frame = simulate_run(world, drive, robot, seed=1, run=1)
        best = min(best, time.perf_counter() - started)
    print(f"paper-room, {drive.duration_s:.0f} s drive: {len(frame)} readings "
          f"in {best:.2f} s (best of 3), {len(frame) / best:.0f} readings/s")


if __name__ == "__main__":
    main()
