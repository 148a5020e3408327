"""Dempster-Shafer and HIMM fusion against exact combinations, hand values and slow sequential references."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.fusion import walk
from sonargrid_cli.fusion.dempster import build_ds_map, combine, ds_update, masses_from_p
from sonargrid_cli.fusion.himm import build_himm_map
from sonargrid_cli.geometry import Grid, Readings, build_table
from sonargrid_cli.models import ParameterizedModel, StandardModel

from .reference import proposed_p

GRID = Grid(0.1, 24, 20, -1.0, -0.8)
ROW_GRID = Grid(0.125, 20, 20, 0.0, 0.0)  # binary fractions: r of a cell on the axis is exact


# ----------------------------------------------------------------------------- Dempster's rule

@st.composite
def mass_triples(draw):
    """(m(O), m(E), m(U)) >= 0 summing to 1 (to the float rounding of u)."""
    o = draw(st.floats(0.0, 1.0))
    e = draw(st.floats(0.0, 1.0)) * (1.0 - o)
    assume(Fraction(o) + Fraction(e) <= 1)
    return o, e, 1.0 - o - e


def exact(m):
    """The rational masses of a triple: its m(O), m(E) and exactly the rest as m(U)."""
    o, e = Fraction(m[0]), Fraction(m[1])
    return o, e, 1 - o - e


def exact_combine(m1, m2):
    """Dempster's rule on {O, E} in rational arithmetic, from the definition (intersections)."""
    (o1, e1, u1), (o2, e2, u2) = exact(m1), exact(m2)
    k = o1 * e2 + e1 * o2
    return ((o1 * o2 + o1 * u2 + u1 * o2) / (1 - k), (e1 * e2 + e1 * u2 + u1 * e2) / (1 - k),
            u1 * u2 / (1 - k), k)


@settings(max_examples=300, deadline=None)
@given(mass_triples(), mass_triples())
def test_dempster_rule_matches_the_exact_combination(m1, m2):
    k_exact = Fraction(m1[0]) * Fraction(m2[1]) + Fraction(m1[1]) * Fraction(m2[0])
    assume(k_exact < Fraction(999, 1000))  # near K = 1 the floats' 1 - K loses all digits
    got = combine(*m1, *m2)
    for g, x in zip(got, exact_combine(m1, m2)):
        assert g == pytest.approx(float(x), rel=1e-12, abs=1e-15)
    assert sum(got[:3]) == pytest.approx(1.0, abs=1e-12)


