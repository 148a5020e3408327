"""Drives must not pass through walls: the first place the ideal path touches one.

The check runs on the true path before any wheel error (:func:`.path.sample_path`),
so a drive is refused for what it asks, not for what the noise of one run does. The
robot is a disc of its profile's radius; every wall counts, sonar-visible or not.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..formats.drive import Drive
from ..formats.path import sample_path
from ..formats.world import World

__all__ = ["Contact", "check_clearance", "first_contact", "wall_distances"]

SPACING_M = 0.005  # path sampling: a contact is missed by at most half of this


@dataclass(frozen=True)
class Contact:
    """Where the robot's disc first reaches a wall."""

    command: int  # index into ``drive.commands``
    segment: int  # index into the drive file's ``segments``
    t_s: float
    x_m: float
    y_m: float
    distance_m: float  # from the robot's centre to the wall
    wall: int  # index into ``world.walls``


def wall_distances(px: np.ndarray, py: np.ndarray, world: World) -> np.ndarray:
    """(N, W) distances from the points to the wall segments."""
    a = np.array([w.start for w in world.walls], dtype=float)
    b = np.array([w.end for w in world.walls], dtype=float)
    ab = b - a
    p = np.stack([px, py], axis=1)[:, None, :]
    u = np.clip(((p - a) * ab).sum(axis=2) / (ab * ab).sum(axis=1), 0.0, 1.0)
    nearest = a + u[..., None] * ab
    return np.hypot(*(p - nearest).transpose(2, 0, 1))


def first_contact(world: World, drive: Drive, radius_m: float, chunk: int = 4096) -> Contact | None:
    """The first point of ``drive``'s ideal path closer than ``radius_m`` to a wall, or None."""
    if radius_m < 0:
        raise ValueError(f"radius_m must be >= 0, got {radius_m}")
    t, x, y, cmd = sample_path(drive.start_pose, drive.commands, SPACING_M)
    for lo in range(0, len(t), chunk):
        d = wall_distances(x[lo:lo + chunk], y[lo:lo + chunk], world)
        near = d.min(axis=1)
        hits = np.flatnonzero(near < radius_m)
        if hits.size:
            i = int(hits[0])
            k = int(cmd[lo + i])
            segment = drive.segment_of[k] if drive.segment_of else k
            return Contact(k, segment, float(t[lo + i]), float(x[lo + i]), float(y[lo + i]),
                           float(near[i]), int(np.argmin(d[i])))
    return None


def check_clearance(world: World, drive: Drive, radius_m: float) -> None:
    """Refuse (one-line :class:`InputError` at the drive segment) a drive that hits a wall."""
    hit = first_contact(world, drive, radius_m)
    if hit is None:
        return
    wall = world.walls[hit.wall]
    what = wall.source or f"wall {hit.wall}"
    where = f" of {world.path}" if world.path else ""
    key = ("start_pose",) if hit.t_s == 0 else ("segments", hit.segment)
    raise drive.error(key, f"the robot (radius {radius_m:.3f} m) would touch {what}{where}: "
                           f"its centre passes {hit.distance_m:.3f} m from it at "
                           f"(x, y) = ({hit.x_m:.2f}, {hit.y_m:.2f}) m, t = {hit.t_s:.1f} s")
