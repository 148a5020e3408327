"""Murphy's standard sonar model (the paper's eqs. 1-4), as fixed in spec/sensor-models.md."""

from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from .base import SensorModel
from .registry import ModelEntry, Parameter, constraint, length_constraint, register


@njit(cache=True)
def standard_reading(params, s, free, out):
    """Write into ``out`` what every cell of one reading (range ``s`` cells) shares.

    ``free`` (a max-range reading kept as empty evidence) gives Region 2 up to s and
    no Region 1.
    """
    beta, tolerance, max_occupied, max_range = params[0], params[1], params[2], params[3]
    out[0] = s
    out[1] = -1.0 if free else tolerance
    out[2] = s if free else s - tolerance  # Region 2 is r < this
    out[3] = beta
    out[4] = 1.0 / beta
    out[5] = max_range
    out[6] = 1.0 / max_range
    out[7] = max_occupied


@njit(cache=True)
def standard_cell(c, k, r, alpha):
    """P(s|O) of a cell (r cells, alpha degrees) from ``standard_reading``'s values, column ``k`` of ``c``.

    Region 1 peaks at its near edge, and P(s|O) is exactly 0 at r = 0 on the axis:
    the defects the paper criticises, kept on purpose. A cell at or beyond the
    maximum range R gets 0.5: eqs. 1-4 are not defined there ((R - r)/R < 0 would put
    P(s|O) outside [0, 1]).
    """
    strength = ((c[5, k] - r) * c[6, k] + (c[3, k] - alpha) * c[4, k]) / 2.0
    in_region1 = abs(r - c[0, k]) <= c[1, k]
    occupied, empty = strength * c[7, k], 1.0 - strength
    value = occupied if in_region1 else empty
    # both computed and one selected, without a branch or a masked load (see proposed_cell)
    inside = (alpha <= c[3, k]) & (r < c[5, k]) & (in_region1 | (r < c[2, k]))
    return value if inside else 0.5


@dataclass(frozen=True)
class StandardModel(SensorModel):
    """Murphy's model; ``max_range`` (cells) defaults to the log's maximum range.

    Parameters
    ----------
    beta : float
        Half-width of the cone, degrees.
    tolerance : float
        Half-width of Region 1, cells.
    max_occupied : float
        Scale of Region 1 (< 1, so no cell is ever certain).
    max_range : float
        R of eqs. 1 and 4, cells.
    """

    beta: float = 15.0
    tolerance: float = 1.0
    max_occupied: float = 0.98
    max_range: float = 50.0

    name = "standard"


FIGURE_6_LEFT = "authors (the paper): Figure 6, left: Beta 15, Tolerance 1.0, Max_occupied 0.98"  # the registry's source

ENTRY = register(ModelEntry(
    name="standard", cone_parameter="beta", cls=StandardModel, title="Murphy's standard model",
    parameter_specs=(
        Parameter("beta", 15.0, "deg", "beta", "half-width of the cone", source=FIGURE_6_LEFT),
        Parameter("tolerance", 1.0, "cells", "tolerance", "half-width of Region 1", source=FIGURE_6_LEFT),
        Parameter("max_occupied", 0.98, "", "Max_occupied", "scale of Region 1", source=FIGURE_6_LEFT),
        Parameter("max_range", None, "cells", "R", "R of eqs. 1 and 4", from_log="max_range"),
    ),
    constraints=(
        constraint("0 < beta <= 180", "beta", lambda v: (v["beta"] > 0) & (v["beta"] <= 180)),
        constraint("tolerance > 0", "tolerance", lambda v: v["tolerance"] > 0),
        length_constraint("tolerance"),
        constraint("0 < max_occupied < 1", "max_occupied",
                   lambda v: (v["max_occupied"] > 0) & (v["max_occupied"] < 1)),
        constraint("max_range > 0", "max_range", lambda v: v["max_range"] > 0),
        length_constraint("max_range"),
    ),
    extent=lambda v: (v["beta"], v["tolerance"]), reading=standard_reading, cell=standard_cell, n_coefficients=8,
))
