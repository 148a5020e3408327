"""Sensor poses: each reading's robot pose composed with its transducer's mount."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # annotations only: geometry's users (sweep workers) need not import the log reader (pandas)
    from ..logs import SonarLog


@dataclass(frozen=True)
class Readings:
    """Per reading: sensor position (m), acoustic-axis heading (rad), range (m), no-echo flag.

    ``cycle`` numbers the firing cycles (one turn of the sonar ring): readings of
    even and odd cycles make the two halves of a log that each see every transducer.
    """

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    range_m: np.ndarray
    no_echo: np.ndarray
    cycle: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.cycle is None:
            object.__setattr__(self, "cycle", np.arange(len(self.x), dtype=np.int64))

    def __len__(self) -> int:
        return len(self.x)

    def end_points(self) -> tuple[np.ndarray, np.ndarray]:
        return (self.x + self.range_m * np.cos(self.heading), self.y + self.range_m * np.sin(self.heading))


def _sensor_poses(log: SonarLog, x_col: str, y_col: str, th_col: str):
    """Sensor x, y (m) and acoustic-axis heading (rad) of every reading, from the given pose columns."""
    frame = log.frame
    sonar = frame["sonar"].to_numpy()
    mx, my, mh = (log.mounts[sonar, i] for i in range(3))
    th = np.deg2rad(frame[th_col].to_numpy())
    c, s = np.cos(th), np.sin(th)
    x = (frame[x_col].to_numpy() + c * mx - s * my) / 1000.0
    y = (frame[y_col].to_numpy() + s * mx + c * my) / 1000.0
    return x, y, th + np.deg2rad(mh)


def true_sensor_poses(log: SonarLog) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Where each transducer truly was and pointed: ``(x_m, y_m, heading_rad, from_truth)``.

    A simulated log carries the true poses (``true_*`` columns); a real one has only its
    odometry, which then stands in for the truth (``from_truth`` False: say so).
    """
    if log.has_truth:
        return (*_sensor_poses(log, "true_x_mm", "true_y_mm", "true_th_deg"), True)
    return (*_sensor_poses(log, "x_mm", "y_mm", "th_deg"), False)


def sensor_readings(log: SonarLog) -> Readings:
    """Where each transducer was and where it pointed when it fired, in the log's frame.

    A reading at or beyond the log's maximum range is flagged as no echo, and its
    range is the maximum range (it says nothing of what lies beyond).
    """
    frame = log.frame
    sonar = frame["sonar"].to_numpy()
    x, y, heading = _sensor_poses(log, "x_mm", "y_mm", "th_deg")
    range_mm = frame["range_mm"].to_numpy()
    no_echo = range_mm >= log.max_range_mm
    range_m = np.where(no_echo, log.max_range_mm, range_mm) / 1000.0
    ring = max(len(np.unique(sonar)), 1)  # transducers fire in turn: one cycle is one of each
    return Readings(x, y, heading, range_m, no_echo, np.arange(len(sonar), dtype=np.int64) // ring)
