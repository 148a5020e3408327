"""What every importer shares: the pose at a reading's time, the start frame, the log rows.

Pure functions over arrays; the importers read their sources and call these.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..se2 import in_frame, wrap_deg_array
from ..logs import COLUMNS

POSE_LOOKUPS = ("interpolate", "previous", "nearest")


def to_start_frame(poses: np.ndarray, origin) -> np.ndarray:
    """Poses ``(n, 3)`` of ``x, y, theta_rad`` re-expressed in the frame of ``origin``.

    Composes the inverse of ``origin`` with each pose, so ``origin`` itself becomes
    ``(0, 0, 0)``. Units of x and y are kept; theta is not wrapped.
    """
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise ValueError(f"poses must have shape (n, 3), got {poses.shape}")
    origin = tuple(float(v) for v in origin)
    x, y = in_frame(origin, poses[:, 0], poses[:, 1])
    return np.column_stack((x, y, poses[:, 2] - origin[2]))


def poses_at(t_pose: np.ndarray, poses: np.ndarray, t: np.ndarray, lookup: str = "interpolate") -> np.ndarray:
    """The pose ``(x, y, theta_rad)`` at each time ``t``, from poses sampled at ``t_pose``.

    Parameters
    ----------
    t_pose : ndarray, shape (n,)
        Non-decreasing pose times.
    poses : ndarray, shape (n, 3)
    t : ndarray, shape (m,)
    lookup : {'interpolate', 'previous', 'nearest'}
        Linear interpolation (theta along the shorter way, unwrapped), the nearest
        pose at or before ``t``, or the nearest pose in time (the earlier on a tie).
        After the last pose all give the last pose.

    Returns
    -------
    ndarray, shape (m, 3)
        NaN rows where ``t`` is before the first pose.
    """
    t_pose = np.asarray(t_pose, dtype=float)
    poses = np.asarray(poses, dtype=float)
    t = np.asarray(t, dtype=float)
    if t_pose.ndim != 1 or poses.shape != (len(t_pose), 3) or len(t_pose) == 0:
        raise ValueError(f"need t_pose (n,) and poses (n, 3) with n > 0, got {t_pose.shape} and {poses.shape}")
    if np.any(np.diff(t_pose) < 0):
        raise ValueError("t_pose must be non-decreasing")
    if lookup not in POSE_LOOKUPS:
        raise ValueError(f"lookup must be one of {', '.join(POSE_LOOKUPS)} (got {lookup!r})")
    theta = np.unwrap(poses[:, 2])
    if lookup == "interpolate":
        out = np.column_stack([np.interp(t, t_pose, col) for col in (poses[:, 0], poses[:, 1], theta)])
    else:
        index = np.clip(np.searchsorted(t_pose, t, side="right") - 1, 0, None)
        if lookup == "nearest":
            later = np.clip(index + 1, None, len(t_pose) - 1)
            index = np.where(t_pose[later] - t < t - t_pose[index], later, index)
        out = np.column_stack((poses[index, 0], poses[index, 1], theta[index]))
    out[t < t_pose[0]] = np.nan
    return out


def start_odometry(pose) -> list[float]:
    """A first pose (x_m, y_m, th_rad) as the header's ``start_odometry``: mm (0.1), mm, degrees (0.001)."""
    x, y, th = (float(v) for v in pose)
    return [round(x * 1000.0, 1), round(y * 1000.0, 1), round(math.degrees(th), 3)]


def log_rows(t_s: np.ndarray, poses_m: np.ndarray, sonar: np.ndarray, range_mm: np.ndarray,
             max_range_mm: float) -> pd.DataFrame:
    """Sonar-log rows from times (s), start-frame poses ``(n, 3)`` (m, m, rad), sonars and ranges (mm).

    Rounded as the log stores them (1 us, 0.1 mm, 0.001 deg, 1 mm); ranges at or
    beyond the maximum are the maximum, the log's "no echo".
    """
    frame = pd.DataFrame({
        "t_s": np.round(t_s, 6),
        "x_mm": np.round(poses_m[:, 0] * 1000.0, 1),
        "y_mm": np.round(poses_m[:, 1] * 1000.0, 1),
        "th_deg": wrap_deg_array(np.round(wrap_deg_array(np.degrees(poses_m[:, 2])), 3)),  # rounding can reach -180
        "sonar": np.asarray(sonar).astype(np.int64),
        "range_mm": np.minimum(np.round(range_mm), max_range_mm).astype(np.int64),
    }, columns=list(COLUMNS))
    return frame
