"""Benchmark the task-truth measures on the bundled paper room; prints its figures.

    python benchmarks/bench_task_truth.py [--config configs/paper.yaml] [--every 6] [--skip-full]

Maps of log a for every ``--every``-th point of the sweep (240 of the 1440 by default),
log b's readings and true poses. Figures: the CPU (``/proc/cpuinfo`` model name, avx512f),
log b's readings and echoes; for :func:`localisation_scores` with the default
(subsampled) options and with :meth:`LocalisationOptions.full`, the CPU ms per map (process
time, so other processes on a shared machine do not count) and the wall time, the cost of
1440 maps on 2 cores, and Spearman's rank correlation of the two over the maps per column
(and of the default options against themselves under another seed: the noise floor);
for :func:`navigation_scores`, the same costs, and the cost of one map's searches with
``scipy.sparse.csgraph.dijkstra`` (graph built per map) for comparison.

Figures of 2026-12-18 (AMD EPYC, avx512f absent, 2 cores shared with other jobs: load
average about 7, so the CPU times are pessimistic), 240 maps, log b of 7500 readings (4613
echoes, 300 s):

- localisation, defaults: 12.9 ms CPU per map (tracking 7.8, global 5.1); 1440 maps on
  2 cores 9.3 s (tracking alone 5.6 s);
- localisation, full: 208 ms CPU per map; 1440 maps on 2 cores 150 s;
- Spearman default vs full: loc_rms_mm 0.986, loc_p95_mm 0.958, loc_heading_deg 0.995,
  loc_lost 0.999, loc_global_converge_s 0.49 (default vs default with seed 1: 0.971,
  0.904, 0.989, 0.999, 0.06);
- navigation: 8.0 ms CPU per map (both variants, 10 searches each); 1440 maps on 2 cores
  5.8 s; scipy's csgraph: 24 ms per map and variant.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from scipy.sparse import coo_matrix  # noqa: E402
from scipy.sparse.csgraph import dijkstra as csgraph_dijkstra  # noqa: E402
from scipy.stats import spearmanr  # noqa: E402

from sonargrid_cli.maps import build_maps  # noqa: E402
from sonargrid_cli.metrics import split_truth  # noqa: E402
from sonargrid_cli.metrics.localisation import (  # noqa: E402
    LOCALISATION_COLUMNS,
    LocalisationOptions,
    localisation_scores,
)
from sonargrid_cli.metrics.navigation import (  # noqa: E402
    NAVIGATION_COLUMNS,
    NavigationOptions,
    draw_pairs,
    footprint_offsets,
    inflate,
    navigation_scores,
)
from sonargrid_cli.models import make_model  # noqa: E402
from sonargrid_cli.sweep import load_config  # noqa: E402
from sonargrid_cli.sweep.prepare import prepare  # noqa: E402

from machine import cpu_description  # noqa: E402

SWEEP_MAPS = 1440
CORES = 2


def timed(function, *args, **kwargs):
    """(result, CPU ms, wall ms) of one call."""
    cpu, wall = time.process_time(), time.perf_counter()
    result = function(*args, **kwargs)
    return result, (time.process_time() - cpu) * 1000.0, (time.perf_counter() - wall) * 1000.0


def paper_maps(config_path: Path, every: int):
    config = load_config(config_path)
    inputs = prepare(config)
    points = inputs.points.iloc[::every]
    models = [make_model("proposed", **{name: float(v) for name, v in row.items() if v == v})
              for _, row in points.iterrows()]
    stacks = [build_maps(inputs.tables["a"], models[i:i + 16], 1, False).posteriors()
              for i in range(0, len(models), 16)]
    return inputs, np.concatenate(stacks)


def cost_line(name: str, cpu_ms: float, wall_ms: float, n_maps: int) -> str:
    per_map = cpu_ms / n_maps
    return (f"{name}: {per_map:.2f} ms CPU per map ({wall_ms / n_maps:.2f} ms wall); 1440 maps on {CORES} cores: "
            f"{per_map * SWEEP_MAPS / CORES / 1000.0:.1f} s")


def csgraph_cost_ms(free: np.ndarray, starts: np.ndarray) -> float:
    """CPU ms of one map's searches with scipy: the 8-connected graph of ``free`` built, then Dijkstra
    from the starts."""
    cpu = time.process_time()
    ny, nx = free.shape
    index = np.arange(ny * nx).reshape(ny, nx)
    rows, cols, weights = [], [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        ys, xs = slice(max(0, -dy), ny - max(0, dy)), slice(max(0, -dx), nx - max(0, dx))
        a = index[ys, xs]
        b = index[ys.start + dy:ys.stop + dy, xs.start + dx:xs.stop + dx]
        keep = free.flat[a.ravel()] & free.flat[b.ravel()]
        rows.append(a.ravel()[keep])
        cols.append(b.ravel()[keep])
        weights.append(np.full(keep.sum(), math.sqrt(2.0) if dy and dx else 1.0))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(ny * nx, ny * nx)).tocsr()
    csgraph_dijkstra(graph, directed=False, indices=starts, return_predecessors=True)
    return (time.process_time() - cpu) * 1000.0


def describe(scores: dict) -> None:
    for column in LOCALISATION_COLUMNS:
        values = scores[column]
        never = f", inf (never found) in {np.isinf(values).mean():.0%}" if np.isinf(values).any() else ""
        print(f"  {column}: median {np.median(values):.3g}, range {values.min():.3g}..{values.max():.3g}{never}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "paper.yaml")
    parser.add_argument("--every", type=int, default=6, help="maps of every n-th sweep point (default 6: 240 maps)")
    parser.add_argument("--skip-full", action="store_true", help="no full (unsubsampled) localisation")
    args = parser.parse_args()

    print(f"CPU: {cpu_description()}")
    inputs, maps = paper_maps(args.config, args.every)
    n_maps = len(maps)
    log = inputs.logs["b"]
    frame = log.frame
    echoes = int((frame["range_mm"] < log.max_range_mm).sum())
    print(f"maps: {n_maps} of log a ({inputs.grid.nx} x {inputs.grid.ny} cells of {inputs.grid.resolution} m); "
          f"log b: {len(frame)} readings ({echoes} echoes, {frame['t_s'].iloc[-1]:.0f} s)")

    # ------------------------------------------------------------------ localisation
    loc_args = (inputs.grid, frame[["x_mm", "y_mm", "th_deg"]].to_numpy(),
                frame[["true_x_mm", "true_y_mm", "true_th_deg"]].to_numpy(), frame["sonar"].to_numpy(),
                frame["range_mm"].to_numpy(), log.mounts, log.max_range_mm)
    default = LocalisationOptions()
    full = LocalisationOptions.full()
    localisation_scores(maps[:1], *loc_args, default.replace(global_particles=1, runs=1))  # compile or load
    print(f"localisation, default: {default}")
    scores, cpu_ms, wall_ms = timed(localisation_scores, maps, *loc_args, default)
    print("  " + cost_line("default (subsampled)", cpu_ms, wall_ms, n_maps))
    _, cpu_ms, wall_ms = timed(localisation_scores, maps, *loc_args, default.replace(global_particles=0))
    print("  " + cost_line("  of which tracking", cpu_ms, wall_ms, n_maps))
    other_seed, _, _ = timed(localisation_scores, maps, *loc_args, default.replace(seed=1))
    describe(scores)
    if not args.skip_full:
        print(f"localisation, full: {full}")
        reference, cpu_ms, wall_ms = timed(localisation_scores, maps, *loc_args, full)
        print("  " + cost_line("full", cpu_ms, wall_ms, n_maps))
        describe(reference)
        print(f"  Spearman over {n_maps} maps, default vs full | default vs default with seed 1 (another "
              "degradation, other particle noise):")
        for column in LOCALISATION_COLUMNS[:4] + LOCALISATION_COLUMNS[5:]:
            against_full = spearmanr(scores[column], reference[column])[0]
            against_seed = spearmanr(scores[column], other_seed[column])[0]
            print(f"    {column}: {against_full:.3f} | {against_seed:.3f}")

    # ------------------------------------------------------------------ navigation
    occupied, observable = split_truth(inputs.truth)
    options = NavigationOptions()
    resolution = inputs.grid.resolution
    navigation_scores(maps[:1], occupied, observable, resolution, options)  # compile or load
    nav, cpu_ms, wall_ms = timed(navigation_scores, maps, occupied, observable, resolution, options)
    print(f"navigation: {options}")
    print("  " + cost_line("compiled Dijkstra", cpu_ms, wall_ms, n_maps))
    stencil = footprint_offsets(options.robot_radius_mm, resolution)
    truth_blocked = inflate(occupied | ~observable, stencil)
    starts, goals = draw_pairs(~truth_blocked, resolution, options)
    free = ~inflate(maps[0] > options.threshold, stencil)
    scipy_ms = csgraph_cost_ms(free, starts)
    print(f"  scipy.sparse.csgraph.dijkstra, one map's graph and {len(starts)} searches, one variant: "
          f"{scipy_ms:.2f} ms "
          f"CPU (x2 variants: {2 * scipy_ms:.1f} ms per map)")
    for column in NAVIGATION_COLUMNS:
        values = nav[column]
        print(f"  {column}: median {np.nanmedian(values):.3g}, range {np.nanmin(values):.3g}..{np.nanmax(values):.3g}")


if __name__ == "__main__":
    main()
