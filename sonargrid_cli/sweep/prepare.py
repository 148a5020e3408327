"""Everything a sweep computes once before its points: logs, grid, geometry tables, truth."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from ..geometry import GeometryTable, Grid, build_table, sensor_readings
from ..logs import SonarLog, read_log
from ..fusion import rules
from ..mapping import grid_for_logs, header_used_sonars, max_range_cells as log_max_range_cells, select_readings
from ..models import registry
from .config import SweepConfig
from .measures import save_measure_inputs
from .truth import observable_truth, truth_on_grid



@dataclass(frozen=True)
class SweepInputs:
    """The prepared inputs: logs, the shared grid, one table per log, the three-state truth (or None)."""

    logs: dict[str, SonarLog]
    grid: Grid
    tables: dict[str, GeometryTable]
    truth: np.ndarray | None
    points: pd.DataFrame
    max_range_cells: float
    labels: pd.DataFrame | None = None  # per point: model and fusion (rule label)


def load_logs(config: SweepConfig) -> dict[str, SonarLog]:
    """The sweep's logs, checked to be usable together: readings left, one frame, one range."""
    paths = {"a": config.logs.a} if config.logs.b is None else {"a": config.logs.a, "b": config.logs.b}
    logs = {}
    for key, path in paths.items():
        log = read_log(path)
        used = header_used_sonars(log) if config.sonars is None else None
        log = select_readings(log, config.sonars)  # default: the header's used_sonars
        if len(log) == 0:
            chosen = (f" of sonars {list(config.sonars)}" if config.sonars is not None
                      else "" if used is None else f" of the header's used_sonars {list(used)}")
            raise InputError(path, f"no readings{chosen} to map")
        logs[key] = log
    if "b" in logs:
        a, b = logs["a"].header, logs["b"].header
        if logs["a"].max_range_mm != logs["b"].max_range_mm:
            raise InputError(config.logs.b, f"max_range_mm {b['max_range_mm']} differs from log a's "
                             f"{a['max_range_mm']}: the two runs must come from the same sensor")
        if "start_pose" in a and "start_pose" in b and list(a["start_pose"]) != list(b["start_pose"]):
            raise InputError(config.logs.b, f"start_pose {b['start_pose']} differs from log a's {a['start_pose']}: "
                             "two-run agreement needs two runs from the same start")
    return logs


def sweep_grid(config: SweepConfig, logs: dict[str, SonarLog]) -> Grid:
    """One grid for all the sweep's logs, so maps of two runs compare cell for cell (as ``map``'s)."""
    spec = config.grid
    return grid_for_logs(logs.values(), spec.resolution, spec.size, spec.origin)


def table_extent(config: SweepConfig, points: pd.DataFrame) -> tuple[float, float]:
    """The widest cone and Region 1 over the sweep's points and rules: the table must serve them all."""
    labels = config.labels()
    cone, region1 = 0.0, 0.0
    for run in config.runs:
        rows = (labels["model"] == run.model) & (labels["fusion"] == run.fusion_label)
        columns = {n: points.loc[rows.to_numpy(), n].to_numpy(float) for n in registry.get(run.model).parameters}
        c, r = registry.get(run.model).extent(columns)
        rule = rules.get(run.fusion)
        cone = max(cone, float(np.max(c)), rule.extent[0])
        region1 = max(region1, float(np.max(r)), rule.extent[1])
    return cone, region1


