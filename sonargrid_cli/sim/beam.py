"""Beam pattern of the Polaroid 6500 transducer, tabulated once per parameter set.

A baffled circular piston has the far-field amplitude ``D(theta) = 2 J1(x) / x`` with
``x = k a sin(theta)``. The 16-cycle pulse is not a pure tone, so the power pattern is
averaged over ``f0 +- 5 %``; that fills the ideal nulls the way a real pulse does
(sonar-physics.md section 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.special import j1

FLOOR_DB = -200.0  # level given to directions behind the baffle and to exact nulls


def piston_amplitude(theta_rad: np.ndarray, ka: float) -> np.ndarray:
    """One-way amplitude ``2 J1(x)/x`` of a baffled piston; 0 at and behind 90 degrees."""
    theta = np.abs(np.asarray(theta_rad, dtype=float))
    x = ka * np.sin(theta)
    safe = np.where(np.abs(x) < 1e-9, 1.0, x)
    amp = np.where(np.abs(x) < 1e-9, 1.0, 2.0 * j1(safe) / safe)
    return np.where(theta < np.pi / 2, amp, 0.0)


@dataclass(frozen=True)
class BeamTable:
    """One-way beam level in dB, ``20 log10 D``, on a regular grid of off-axis angles.

    Look-ups interpolate linearly; two-way levels are the sum of the two one-way ones.
    """

    step_rad: float
    level_db: np.ndarray  # level_db[i] is the level at i * step_rad, 0 .. 90 degrees

    def one_way_db(self, theta_rad: np.ndarray) -> np.ndarray:
        """Level at the off-axis angles ``theta_rad`` (any sign, radians)."""
        theta = np.abs(np.asarray(theta_rad, dtype=float))
        pos = theta / self.step_rad
        i = np.minimum(pos.astype(np.int64), self.level_db.size - 2)
        frac = pos - i
        level = self.level_db[i] * (1.0 - frac) + self.level_db[i + 1] * frac
        return np.where(theta < np.pi / 2, level, FLOOR_DB)


@lru_cache(maxsize=8)
def beam_table(
    radius_mm: float = 19.2,
    frequency_hz: float = 49_400.0,
    sound_speed_m_s: float = 343.2,
    bandwidth_frac: float = 0.05,
    n_freq: int = 41,
    step_deg: float = 0.01,
) -> BeamTable:
    """Tabulate the frequency-averaged pattern ``sqrt(mean |D|^2)`` over ``f0 (1 +- bw)``.

    Parameters
    ----------
    radius_mm : float
        Piston radius ``a`` (19.2 mm for the 1.513-in Polaroid 6500).
    frequency_hz, sound_speed_m_s : float
        Centre frequency and speed of sound; ``k = 2 pi f / c``.
    bandwidth_frac : float
        Half-width of the averaged band as a fraction of ``f0`` (0 gives the ideal pattern).
    n_freq : int
        Frequencies sampled uniformly over the band.
    step_deg : float
        Angular step of the table.
    """
    if radius_mm <= 0 or frequency_hz <= 0 or sound_speed_m_s <= 0:
        raise ValueError("radius, frequency and sound speed must be positive")
    theta = np.deg2rad(np.arange(0.0, 90.0 + 2 * step_deg, step_deg))
    freqs = frequency_hz * np.linspace(1 - bandwidth_frac, 1 + bandwidth_frac, n_freq)
    ka = 2 * np.pi * freqs / sound_speed_m_s * radius_mm * 1e-3
    power = np.mean([piston_amplitude(theta, k) ** 2 for k in ka], axis=0)
    level = 10 * np.log10(np.maximum(power, 10 ** (FLOOR_DB / 10)))
    level[theta >= np.pi / 2] = FLOOR_DB
    return BeamTable(step_rad=float(np.deg2rad(step_deg)), level_db=level)
