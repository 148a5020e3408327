"""The noise-free path of velocity commands: exact arcs, for waypoints and wall checks.

A command holds ``v`` and ``w`` for a time, so the ideal robot moves on a straight
line (``w = 0``), turns in place (``v = 0``) or follows a circular arc. These pure
functions give that ideal (true, before any wheel error) path in closed form; the
motion model (:mod:`.motion`) adds the wheel errors on top.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["advance", "sample_path"]


def advance(pose: tuple[float, float, float], v_m_s: float, w_rad_s: float,
            duration_s: float) -> tuple[float, float, float]:
    """The pose ``(x_m, y_m, th_rad)`` after holding ``(v, w)`` for ``duration_s`` from ``pose``."""
    x, y, th = pose
    th1 = th + w_rad_s * duration_s
    if abs(w_rad_s * duration_s) < 1e-12:
        return (x + v_m_s * duration_s * math.cos(th), y + v_m_s * duration_s * math.sin(th), th1)
    r = v_m_s / w_rad_s
    return (x + r * (math.sin(th1) - math.sin(th)), y - r * (math.cos(th1) - math.cos(th)), th1)


def sample_path(start_pose, commands, spacing_m: float = 0.005, step_rad: float = 0.01):
    """Points along the ideal path of ``commands`` from ``start_pose = (x_m, y_m, th_deg)``.

    Consecutive points of a command are at most ``spacing_m`` of travel apart (and, on an
    arc, ``step_rad`` of turn); each command contributes its start and end point.

    Returns
    -------
    t_s, x_m, y_m : (N,) arrays
        Time from the start and position, in the frame of ``start_pose``'s world.
    command : (N,) int array
        Index of the command each point belongs to.
    """
    if spacing_m <= 0 or step_rad <= 0:
        raise ValueError("spacing_m and step_rad must be positive")
    pose = (float(start_pose[0]), float(start_pose[1]), math.radians(start_pose[2]))
    t0 = 0.0
    parts = []
    for k, c in enumerate(commands):
        v, w, d = c.v_mm_s / 1000, math.radians(c.w_deg_s), c.duration_s
        n = 1 if v == 0 else max(1, math.ceil(abs(v) * d / spacing_m), math.ceil(abs(w) * d / step_rad))
        frac = np.linspace(0.0, 1.0, n + 1)
        th = pose[2] + w * d * frac
        if v == 0:
            x = np.full(n + 1, pose[0])
            y = np.full(n + 1, pose[1])
        elif abs(w * d) < 1e-12:
            x = pose[0] + v * d * frac * math.cos(pose[2])
            y = pose[1] + v * d * frac * math.sin(pose[2])
        else:
            r = v / w
            x = pose[0] + r * (np.sin(th) - math.sin(pose[2]))
            y = pose[1] - r * (np.cos(th) - math.cos(pose[2]))
        parts.append((t0 + d * frac, x, y, np.full(n + 1, k)))
        pose = advance(pose, v, w, d)
        t0 += d
    if not parts:
        raise ValueError("no commands: a path needs at least one")
    return tuple(np.concatenate(a) for a in zip(*parts))
