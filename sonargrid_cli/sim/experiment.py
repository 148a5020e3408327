"""One simulated run of the paper's experiment: drive, fire the ring, log the readings."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ..geometry import Grid
from ..se2 import out_of_frame, wrap_deg_array
from ..logs.robots import RobotProfile, load_robot
from ..logs.sonarlog import new_header
from .clearance import check_clearance
from ..formats.drive import Drive, load_drive
from .motion import OdometryNoise, draw_calibration, simulate_motion
from .sonar import build_scene, fire_batch
from ..formats.sonar_params import SonarParams, params_with
from ..formats.world import World, load_world, rasterize, transform_world

COLUMNS = ["t_s", "x_mm", "y_mm", "th_deg", "sonar", "range_mm",
           "true_x_mm", "true_y_mm", "true_th_deg"]


def _wrap_deg(th_rad: np.ndarray) -> np.ndarray:
    """Radians to degrees in (-180, 180]."""
    return wrap_deg_array(np.degrees(th_rad))


def run_streams(seed: int, run: int) -> tuple[np.random.Generator, np.random.Generator,
                                              np.random.Generator]:
    """Random streams (calibration, motion, sonar) for ``run`` of experiment ``seed``.

    The calibration is the robot's, shared by every run of one seed; motion and sonar
    noise are independent per run.
    """
    calib = np.random.default_rng(np.random.SeedSequence([seed, 0]))
    motion, sonar = (np.random.default_rng(s)
                     for s in np.random.SeedSequence([seed, run]).spawn(2))
    return calib, motion, sonar


def simulate_run(
    world: World | str | Path,
    drive: Drive | str | Path,
    robot: RobotProfile | str | Path = "amigo-sh",
    seed: int = 1,
    run: int = 1,
    params: SonarParams | None = None,
    noise: OdometryNoise = OdometryNoise(),
) -> tuple[dict, pd.DataFrame]:
    """Simulate run number ``run`` (1, 2, ...) of ``drive`` through ``world``.

    A drive whose ideal path brings the robot's disc into a wall is refused
    (:func:`.clearance.check_clearance`). The robot fires ``used_sonars`` one at a time, one every ``sonar_cycle_ms``, from
    t = 0; each reading is taken at its firing-time true pose and logged with the
    odometry pose of that moment, both in the robot's start frame.

    Returns
    -------
    header : dict
        For the log writer: robot, sonar mounts, max range, seed, run, world path,
        ``start_pose`` (x_m, y_m, th_deg of the start frame in the world), ...
    frame : pandas.DataFrame
        Columns ``COLUMNS``, one row per reading.
    """
    world = world if isinstance(world, World) else load_world(world)
    drive = drive if isinstance(drive, Drive) else load_drive(drive)
    robot = robot if isinstance(robot, RobotProfile) else load_robot(robot)
    if run < 1:
        raise ValueError(f"run numbers start at 1, got {run}")
    check_clearance(world, drive, robot.radius_mm / 1000)
    base = params or SonarParams(r_max_m=robot.max_range_mm / 1000)
    params = params_with(world.sonar_overrides, base, source=world.path)
    calib_rng, motion_rng, sonar_rng = run_streams(seed, run)
    calibration = draw_calibration(noise, calib_rng)

    cycle = robot.sonar_cycle_ms / 1000
    n = int(math.floor(drive.duration_s / cycle + 1e-9))
    t = np.arange(n) * cycle
    used = np.asarray(robot.used_sonars)
    sonar = used[np.arange(n) % len(used)]
    odom, truth = simulate_motion(drive.commands, t, noise, calibration, motion_rng)

    x0, y0, th0 = drive.start_pose[0], drive.start_pose[1], math.radians(drive.start_pose[2])
    mounts = np.asarray(robot.sonars, dtype=float)[sonar]
    th_w = th0 + truth[:, 2]
    rx, ry = out_of_frame((x0, y0, th0), truth[:, 0], truth[:, 1])
    mx, my = mounts[:, 0] / 1000, mounts[:, 1] / 1000
    sensor = np.stack(out_of_frame((rx, ry, th_w), mx, my), axis=1)
    heading = th_w + np.deg2rad(mounts[:, 2])
    ranges = fire_batch(sensor, heading, build_scene(world), params, sonar_rng)

    frame = pd.DataFrame({
        "t_s": np.round(t, 3),
        "x_mm": np.round(odom[:, 0] * 1e3, 1),
        "y_mm": np.round(odom[:, 1] * 1e3, 1),
        "th_deg": np.round(_wrap_deg(odom[:, 2]), 3),
        "sonar": sonar.astype(np.int64),
        "range_mm": ranges.astype(np.int64),
        "true_x_mm": np.round(truth[:, 0] * 1e3, 1),
        "true_y_mm": np.round(truth[:, 1] * 1e3, 1),
        "true_th_deg": np.round(_wrap_deg(truth[:, 2]), 3),
    }, columns=COLUMNS)
    header = new_header(robot, "simulate", max_range_mm=params.r_max_m * 1000,
                        world=world.path or world.name, drive=drive.path or drive.name,
                        start_pose=[float(v) for v in drive.start_pose], seed=int(seed), run=int(run))
    return header, frame


def true_map(
    world: World,
    start_pose: tuple[float, float, float],
    resolution: float = 0.05,
    min_size_m: float = 10.0,
    margin_m: float = 0.5,
) -> tuple[np.ndarray, dict]:
    """The true occupancy grid in the log (start) frame, and its description.

    The grid covers the world's walls plus ``margin_m``, and at least ``min_size_m``
    square, centred on the walls; its origin is a whole number of cells.

    Returns
    -------
    grid : (ny, nx) uint8 array
        ``grid[iy, ix]``, 1 occupied.
    meta : dict
        ``resolution``, ``origin`` (x0, y0 of the lower-left corner, m), ``size``
        (nx, ny), ``frame`` and ``start_pose``, for ``truth.yaml``.
    """
    local = transform_world(world, start_pose)
    pts = np.array([p for w in local.walls for p in (w.start, w.end)])
    lo, hi = pts.min(axis=0) - margin_m, pts.max(axis=0) + margin_m
    span = np.maximum(hi - lo, min_size_m)
    centre = (lo + hi) / 2
    size = np.ceil(span / resolution).astype(int)
    origin = np.round((centre - size * resolution / 2) / resolution) * resolution
    Grid(resolution, int(size[0]), int(size[1]))  # refuses a grid too large to allocate, in one line
    grid = rasterize(local, resolution, tuple(origin), tuple(size))
    meta = {
        "resolution": float(resolution),
        "origin": [round(float(v), 6) for v in origin],
        "size": [int(v) for v in size],
        "frame": "start",
        "start_pose": [float(v) for v in start_pose],
        "index": "grid[iy, ix]; cell centre x0 + (ix + 0.5) * resolution",
        "values": "1 occupied, 0 free",
    }
    return grid, meta
