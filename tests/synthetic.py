"""Small synthetic logs for tests: a rectangular room, axis-ray ranges, no sonar physics."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from sonargrid_cli.logs import write_log

MOUNTS = [[70, 100, 90], [125, 75, 41], [144, 30, 15], [144, -30, -15], [120, -75, -41], [70, -100, -90]]
ROOM = (-1.0, 3.0, -1.5, 1.5)  # x_min, x_max, y_min, y_max in metres, in the start frame


def axis_range_mm(x, y, heading, room=ROOM, max_mm=5000.0):
    """Distance along the ray to the room's walls, mm (capped at max range)."""
    x_min, x_max, y_min, y_max = room
    c, s = math.cos(heading), math.sin(heading)
    ts = []
    if c > 1e-12:
        ts.append((x_max - x) / c)
    if c < -1e-12:
        ts.append((x_min - x) / c)
    if s > 1e-12:
        ts.append((y_max - y) / s)
    if s < -1e-12:
        ts.append((y_min - y) / s)
    return min(min(ts) * 1000.0, max_mm)


def room_log(path, n_steps=60, seed=0, noise_mm=5.0, true_poses=False):
    """The robot drives along x from 0 to 2 m, firing six sonars in turn; with ``true_poses`` the
    log also holds them (a simulated log's columns; the odometry is exact here)."""
    rng = np.random.default_rng(seed)
    rows = []
    for k in range(n_steps):
        sonar = k % len(MOUNTS)
        x_mm = 2000.0 * k / n_steps
        mx, my, mh = MOUNTS[sonar]
        heading = math.radians(mh)
        r = axis_range_mm((x_mm + mx) / 1000.0, my / 1000.0, heading)
        r = min(5000.0, round(r + rng.normal(0, noise_mm)))
        rows.append((0.04 * (k + 1), x_mm, 0.0, 0.0, sonar, r))
    frame = pd.DataFrame(rows, columns=["t_s", "x_mm", "y_mm", "th_deg", "sonar", "range_mm"])
    if true_poses:
        frame = frame.assign(true_x_mm=frame["x_mm"], true_y_mm=frame["y_mm"], true_th_deg=frame["th_deg"])
    header = {"sonargrid-log": 1, "robot": "amigo-sh", "sonars": MOUNTS, "max_range_mm": 5000,
              "source": "tests.synthetic", "start_pose": [0.0, 0.0, 0.0]}
    write_log(path, header, frame)
    return path


ROOM_WORLD = """name: synthetic-room
walls:
  - {points: [[-1.0, -1.5], [3.0, -1.5], [3.0, 1.5], [-1.0, 1.5], [-1.0, -1.5]]}
"""
