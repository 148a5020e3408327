"""Moravec and Elfes' probabilistic sonar model: quadratic empty and occupied profiles.

Source: H. P. Moravec and A. Elfes, "High resolution maps from wide angle sonar",
Proc. IEEE ICRA 1985; the same profiles are in A. Elfes, "Sonar-based real-world
mapping and navigation", IEEE J. Robotics and Automation RA-3(3), 1987. A. Elfes,
"Using occupancy grids for mobile robot perception and navigation", Computer 22(6),
1989, recasts the grid update as Bayes' rule, which is how our kernel fuses the value
below. For a reading R with measurement error epsilon, a point at distance delta and
angle theta from the axis of a beam of (full) width omega has

    empty    p_E = E_r(delta) E_a(theta),  E_r = 1 - ((delta - R_min) / (R - epsilon - R_min))^2
             for R_min <= delta <= R - epsilon (else 0);
    occupied p_O = O_r(delta) O_a(theta),  O_r = 1 - ((delta - R) / epsilon)^2
             for |delta - R| <= epsilon (else 0);
    E_a = O_a = 1 - (2 theta / omega)^2 for |theta| <= omega / 2 (else 0).

The paper keeps two numbers per cell (Emp, Occ) and normalises p_O over the arc. Our
kernel fuses one P(s|O) per cell by Bayes, so this module maps the two profiles onto
one value symmetric about "no information" (0.5):

    P(s|O) = 0.5 - empty_weight * p_E / 2    in the empty region,
    P(s|O) = 0.5 + occupied_weight * p_O / 2 in the occupied band, 0.5 elsewhere.

With weights of 1 this is 0.5 -/+ p/2, which reaches 0 and 1 exactly; the weights
(< 1) keep every value inside (0, 1) so that a cell seen empty at R_min on the axis by
one reading and occupied at the echo by another does not end as -inf + inf. The
defaults 0.96 bound the values to [0.02, 0.98], P1 and P4 of the project paper's
Figure 6 set (spec/sensor-models.md).
"""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from .base import SensorModel
from .registry import ModelEntry, Parameter, constraint, length_constraint, register


@njit(cache=True)
def elfes_reading(params, s, free, out):
    """Write into ``out`` what every cell of one reading (range ``s`` cells) shares.

    ``free`` (a max-range reading kept as empty evidence) gives the empty region up
    to s and no occupied band.
    """
    half_beam, epsilon, r_min, empty_weight, occupied_weight = params[0], params[1], params[2], params[3], params[4]
    edge = s if free else s - epsilon  # the empty region is r_min <= r < edge
    out[0] = s
    out[1] = -1.0 if free else epsilon
    out[2] = 1.0 / epsilon
    out[3] = r_min
    out[4] = edge
    out[5] = 1.0 / (edge - r_min) if edge > r_min else 0.0
    out[6] = 1.0 / (half_beam * half_beam)
    out[7] = empty_weight / 2.0
    out[8] = occupied_weight / 2.0


@njit(cache=True)
def elfes_cell(c, k, r, alpha):
    """P(s|O) of a cell (r cells, alpha degrees) from ``elfes_reading``'s values, column ``k`` of ``c``."""
    angular = 1.0 - alpha * alpha * c[6, k]  # E_a = O_a, 1 - (alpha / half_beam)^2
    d = abs(r - c[0, k])
    in_occupied = d <= c[1, k]
    x_occupied = d * c[2, k]
    x_empty = (r - c[3, k]) * c[5, k]
    occupied = 0.5 + c[8, k] * (1.0 - x_occupied * x_occupied) * angular
    empty = 0.5 - c[7, k] * (1.0 - x_empty * x_empty) * angular
    value = occupied if in_occupied else empty
    # both computed and one selected, without a branch or a masked load (see models/proposed.py)
    inside = (angular > 0.0) & (in_occupied | ((c[3, k] <= r) & (r < c[4, k])))
    return value if inside else 0.5


@dataclass(frozen=True)
class ElfesModel(SensorModel):
    """Moravec and Elfes' model (1985), mapped to one P(s|O) per cell (see the module).

    Parameters
    ----------
    half_beam : float
        Half the beam width, omega / 2, degrees (30-degree Polaroid beam: 15).
    epsilon : float
        Measurement error: half-width of the occupied band around the echo, cells.
    r_min : float
        Minimum range of the sensor, cells: nearer cells get no empty evidence.
    empty_weight : float
        Scale of the empty profile: P(s|O) = 0.5 - empty_weight * p_E / 2.
    occupied_weight : float
        Scale of the occupied profile: P(s|O) = 0.5 + occupied_weight * p_O / 2.
    """

    half_beam: float = 15.0
    epsilon: float = 1.0
    r_min: float = 0.0
    empty_weight: float = 0.96
    occupied_weight: float = 0.96

    name = "elfes"


WEIGHTS = "ours: bounds P(s|O) to [0.02, 0.98], P1 and P4 of the paper's Figure 6"

ENTRY = register(ModelEntry(
    name="elfes", cone_parameter="half_beam", cls=ElfesModel, title="Moravec and Elfes (1985)",
    parameter_specs=(
        Parameter("half_beam", 15.0, "deg", "omega/2", "half the beam width",
                  source="ours: a Polaroid beam of about 30 deg"),
        Parameter("epsilon", 1.0, "cells", "epsilon", "half-width of the occupied band",
                  source="ours: one cell, not traced to the authors"),
        Parameter("r_min", 0.0, "cells", "R_min", "minimum range: nearer cells get no empty evidence",
                  source="ours: none, not traced to the authors"),
        Parameter("empty_weight", 0.96, "", "w_E", "scale of the empty profile", source=WEIGHTS),
        Parameter("occupied_weight", 0.96, "", "w_O", "scale of the occupied profile", source=WEIGHTS),
    ),
    constraints=(
        constraint("0 < half_beam <= 180", "half_beam", lambda v: (v["half_beam"] > 0) & (v["half_beam"] <= 180)),
        constraint("epsilon > 0", "epsilon", lambda v: v["epsilon"] > 0),
        length_constraint("epsilon"),
        constraint("r_min >= 0", "r_min", lambda v: v["r_min"] >= 0),
        length_constraint("r_min"),
        constraint("0 < empty_weight < 1", "empty_weight",
                   lambda v: (v["empty_weight"] > 0) & (v["empty_weight"] < 1)),
        constraint("0 < occupied_weight < 1", "occupied_weight",
                   lambda v: (v["occupied_weight"] > 0) & (v["occupied_weight"] < 1)),
    ),
    extent=lambda v: (v["half_beam"], v["epsilon"]), reading=elfes_reading, cell=elfes_cell, n_coefficients=9,
))