@settings(max_examples=200, deadline=None)
@given(mass_triples(), mass_triples())
def test_dempster_rule_is_commutative(m1, m2):
    assume(Fraction(m1[0]) * Fraction(m2[1]) + Fraction(m1[1]) * Fraction(m2[0]) < Fraction(999, 1000))
    np.testing.assert_allclose(combine(*m1, *m2), combine(*m2, *m1), rtol=1e-12, atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(mass_triples(), mass_triples(), mass_triples())
def test_dempster_rule_is_associative_where_no_step_is_total_conflict(m1, m2, m3):
    def conflict(a, b):
        return Fraction(a[0]) * Fraction(b[1]) + Fraction(a[1]) * Fraction(b[0])

    assume(conflict(m1, m2) < 1 and conflict(m2, m3) < 1)
    m12, m23 = exact_combine(m1, m2)[:3], exact_combine(m2, m3)[:3]
    assume(conflict(m12, m3) < 1 and conflict(m1, m23) < 1)
    left, right = exact_combine(m12, m3), exact_combine(m1, m23)
    assert left[:3] == right[:3]  # exactly, in rationals
    # and in floats, away from K = 1, the compiled rule agrees with both
    assume(max(conflict(m1, m2), conflict(m2, m3), left[3], right[3]) < Fraction(99, 100))
    f_left = combine(*combine(*m1, *m2)[:3], *m3)[:3]
    f_right = combine(*m1, *combine(*m2, *m3)[:3])[:3]
    np.testing.assert_allclose(f_left, [float(x) for x in left[:3]], rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(f_right, [float(x) for x in left[:3]], rtol=1e-10, atol=1e-13)


def test_long_chains_of_conflicting_evidence_stay_normalised():
    # renormalising by 1 - K amplifies any rounding in the masses' sum by 1 / (1 - K) per step;
    # 1e4 strongly conflicting readings on one cell must keep the masses a mass function
    rng = np.random.default_rng(11)
    m = (0.0, 0.0, 1.0)
    for p in np.where(rng.random(10_000) < 0.5, rng.uniform(0.9, 0.98, 10_000), rng.uniform(0.02, 0.1, 10_000)):
        o, e, u, k = combine(*m, *masses_from_p(p))
        assert k < 1
        m = (o, e, u)
    assert min(m) >= 0 and sum(m) == pytest.approx(1.0, abs=1e-12)


def test_masses_and_pignistic_by_hand():
    assert masses_from_p(0.9) == pytest.approx((0.8, 0.0, 0.2))
    assert masses_from_p(0.2) == pytest.approx((0.0, 0.6, 0.4))
    # (0.8, 0, 0.2) with (0, 0.6, 0.4): K = 0.48; O = 0.32 / 0.52, E = 0.12 / 0.52, U = 0.08 / 0.52
    o, e, u, k = combine(0.8, 0.0, 0.2, 0.0, 0.6, 0.4)
    assert (o, e, u, k) == pytest.approx((8 / 13, 3 / 13, 2 / 13, 0.48))
    assert o + u / 2 == pytest.approx(9 / 13)  # BetP(O)
    # vacuous masses change nothing
    assert combine(0.3, 0.5, 0.2, 0.0, 0.0, 1.0) == pytest.approx((0.3, 0.5, 0.2, 0.0))


def test_total_conflict_keeps_the_cell_and_reports_k_one():
    assert combine(1.0, 0.0, 0.0, 0.0, 1.0, 0.0) == (1.0, 0.0, 0.0, 1.0)
    assert combine(0.0, 1.0, 0.0, 1.0, 0.0, 0.0) == (0.0, 1.0, 0.0, 1.0)


# ----------------------------------------------------------------------------- the DS map

def random_readings(rng, n, no_echo_rate=0.0, min_range=0.05):
    return Readings(rng.uniform(-0.8, 1.2, n), rng.uniform(-0.6, 1.0, n), rng.uniform(-math.pi, math.pi, n),
                    rng.uniform(min_range, 1.8, n), rng.random(n) < no_echo_rate)


def cell_geometry(grid, sx, sy, heading):
    """r (cells) and alpha (degrees) of every cell centre, arrays (ny, nx), from coordinates."""
    res = grid.resolution
    xs = grid.x0 + (np.arange(grid.nx) + 0.5) * res
    ys = grid.y0 + (np.arange(grid.ny) + 0.5) * res
    dx = (xs[None, :] - sx) / res
    dy = (ys[:, None] - sy) / res
    ux, uy = math.cos(heading), math.sin(heading)
    r = np.hypot(dx, dy)
    alpha = np.abs(np.degrees(np.arctan2(ux * dy - uy * dx, ux * dx + uy * dy)))
    return r, np.where(r == 0, 0.0, alpha)


def reference_ds(readings, grid, model_p, keep):
    """Pignistic map, per-cell conflict sums and K = 1 count: Dempster's rule reading by reading."""
    masses = {}
    conflict = np.zeros(grid.shape)
    events = 0
    for k in np.flatnonzero(keep):
        s = readings.range_m[k] / grid.resolution
        free = bool(readings.no_echo[k])
        r, alpha = cell_geometry(grid, readings.x[k], readings.y[k], readings.heading[k])
        for iy in range(grid.ny):
            for ix in range(grid.nx):
                p = model_p(r[iy, ix], alpha[iy, ix], s, free)
                if p == 0.5:
                    continue
                m2 = (2 * p - 1, 0.0, 2 - 2 * p) if p > 0.5 else (0.0, 1 - 2 * p, 2 * p)
                m1 = masses.get((iy, ix), (0.0, 0.0, 1.0))
                k_ = m1[0] * m2[1] + m1[1] * m2[0]
                if k_ >= 1:
                    events += 1
                    k_ = 1.0
                else:
                    masses[(iy, ix)] = tuple(x / (1 - k_) for x in (
                        m1[0] * m2[0] + m1[0] * m2[2] + m1[2] * m2[0],
                        m1[1] * m2[1] + m1[1] * m2[2] + m1[2] * m2[1], m1[2] * m2[2]))
                conflict[iy, ix] += k_
    bet = np.full(grid.shape, 0.5)
    for (iy, ix), (o, _, u) in masses.items():
        bet[iy, ix] = o + u / 2
    return bet, conflict, events


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([6.0, 15.0]), st.sampled_from([0.5, 1.0]),
       st.sampled_from(["drop", "free"]))
def test_ds_map_equals_the_sequential_reference(seed, p5, p3, policy):
    rng = np.random.default_rng(seed)
    readings = random_readings(rng, 10, no_echo_rate=0.25)
    model = ParameterizedModel(p1=0.03, p2=0.1, p3=p3, p4=0.97, p5=p5)
    table = build_table(readings, GRID, 20.0, 1.5, policy)  # wider than the model: the kernel cuts it
    dsm = build_ds_map(table, model, parts=2)
    model_p = lambda r, a, s, free: proposed_p(r, a, s, 0.03, 0.1, p3, 0.97, p5, free)  # noqa: E731
    kept = np.ones(len(readings), bool) if policy == "free" else ~readings.no_echo
    bet, conflict, events = reference_ds(readings, GRID, model_p, kept)
    np.testing.assert_allclose(dsm.posterior(), bet, atol=1e-12)
    np.testing.assert_allclose(dsm.conflict_map(), conflict, atol=1e-12)
    assert dsm.total_conflict == pytest.approx(conflict.sum(), abs=1e-12)
    assert dsm.total_conflict_events[0] == events == 0
    # each interleaved part is the map of its own readings (cycle = reading index here)
    for part in range(2):
        bet_p, _, _ = reference_ds(readings, GRID, model_p, kept & (readings.cycle % 2 == part))
        np.testing.assert_allclose(dsm.part_posterior(part), bet_p, atol=1e-12)


def test_ds_kernel_counts_total_conflict_and_keeps_the_cell():
    # no bundled model says P = 1, so the cell starts certain O; the standard model gives the
    # sensor's own cell (r = 0, alpha = 0) P = 1 - strength = 0: certain E, K = 1
    readings = Readings(np.array([5.5]) * 0.125, np.array([10.5]) * 0.125, np.zeros(1), np.array([1.0]),
                        np.zeros(1, bool))
    table = build_table(readings, ROW_GRID, 15.0, 1.0)
    model = StandardModel(beta=15, tolerance=0.5, max_occupied=0.98, max_range=50)
    cell = 10 * 20 + 5
    masses = np.zeros((1, ROW_GRID.n_cells, 3))
    masses[0, :, 2] = 1.0
    masses[0, cell] = (1.0, 0.0, 0.0)
    conflict, updates, events = np.zeros((1, ROW_GRID.n_cells)), np.zeros((1, ROW_GRID.n_cells), np.int64), \
        np.zeros(1, np.int64)
    walk.specialise(walk.walk_one, model, ds_update)(model.params(), 15.0, 0.5, table.offsets, table.cell, table.r,
                                                    table.alpha, table.s, table.free, table.cycle, 1,
                                                    (masses, conflict, updates, events, 1))
    assert events[0] == 1
    assert masses[0, cell].tolist() == [1.0, 0.0, 0.0]  # the cell keeps its masses
    assert conflict[0, cell] == 1.0 and updates[0, cell] == 1
    assert conflict[0].sum() == 1.0  # no other cell it reached held an opinion


def test_ds_mean_conflict_and_an_unvisited_map():
    rng = np.random.default_rng(5)
    dsm = build_ds_map(build_table(random_readings(rng, 12), GRID, 15.0, 1.0), ParameterizedModel())
    assert dsm.mean_conflict == pytest.approx(dsm.total_conflict / dsm.updates[0].sum())
    assert 0 < dsm.mean_conflict < 1
    with pytest.raises(ValueError, match="part"):
        dsm.part_posterior(1)
    far = Readings(np.array([50.0]), np.array([50.0]), np.array([0.0]), np.array([1.0]), np.zeros(1, bool))
    empty = build_ds_map(build_table(far, GRID, 15.0, 1.0), ParameterizedModel())
    assert math.isnan(empty.mean_conflict) and np.all(empty.posterior() == 0.5)


# ----------------------------------------------------------------------------- HIMM

def reference_himm(readings, grid, gro=False, order=None, shown=False):
    """Certainty values (ny, nx) by the rules of fusion/himm.py, reading by reading, from coordinates;
    ``shown``: the map shown and scored instead, CV / 15 where a reading touched the cell, else 0.5."""
    cv = np.zeros(grid.shape)
    seen = np.zeros(grid.shape, bool)
    res = grid.resolution
    xs = grid.x0 + (np.arange(grid.nx) + 0.5) * res
    ys = grid.y0 + (np.arange(grid.ny) + 0.5) * res
    for k in (range(len(readings)) if order is None else order):
        s = readings.range_m[k] / res
        free = bool(readings.no_echo[k])
        r, alpha = cell_geometry(grid, readings.x[k], readings.y[k], readings.heading[k])
        echo = None
        if not free:  # the cell centre nearest the echo point, within half a diagonal
            ex = readings.x[k] + readings.range_m[k] * math.cos(readings.heading[k])
            ey = readings.y[k] + readings.range_m[k] * math.sin(readings.heading[k])
            d = np.hypot((xs[None, :] - ex) / res, (ys[:, None] - ey) / res)
            d = np.where(alpha <= 15.0, d, np.inf)
            iy, ix = np.unravel_index(np.argmin(d), d.shape)
            if d[iy, ix] <= math.sqrt(0.5):
                echo = (iy, ix)
        for iy in range(grid.ny):
            for ix in range(grid.nx):
                if alpha[iy, ix] > 15 or r[iy, ix] * math.sin(math.radians(alpha[iy, ix])) > 0.5:
                    continue
                if (iy, ix) != echo and (r[iy, ix] <= s if free else r[iy, ix] < s - 0.5):
                    cv[iy, ix] = max(cv[iy, ix] - 1, 0)
                    seen[iy, ix] = True
        if echo is not None:
            cv[echo] = min(cv[echo] + 3, 15)
            seen[echo] = True
            if gro:
                iy, ix = echo
                window = cv[max(iy - 1, 0):iy + 2, max(ix - 1, 0):ix + 2]
                cv[echo] = min(0.5 * window.sum() + 0.5 * cv[echo], 15)
    return np.where(seen, cv / 15, 0.5) if shown else cv


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans(), st.sampled_from(["drop", "free"]))
def test_himm_map_equals_the_sequential_reference(seed, gro, policy):
    rng = np.random.default_rng(seed)
    # many readings from few poses, mostly of about the same range, so cells clamp at 15 and at 0
    n = 60
    base = random_readings(rng, 4, min_range=0.3)
    pick = rng.integers(0, 4, n)
    ranges = np.where(rng.random(n) < 0.7, base.range_m[pick] + rng.normal(0, 0.03, n), rng.uniform(0.3, 1.8, n))
    readings = Readings(base.x[pick], base.y[pick], base.heading[pick] + rng.normal(0, 0.03, n),
                        np.maximum(ranges, 0.3), rng.random(n) < 0.15)
    if policy == "drop":
        readings = Readings(*(a[~readings.no_echo] for a in (readings.x, readings.y, readings.heading,
                                                             readings.range_m, readings.no_echo)))
    table = build_table(readings, GRID, 25.0, 1.0, "free")
    hm = build_himm_map(table, parts=2, gro=gro)
    np.testing.assert_allclose(hm.cv[0].reshape(GRID.shape), reference_himm(readings, GRID, gro), atol=1e-12)
    np.testing.assert_allclose(hm.posterior(), reference_himm(readings, GRID, gro, shown=True), atol=1e-12)
    for part in range(2):
        order = [k for k in range(len(readings)) if k % 2 == part]
        np.testing.assert_allclose(hm.part_posterior(part), reference_himm(readings, GRID, gro, order, shown=True),
                                   atol=1e-12)


