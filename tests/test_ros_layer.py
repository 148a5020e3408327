"""The ``ros-layer`` rule (fusion/ros_layer.py) against a slow port of ROS' range_sensor_layer.

The reference is written from DLu/navigation_layers ``range_sensor_layer/src/range_sensor_layer.cpp``
(``updateCostmap`` 250-378, ``update_cell`` 381-403, ``sensor_model`` 145-161, ``gamma``
119-125, ``delta`` 127-130) and ``range_sensor_layer.h`` (``to_prob``/``to_cost`` 60-67),
statement by statement in plain Python with a dict of byte costs, readings in log order:
the echo cell set to 233 (296), the box of the sensor and the cone's edges at 1.2 x range
(300-329), every box cell's Bayes update stored as ``(unsigned char)(p * 254)``, and
``clear_on_max_reading`` (237-248: a max-range reading clears the box, else is a reading).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.fusion import rules
from sonargrid_cli.geometry import Grid, Readings, build_table
from sonargrid_cli.models import MrptModel, RosRangeModel

GRID = Grid(0.1, 40, 32, -0.5, -0.4)


def port(readings, grid, max_angle_deg, phi_v, clear_on_max_reading, order=None):
    """Byte costs (ny, nx) of range_sensor_layer after ``readings`` (one Range message each)."""
    res, nx, ny = grid.resolution, grid.nx, grid.ny
    cost = {}  # (x, y) -> byte; absent: default_value_ = to_cost(0.5) = int(0.5 * 254) = 127
    max_angle = math.radians(max_angle_deg)

    def world_to_map(wx, wy):  # costmap_2d::worldToMap, origin at the grid's corner
        if wx < 0 or wy < 0:
            return None
        mx, my = int(wx / res), int(wy / res)
        return (mx, my) if mx < nx and my < ny else None

    def model(r, phi, theta):
        lbda = (1 - (1 + math.tanh(2 * (phi - phi_v))) / 2) * (0.0 if abs(theta) > max_angle
                                                                  else 1 - (theta / max_angle) ** 2)
        d = res
        if 0.0 <= phi < r - 2 * d * r:
            return (1 - lbda) * 0.5
        if phi < r - d * r:
            return lbda * 0.5 * ((phi - (r - 2 * d * r)) / (d * r)) ** 2 + (1 - lbda) * 0.5
        if phi < r + d * r:
            return lbda * ((1 - 0.5 * ((r - phi) / (d * r)) ** 2) - 0.5) + 0.5
        return 0.5

    for k in (range(len(readings)) if order is None else order):
        ox, oy = readings.x[k] - grid.x0, readings.y[k] - grid.y0
        theta, r = readings.heading[k], readings.range_m[k]
        clear = bool(readings.no_echo[k]) and clear_on_max_reading
        target = world_to_map(ox + r * math.cos(theta), oy + r * math.sin(theta))
        if target is not None:
            cost[target] = 233
        corners = [(int(ox / res), int(oy / res))]
        for side in (-1, 1):
            corners.append((int((ox + math.cos(theta + side * max_angle) * r * 1.2) / res),
                            int((oy + math.sin(theta + side * max_angle) * r * 1.2) / res)))
        bx0, bx1 = max(0, min(c[0] for c in corners)), min(nx, max(c[0] for c in corners))
        by0, by1 = max(0, min(c[1] for c in corners)), min(ny, max(c[1] for c in corners))
        for x in range(bx0, bx1 + 1):
            for y in range(by0, by1 + 1):
                wx, wy = (x + 0.5) * res, (y + 0.5) * res
                if world_to_map(wx, wy) is None:
                    continue
                dx, dy = wx - ox, wy - oy
                t = math.atan2(dy, dx) - theta
                t = math.atan2(math.sin(t), math.cos(t))
                sensor = 0.0 if clear else model(r, math.hypot(dx, dy), t)
                prior = cost.get((x, y), 127) / 254
                occ, nocc = sensor * prior, (1 - sensor) * (1 - prior)
                cost[(x, y)] = 0 if occ + nocc == 0 else int(occ / (occ + nocc) * 254)
    out = np.full(grid.shape, 127)
    for (x, y), c in cost.items():
        out[y, x] = c
    return out


def layer(readings, grid=GRID, clear=False, parts=1, **params):
    table = build_table(readings, grid, 5.0, 0.5, "free")
    model = RosRangeModel(resolution=grid.resolution, max_range=50.0, **params)
    return rules.get("ros-layer").build(table, model, parts=parts, clear_on_max_reading=clear)


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans(), st.sampled_from([(15.0, 1.2), (8.0, 0.6), (30.0, 2.4)]))
def test_layer_equals_the_port_of_range_sensor_layer(seed, clear, params):
    rng = np.random.default_rng(seed)
    n = 40  # few poses, many readings: cells reach 0 and 254, the echo cells are reset again and again
    base = rng.integers(0, 5, n)
    xs, ys = rng.uniform(0.0, 3.4, 5)[base], rng.uniform(0.0, 2.7, 5)[base]
    readings = Readings(xs, ys, rng.uniform(-math.pi, math.pi, 5)[base] + rng.normal(0, 0.05, n),
                        rng.uniform(0.15, 2.0, 5)[base] + rng.normal(0, 0.02, n), rng.random(n) < 0.2)
    built = layer(readings, clear=clear, parts=2, max_angle=params[0], phi_v=params[1])
    want = port(readings, GRID, params[0], params[1], clear)
    np.testing.assert_array_equal(built.costs[0].reshape(GRID.shape), want)
    np.testing.assert_array_equal(built.posterior(), want / 254)
    for part in range(2):
        order = [k for k in range(n) if k % 2 == part]
        np.testing.assert_array_equal(built.part_posterior(part) * 254,
                                      port(readings, GRID, params[0], params[1], clear, order))


def one_reading(range_m, no_echo=False, heading=0.0):
    return Readings(np.array([0.55]), np.array([1.55]), np.array([heading]), np.array([range_m]),
                    np.array([no_echo]))


def test_the_echo_cell_is_reset_to_233_on_every_reading():
    # sensor at (0.55, 1.55) m - corner (-0.5, -0.4): cell (10, 19); a 1.0 m echo lands in cell (20, 19).
    # Ten readings make it occupied; one more resets it to 233 before its own update, so it never
    # climbs past what 233 and one update give.
    grid_cell = (19, 20)
    once = layer(one_reading(1.0)).costs[0].reshape(GRID.shape)[grid_cell]
    ten = Readings(*(np.repeat(a, 10) for a in (np.array([0.55]), np.array([1.55]), np.array([0.0]),
                                                np.array([1.0]), np.array([False]))))
    assert layer(ten).costs[0].reshape(GRID.shape)[grid_cell] == once
    # phi = 1.0 (centre of cell 20 is 1.0 m from the sensor), theta 0: lambda = delta(1.0)
    # = 1 - (1 + tanh(-0.4)) / 2 = 0.689974, J = 0, sensor = lambda / 2 + 1/2 = 0.844987;
    # prior 233/254: p = 0.983735, to_cost int(249.87) = 249
    lam = 1 - (1 + math.tanh(2 * (1.0 - 1.2))) / 2
    s = lam * 0.5 + 0.5
    p = s * (233 / 254) / (s * (233 / 254) + (1 - s) * (21 / 254))
    assert once == int(p * 254) == 249


def test_zero_costs_stick_and_the_clear_box_reaches_past_the_range():
    # a no-echo reading of 1.5 m with clear_on_max_reading clears the box out to 1.2 x 1.5 m:
    # cells beyond the range on the axis too (phi 1.65 m), and the sensor's own row behind it
    cleared = layer(one_reading(1.5, no_echo=True), clear=True).costs[0].reshape(GRID.shape)
    assert cleared[19, 10 + 16] == 0 and cleared[19, 10] == 0  # (0.55 + 1.65 + 0.5) / 0.1 = 27.0: cell 26
    assert cleared[19, 30] == 127  # 2.55 m: beyond 1.2 x 1.5 + the cell
    # then echoes at 1.0 m: the cleared cells before the echo stay 0 (0 x anything), the echo cell
    # alone leaves 0, by the 233 mark
    both = Readings(np.array([0.55] * 6), np.array([1.55] * 6), np.zeros(6), np.array([1.5] + [1.0] * 5),
                    np.array([True] + [False] * 5))
    costs = layer(both, clear=True).costs[0].reshape(GRID.shape)
    assert costs[19, 15] == 0 and costs[19, 20] == 249
    # without clear_on_max_reading (ROS' default) the no-echo reading is a reading at 1.5 m: its echo cell marked
    costs = layer(one_reading(1.5, no_echo=True)).costs[0].reshape(GRID.shape)
    assert costs[19, 25] > 200 and costs[19, 15] < 127


def test_the_layer_takes_the_ros_model_at_the_grids_resolution():
    table = build_table(one_reading(1.0), GRID, 5.0, 0.5)
    with pytest.raises(ParameterError, match="takes model 'ros'"):
        rules.get("ros-layer").build(table, MrptModel())
    with pytest.raises(ParameterError, match="resolution"):
        rules.get("ros-layer").build(table, RosRangeModel(resolution=0.05))
