"""The bundled corridor world with its own materials and with configs/study-calibrated.yaml's,
against the real bag: per-sonar no-echo shares and median ranges on straight stretches.

Simulates configs/worlds/corridor.yaml with its drive and the p3dx profile (seed 1, one
run), once as it is and once with the calibrated study's materials (the study runner's own
merge, sonargrid_cli.study.runner.world_data), and prints both beside the bag's
(short_corredor_fast.straight.csv and ...straight-set-aside-2465.csv here).

    python docs/real-logs/compare_corridor.py
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from sonargrid_cli.analysis import stats as st
from sonargrid_cli.logs import load_robot
from sonargrid_cli.logs.sonarlog import SonarLog
from sonargrid_cli.formats.drive import load_drive
from sonargrid_cli.sim.experiment import simulate_run
from sonargrid_cli.formats.world import world_from_dict
from sonargrid_cli.study import load_study
from sonargrid_cli.study.runner import world_data

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def straight_stats(world_file: Path, materials: dict | None) -> pd.DataFrame:
    world = world_from_dict(world_data(world_file, materials))
    header, frame = simulate_run(world, load_drive(world.default_drive), load_robot("p3dx"), seed=1, run=1)
    log = SonarLog(None, header, frame)
    return st.sonar_stats(log, st.straight_mask(log))


def main() -> None:
    corridor = ROOT / "configs" / "worlds" / "corridor.yaml"
    calibrated = load_study(ROOT / "configs" / "study-calibrated.yaml").materials
    real = pd.read_csv(HERE / "short_corredor_fast.straight.csv", index_col="sonar")
    real_sa = pd.read_csv(HERE / "short_corredor_fast.straight-set-aside-2465.csv", index_col="sonar")
    plain, fitted = straight_stats(corridor, None), straight_stats(corridor, calibrated)
    table = pd.DataFrame({
        "mount_deg": real["mount_deg"],
        "real": real["no_echo"], "real_without_2465": real_sa["no_echo"],
        "corridor": plain["no_echo"], "corridor_calibrated": fitted["no_echo"],
        "q50_real_without_2465": real_sa["q50_mm"], "q50_corridor": plain["q50_mm"],
        "q50_corridor_calibrated": fitted["q50_mm"],
    })
    print("straight stretches: no-echo share and median echo range (mm) per sonar")
    print(table.round(3).to_string())


if __name__ == "__main__":
    main()