def along_x(*rows_and_ranges, no_echo=None):
    """Readings from the centres of cells (0, row), aiming along +x, with ranges in cells."""
    n = len(rows_and_ranges)
    rows = np.array([rr[0] for rr in rows_and_ranges], float)
    ranges = np.array([rr[1] for rr in rows_and_ranges], float)
    return Readings(np.full(n, 0.0625), (rows + 0.5) * 0.125, np.zeros(n), ranges * 0.125,
                    np.zeros(n, bool) if no_echo is None else np.asarray(no_echo))


def himm_cv(readings, **kwargs):
    return build_himm_map(build_table(readings, ROW_GRID, 15.0, 1.0, "free"), **kwargs).cv[0].reshape(20, 20)


def test_himm_order_matters_and_clamps_at_zero():
    # echo at cell (10, 10), then a longer reading through it: 0 + 3 - 1 = 2; reversed, the
    # decrement hits 0 first and is clamped, so 0 + 3 = 3
    forward = along_x((10, 10), (10, 14))
    backward = along_x((10, 14), (10, 10))
    assert himm_cv(forward)[10, 10] == 2 and himm_cv(backward)[10, 10] == 3
    assert himm_cv(forward)[10, 14] == 3 and himm_cv(forward)[10, 3] == 0
    assert himm_cv(forward)[11, 10] == 0  # a cell off the axis is not touched


