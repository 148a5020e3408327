"""The fusion rule ``ros-layer``: ROS' ``range_sensor_layer`` update, as its code computes it.

Source: DLu/navigation_layers, ``range_sensor_layer/src/range_sensor_layer.cpp`` (line numbers
of the fetched HEAD) and ``cfg/RangeSensorLayer.cfg``. The ``ros`` model's values fused by
summed log-odds (rule ``bayes``) are the layer's sensor model; the layer itself does more
around it, and this rule does what it does, reading by reading in log order:

- the cell holding the echo point is set to cost 233 (``setCost(aa, ab, 233)``, 296), which
  throws away what the cell held, on every reading;
- every cell of the bounding box of the sensor and the two cone edges' ends at 1.2 x range
  (300-323; ``inflate_cone`` at its default 1, so no triangle test, 339) is updated by
  ``update_cell`` (381-403): the sensor model at the cell centre, Bayes' rule against the
  prior ``cost / 254``, and the result stored as a byte, ``(unsigned char)(p * 254)``
  (``to_cost``, range_sensor_layer.h:64-67): so costs 0 and 254 never move again (0 x
  anything is 0), and values drift down a step where truncation bites;
- a reading at the sensor's maximum range (here: a no-echo reading, kept by
  ``max_range_policy: free``) is an ordinary reading at that range when
  ``clear_on_max_reading`` is off (ROS' default, the .cfg; processVariableRangeMsg, 237-248),
  else it clears the whole box (sensor = 0, 388-389).

The map shown and scored is cost / 254; cells no reading reached keep the layer's
``default_value_ = to_cost(0.5) = 127`` (29), 0.5. Indices follow ``worldToMap``
(bounds-checked) and ``worldToMapNoBounds`` (C's truncation toward zero) of
``costmap_2d``; the box is limited to the grid as at 326-329 (its upper bound is
inclusive of ``size``, which ``update_cell``'s own ``worldToMap`` then drops; a box wholly
off the grid updates nothing here, where ROS' unsigned loop bound would run on). Not
modelled: ``use_decay``, ``inflate_cone`` below 1, and the clear and mark thresholds, which
only shape what the layer passes to the master costmap, not its own costs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import ParameterError
from ..geometry import GeometryTable, Grid

LETHAL = 254.0  # costmap_2d::LETHAL_OBSTACLE: to_prob / to_cost's scale
ECHO_COST = 233  # range_sensor_layer.cpp:296
UNKNOWN_COST = 127  # to_cost(0.5)
BOX_REACH = 1.2  # range_sensor_layer.cpp:303-314: the cone's edges out to 1.2 x range


@njit(cache=True, nogil=True)
def _truncate(v):
    """C's ``(int)`` of a double: toward zero."""
    return int(v)


@njit(cache=True, nogil=True)
def sensor_model(r, phi, theta, max_angle, phi_v, resolution):
    """``RangeSensorLayer::sensor_model`` (145-161) with ``gamma`` (119-125) and ``delta`` (127-130); metres, radians."""
    gamma = 0.0 if abs(theta) > max_angle else 1.0 - (theta / max_angle) ** 2
    lbda = (1.0 - (1.0 + math.tanh(2.0 * (phi - phi_v))) / 2.0) * gamma
    d = resolution
    if phi >= 0.0 and phi < r - 2.0 * d * r:
        return (1.0 - lbda) * 0.5
    elif phi < r - d * r:
        return lbda * 0.5 * ((phi - (r - 2.0 * d * r)) / (d * r)) ** 2 + (1.0 - lbda) * 0.5
    elif phi < r + d * r:
        j = (r - phi) / (d * r)
        return lbda * ((1.0 - 0.5 * j ** 2) - 0.5) + 0.5
    return 0.5


@njit(cache=True, nogil=True)
def _to_cost(p):
    """``to_cost``: ``(unsigned char)(p * 254)``; NaN (0/0 at a stuck cell being cleared) gives 0 as x86 does."""
    if p != p:
        return 0
    return int(p * LETHAL)


