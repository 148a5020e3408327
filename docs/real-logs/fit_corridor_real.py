"""Fit the echo model's wall material to the real Pioneer bag (issue 21).

Simulates configs/worlds/corridor-real.yaml along the bag's path (its drive up to the end
stand, bag_drive: the way home for the next pass is not in the bag) with the p3dx profile, with
the world's material ``real-wall`` replaced by each candidate of a grid of
(diffuse_db S_d, roughness_mm h, reflectivity R), and compares the per-sonar statistics
of the straight stretches (sonargrid_cli.analysis.stats, the same rule as
``sonargrid stats --straight``) with the bag's (short_corredor_fast.straight-set-aside-2465.csv
here: the bag's 2465 mm code readings left out; --raw compares with the bag as read).
Prints, per candidate, the largest no-echo residual (sim - real) and the largest relative
range-quantile residual ((sim - real) / real, quantiles 5/25/50/75/95 %), then the best
candidate's residual table and its parameters. The physics code is not touched: only
the material's parameters (sonar-physics.md section 4, W: R, h, S_d) change.

    python docs/real-logs/fit_corridor_real.py                 # the grid, seeds 1 2 3
    python docs/real-logs/fit_corridor_real.py --only -10 0.2 1.0 -15 --seeds 1 2 3 4 5 6 [--save-log run-1.sonarlog]
    python docs/real-logs/fit_corridor_real.py --world VARIANT.yaml --drive ITS-DRIVE.yaml --grid "diffuse_db=-10,-5;edge_db=-25,-15"
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from sonargrid_cli.analysis import stats as st
from sonargrid_cli.logs import load_robot
from sonargrid_cli.logs.sonarlog import SonarLog
from sonargrid_cli.formats.drive import drive_from_dict, load_drive
from sonargrid_cli.sim.experiment import simulate_run
from sonargrid_cli.formats.world import world_from_dict

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
WORLD = ROOT / "configs" / "worlds" / "corridor-real.yaml"
DRIVE = ROOT / "configs" / "drives" / "corridor-real.yaml"
TARGET = HERE / "short_corredor_fast.straight-set-aside-2465.csv"
TARGET_RAW = HERE / "short_corredor_fast.straight.csv"
MATERIAL = "real-wall"
NO_ECHO_TOL, QUANTILE_TOL = 0.05, 0.10  # the acceptance: within 0.05 and 10 %

# A coarse pass on the first world (S_d -25..0 dB in 5 dB steps, h 0.2/1/3 mm, E -25/-15 dB)
# found the residuals flat over S_d -15..-5 dB; on the second world (README) S_d -12.5..0 dB and
# E -25/-15 dB were flat between -12.5 and -5 dB again; this grid picks within that.
GRID = {
    "diffuse_db": [-20.0, -15.0, -10.0],
    "roughness_mm": [0.2, 1.0],
    "reflectivity": [1.0],
    "edge_db": [-25.0, -15.0],
}


def world_with(material: dict, world_path: Path = WORLD):
    data = yaml.safe_load(world_path.read_text())
    data["materials"][MATERIAL] = dict(material)
    return world_from_dict(data, world_path)


def bag_drive(drive_path: Path):
    """The drive's first pass up to its first ``pause_s`` segment: the bag's path (the bag ends
    standing). The way home after it (for the next pass) is not in the bag, and in later passes
    the simulated robot has drifted from the corridor's middle (open-loop odometry noise; the
    bag's robot was steered), so the fit simulates the bag's path once per seed."""
    data = yaml.safe_load(drive_path.read_text())
    segments = data["segments"]
    end = next((i for i, seg in enumerate(segments) if "pause_s" in seg), len(segments) - 1)
    return drive_from_dict({"start_pose": data["start_pose"], "segments": segments[:end + 1]}, drive_path)


def simulated_stats(material: dict, seeds, world_path: Path = WORLD, drive_path: Path = DRIVE,
                    save: Path | None = None) -> pd.DataFrame:
    """Per-sonar statistics of the straight stretches of the bag's path, one run per seed, pooled;
    ``save``: write the first seed's run there."""
    world, drive, robot = world_with(material, world_path), bag_drive(drive_path), load_robot("p3dx")
    frames, masks, header = [], [], None
    for seed in seeds:
        header, frame = simulate_run(world, drive, robot, seed=seed, run=1)
        log = SonarLog(None, header, frame)
        if save is not None and seed == seeds[0]:
            from sonargrid_cli.logs.sonarlog import write_log
            write_log(save, header, frame)
        frames.append(frame)
        masks.append(st.straight_mask(log))
    pooled = SonarLog(None, header, pd.concat(frames, ignore_index=True))
    return st.sonar_stats(pooled, np.concatenate(masks))


