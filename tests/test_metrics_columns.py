"""The sweep's results columns: evaluate_point fills exactly RESULT_COLUMNS, and the new measures equal
those of the paper's explicit L x M x N stack built reading by reading."""

import math

import numpy as np
import pytest

from sonargrid_cli.geometry import Grid, build_table
from sonargrid_cli.geometry.poses import Readings
from sonargrid_cli.metrics import derivative_noise
from sonargrid_cli.sweep.evaluate import RESULT_COLUMNS, evaluate_point, result_columns
from sonargrid_cli.sweep.measures import MeasureOptions, context_for, prediction_sets

from .reference import (
    proposed_p,
    reference_literal_vsdns,
    reference_noise_known,
    reference_occupied_agreement,
    reference_seen_vsdns,
    reference_stack,
    stack_posterior,
)

PARAMS = {"p1": 0.03, "p2": 0.15, "p3": 0.5, "p4": 0.97, "p5": 20.0}
# 12 x 8 cells of 0.2 m; the grid covers part of the scene only, so some readings reach no cell
GRID = Grid(0.2, 12, 8, -0.4, -0.8)


def readings(seed, n=24):
    """The same 24 poses for every seed (two runs of one path); the seed jitters the ranges."""
    rng = np.random.default_rng(0)
    x = rng.uniform(0.0, 1.6, n)
    y = rng.uniform(-0.5, 0.5, n)
    heading = rng.uniform(-math.pi, math.pi, n)
    range_m = rng.uniform(0.3, 1.2, n) + np.random.default_rng(seed).normal(0.0, 0.1, n)
    no_echo = np.zeros(n, dtype=bool)
    no_echo[::5] = True  # no-echo readings: dropped under "drop", empty-space evidence under "free"
    range_m[no_echo] = 1.5
    x[3], y[3], heading[3] = 9.0, 9.0, 0.0  # far outside the grid, pointing away: gives no cell anything
    return Readings(x, y, heading, range_m, no_echo, np.arange(n) // 6)


def context(policy="drop", has_b=True):
    """The measure families' inputs of these readings (max range 1.5 m: 7.5 cells)."""
    return context_for(GRID, prediction_sets(readings(1), GRID, 7.5, policy, MeasureOptions(),
                                             readings(2) if has_b else None))


def stack_of(rd, policy):
    return reference_stack(rd.x, rd.y, rd.heading, rd.range_m, rd.no_echo, GRID,
                           lambda r, a, s, free: proposed_p(r, a, s, free=free, **PARAMS), policy)


@pytest.mark.parametrize("policy", ["drop", "free"])
def test_new_measures_equal_the_explicit_stack(policy):
    tables = {key: build_table(readings(seed), GRID, 40.0, 1.5, policy) for key, seed in (("a", 1), ("b", 2))}
    row, post = evaluate_point(tables, "proposed", PARAMS, None, 0.5, (3, 3), ctx=context(policy))
    stack_a, stack_b = stack_of(readings(1), policy), stack_of(readings(2), policy)
    # N: every reading fused, also the one that reaches no cell; no-echo ones only under "free"
    assert row["n_readings"] == stack_a.shape[2] == (24 if policy == "free" else 24 - 5)
    assert not stack_a[:, :, 3 if policy == "free" else 2].any()  # reading 3's layer is all zeros
    np.testing.assert_allclose(post, stack_posterior(stack_a), atol=1e-9)
    assert row["vsdns"] == pytest.approx(reference_literal_vsdns(stack_a), rel=1e-9)
    assert row["vsdns_seen"] == pytest.approx(reference_seen_vsdns(stack_a), rel=1e-9)
    assert row["vsdns"] != pytest.approx(row["vsdns_seen"], rel=1e-3)  # two different measures
    assert row["noise_known"] == pytest.approx(reference_noise_known(stack_posterior(stack_a)), rel=1e-9)
    assert row["noise_total"] == pytest.approx(derivative_noise(stack_posterior(stack_a))[0], rel=1e-9)
    want = reference_occupied_agreement(stack_posterior(stack_a), stack_posterior(stack_b))
    assert (row["agreement_all"], row["agree_occupied"], row["disagree_occupied"]) == (
        pytest.approx(want[0]), want[1], want[2])
    assert row["agree_occupied"] > 0 and row["disagree_occupied"] > 0  # the case is not degenerate


@pytest.mark.parametrize("has_b, has_truth", [(False, False), (True, False), (False, True), (True, True)])
def test_rows_have_exactly_the_listed_columns(has_b, has_truth):
    tables = {"a": build_table(readings(1), GRID, 40.0, 1.5)}
    if has_b:
        tables["b"] = build_table(readings(2), GRID, 40.0, 1.5)
    truth = np.zeros(GRID.shape, dtype=bool) if has_truth else None
    if has_truth:
        truth[0, :] = True
    row, _ = evaluate_point(tables, "proposed", PARAMS, truth, 0.5, (3, 3), ctx=context(has_b=has_b))
    assert list(row) == [c.name for c in result_columns(has_b, has_truth)]
    for c in result_columns(has_b, has_truth):
        value = row[c.name]
        if c.dtype == "int64":
            assert isinstance(value, int), c.name
        elif c.dtype == "float64":
            assert isinstance(value, float), c.name


def test_column_names_are_unique_and_documented():
    names = [c.name for c in RESULT_COLUMNS]
    assert len(set(names)) == len(names)
    assert all(c.doc and c.needs in ("", "b", "truth") for c in RESULT_COLUMNS)
