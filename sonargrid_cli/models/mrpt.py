"""MRPT's insertion of a sonar reading into ``COccupancyGridMap2D``, as MRPT's code computes it.

Source: MRPT/mrpt, ``modules/mrpt_maps/src/maps/COccupancyGridMap2D_insert.cpp``,
``COccupancyGridMap2D::internal_insertObservation``, the ``CObservationRange`` branch;
the update and log-odds tables in ``CLogOddsGridMap2D.h`` and ``CLogOddsGridMapLUT.h``;
defaults of ``TInsertionOptions`` in ``COccupancyGridMap2D.h`` (MRPT 3.x: 8-bit cells) and
``CObservationRange::sensorConeAperture`` (20 degrees) in ``CObservationRange.h``.

Which cells a reading updates, and how often, is MRPT's raster (``mrpt_raster.py``): the
cone off the axis as MRPT aims it, [phi - aperture, phi] (``centred_cone`` 1: the
correction, +-aperture/2 about the axis, as MRPT's own simulator has it), its scan fill
of the free triangle and its chord walk, which updates some cells twice. Each update's
log-odds (insert.cpp:70-71):

- triangle: -L_free, L_free = max(1, p2l(maxFreenessUpdateCertainty)) (0: as the
  occupancy certainty, 60-63), also for a no-echo reading (the fills at 1049, 1126 and
  1203 use it for every range: ``maxFreenessInvalidRanges`` serves laser scans only, 296);
- chord: +3 max(1, p2l(maxOccupancyUpdateCertainty)) (the factor 3 is MRPT's).

p2l(p) is MRPT's table: round(16 logit(j / 127)) at j = int(127 p). A reading's updates of
one cell sum to a level L, and the cell gets P(s|O) = 1 / (1 + exp(-L / 16)): one value per
reading and cell, as the other models give. A reading is an echo if the log has one
(``maxDistanceInsertion`` taken as the log's maximum range: MRPT's default 15 m would take
a sonar's 5 m no-echo readings as echoes at 5 m). Not modelled, being the cell state's
business: the saturation of the cells at the table's ends (fusion here is unclamped by
default), and ``float`` arithmetic (``mrpt_raster``).

Because the cells come from the raster, the model's table is its own (``raster``): its
rows carry, in place of (r, alpha), the chord's and the triangle's hits of the cell,
which is all ``mrpt_cell`` reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .mrpt_raster import raster
from .base import SensorModel
from .registry import ModelEntry, Parameter, constraint, register

LOGODD_K = 16.0  # CLogOddsGridMapLUT: integer log-odds per unit of logit
P2L_TABLE_SIZE = 127  # logoddscell_traits<int8_t>::P2LTABLE_SIZE
# 3 x p2l(p) must fit the int8 cell (127): p2l(118 / 127) = 41, p2l(119 / 127) = 43.
MAX_OCCUPANCY_CERTAINTY = 119.0 / 127.0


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
def mrpt_reading(params, s, free, out):
    """Write into ``out`` the log-odds levels of one triangle and one chord update (insert.cpp:60-71).

    A freeness certainty of 0 means "as the occupancy one", as in MRPT. The levels do
    not depend on the range (``s``, ``free``): the raster decided the cells.
    """
    occupancy_certainty, freeness_certainty = params[1], params[2]
    if freeness_certainty == 0.0:
        freeness_certainty = occupancy_certainty
    out[0] = max(1.0, p2l(freeness_certainty))
    out[1] = 3.0 * max(1.0, p2l(occupancy_certainty))


@njit(cache=True)
def mrpt_cell(c, k, chord_hits, triangle_hits):
    """P(s|O) of a cell the raster updated ``chord_hits`` and ``triangle_hits`` times, from column ``k`` of ``c``."""
    return _probability(chord_hits * c[1, k] - triangle_hits * c[0, k])


@dataclass(frozen=True)
class MrptModel(SensorModel):
    """MRPT's insertion of a range reading (see the module), with its insertion options.

    Parameters
    ----------
    half_aperture : float
        Half the cone, ``CObservationRange::sensorConeAperture / 2``, degrees (MRPT's
        default aperture is 20 degrees, so 10; a Polaroid beam is about 30).
    max_occupancy_update_certainty : float
        ``insertionOptions.maxOccupancyUpdateCertainty`` (MRPT default 0.65); its
        log-odds, times 3, is added at the chord.
    max_freeness_update_certainty : float
        ``maxFreenessUpdateCertainty``: the triangle's certainty of "free"; 0 (MRPT's
        default) means the occupancy one.
    centred_cone : float
        0 (MRPT as written): the cone spans [phi - aperture, phi]; 1: centred on the
        axis, our correction of MRPT.
    """

    half_aperture: float = 10.0
    max_occupancy_update_certainty: float = 0.65
    max_freeness_update_certainty: float = 0.0
    centred_cone: float = 0.0

    name = "mrpt"


ENTRY = register(ModelEntry(
    name="mrpt", cone_parameter="half_aperture", cls=MrptModel, title="MRPT COccupancyGridMap2D",
    parameter_specs=(
        Parameter("half_aperture", 10.0, "deg", "aperture/2", "half the cone",
                  source="MRPT: CObservationRange.h, sensorConeAperture = 20 deg"),
        Parameter("max_occupancy_update_certainty", 0.65, "", "p_occ", "certainty added at the chord",
                  source="MRPT: COccupancyGridMap2D.h, TInsertionOptions"),
        Parameter("max_freeness_update_certainty", 0.0, "", "p_free", "the triangle's certainty (0: as p_occ)",
                  source="MRPT: COccupancyGridMap2D.h, TInsertionOptions"),
        Parameter("centred_cone", 0.0, "", "centred", "1: the cone centred on the axis (our correction of "
                  "MRPT, whose cone spans [phi - aperture, phi])", source="ours: 0 is MRPT as written"),
    ),
    constraints=(
        constraint("0 < half_aperture < 90", "half_aperture",
                   lambda v: (v["half_aperture"] > 0) & (v["half_aperture"] < 90)),
        constraint(f"0.5 <= max_occupancy_update_certainty < {MAX_OCCUPANCY_CERTAINTY:.4f} "
                   "(above, 3 x its log-odds overflows MRPT's 8-bit cell)",
                   "max_occupancy_update_certainty",
                   lambda v: (v["max_occupancy_update_certainty"] >= 0.5)
                   & (v["max_occupancy_update_certainty"] < MAX_OCCUPANCY_CERTAINTY)),
        constraint("max_freeness_update_certainty is 0 (as max_occupancy_update_certainty) or in [0.5, 1]", "max_freeness_update_certainty",
                   lambda v: (v["max_freeness_update_certainty"] == 0)
                   | ((v["max_freeness_update_certainty"] >= 0.5) & (v["max_freeness_update_certainty"] <= 1))),
        constraint("centred_cone is 0 (MRPT's cone) or 1 (centred)", "centred_cone",
                   lambda v: (v["centred_cone"] == 0) | (v["centred_cone"] == 1)),
    ),
    # the cone wherever MRPT aims it (what a sweep's observable truth takes as the beam: the
    # off-centre aim is MRPT's, not the sonar's); the chord's cells reach a cell's diagonal
    # beyond the echo. The raster needs no table rows.
    extent=lambda v: (v["half_aperture"], np.full(np.shape(v["half_aperture"]), math.sqrt(2.0))),
    reading=mrpt_reading, cell=mrpt_cell, n_coefficients=2,
    raster=raster, raster_key=lambda m: (m.half_aperture, m.centred_cone),
))