def residuals(sim: pd.DataFrame, real: pd.DataFrame) -> pd.DataFrame:
    """Per sonar: no-echo sim - real, and (sim - real) / real for every quantile."""
    out = pd.DataFrame(index=real.index)
    out["no_echo"] = sim["no_echo"] - real["no_echo"]
    for col in st.QUANTILE_COLUMNS:
        out[col] = (sim[col] - real[col]) / real[col]
    return out


def score(res: pd.DataFrame) -> tuple[float, float, float]:
    """(largest |no-echo residual|, largest |quantile residual|, a sum of squares in tolerances)."""
    ne = res["no_echo"].abs()
    q = res[list(st.QUANTILE_COLUMNS)].abs()
    ss = float(((ne / NO_ECHO_TOL) ** 2).sum() + ((q / QUANTILE_TOL) ** 2).to_numpy().sum())
    return float(ne.max()), float(q.to_numpy().max()), ss


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--only", type=float, nargs=4, metavar=("S_D", "H_MM", "R", "E"),
                        help="one candidate: diffuse_db, roughness_mm, reflectivity, edge_db")
    parser.add_argument("--raw", action="store_true", help="compare with the bag as read (2465 mm kept)")
    parser.add_argument("--save-log", type=Path, default=None,
                        help="with --only: write the first seed's readings on the bag's path to this sonarlog")
    parser.add_argument("--world", type=Path, default=WORLD, help="a variant of the world (default: corridor-real)")
    parser.add_argument("--drive", type=Path, default=DRIVE, help="its drive (default: corridor-real's)")
    parser.add_argument("--grid", type=str, default=None,
                        help="the grid as KEY=V1,V2;KEY=... (diffuse_db, roughness_mm, reflectivity, edge_db)")
    args = parser.parse_args(argv)
    real = pd.read_csv(TARGET_RAW if args.raw else TARGET, index_col="sonar")
    real_raw = pd.read_csv(TARGET_RAW, index_col="sonar")
    if args.only:
        candidates = [dict(diffuse_db=args.only[0], roughness_mm=args.only[1], reflectivity=args.only[2],
                           edge_db=args.only[3])]
    else:
        grid = dict(GRID)
        for item in (args.grid.split(";") if args.grid else []):
            k, _, v = item.partition("=")
            grid[k.strip()] = [float(x) for x in v.split(",")]
        keys = list(grid)
        candidates = [dict(zip(keys, values)) for values in itertools.product(*grid.values())]
    results = []
    print(f"{'S_d dB':>7} {'h mm':>5} {'R':>4} {'E dB':>5}  {'max|no-echo|':>12} {'max|q rel|':>10} {'sum sq':>8}  (s)")
    for material in candidates:
        started = time.perf_counter()
        sim = simulated_stats(material, args.seeds, args.world, args.drive, args.save_log if args.only else None)
        res = residuals(sim, real)
        ne, q, ss = score(res)
        results.append((ss, material, sim, res))
        print(f"{material['diffuse_db']:7.1f} {material['roughness_mm']:5.2f} {material['reflectivity']:4.2f}"
              f" {material['edge_db']:5.1f}"
              f"  {ne:12.3f} {q:10.3f} {ss:8.1f}  ({time.perf_counter() - started:.0f})", flush=True)
    ss, material, sim, res = min(results, key=lambda r: r[0])
    pd.set_option("display.width", 200)
    print(f"\nbest: {material} (seeds {args.seeds}); target {TARGET.name if not args.raw else TARGET_RAW.name}")
    table = pd.DataFrame({"mount_deg": real["mount_deg"], "no_echo_real": real["no_echo"],
                          "no_echo_sim": sim["no_echo"]})
    table = table.join(res.add_suffix("_res"))
    print(table.round(3).to_string())
    raw = residuals(sim, real_raw)
    ne, q, _ = score(raw)
    print(f"against the bag as read (2465 mm kept): max |no-echo| {ne:.3f}, max |q rel| {q:.3f}")
    print(raw.round(3).to_string())
    ok_ne = (res["no_echo"].abs() <= NO_ECHO_TOL)
    ok_q = (res[list(st.QUANTILE_COLUMNS)].abs() <= QUANTILE_TOL)
    print(f"within {NO_ECHO_TOL} no-echo: {int(ok_ne.sum())}/8 sonars; within {QUANTILE_TOL:.0%}: "
          f"{int(ok_q.to_numpy().sum())}/{ok_q.size} quantiles")
    return 0


if __name__ == "__main__":
    sys.exit(main())
