"""The paper's parameterised sensor model (P1..P5), as fixed in spec/sensor-models.md."""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from .base import SensorModel
from .registry import EPS, ModelEntry, Parameter, constraint, length_constraint, register


@njit(cache=True)
def proposed_reading(params, s, free, out):
    """Write into ``out`` what every cell of one reading (range ``s`` cells) shares.

    ``free`` marks a max-range reading kept as empty-space evidence: Region 2 runs up
    to s and there is no Region 1. Precomputing per reading keeps divisions out of the
    per-cell loop of the map kernel.
    """
    p1, p2, p3, p4, p5 = params[0], params[1], params[2], params[3], params[4]
    region1 = -1.0 if free else p3
    edge = s if free else s - p3  # Region 2 is 0 <= r < edge (none if edge <= 0)
    out[0] = s
    out[1] = region1
    out[2] = (p4 - (0.5 + p2)) / p3  # Region 1 slope away from the echo
    out[3] = p4
    out[4] = p1
    out[5] = (0.5 - p2 - p1) / edge if edge > 0.0 else 0.0  # Region 2 slope
    out[6] = edge
    out[7] = p5
    out[8] = 1.0 / p5


@njit(cache=True)
def proposed_cell(c, k, r, alpha):
    """P(s|O) of a cell at distance r (cells) and angle alpha (degrees), from ``proposed_reading``'s values, column ``k`` of ``c``.

    Both regions' values are computed, from coefficients loaded whatever the region, and one
    is selected, without a branch: the batched kernel's loop over K sets becomes vector code
    on AVX2 as on AVX-512 (the branchy form ran 1.5x slower there), and with no masked loads,
    which a choice between two loaded expressions compiles to (the kernel 1.5x slower on an
    AMD EPYC with AVX2). The selected value is the same float.
    """
    d = abs(r - c[0, k])
    in_region1 = d <= c[1, k]
    near = c[3, k] - c[2, k] * d  # Region 1, falling away from the echo
    far = c[4, k] + c[5, k] * r  # Region 2, rising from the sonar
    on_axis = near if in_region1 else far
    value = (c[7, k] - alpha) * c[8, k] * (on_axis - 0.5) + 0.5
    inside = (in_region1 | (r < c[6, k])) & (alpha <= c[7, k])
    return value if inside else 0.5


@dataclass(frozen=True)
class ParameterizedModel(SensorModel):
    """The proposed model. Defaults are the paper's Figure 6 set.

    Parameters
    ----------
    p1 : float
        Lowest ("most empty") probability in Region 2, on the axis at r = 0.
    p2 : float
        Margin between known and unknown on the axis: Region 2 ends at 0.5 - p2,
        Region 1 starts at 0.5 + p2.
    p3 : float
        Half-width of Region 1, in cells (Table 1 lists 2 * p3).
    p4 : float
        Highest probability, at r = s on the axis.
    p5 : float
        Half-width of the cone, degrees.
    """

    p1: float = 0.02
    p2: float = 0.15
    p3: float = 1.0
    p4: float = 0.98
    p5: float = 15.0

    name = "proposed"


FIGURE_6 = "authors: the paper's Figure 6, right (its 'arbitrary' set)"  # the registry's source

ENTRY = register(ModelEntry(
    name="proposed", cone_parameter="p5", cls=ParameterizedModel, title="the paper's parameterised model",
    parameter_specs=(
        Parameter("p1", 0.02, "", "P1", "lowest probability in Region 2, on the axis at r = 0",
                  source=FIGURE_6),
        Parameter("p2", 0.15, "", "P2", "margin between known and unknown around 0.5", source=FIGURE_6),
        Parameter("p3", 1.0, "cells", "P3", "half-width of Region 1", source=FIGURE_6),
        Parameter("p4", 0.98, "", "P4", "highest probability, at r = s on the axis", source=FIGURE_6),
        Parameter("p5", 15.0, "deg", "P5", "half-width of the cone", source=FIGURE_6),
    ),
    constraints=(
        constraint("0 < p1 < 0.5", "p1", lambda v: (v["p1"] > 0) & (v["p1"] < 0.5)),
        constraint("0 <= p2 < 0.5", "p2", lambda v: (v["p2"] >= 0) & (v["p2"] < 0.5)),
        constraint("p3 > 0", "p3", lambda v: v["p3"] > 0),
        length_constraint("p3"),
        constraint("0.5 < p4 < 1", "p4", lambda v: (v["p4"] > 0.5) & (v["p4"] < 1)),
        constraint("0 < p5 <= 180", "p5", lambda v: (v["p5"] > 0) & (v["p5"] <= 180)),
        constraint("p1 <= 0.5 - p2", "p1 p2", lambda v: v["p1"] <= 0.5 - v["p2"] + EPS),
        constraint("0.5 + p2 <= p4", "p4 p2", lambda v: 0.5 + v["p2"] <= v["p4"] + EPS),
    ),
    extent=lambda v: (v["p5"], v["p3"]), reading=proposed_reading, cell=proposed_cell, n_coefficients=9,
))
