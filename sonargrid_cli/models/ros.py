"""The sonar model of ROS' ``range_sensor_layer`` (navigation_layers), in grid cells.

Source: ros-perception/navigation_layers, ``range_sensor_layer/src/range_sensor_layer.cpp``,
functions ``RangeSensorLayer::gamma``, ``delta``, ``sensor_model`` and ``update_cell``;
defaults from ``cfg/RangeSensorLayer.cfg``. With r the reading and phi the distance of a
cell centre (both metres), theta its angle to the axis:

    gamma(theta) = 1 - (theta / max_angle)^2 (0 beyond max_angle = field_of_view / 2),
    delta(phi)   = 1 - (1 + tanh(2 (phi - phi_v))) / 2,  lambda = delta(phi) gamma(theta),
    and with the layer's band fraction d = the costmap resolution (metres per cell):
    phi <  r - 2dr:  (1 - lambda) / 2                               (near, empty)
    phi <  r -  dr:  lambda/2 ((phi - (r - 2dr)) / (dr))^2 + (1 - lambda)/2  (rising to 0.5)
    phi <  r +  dr:  lambda ((1 - J^2 / 2) - 1/2) + 1/2,  J = (r - phi) / (dr)  (occupied)
    otherwise 0.5.

``update_cell`` feeds this value to Bayes as P(s|O) (``prob_occ = sensor * prior``), so
it is our value unchanged, fused here by summed log-odds (rule ``bayes``) or Dempster's
rule. The zone edges are fractions of the range, so they read the same in cells; only the
tanh term needs metres, hence ``resolution``. A no-echo reading (kept by
``max_range_policy: free``) gives 0 in the cone up to s: the sensor = 0 of the layer's
``clear_on_max_reading``, but over the cone only (ours), where the layer clears the whole
bounding box out to 1.2 x range and, by default (clear_on_max_reading false), inserts a
max-range reading as an echo instead. What the layer does around the value (the echo
cell set to cost 233 on every reading, costs stored as bytes so that 0 and 254 stick,
that box, and its max-range behaviour) is the fusion rule ``ros-layer``
(``fusion/ros_layer.py``). ``max_angle`` is ours: ROS takes half of each message's
``field_of_view``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from .base import SensorModel
from .registry import ModelEntry, Parameter, constraint, length_constraint, register


@njit(cache=True)
def ros_reading(params, s, free, out):
    """Write into ``out`` what every cell of one reading (range ``s`` cells) shares.

    ``max_range`` only bounds the band (``region1_halfwidth``); it is not used here.
    """
    max_angle, phi_v, resolution = params[0], params[1], params[2]
    band = resolution * s  # the layer's delta * r, in cells
    out[0] = s
    out[1] = s - 2.0 * band  # near zone is r < this
    out[2] = s - band  # rising zone is r < this
    out[3] = -1.0 if free else s + band  # band is r < this
    out[4] = 1.0 / band if band > 0.0 else 0.0
    out[5] = resolution
    out[6] = phi_v
    out[7] = 1.0 / max_angle
    out[8] = 1.0 if free else 0.0


@njit(cache=True)
def ros_cell(c, k, r, alpha):
    """P(s|O) of a cell (r cells, alpha degrees) from ``ros_reading``'s values, column ``k`` of ``c``."""
    a = alpha * c[7, k]
    if a > 1.0:
        return 0.5
    if c[8, k] != 0.0:  # clear_on_max_reading: sensor = 0 up to the reading
        return 0.0 if r < c[0, k] else 0.5
    if r >= c[3, k]:
        return 0.5
    lam = (1.0 - (1.0 + math.tanh(2.0 * (r * c[5, k] - c[6, k]))) / 2.0) * (1.0 - a * a)
    if r < c[1, k]:
        return (1.0 - lam) * 0.5
    if r < c[2, k]:
        x = (r - c[1, k]) * c[4, k]
        return lam * 0.5 * x * x + (1.0 - lam) * 0.5
    j = (c[0, k] - r) * c[4, k]
    return lam * ((1.0 - 0.5 * j * j) - 0.5) + 0.5


@dataclass(frozen=True)
class RosRangeModel(SensorModel):
    """``range_sensor_layer``'s model; ``resolution`` and ``max_range`` are the grid's and the log's.

    Parameters
    ----------
    max_angle : float
        Half the sensor's ``field_of_view``, degrees: the cone, and the scale of gamma.
    phi_v : float
        Distance, metres, at which the tanh range term delta(phi) falls to 1/2
        (the layer's ``phi``, default 1.2).
    resolution : float
        Metres per cell: converts cells to metres for delta(phi), and is the layer's
        band fraction (the band is resolution x range either side of the echo).
    max_range : float
        Largest reading, cells: bounds the band, so ``region1_halfwidth``.
    """

    max_angle: float = 15.0
    phi_v: float = 1.2
    resolution: float = 0.1
    max_range: float = 50.0

    name = "ros"


ENTRY = register(ModelEntry(
    name="ros", cone_parameter="max_angle", cls=RosRangeModel, title="ROS range_sensor_layer",
    parameter_specs=(
        Parameter("max_angle", 15.0, "deg", "max_angle", "half the field of view",
                  source="ours: ROS takes field_of_view / 2 from each Range message"),
        Parameter("phi_v", 1.2, "m", "phi", "distance at which the tanh range term is 1/2",
                  source="navigation_layers: cfg/RangeSensorLayer.cfg, phi = 1.2"),
        Parameter("resolution", None, "m/cell", "d", "metres per cell (the band fraction)",
                  from_log="resolution"),
        Parameter("max_range", None, "cells", "R", "largest reading (bounds the band)", from_log="max_range"),
    ),
    constraints=(
        constraint("0 < max_angle <= 180", "max_angle", lambda v: (v["max_angle"] > 0) & (v["max_angle"] <= 180)),
        constraint("phi_v >= 0", "phi_v", lambda v: v["phi_v"] >= 0),
        length_constraint("phi_v", "m"),
        constraint("0 < resolution <= 0.5", "resolution",
                   lambda v: (v["resolution"] > 0) & (v["resolution"] <= 0.5)),
        constraint("max_range > 0", "max_range", lambda v: v["max_range"] > 0),
        length_constraint("max_range"),
    ),
    extent=lambda v: (v["max_angle"], v["resolution"] * v["max_range"]), reading=ros_reading, cell=ros_cell, n_coefficients=9,
))
