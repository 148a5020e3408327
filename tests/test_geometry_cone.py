"""The cone table: each reading's rows equal the plain formula's, stably sorted by alpha."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sonargrid_cli.geometry.cone import _stable_order, build_cone_table


def test_stable_order_matches_numpy_stable_argsort_with_ties():
    rng = np.random.default_rng(3)
    for n in (0, 1, 2, 3, 7, 64, 200, 1025):
        key = rng.integers(0, 5, n).astype(np.float64)  # many ties: stability matters
        padded = np.concatenate([[9.0, -9.0], key])  # the key is read from an offset
        order = np.empty(n, dtype=np.int64)
        _stable_order(padded, 2, n, order, np.empty(n, dtype=np.int64))
        assert np.array_equal(order, np.argsort(key, kind="stable"))


def _raster_rows(cx, cy, heading, reach, cone, nx, ny):
    """The reference: every cell of the reach's bounding box by the plain formula (a sqrt and an
    atan2 for each, no shortcut), kept when within reach and cone, in raster order."""
    ux, uy = math.cos(heading), math.sin(heading)
    rows = []
    for iy in range(max(math.ceil(cy - reach - 0.5), 0), min(math.floor(cy + reach - 0.5) + 1, ny)):
        for ix in range(max(math.ceil(cx - reach - 0.5), 0), min(math.floor(cx + reach - 0.5) + 1, nx)):
            dx, dy = ix + 0.5 - cx, iy + 0.5 - cy
            dist = math.sqrt(dx * dx + dy * dy)
            if dist > reach:
                continue
            angle = 0.0 if dist == 0.0 else abs(math.degrees(math.atan2(ux * dy - uy * dx, ux * dx + uy * dy)))
            if angle <= cone:
                rows.append((iy * nx + ix, dist, angle))
    return rows


@pytest.mark.parametrize("cone", [6.0, 27.0, 88.9, 89.0, 90.0, 120.0, 180.0])
def test_rows_equal_a_stable_sort_of_the_plain_raster_rows_on_random_cones(cone):
    rng = np.random.default_rng(12)
    nx, ny, k = 40, 30, 25
    cx, cy = rng.uniform(0, nx, k), rng.uniform(0, ny, k)
    heading, reach = rng.uniform(-np.pi, np.pi, k), rng.uniform(0.3, 25.0, k)
    cx[0], cy[0], heading[0] = 20.5, 15.5, 0.0  # a sensor at a cell centre: its own cell, r = 0
    offsets, cell, r, alpha = build_cone_table(cx, cy, heading, reach, cone, nx, ny)
    assert offsets[-1] == cell.size == r.size == alpha.size
    for i in range(k):
        rows = _raster_rows(cx[i], cy[i], heading[i], reach[i], cone, nx, ny)
        c0 = np.array([c for c, _, _ in rows], np.int32)
        r0, a0 = np.array([d for _, d, _ in rows]), np.array([a for _, _, a in rows])
        order = np.argsort(a0, kind="stable")
        a, b = offsets[i], offsets[i + 1]
        assert b - a == len(rows)
        assert np.array_equal(cell[a:b], c0[order])
        assert np.array_equal(r[a:b], r0[order]) and np.array_equal(alpha[a:b], a0[order])


def test_buffers_grow_when_the_rows_outgrow_the_first_capacity():
    rng = np.random.default_rng(4)
    k, nx, ny = 60, 40, 30
    args = (rng.uniform(0, nx, k), rng.uniform(0, ny, k), rng.uniform(-np.pi, np.pi, k), rng.uniform(0.3, 25.0, k),
            35.0, nx, ny)
    sized = build_cone_table(*args)
    for capacity in (1, 16, 1000):  # grown many times, from a single row up
        grown = build_cone_table(*args, capacity)
        assert all(np.array_equal(x, y) for x, y in zip(grown, sized))
    assert sized[0][-1] > 1000