def test_himm_clamps_at_fifteen_and_a_free_reading_decrements_to_max_range():
    cv = himm_cv(along_x(*[(10, 10)] * 6))
    assert cv[10, 10] == 15  # 6 x 3 = 18, clamped
    cv = himm_cv(along_x(*[(10, 10)] * 6, (10, 12)))
    assert cv[10, 10] == 14
    # a no-echo reading of max range 7 cells: the axis cells with r <= 7 lose 1, no cell gains
    cv = himm_cv(along_x(*[(5, 8)] * 3, (5, 7), no_echo=[False] * 3 + [True]))
    assert cv[5, 8] == 9 - 0  # r = 8 > 7: beyond the free reading's max range, untouched
    cv = himm_cv(along_x(*[(5, 7)] * 3, (5, 7), no_echo=[False] * 3 + [True]))
    assert cv[5, 7] == 8  # r = 7 <= 7: decremented


def test_himm_unseen_cells_are_unknown():
    # one echo at cell (10, 10): the axis cells before it are seen (CV 0, shown 0), the echo
    # cell 3 / 15, and every cell no reading touched 0.5, not HIMM's CV 0 (certain free)
    hm = build_himm_map(build_table(along_x((10, 10)), ROW_GRID, 15.0, 1.0), parts=2)
    shown = hm.posterior()
    assert shown[10, 10] == pytest.approx(0.2) and shown[10, 3] == 0.0
    assert shown[11, 10] == 0.5 and shown[10, 15] == 0.5 and shown[0, 0] == 0.5
    assert np.count_nonzero(shown != 0.5) == 11  # cells 0..9 of row 10 and the echo cell
    # reading 0 is of cycle 0: part 1 saw nothing, so all of it is unknown
    assert np.array_equal(hm.part_posterior(0), shown) and np.all(hm.part_posterior(1) == 0.5)


