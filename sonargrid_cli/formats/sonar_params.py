"""The echo model's constants (sonar-physics.md section 4) and a world's overrides of them.

Part of the world format (a world's ``sonar:`` mapping overrides these fields), so it is
checked where worlds are read, without the simulator (``sim/sonar.py``) that uses them.
"""

from __future__ import annotations

import math
from typing import Annotated, ClassVar, Literal

from pydantic import Field, model_validator

from ..validation import Positive, Schema, fail, validate
from ..yamlfile import YamlDocument


NonNegative = Annotated[float, Field(ge=0)]


class SonarParams(Schema):
    """Every constant of the echo model, with the defaults of sonar-physics.md section 4.

    EJ marks engineering judgement. A world file's ``sonar:`` mapping overrides fields.
    """

    what: ClassVar[str] = "sonar"
    transducer_radius_mm: Positive = 19.2  # a, 1.513-in Polaroid 6500 [S3]
    frequency_hz: Positive = 49_400.0  # f0 [S2]
    pulse_cycles: Annotated[int, Field(gt=0)] = 16  # pulse length T_p = cycles / f0
    bandwidth_frac: NonNegative = 0.05  # beam averaged over f0 +- 5 % (EJ)
    temperature_c: Annotated[float, Field(gt=-273.15)] = 20.0  # air; sets the true speed of sound
    assumed_speed_m_s: Positive = 343.0  # what the firmware converts time of flight with
    absorption_db_m: NonNegative = 1.64  # alpha, 20 C 50 % RH [S5]
    m0_db: float = 40.0  # receiver margin of a head-on plane at 1 m (EJ)
    sigma_a_db: NonNegative = 2.0  # ping-to-ping fluctuation of the margin (EJ)
    r_min_m: Positive = 0.15  # closer echoes are skipped [S2]
    r_max_m: Positive = 5.0  # listening window; no echo reads exactly this [S10, S11]
    range_sigma_mm: NonNegative = 2.0  # constant part of the range noise (EJ)
    range_sigma_frac: NonNegative = 0.002  # proportional part of the range noise (EJ)
    quantum_mm: Positive = 1.0  # readings in whole mm [S11]
    p_outlier: Annotated[float, Field(ge=0, le=1)] = 0.005  # i.i.d. outliers, uniform over [r_min, r_max] (EJ)
    multipath_order: Literal[1, 2, 3] = 3  # 1: none, 2: A-B, 3: A-B and A-B-A
    vertex_images: bool = True  # one-bounce wall images of corners and edges
    corner_full_deg: float = 40.0  # corner at full strength for |gamma| below this (EJ)
    corner_cutoff_deg: float = 45.0  # ... and gone at this bisector offset (EJ)
    fan_half_deg: float = 60.0  # diffuse ray fan half-width
    fan_step_deg: Positive = 0.5  # diffuse ray spacing
    prune_sigmas: NonNegative = 5.0  # candidates this far below threshold are dropped early

    @model_validator(mode="after")
    def _ordered(self):
        if not self.r_min_m < self.r_max_m:
            raise fail(f"need r_min_m < r_max_m (got {self.r_min_m:g} and {self.r_max_m:g})")
        if not 0 < self.corner_full_deg < self.corner_cutoff_deg <= 90:
            raise fail("need 0 < corner_full_deg < corner_cutoff_deg <= 90")
        return self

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


class _Overrides(Schema):
    sonar: SonarParams


def params_with(overrides: dict, base: SonarParams = SonarParams(), source=None) -> SonarParams:
    """``base`` with the fields of ``overrides`` replaced; a bad one is an :class:`InputError`
    naming ``source`` and ``sonar.KEY``."""
    return validate(_Overrides, YamlDocument(source, {"sonar": base.model_dump() | dict(overrides)})).sonar
