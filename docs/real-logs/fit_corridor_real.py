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

The same readings on both sides: the bag's 2465 mm code comes in runs at fixed places (its
sonar 4 reads it in every cloud of the 4 s standing at the start, 0.2-1.5 m, 5-7 m and 17-19 m
along the path), so the target's shares are over the bag's places without the code. The
simulated readings taken where the bag's reading of the same sonar is the code are set aside
too (matched_codes: a simulated reading's place on the bag's path by the distance travelled
between the drive's waypoints, the bag's odometry one a second; the bag's code runs per sonar,
short_corredor_fast.code-2465-runs.csv, from --code-runs short.sonarlog). --unmatched keeps
every simulated reading (the measure before).

    python docs/real-logs/fit_corridor_real.py                 # the grid, seeds 1 2 3
    python docs/real-logs/fit_corridor_real.py --only -10 0.2 1.0 -15 --seeds 1 2 3 4 5 6 [--save-log run-1.sonarlog]
    python docs/real-logs/fit_corridor_real.py --world VARIANT.yaml --drive ITS-DRIVE.yaml --grid "diffuse_db=-10,-5;edge_db=-25,-15"
    python docs/real-logs/fit_corridor_real.py --code-runs short.sonarlog   # rewrite CODE_RUNS from the bag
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
CODE_RUNS = HERE / "short_corredor_fast.code-2465-runs.csv"  # sonar, t0_s, t1_s: the bag reads the code from t0 to t1
CODE_MM = 2465.0
BAG_END_S = 65.553  # the bag's last cloud (its end stand: the drive's last pause ends there)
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