def test_himm_growth_rate_operator_by_hand():
    # 1: echo at (10, 10): 0 + 3, neighbours 0 -> 3
    # 2: echo at (10, 11) (row 11): 0 + 3 + 0.5 * 3 (its neighbour (10, 10)) -> 4.5
    # 3: echo at (10, 10) again: 3 + 3 + 0.5 * 4.5 -> 8.25 (its row-10 neighbours are 0)
    readings = along_x((10, 10), (11, 10), (10, 10))
    cv = himm_cv(readings, gro=True)
    assert cv[10, 10] == 8.25 and cv[11, 10] == 4.5
    assert himm_cv(readings)[10, 10] == 6  # without the GRO
    # clamped at 15, and a corner cell sees only its in-grid neighbours
    cv = himm_cv(along_x(*[(10, 10)] * 5), gro=True)
    assert cv[10, 10] == 15
    cv = himm_cv(along_x((19, 19), (18, 19)), gro=True)
    assert cv[19, 19] == 3 and cv[18, 19] == 4.5
    # an edge cell's neighbourhood does not wrap to the next row: echo at (row 11, ix 0) from
    # a reading aiming -x, then one at (row 10, ix 19), whose flat index + 1 is (row 11, ix 0)
    wrap = Readings(np.array([5.5, 0.5]) * 0.125, np.array([11.5, 10.5]) * 0.125, np.array([math.pi, 0.0]),
                    np.array([5.0, 19.0]) * 0.125, np.zeros(2, bool))
    cv = himm_cv(wrap, gro=True)
    assert cv[11, 0] == 3 and cv[10, 19] == 3


def test_himm_refuses_a_table_too_narrow():
    readings = along_x((10, 10))
    with pytest.raises(ParameterError, match="wider than the table"):
        build_himm_map(build_table(readings, ROW_GRID, 10.0, 1.0))
    with pytest.raises(ParameterError, match="Region 1"):
        build_himm_map(build_table(readings, ROW_GRID, 15.0, 0.5))