@njit(cache=True, nogil=True)
def _update(costs, seen, row, ox, oy, theta, r, clear, max_angle, phi_v, res, nx, ny):
    """One reading into ``costs[row]`` (bytes as int16), positions in metres from the grid's corner."""
    tx = ox + r * math.cos(theta)
    ty = oy + r * math.sin(theta)
    if tx >= 0.0 and ty >= 0.0:
        ax, ay = _truncate(tx / res), _truncate(ty / res)
        if ax < nx and ay < ny:
            costs[row, ay * nx + ax] = ECHO_COST
            seen[row, ay * nx + ax] = True
    o_x, o_y = _truncate(ox / res), _truncate(oy / res)
    a_x = _truncate((ox + math.cos(theta - max_angle) * r * BOX_REACH) / res)
    a_y = _truncate((oy + math.sin(theta - max_angle) * r * BOX_REACH) / res)
    b_x = _truncate((ox + math.cos(theta + max_angle) * r * BOX_REACH) / res)
    b_y = _truncate((oy + math.sin(theta + max_angle) * r * BOX_REACH) / res)
    x0, x1 = max(0, min(o_x, a_x, b_x)), min(nx, max(o_x, a_x, b_x))
    y0, y1 = max(0, min(o_y, a_y, b_y)), min(ny, max(o_y, a_y, b_y))
    for x in range(x0, x1 + 1):
        if x >= nx:  # update_cell's worldToMap
            continue
        for y in range(y0, y1 + 1):
            if y >= ny:
                continue
            wx, wy = (x + 0.5) * res, (y + 0.5) * res  # mapToWorld: the cell centre
            dx, dy = wx - ox, wy - oy
            t = math.atan2(dy, dx) - theta
            t = math.atan2(math.sin(t), math.cos(t))  # angles::normalize_angle
            phi = math.sqrt(dx * dx + dy * dy)
            sensor = 0.0 if clear else sensor_model(r, phi, t, max_angle, phi_v, res)
            c = y * nx + x
            prior = costs[row, c] / LETHAL
            prob_occ = sensor * prior
            prob_not = (1.0 - sensor) * (1.0 - prior)
            costs[row, c] = _to_cost(prob_occ / (prob_occ + prob_not) if prob_occ + prob_not != 0.0 else math.nan)
            seen[row, c] = True


@njit(cache=True, nogil=True)
def accumulate_layer(x, y, heading, s, free, cycle, parts, clear_on_max, max_angle, phi_v, res, nx, ny,
                     costs, seen):
    """Every reading, in log order, into ``costs`` (row 0 the log, rows 1.. the parts when parts > 1)."""
    for k in range(s.size):
        clear = free[k] and clear_on_max
        ox, oy, r = x[k] * res, y[k] * res, s[k] * res
        _update(costs, seen, 0, ox, oy, heading[k], r, clear, max_angle, phi_v, res, nx, ny)
        if parts > 1:
            _update(costs, seen, 1 + cycle[k] % parts, ox, oy, heading[k], r, clear, max_angle, phi_v, res, nx, ny)


@dataclass(frozen=True)
class LayerMap:
    """The layer's costs (maps, cells), bytes 0..254: row 0 the whole log, rows 1.. the parts."""

    grid: Grid
    parts: int
    costs: np.ndarray
    seen: np.ndarray

    def posterior(self) -> np.ndarray:
        """cost / 254, shape (ny, nx): 0.5 where no reading reached (the layer's 127)."""
        return (self.costs[0] / LETHAL).reshape(self.grid.shape)

    def part_posterior(self, part: int) -> np.ndarray:
        """The map of the readings of firing cycles ``part, part + parts, ...`` alone."""
        if not 0 <= part < self.parts:
            raise ValueError(f"part must lie in [0, {self.parts}) (got {part})")
        return (self.costs[0 if self.parts == 1 else 1 + part] / LETHAL).reshape(self.grid.shape)

    moments = None  # the layer keeps no per-reading values: no VSDNS

    @property
    def sampled_cells(self) -> int:
        """Cells of the whole-log map some reading updated."""
        return int(np.count_nonzero(self.seen[0]))

    def measures(self) -> dict:
        return {}


def build_layer_map(table: GeometryTable, model, parts: int = 1, clear_on_max_reading: bool = False) -> LayerMap:
    """Apply every reading of ``table`` as ``range_sensor_layer`` does, with the ``ros`` model's parameters."""
    if parts < 1:
        raise ValueError(f"parts must be >= 1 (got {parts})")
    if getattr(model, "name", None) != "ros":
        raise ParameterError(f"fusion 'ros-layer' is ROS' range_sensor_layer: it takes model 'ros' "
                             f"(got {getattr(model, 'name', model)!r})")
    grid = table.grid
    if not math.isclose(model.resolution, grid.resolution, rel_tol=1e-12):
        raise ParameterError(f"fusion 'ros-layer': the ros model's resolution {model.resolution:g} must be the "
                             f"grid's {grid.resolution:g} (the layer's band fraction is its costmap's resolution)")
    rows = 1 if parts == 1 else parts + 1
    costs = np.full((rows, grid.n_cells), UNKNOWN_COST, dtype=np.int16)
    seen = np.zeros((rows, grid.n_cells), dtype=np.bool_)
    accumulate_layer(np.asarray(table.x, np.float64), np.asarray(table.y, np.float64),
                     np.asarray(table.heading, np.float64), np.asarray(table.s, np.float64),
                     np.asarray(table.free, np.bool_), np.asarray(table.cycle, np.int64), parts,
                     bool(clear_on_max_reading), math.radians(model.max_angle), model.phi_v, grid.resolution,
                     grid.nx, grid.ny, costs, seen)
    return LayerMap(grid, parts, costs, seen)