def _make():
    import importlib.util
    spec = importlib.util.spec_from_file_location("make_corridor_real", HERE / "make_corridor_real.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def code_runs(bag: SonarLog) -> pd.DataFrame:
    """The bag's runs of the code per sonar: from the first cloud of a run of CODE_MM readings to the
    next reading of that sonar (the last cloud's time for a run that ends the bag)."""
    rows = []
    for sonar, g in bag.frame.groupby("sonar"):
        t, coded = g["t_s"].to_numpy(), (g["range_mm"] == CODE_MM).to_numpy()
        i = 0
        while i < len(t):
            if coded[i]:
                j = i
                while j + 1 < len(t) and coded[j + 1]:
                    j += 1
                rows.append((int(sonar), round(float(t[i]), 3), round(float(t[j + 1] if j + 1 < len(t) else t[j]), 3)))
                i = j + 1
            else:
                i += 1
    return pd.DataFrame(rows, columns=["sonar", "t0_s", "t1_s"])


def bag_times(frame: pd.DataFrame) -> np.ndarray:
    """For each simulated reading of the bag's path, the bag's time at the same place: the distance the
    simulated robot has travelled, mapped piecewise linearly between its passages of the drive's
    waypoints, which are the bag's odometry at t = 5, 6, ... 30 and 37, 38, ... 58 s; the standing at
    the start by time (both stand 4 s), the end stand by time back from the bag's end."""
    make = _make()
    x, y = frame["true_x_mm"].to_numpy() / 1000, frame["true_y_mm"].to_numpy() / 1000
    t = frame["t_s"].to_numpy()
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    back = make.way_back(make.JUNCTION_TURN_DEG)
    times = [5 + k for k in range(len(make.ODOMETRY))] + [37 + k for k in range(len(back))]
    at_s, at_t, after = [0.0], [4.0], 0.0
    for tk, (px, py) in zip(times, list(make.ODOMETRY) + list(back)):
        i = int(np.argmin(np.hypot(x - px, y - py) + (t < after) * 1e3))  # its passage after the one before
        after = t[i]
        if travelled[i] > at_s[-1] + 1e-6:
            at_s.append(float(travelled[i]))
            at_t.append(float(tk))
    out = np.interp(travelled, at_s, at_t)
    end = travelled >= travelled[-1] - 1e-3
    out[end] = BAG_END_S - (t[-1] - t[end])
    standing = travelled < 1e-6  # not yet moved (before the end stand: a run that never moves stands at the start)
    out[standing] = np.minimum(t[standing], 4.0)
    return out


def matched_codes(frame: pd.DataFrame, runs: pd.DataFrame) -> np.ndarray:
    """True for the simulated readings taken where the bag's reading of the same sonar is the code."""
    tb = bag_times(frame)
    sonar = frame["sonar"].to_numpy()
    coded = np.zeros(len(frame), dtype=bool)
    for r in runs.itertuples():
        coded |= (sonar == r.sonar) & (tb >= r.t0_s) & (tb < r.t1_s)
    return coded


def simulated_stats(material: dict, seeds, world_path: Path = WORLD, drive_path: Path = DRIVE,
                    save: Path | None = None, runs: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per-sonar statistics of the straight stretches of the bag's path, one run per seed, pooled;
    ``runs``: the bag's code runs, whose places are set aside in the simulated runs too (None: keep
    every reading); ``save``: write the first seed's run there."""
    world, drive, robot = world_with(material, world_path), bag_drive(drive_path), load_robot("p3dx")
    frames, masks, kept, header = [], [], [], None
    for seed in seeds:
        header, frame = simulate_run(world, drive, robot, seed=seed, run=1)
        log = SonarLog(None, header, frame)
        if save is not None and seed == seeds[0]:
            from sonargrid_cli.logs.sonarlog import write_log
            write_log(save, header, frame)
        frames.append(frame)
        mask = st.straight_mask(log)
        masks.append(mask)
        kept.append(mask & ~matched_codes(frame, runs) if runs is not None else mask)
    pooled = SonarLog(None, header, pd.concat(frames, ignore_index=True))
    matched = st.sonar_stats(pooled, np.concatenate(kept))
    matched.attrs["every_reading"] = st.sonar_stats(pooled, np.concatenate(masks)) if runs is not None else matched
    return matched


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
    parser.add_argument("--unmatched", action="store_true",
                        help="keep the simulated readings where the bag's are the code (the measure before)")
    parser.add_argument("--code-runs", type=Path, metavar="LOG", default=None,
                        help="write CODE_RUNS from the bag's sonarlog and stop")
    args = parser.parse_args(argv)
    if args.code_runs:
        from sonargrid_cli.logs.sonarlog import read_log
        table = code_runs(read_log(args.code_runs))
        CODE_RUNS.write_text("# the bag's runs of 2465 mm readings per sonar (fit_corridor_real.py --code-runs): "
                             "t0_s first cloud of a run, t1_s the next reading\n" + table.to_csv(index=False))
        print(f"wrote {CODE_RUNS} ({len(table)} runs)")
        return 0
    runs = None if (args.unmatched or args.raw) else pd.read_csv(CODE_RUNS, comment="#")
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
        sim = simulated_stats(material, args.seeds, args.world, args.drive, args.save_log if args.only else None, runs)
        res = residuals(sim, real)
        ne, q, ss = score(res)
        results.append((ss, material, sim, res))
        print(f"{material['diffuse_db']:7.1f} {material['roughness_mm']:5.2f} {material['reflectivity']:4.2f}"
              f" {material['edge_db']:5.1f}"
              f"  {ne:12.3f} {q:10.3f} {ss:8.1f}  ({time.perf_counter() - started:.0f})", flush=True)
    ss, material, sim, res = min(results, key=lambda r: r[0])
    pd.set_option("display.width", 200)
    print(f"\nbest: {material} (seeds {args.seeds}); target {TARGET.name if not args.raw else TARGET_RAW.name}; "
          + ("simulated readings where the bag's are the code set aside too" if runs is not None
             else "every simulated reading kept"))
    table = pd.DataFrame({"mount_deg": real["mount_deg"], "no_echo_real": real["no_echo"],
                          "no_echo_sim": sim["no_echo"]})
    table = table.join(res.add_suffix("_res"))
    print(table.round(3).to_string())
    raw = residuals(sim.attrs.get("every_reading", sim), real_raw)
    ne, q, _ = score(raw)
    print(f"against the bag as read (2465 mm kept; every simulated reading): max |no-echo| {ne:.3f}, max |q rel| {q:.3f}")
    print(raw.round(3).to_string())
    if runs is not None:
        every = residuals(sim.attrs["every_reading"], real)
        print("with every simulated reading kept (the measure before, --unmatched): no-echo sim "
              + " ".join(f"{v:.3f}" for v in sim.attrs["every_reading"]["no_echo"])
              + f"; within {NO_ECHO_TOL}: {int((every['no_echo'].abs() <= NO_ECHO_TOL).sum())}/8, within "
              f"{QUANTILE_TOL:.0%}: {int((every[list(st.QUANTILE_COLUMNS)].abs() <= QUANTILE_TOL).to_numpy().sum())}/40")
    ok_ne = (res["no_echo"].abs() <= NO_ECHO_TOL)
    ok_q = (res[list(st.QUANTILE_COLUMNS)].abs() <= QUANTILE_TOL)
    print(f"within {NO_ECHO_TOL} no-echo: {int(ok_ne.sum())}/8 sonars; within {QUANTILE_TOL:.0%}: "
          f"{int(ok_q.to_numpy().sum())}/{ok_q.size} quantiles")
    return 0


if __name__ == "__main__":
    sys.exit(main())