def complete_points(config: SweepConfig, logs: dict[str, SonarLog], grid: Grid) -> tuple[pd.DataFrame, float]:
    """The points with what each model takes from the log and grid (max_range in cells, the
    resolution) filled in where the config left it: the same filling as ``mapping.model_for_log``."""
    points = config.points()
    max_range_cells = log_max_range_cells(logs["a"], grid.resolution)
    start = 0
    for run in config.runs:
        rows = points.index[start:start + len(run.points)]
        filled = registry.fill_log_facts(run.model, {n: 0.0 for n in run.parameter_names},
                                         max_range_cells, grid.resolution)
        entry = registry.get(run.model)
        taken = [name for name in entry.parameters if name not in run.parameter_names]
        for name in taken:
            if name not in points.columns:
                points[name] = np.nan
            points.loc[rows, name] = filled[name]
        for c in entry.constraints:  # a value from the log and grid (max_range in cells) obeys them too
            if set(c.names) & set(taken) and len(rows):
                ok = np.asarray(c.test({n: points.loc[rows, n].to_numpy(dtype=float) for n in c.names}), dtype=bool)
                if not ok.all():
                    shown = ", ".join(f"{n}={filled[n]:g}" for n in c.names if n in taken)
                    raise InputError(config.source, f"grid.resolution: {c.text} fails for {shown}, taken from "
                                     f"log a at {grid.resolution:g} m per cell: use a coarser resolution or set it")
        start += len(run.points)
    return points, max_range_cells


@dataclass(frozen=True)
class SweepFrame:
    """What every table of a sweep is built on: the logs, the grid, the points and the widest extent."""

    logs: dict[str, SonarLog]
    grid: Grid
    points: pd.DataFrame
    max_range_cells: float
    cone: float
    region1: float

    def table(self, key: str, policy: str) -> GeometryTable:
        """The geometry table of log ``key`` under the max-range ``policy``."""
        return build_table(sensor_readings(self.logs[key]), self.grid, self.cone, self.region1, policy)


def sweep_frame(config: SweepConfig) -> SweepFrame:
    """The logs, grid, points and table extent of a sweep, no table built yet (a report
    rebuilding maps needs log a's table alone)."""
    logs = load_logs(config)
    grid = sweep_grid(config, logs)
    points, max_range_cells = complete_points(config, logs, grid)
    return SweepFrame(logs, grid, points, max_range_cells, *table_extent(config, points))


def prepare(config: SweepConfig, table_dir: Path | None = None) -> SweepInputs:
    """Load, fit and build; with ``table_dir`` the tables are saved there for workers to memory-map."""
    frame = sweep_frame(config)
    logs, grid, points, max_range_cells, cone = frame.logs, frame.grid, frame.points, frame.max_range_cells, frame.cone

    def table_for(key: str) -> GeometryTable:
        table = frame.table(key, config.max_range_policy)
        if table_dir is not None:
            table.save(Path(table_dir) / key)
        return table

    def scored_truth() -> np.ndarray | None:  # scored where log a's sonars could have seen, in the widest cone
        if config.truth is None:
            return None
        return observable_truth(truth_on_grid(config.truth, logs["a"].header, grid, config.truth_pose), logs["a"],
                                grid, cone)

    # The table and visibility kernels release the GIL; the map kernels compile in the
    # workers meanwhile (``evaluate.warm_up``).
    with ThreadPoolExecutor(max_workers=len(logs) + 2) as pool:
        builds = [pool.submit(table_for, key) for key in logs]
        truth_future = pool.submit(scored_truth)
        # the measure families' inputs (held-out readings, log b in a's frame) beside the tables
        extra_future = pool.submit(save_measure_inputs, logs, grid, config.max_range_policy,
                                   config.metrics.measure_options(), table_dir)
        tables = dict(zip(logs, (b.result() for b in builds)))
        truth = truth_future.result()
        extra_future.result()
    empty = [key for key, table in tables.items() if table.n_rows == 0]
    if empty:  # every map would be unknown: 0 known cells is an error, not a success
        raise InputError(config.source, f"grid: the grid ({grid.nx} x {grid.ny} cells of {grid.resolution} m at "
                         f"({grid.x0:g}, {grid.y0:g})) holds none of log {empty[0]}'s readings; grid.origin is in "
                         "the logs' frame (the robot starts at (0, 0)): move it, or leave it out to fit the grid")
    return SweepInputs(logs, grid, tables, truth, points, max_range_cells, config.labels())
