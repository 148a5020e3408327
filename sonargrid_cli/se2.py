"""Planar poses (x, y, heading): the one check every pose from a user goes through."""

from __future__ import annotations

import math
import numbers

import numpy as np


def check_pose(value) -> tuple[float, float, float]:
    """``value`` as a pose ``(x_m, y_m, th_deg)`` of three finite numbers.

    Drive files, log headers, truth sidecars and CLI options all give poses; one check
    means a NaN, a string or a pair is refused the same way everywhere.

    Raises
    ------
    ValueError
        With the reason, for the caller to place (file, key or option).
    """
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise ValueError(f"expected [x_m, y_m, th_deg], three numbers (got {value!r})")
    pose = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, numbers.Real):
            raise ValueError(f"expected [x_m, y_m, th_deg], three numbers (got {value!r})")
        try:
            v = float(v)
        except OverflowError:
            v = math.inf
        if not math.isfinite(v):
            raise ValueError(f"expected [x_m, y_m, th_deg], three finite numbers (got {value!r})")
        pose.append(v)
    return tuple(pose)


# ---------------------------------------------------------------- composition (record's frame joins)

def wrap_deg(th_deg: float) -> float:
    """An angle in degrees brought into (-180, 180]; an angle already there is returned unchanged."""
    if -180.0 < th_deg <= 180.0:
        return th_deg
    th = math.fmod(th_deg, 360.0)
    if th <= -180.0:
        th += 360.0
    elif th > 180.0:
        th -= 360.0
    return th


def compose(a, b) -> tuple[float, float, float]:
    """The pose ``b``, given in the frame of pose ``a``, in ``a``'s parent frame (``a ⊕ b``).

    Parameters
    ----------
    a, b : (x, y, th_deg)
        Positions in one length unit (the result has the same), headings in degrees CCW.

    Returns
    -------
    (x, y, th_deg)
        ``x = ax + cos(ath) bx - sin(ath) by``, ``y = ay + sin(ath) bx + cos(ath) by``,
        ``th = ath + bth`` wrapped into (-180, 180].

    Notes
    -----
    ``record`` uses it to continue a log's frame when the robot's odometry starts again
    at 0 (a restart, or ``--append``): rows after the join are ``compose(last_pose, odometry)``.

    Examples
    --------
    >>> compose((1000.0, 0.0, 90.0), (100.0, 0.0, 0.0))
    (1000.0, 100.0, 90.0)
    """
    ax, ay, ath = (float(v) for v in a)
    bx, by, bth = (float(v) for v in b)
    r = math.radians(ath)
    c, s = math.cos(r), math.sin(r)
    return ax + c * bx - s * by, ay + s * bx + c * by, wrap_deg(ath + bth)


# ---------------------------------------------------------------- frames (scalars or NumPy arrays alike)

def wrap_deg_array(deg):
    """Angles in degrees into (-180, 180], elementwise (an array's version of :func:`wrap_deg`)."""
    deg = np.asarray(deg, dtype=float) % 360.0
    return np.where(deg > 180.0, deg - 360.0, deg)


def _cos_sin(th):
    """cos and sin of a scalar with ``math`` (as the scalar code always did), of an array with NumPy."""
    if np.ndim(th) == 0:
        return math.cos(th), math.sin(th)
    return np.cos(th), np.sin(th)


def in_frame(origin, x, y):
    """Points ``(x, y)`` of the parent frame, expressed in the frame of ``origin = (x0, y0, th0_rad)``."""
    x0, y0, th0 = origin
    c, s = _cos_sin(th0)
    dx, dy = x - x0, y - y0
    return c * dx + s * dy, -s * dx + c * dy


def out_of_frame(pose, x, y):
    """Points ``(x, y)`` given in the frame of ``pose = (px, py, th_rad)``, in the parent frame
    (``pose`` may hold arrays: one frame per point, as a reading's mount on its robot pose)."""
    px, py, th = pose
    c, s = _cos_sin(th)
    return px + c * x - s * y, py + s * x + c * y
