"""A toy sensor model registered from outside the package: one module + one registration.

P(s|O) = 0.2 before the echo (r < s - 1), 0.8 within a cell of it, inside a cone of
``half`` degrees; 0.5 elsewhere.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit

from sonargrid_cli.models.base import SensorModel
from sonargrid_cli.models.registry import ModelEntry, Parameter, constraint

@njit(cache=True)
def toy_reading(params, s, free, out):
    out[0] = s
    out[1] = params[0]
    out[2] = -1.0 if free else 1.0


@njit(cache=True)
def toy_cell(c, k, r, alpha):
    if alpha > c[1, k]:
        return 0.5
    if abs(r - c[0, k]) <= c[2, k]:
        return 0.8
    if r < c[0, k] - 1.0 or (c[2, k] < 0 and r < c[0, k]):
        return 0.2
    return 0.5


@dataclass(frozen=True)
class ToyModel(SensorModel):  # the base derives params(), the extent and the checks from ENTRY
    half: float = 12.0
    name = "toy"


ENTRY = ModelEntry(
    name="toy", cls=ToyModel, n_coefficients=3, title="a toy", cone_parameter="half",
    parameter_specs=(Parameter("half", 12.0, "deg", "h", "half-width of the cone"),),
    constraints=(constraint("0 < half <= 90", "half", lambda v: (v["half"] > 0) & (v["half"] <= 90)),),
    extent=lambda v: (v["half"], np.ones_like(v["half"])), reading=toy_reading, cell=toy_cell,
)