def test_batched_ds_kernel_counts_total_conflict_as_the_per_set_kernel():
    # called with max_occupied = 1 (the class refuses it): the first reading (s = 0.25 cells)
    # gives the sensor's own cell P = 1, certain O; the second (s = 8 cells) P = 0, certain E: K = 1
    from sonargrid_cli.fusion.dempster import ds_read_out_many, ds_update_many

    readings = Readings(np.array([5.5, 5.5]) * 0.125, np.array([10.5, 10.5]) * 0.125, np.zeros(2),
                        np.array([0.03125, 1.0]), np.zeros(2, bool))
    table = build_table(readings, ROW_GRID, 15.0, 1.0)
    params = np.array([[15.0, 0.5, 1.0, 50.0], [15.0, 0.5, 0.98, 50.0]])
    n, cell = ROW_GRID.n_cells, 10 * 20 + 5
    args = (table.offsets, table.cell, table.r, table.alpha, table.s, table.free, table.cycle)
    many = (np.zeros((2, 1, n, 3)), np.zeros((2, 1, n)), np.zeros((2, 1, n), np.int64), np.zeros((2, 1), np.int64))
    state = (np.zeros(2 * n), np.zeros(2 * n), np.ones(2 * n), np.zeros(2 * n), np.zeros(2 * n, np.int64),
             np.zeros(2, np.int64), 1, n)
    walk.specialise(walk.walk_many, "standard", ds_update_many)(params, 15.0, 0.5, *args, 1, state)
    ds_read_out_many(state, np.array([1, 0]), *many)
    for k, member in ((0, 1), (1, 0)):
        masses = np.zeros((1, n, 3))
        masses[0, :, 2] = 1.0
        one = (masses, np.zeros((1, n)), np.zeros((1, n), np.int64), np.zeros(1, np.int64))
        walk.specialise(walk.walk_one, "standard", ds_update)(params[k], 15.0, 0.5, *args, 1, (*one, 1))
        for got, want in zip(many, one):
            assert np.array_equal(got[member], want)
    assert many[3][1, 0] == 1 and many[0][1, 0, cell].tolist() == [1.0, 0.0, 0.0]  # the K = 1 set keeps its O
    assert many[3][0, 0] == 0  # max_occupied 0.98: no total conflict


@pytest.mark.parametrize("name", ["bayes", "dempster-shafer", "himm"])
def test_every_rule_meets_the_fusion_interface(name):
    """Each registered rule's maps are what rules.FusedMap / FusedMaps write down, and a batched
    rule's K maps equal its one-set maps (the sweep runs the first, map and report the second)."""
    from sonargrid_cli.fusion import rules

    rule = rules.get(name)
    readings = Readings(np.array([1.0, 1.1, 1.2]), np.array([1.3, 1.3, 1.25]), np.array([0.0, 10.0, -5.0]),
                        np.array([0.9, 1.0, 0.4]), np.zeros(3, bool))
    table = build_table(readings, ROW_GRID, 40.0, 2.0)
    models = [ParameterizedModel(p5=15.0), ParameterizedModel(p5=25.0, p3=1.5)]
    one = [rule.build(table, m, parts=2) for m in models]
    for built in one:
        assert isinstance(built, rules.FusedMap)
        assert built.posterior().shape == ROW_GRID.shape and built.part_posterior(1).shape == ROW_GRID.shape
        assert set(built.measures()) == set(rule.measures)
    many = rule.build_many(table, models, parts=2)  # one pass, or a stack of single builds
    assert isinstance(many, rules.FusedMaps)
    assert many.posteriors().shape == (2, *ROW_GRID.shape)
    assert (many.moments is None) == (one[0].moments is None)
    for k, built in enumerate(one):
        np.testing.assert_array_equal(many.posteriors()[k], built.posterior())
        np.testing.assert_array_equal(many.part_posteriors(1)[k], built.part_posterior(1))
        assert many.sampled_cells[k] == built.sampled_cells
        for column, values in many.measures().items():
            assert values[k] == pytest.approx(built.measures()[column], rel=1e-12)


def test_himm_constants_are_options_a_kernel_takes():
    # hand-counted, as the tests above: echo cell (10, 10) hit twice with I+ = 4 (8), then a
    # longer reading through it takes I- = 2.5 (5.5); a third hit would pass the ceiling 9 (9.5): 9
    cv = himm_cv(along_x((10, 10), (10, 10), (10, 14)), increment=4.0, decrement=2.5, ceiling=9.0)
    assert cv[10, 10] == 5.5 and cv[10, 14] == 4.0 and cv[10, 3] == 0
    cv = himm_cv(along_x(*[(10, 10)] * 3), increment=4.0, decrement=2.5, ceiling=9.0)
    assert cv[10, 10] == 9.0
    hm = build_himm_map(build_table(along_x((10, 10)), ROW_GRID, 15.0, 1.0), increment=4.0, ceiling=9.0)
    assert hm.posterior()[10, 10] == pytest.approx(4 / 9)  # shown as CV / ceiling
    with pytest.raises(ValueError, match="increment"):
        build_himm_map(build_table(along_x((10, 10)), ROW_GRID, 15.0, 1.0), increment=-1.0)


