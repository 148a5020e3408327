"""The echo model's constants (sonar-physics.md section 4) and a world's overrides of them.

Part of the world format (a world's ``sonar:`` mapping overrides these fields), so it is
checked where worlds are read, without the simulator (``sim/sonar.py``) that uses them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ..errors import InputError, ParameterError


@dataclass(frozen=True)
class SonarParams:
    """Every constant of the echo model, with the defaults of sonar-physics.md section 4.

    EJ marks engineering judgement. A world file's ``sonar:`` mapping overrides fields.
    """

    transducer_radius_mm: float = 19.2  # a, 1.513-in Polaroid 6500 [S3]
    frequency_hz: float = 49_400.0  # f0 [S2]
    pulse_cycles: int = 16  # pulse length T_p = cycles / f0
    bandwidth_frac: float = 0.05  # beam averaged over f0 +- 5 % (EJ)
    temperature_c: float = 20.0  # air; sets the true speed of sound
    assumed_speed_m_s: float = 343.0  # what the firmware converts time of flight with
    absorption_db_m: float = 1.64  # alpha, 20 C 50 % RH [S5]
    m0_db: float = 40.0  # receiver margin of a head-on plane at 1 m (EJ)
    sigma_a_db: float = 2.0  # ping-to-ping fluctuation of the margin (EJ)
    r_min_m: float = 0.15  # closer echoes are skipped [S2]
    r_max_m: float = 5.0  # listening window; no echo reads exactly this [S10, S11]
    range_sigma_mm: float = 2.0  # constant part of the range noise (EJ)
    range_sigma_frac: float = 0.002  # proportional part of the range noise (EJ)
    quantum_mm: float = 1.0  # readings in whole mm [S11]
    p_outlier: float = 0.005  # i.i.d. outliers, uniform over [r_min, r_max] (EJ)
    multipath_order: int = 3  # 1: none, 2: A-B, 3: A-B and A-B-A
    vertex_images: bool = True  # one-bounce wall images of corners and edges
    corner_full_deg: float = 40.0  # corner at full strength for |gamma| below this (EJ)
    corner_cutoff_deg: float = 45.0  # ... and gone at this bisector offset (EJ)
    fan_half_deg: float = 60.0  # diffuse ray fan half-width
    fan_step_deg: float = 0.5  # diffuse ray spacing
    prune_sigmas: float = 5.0  # candidates this far below threshold are dropped early

    def __post_init__(self):
        positive = ("transducer_radius_mm", "frequency_hz", "pulse_cycles", "r_min_m",
                    "r_max_m", "quantum_mm", "fan_step_deg", "assumed_speed_m_s")
        for name in positive:
            if not getattr(self, name) > 0:
                raise ParameterError(f"sonar parameter {name} must be > 0, got {getattr(self, name)}")
        for name in ("sigma_a_db", "range_sigma_mm", "range_sigma_frac", "absorption_db_m",
                     "bandwidth_frac", "prune_sigmas"):
            if getattr(self, name) < 0:
                raise ParameterError(f"sonar parameter {name} must be >= 0, got {getattr(self, name)}")
        if not self.r_min_m < self.r_max_m:
            raise ParameterError("sonar parameter r_min_m must be below r_max_m")
        if not 0 <= self.p_outlier <= 1:
            raise ParameterError(f"sonar parameter p_outlier must be in [0, 1], got {self.p_outlier}")
        if self.multipath_order not in (1, 2, 3):
            raise ParameterError("sonar parameter multipath_order must be 1, 2 or 3")
        if not 0 < self.corner_full_deg < self.corner_cutoff_deg <= 90:
            raise ParameterError("need 0 < corner_full_deg < corner_cutoff_deg <= 90")
        if self.temperature_c <= -273.15:
            raise ParameterError("temperature_c must be above absolute zero")

    @property
    def sound_speed_m_s(self) -> float:
        """c(T) = 331.3 sqrt(1 + T/273.15)."""
        return 331.3 * math.sqrt(1.0 + self.temperature_c / 273.15)

    @property
    def wavenumber_per_mm(self) -> float:
        return 2 * math.pi * self.frequency_hz / (self.sound_speed_m_s * 1e3)

    @property
    def bias_max_m(self) -> float:
        """Threshold-crossing delay at zero margin, (c/2) T_p."""
        return self.sound_speed_m_s / 2 * self.pulse_cycles / self.frequency_hz

    @property
    def bias_step_m(self) -> float:
        """One carrier cycle of range, (c/2) / f0."""
        return self.sound_speed_m_s / 2 / self.frequency_hz


def params_with(overrides: dict, base: SonarParams = SonarParams(), source=None,
                error=None) -> SonarParams:
    """``base`` with the fields of ``overrides`` replaced.

    Bad keys or values raise ``error(key, reason)`` (default: an :class:`InputError`
    naming ``source`` and ``sonar.KEY``); ``key`` is None when the combination is wrong.
    """
    if error is None:
        def error(key, reason):
            return InputError(source, f"sonar.{key}: {reason}" if key else reason)
    known = {f.name: f.type for f in fields(SonarParams)}
    for key, value in overrides.items():
        if key not in known:
            raise error(key, "unknown sonar parameter")
        if isinstance(value, bool) != (key == "vertex_images") or not isinstance(value, (int, float)):
            raise error(key, f"expected a number, got {value!r}")
    try:
        return replace(base, **overrides)
    except ParameterError as exc:
        raise error(None, str(exc)) from None
