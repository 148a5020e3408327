"""Differential-drive kinematics with wheel errors: the true path and the odometry.

The wheel controllers hold the encoders near the commanded speeds (the heading loop
exactly, the speed with a small wander), and odometry integrates the encoders with
the nominal geometry; the floor sees each wheel's travel scaled by its small
circumference error, plus random slip, and a slightly different effective wheel base. Odometry therefore
drifts from the truth the way a real robot's does: systematically with the
calibration errors (the same robot in every run) and as a random walk with slip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..formats.drive import MAX_DRIVE_S, VelocityCommand


@dataclass(frozen=True)
class OdometryNoise:
    """Wheel-error magnitudes (engineering judgement for a calibrated AmigoBot)."""

    wheel_base_m: float = 0.24  # nominal distance between the wheels
    scale_sigma: float = 1e-4  # per-wheel circumference error, 1 sigma, fraction
    base_sigma: float = 3e-3  # effective wheel-base error, 1 sigma, fraction
    slip_m_per_sqrt_m: float = 5e-4  # random slip per wheel: std after 1 m of travel
    tracking_sigma_mm_s: float = 2.0  # wander of the speed about the command, 1 sigma
    tracking_tau_s: float = 0.5  # ... and its correlation time
    step_s: float = 0.01  # integration step

    def __post_init__(self):
        if self.wheel_base_m <= 0 or self.step_s <= 0:
            raise ValueError("wheel_base_m and step_s must be positive")
        if self.tracking_tau_s <= 0:
            raise ValueError("tracking_tau_s must be positive")
        if min(self.scale_sigma, self.base_sigma, self.slip_m_per_sqrt_m,
               self.tracking_sigma_mm_s) < 0:
            raise ValueError("odometry noise magnitudes must be >= 0")


@dataclass(frozen=True)
class Calibration:
    """The one robot's wheel errors: true travel per encoder travel, true base / nominal."""

    left_scale: float = 1.0
    right_scale: float = 1.0
    base_scale: float = 1.0


def draw_calibration(noise: OdometryNoise, rng: np.random.Generator) -> Calibration:
    """Draw a robot's systematic wheel errors."""
    left, right, base = rng.standard_normal(3)
    return Calibration(1 + noise.scale_sigma * left, 1 + noise.scale_sigma * right,
                       1 + noise.base_sigma * base)


def _integrate(dl, dr, base):
    """Poses (x, y, th) after each step of wheel travels ``dl``, ``dr`` (midpoint rule)."""
    ds = (dl + dr) / 2
    dth = (dr - dl) / base
    th = np.concatenate([[0.0], np.cumsum(dth)])
    mid = th[:-1] + dth / 2
    x = np.concatenate([[0.0], np.cumsum(ds * np.cos(mid))])
    y = np.concatenate([[0.0], np.cumsum(ds * np.sin(mid))])
    return x, y, th


def simulate_motion(
    commands: tuple[VelocityCommand, ...] | list[VelocityCommand],
    times_s: np.ndarray,
    noise: OdometryNoise,
    calibration: Calibration,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Odometry and true poses at ``times_s``, both in the start frame.

    Returns
    -------
    odometry, truth : (N, 3) arrays
        ``x_m, y_m, th_rad`` (th unwrapped), starting at (0, 0, 0).
    """
    ends = np.concatenate([[0.0], np.cumsum([c.duration_s for c in commands])])
    if not ends[-1] <= MAX_DRIVE_S:  # a drive file is refused sooner, naming its segment (formats.drive)
        raise ParameterError(f"the commands last {ends[-1]:.4g} s: more than {MAX_DRIVE_S:g} s, the longest drive")
    n = int(np.ceil(ends[-1] / noise.step_s - 1e-9)) if len(commands) else 0
    t_grid = np.arange(n + 1) * noise.step_s

    def step_mean(values):
        """Each step's time average of the piecewise-constant command ``values``.

        Commands rarely last whole steps (a goto's turn), so a step straddling two
        commands gets its share of each: the ideal path is then followed to O(step^2).
        """
        area = np.concatenate([[0.0], np.cumsum(np.asarray(values, dtype=float) * np.diff(ends))])
        return np.diff(np.interp(t_grid, ends, area)) / noise.step_s

    v = step_mean([c.v_mm_s for c in commands]) * 1e-3
    moving = v != 0
    a = math.exp(-noise.step_s / noise.tracking_tau_s)
    from scipy.signal import lfilter  # scipy.signal is slow to import: only here

    wander = lfilter([math.sqrt(1 - a * a) * noise.tracking_sigma_mm_s * 1e-3], [1, -a],
                     rng.standard_normal(n))
    v = np.where(moving, v + wander, 0.0)
    w = np.deg2rad(step_mean([c.w_deg_s for c in commands]))
    half = w * noise.wheel_base_m / 2
    enc_l, enc_r = (v - half) * noise.step_s, (v + half) * noise.step_s
    slip = noise.slip_m_per_sqrt_m * rng.standard_normal((2, n))
    true_l = enc_l * calibration.left_scale + slip[0] * np.sqrt(np.abs(enc_l))
    true_r = enc_r * calibration.right_scale + slip[1] * np.sqrt(np.abs(enc_r))
    out = []
    for dl, dr, base in ((enc_l, enc_r, noise.wheel_base_m),
                         (true_l, true_r, noise.wheel_base_m * calibration.base_scale)):
        x, y, th = _integrate(dl, dr, base)
        out.append(np.stack([np.interp(times_s, t_grid, c) for c in (x, y, th)], axis=1))
    return out[0], out[1]