def test_a_rule_label_names_the_options_off_their_defaults_and_reads_back():
    from sonargrid_cli.errors import ParameterError
    from sonargrid_cli.fusion import rules

    every = rules.get("himm").check_options({"gro": True, "increment": 1e20})
    assert every == {"gro": True, "increment": 1e20, "decrement": 1.0, "ceiling": 15.0}
    text = rules.label("himm", every)
    assert text == "himm+gro+increment=1e+20"  # an exponent's + is no separator
    assert rules.parse_label(text) == (rules.HIMM, every)
    assert rules.label("himm", rules.HIMM.defaults) == "himm" and rules.label("bayes") == "bayes"
    assert rules.parse_label("himm+gro")[1]["gro"] is True
    with pytest.raises(ParameterError, match=r"fusion 'himm' option increment: expected a number \(got 'x'\)"):
        rules.parse_label("himm+increment=x")
    with pytest.raises(ParameterError, match="fusion 'himm' has no option 'grow' \\(did you mean 'gro'\\?\\)"):
        rules.parse_label("himm+grow")


@pytest.mark.parametrize("name, options", [("himm", {"gro": True, "increment": 4.0}),
                                           ("ros-layer", {"clear_on_max_reading": True})])
def test_a_rule_without_a_batched_pass_stacks_its_single_builds_with_their_options(name, options):
    """build_many of a rule with no batched kernel: each set's map is the rule's own build of that
    set with the options given, set axis first, down to the parts, moments and measures."""
    from sonargrid_cli.fusion import rules
    from sonargrid_cli.models import RosRangeModel

    rule = rules.get(name)
    assert not rule.batched
    models = [RosRangeModel(max_angle=a, max_range=40.0) for a in (8.0, 12.0, 15.0)]
    table = build_table(random_readings(np.random.default_rng(7), 40, no_echo_rate=0.3), GRID, 15.0, 4.0, "free")
    stacked = rule.build_many(table, models, parts=2, **options)
    singles = [rule.build(table, m, parts=2, **options) for m in models]
    plain = rule.build_many(table, models, parts=2)
    assert not np.array_equal(stacked.posteriors(), plain.posteriors())  # the options reached every build
    np.testing.assert_array_equal(stacked.posteriors(), np.stack([s.posterior() for s in singles]))
    np.testing.assert_array_equal(stacked.part_posteriors(1), np.stack([s.part_posterior(1) for s in singles]))
    np.testing.assert_array_equal(stacked.sampled_cells, [s.sampled_cells for s in singles])
    assert stacked.moments is None and all(s.moments is None for s in singles)
    assert stacked.measures() == {} == singles[0].measures()


def test_stacked_maps_put_the_set_axis_first_in_every_read_out():
    from types import SimpleNamespace

    from sonargrid_cli.fusion.rules import StackedMaps

    def one(k):
        return SimpleNamespace(posterior=lambda: np.full((2, 3), k / 10), part_posterior=lambda part: np.full((2, 3), k + part),
                               moments=(np.full(6, k), np.zeros(6), np.ones(6)), sampled_cells=k,
                               measures=lambda: {"conflict": k / 4, "events": k})

    maps = StackedMaps((one(1), one(2)))
    np.testing.assert_array_equal(maps.posteriors()[:, 0, 0], [0.1, 0.2])
    np.testing.assert_array_equal(maps.part_posteriors(3)[:, 1, 2], [4.0, 5.0])
    np.testing.assert_array_equal(maps.moments[0][:, 0], [1, 2])
    np.testing.assert_array_equal(maps.sampled_cells, [1, 2])
    measures = maps.measures()
    assert set(measures) == {"conflict", "events"} and measures["conflict"].dtype == np.float64
    np.testing.assert_array_equal(measures["conflict"], [0.25, 0.5])
    assert StackedMaps((one(1), SimpleNamespace(**{**vars(one(2)), "moments": None}))).moments is None
