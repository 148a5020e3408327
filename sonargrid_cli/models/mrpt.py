"""MRPT's insertion of a sonar reading into ``COccupancyGridMap2D``, in grid cells.

Source: MRPT/mrpt, ``modules/mrpt_maps/src/maps/COccupancyGridMap2D_insert.cpp``,
``COccupancyGridMap2D::internal_insertObservation``, the ``CObservationRange`` branch;
the update and log-odds tables in ``CLogOddsGridMap2D.h`` and ``CLogOddsGridMapLUT.h``;
defaults of ``TInsertionOptions`` in ``COccupancyGridMap2D.h`` (MRPT 3.x: 8-bit cells).
For a reading R of a cone of aperture 2h MRPT

- fills the triangle sensor - (R - 1 cell, -h) - (R - 1 cell, +h) as free: each cell
  gets log-odds -L_free, L_free = max(1, p2l(maxFreenessUpdateCertainty));
- marks the cells on the chord from (R, -h) to (R, +h) occupied: +3 max(1, p2l(
  maxOccupancyUpdateCertainty)) (the factor 3 is MRPT's);
- skips a reading shorter than one cell; a no-echo reading, if
  ``considerInvalidRangesAsFreeSpace``, fills the triangle only, with
  maxFreenessInvalidRanges (our ``free``: to s - 1 cell, where MRPT uses half the
  last valid range).

p2l(p) is MRPT's table: round(16 logit(j / 127)) at j = int(127 p). A cell's integer
log-odds L stands for logit L / 16, so P(s|O) = 1 / (1 + exp(-L / 16)); a cell both in
the triangle and on the chord (only when h > 60 degrees) gets the sum of both. In polar
terms the triangle is alpha <= h and r cos(alpha) <= (s - 1) cos h, and the chord is
alpha <= h and |r cos(alpha) - s cos h| <= 1/2 (MRPT rasterises it one cell thick):
the chord passes inside the echo's arc, so a cell at r = s on the axis gets no
evidence when s (1 - cos h) > 1/2. Not modelled, being the cell state's business: the
saturation of the cells at the table's ends (fusion here is unclamped by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import ParameterError
from .registry import ModelEntry, Parameter, constraint, register

LOGODD_K = 16.0  # CLogOddsGridMapLUT: integer log-odds per unit of logit
P2L_TABLE_SIZE = 127  # logoddscell_traits<int8_t>::P2LTABLE_SIZE
# 3 x p2l(p) must fit the int8 cell (127): p2l(118 / 127) = 41, p2l(119 / 127) = 43.
MAX_OCCUPANCY_CERTAINTY = 119.0 / 127.0
CHORD_HALF_THICKNESS = 0.5  # cells either side of the chord


@njit(cache=True)
def p2l(p):
    """MRPT's ``CLogOddsGridMapLUT::p2l`` for 8-bit cells: integer log-odds of ``p``."""
    j = int(p * P2L_TABLE_SIZE)
    q = min(1.0 - 1e-14, max(1e-14, j / P2L_TABLE_SIZE))
    x = (math.log(q) - math.log(1.0 - q)) * LOGODD_K
    level = math.floor(abs(x) + 0.5)  # C's round(): halves away from zero
    return max(-float(P2L_TABLE_SIZE), min(float(P2L_TABLE_SIZE), level if x >= 0.0 else -level))


@njit(cache=True)
def _probability(level):
    return 1.0 / (1.0 + math.exp(-level / LOGODD_K))


@njit(cache=True)
def mrpt_reading(s, free, half_aperture, occupancy_certainty, freeness_certainty, invalid_certainty, out):
    """Write into ``out`` what every cell of one reading (range ``s`` cells) shares.

    A freeness certainty of 0 means "as ``occupancy_certainty``", as in MRPT.
    """
    if freeness_certainty == 0.0:
        freeness_certainty = occupancy_certainty
    if invalid_certainty == 0.0:
        invalid_certainty = occupancy_certainty
    free_level = max(1.0, p2l(invalid_certainty if free else freeness_certainty))
    occupied_level = 3.0 * max(1.0, p2l(occupancy_certainty))
    cos_h = math.cos(math.radians(half_aperture))
    out[0] = (s - 1.0) * cos_h if s >= 1.0 else -1.0  # triangle: r cos(alpha) <= this
    out[1] = s * cos_h  # the chord's distance from the sensor
    out[2] = -1.0 if free or s < 1.0 else CHORD_HALF_THICKNESS
    out[3] = half_aperture
    out[4] = _probability(-free_level)
    out[5] = _probability(occupied_level)
    out[6] = _probability(occupied_level - free_level)


@njit(cache=True)
def mrpt_cell(r, alpha, c, k):
    """P(s|O) of a cell (r cells, alpha degrees) from ``mrpt_reading``'s values, column ``k`` of ``c``."""
    if alpha > c[3, k]:
        return 0.5
    x = r * math.cos(math.radians(alpha))  # distance along the axis
    in_triangle = x <= c[0, k]
    on_chord = abs(x - c[1, k]) <= c[2, k]
    if in_triangle and on_chord:
        return c[6, k]
    if in_triangle:
        return c[4, k]
    if on_chord:
        return c[5, k]
    return 0.5


@dataclass(frozen=True)
class MrptModel:
    """MRPT's cone fill of a range reading (see the module), with its insertion options.

    Parameters
    ----------
    half_aperture : float
        Half the cone, ``CObservationRange::sensorConeAperture / 2``, degrees
        (MRPT's own default aperture is 20 degrees; a Polaroid beam is 30).
    max_occupancy_update_certainty : float
        ``insertionOptions.maxOccupancyUpdateCertainty`` (MRPT default 0.65); its
        log-odds, times 3, is added at the chord.
    max_freeness_update_certainty : float
        ``maxFreenessUpdateCertainty``: the triangle's certainty of "free"; 0 (MRPT's
        default) means the occupancy one.
    max_freeness_invalid_ranges : float
        ``maxFreenessInvalidRanges``: the same for a no-echo reading; 0 means the
        occupancy one.
    """

    half_aperture: float = 15.0
    max_occupancy_update_certainty: float = 0.65
    max_freeness_update_certainty: float = 0.0
    max_freeness_invalid_ranges: float = 0.0

    name = "mrpt"

    def __post_init__(self) -> None:
        keys = ("half_aperture", "max_occupancy_update_certainty", "max_freeness_update_certainty",
                "max_freeness_invalid_ranges")
        for key in keys:
            value = getattr(self, key)
            if not np.isfinite(value):
                raise ParameterError(f"{key} must be a finite number (got {value!r})")
        if not 0.0 < self.half_aperture < 90.0:
            raise ParameterError(f"half_aperture must lie in (0, 90) degrees (got {self.half_aperture})")
        if not 0.5 <= self.max_occupancy_update_certainty < MAX_OCCUPANCY_CERTAINTY:
            raise ParameterError(
                f"max_occupancy_update_certainty must lie in [0.5, {MAX_OCCUPANCY_CERTAINTY:.4f}) "
                f"(3 x its log-odds overflows MRPT's 8-bit cell above; got {self.max_occupancy_update_certainty})")
        for key in keys[2:]:
            value = getattr(self, key)
            if not (value == 0.0 or 0.5 <= value <= 1.0):
                raise ParameterError(f"{key} must be 0 (same as max_occupancy_update_certainty) "
                                     f"or lie in [0.5, 1] (got {value})")

    @property
    def cone_deg(self) -> float:
        return self.half_aperture

    @property
    def region1_halfwidth(self) -> float:
        # the chord's far end: r cos h <= s cos h + 1/2 at alpha = h
        return CHORD_HALF_THICKNESS / math.cos(math.radians(self.half_aperture))

    def params(self) -> np.ndarray:
        return np.array([self.half_aperture, self.max_occupancy_update_certainty,
                         self.max_freeness_update_certainty, self.max_freeness_invalid_ranges], dtype=np.float64)


@njit(cache=True)
def kernel_reading(params, s, free, out):
    """``mrpt_reading`` as the map kernels call it (the registry's signature)."""
    mrpt_reading(s, free, params[0], params[1], params[2], params[3], out)


@njit(cache=True)
def kernel_cell(coefficients, k, r, alpha):
    """``mrpt_cell`` as the map kernels call it."""
    return mrpt_cell(r, alpha, coefficients, k)


ENTRY = register(ModelEntry(
    name="mrpt", cone_parameter="half_aperture", cls=MrptModel, title="MRPT COccupancyGridMap2D",
    parameter_specs=(
        Parameter("half_aperture", 15.0, "deg", "aperture/2", "half the cone"),
        Parameter("max_occupancy_update_certainty", 0.65, "", "p_occ", "certainty added at the chord"),
        Parameter("max_freeness_update_certainty", 0.0, "", "p_free", "the triangle's certainty (0: as p_occ)"),
        Parameter("max_freeness_invalid_ranges", 0.0, "", "p_invalid", "a no-echo reading's (0: as p_occ)"),
    ),
    constraints=(
        constraint("0 < half_aperture < 90", "half_aperture",
                   lambda v: (v["half_aperture"] > 0) & (v["half_aperture"] < 90)),
        constraint(f"0.5 <= max_occupancy_update_certainty < {MAX_OCCUPANCY_CERTAINTY:.4f}",
                   "max_occupancy_update_certainty",
                   lambda v: (v["max_occupancy_update_certainty"] >= 0.5)
                   & (v["max_occupancy_update_certainty"] < MAX_OCCUPANCY_CERTAINTY)),
        constraint("max_freeness_update_certainty is 0 or in [0.5, 1]", "max_freeness_update_certainty",
                   lambda v: (v["max_freeness_update_certainty"] == 0)
                   | ((v["max_freeness_update_certainty"] >= 0.5) & (v["max_freeness_update_certainty"] <= 1))),
        constraint("max_freeness_invalid_ranges is 0 or in [0.5, 1]", "max_freeness_invalid_ranges",
                   lambda v: (v["max_freeness_invalid_ranges"] == 0)
                   | ((v["max_freeness_invalid_ranges"] >= 0.5) & (v["max_freeness_invalid_ranges"] <= 1))),
    ),
    extent=lambda v: (v["half_aperture"], CHORD_HALF_THICKNESS / np.cos(np.radians(v["half_aperture"]))),
    reading=kernel_reading, cell=kernel_cell, n_coefficients=7,
))
