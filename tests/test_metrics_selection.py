"""Choosing a parameter set from a sweep; Spearman and regret."""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.metrics import (
    MetricInputError,
    average_ranks,
    histogram_choice,
    lexicographic_choice,
    mean_choice,
    minimum_choice,
    regret,
    spearman,
)


def sweep():
    # 6 parameter sets; VSDNS range [0.10, 0.38], 14 bins of width 0.02:
    # lowest bin [0.10, 0.12) holds 0.10 and 0.115 (rows "a" and "d"), row "f" is NaN
    values = [0.10, 0.30, 0.38, 0.115, 0.125, np.nan]
    params = pd.DataFrame(
        {"P2": [0.2, 0.05, 0.1, 0.15, 0.2, 0.2], "P5": [6, 40, 13, 8, 7, 6]},
        index=list("abcdef"),
    )
    return values, params


def test_histogram_choice_hand_computed():
    values, params = sweep()
    edges, counts, rows, optimum = histogram_choice(values, params)
    np.testing.assert_allclose(edges, 0.10 + 0.02 * np.arange(15))
    assert counts.sum() == 5 and len(counts) == 14
    # 0.125 is in bin 1 [0.12, 0.14)
    assert counts[0] == 2 and counts[1] == 1
    assert list(rows) == ["a", "d"]
    # optimum = mean over rows a, d: P2 (0.2 + 0.15)/2 = 0.175, P5 (6 + 8)/2 = 7
    assert optimum == {"P2": pytest.approx(0.175), "P5": pytest.approx(7.0)}


def test_histogram_bins_setting_and_named_fields():
    values, params = sweep()
    r = histogram_choice(values, params, bins=2)
    # 2 bins over [0.10, 0.38]: [0.10, 0.24) holds 0.10, 0.115, 0.125
    assert list(r.counts) == [3, 2]
    assert list(r.rows) == ["a", "d", "e"]
    assert r.optimum["P5"] == pytest.approx((6 + 8 + 7) / 3)
    one = histogram_choice(values, params, bins=1)
    assert list(one.counts) == [5] and list(one.rows) == list("abcde")


def test_histogram_all_equal():
    params = pd.DataFrame({"x": [1.0, 2.0, 3.0]})
    edges, counts, rows, optimum = histogram_choice([0.2, 0.2, 0.2], params, bins=4)
    assert list(counts) == [3, 0, 0, 0] and list(rows) == [0, 1, 2]
    assert np.all(edges == 0.2) and optimum == {"x": 2.0}


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0, 1) | st.just(float("nan")), min_size=1, max_size=40), st.integers(1, 20))
def test_histogram_lowest_bin_properties(values, bins):
    v = np.array(values)
    if not np.isfinite(v).any():
        return
    params = pd.DataFrame({"i": np.arange(v.size, dtype=float)})
    edges, counts, rows, optimum = histogram_choice(v, params, bins=bins)
    finite = v[np.isfinite(v)]
    assert counts.sum() == finite.size and len(edges) == bins + 1
    assert len(rows) == counts[0] >= 1
    # the rows are exactly those with the smallest values, and include the minimum
    chosen = v[np.asarray(rows)]
    others = np.delete(finite, np.isin(np.flatnonzero(np.isfinite(v)), rows))
    assert np.nanargmin(v) in set(rows)
    assert others.size == 0 or chosen.max() < others.min() or np.ptp(finite) == 0
    assert optimum["i"] == pytest.approx(np.mean(np.asarray(rows, dtype=float)))


def test_minimum_and_mean_choice():
    values = [0.3, np.nan, 0.1, 0.5, 0.1]
    assert minimum_choice(values) == 2  # first of the tie
    # mean of finite values = (0.3 + 0.1 + 0.5 + 0.1) / 4 = 0.25 -> nearest is 0.3
    assert mean_choice(values) == 0
    assert mean_choice([1.0, 2.0, 3.0, 10.0]) == 2  # mean 4 -> 3.0
    with pytest.raises(MetricInputError, match="no finite"):
        minimum_choice([np.nan, np.nan])
    with pytest.raises(MetricInputError, match="no finite"):
        mean_choice([])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(-3, 3) | st.floats(-1e3, 1e3), max_size=40))
def test_average_ranks_are_scipys_exactly(values):
    """Ties share their average rank, as scipy's rankdata (which the report no longer imports) gives it."""
    np.testing.assert_array_equal(average_ranks(values), stats.rankdata(np.asarray(values, dtype=float)))


def test_average_ranks_hand_computed():
    np.testing.assert_array_equal(average_ranks([3.0, 1.0, 3.0, 2.0, 3.0]), [4.0, 1.0, 4.0, 2.0, 4.0])


def test_spearman_hand_computed():
    # no ties: d = rank differences; rho = 1 - 6 sum d^2 / (n (n^2 - 1))
    # a ranks [1, 2, 3, 4, 5], b = [5, 6, 7, 8, 7.5] -> ranks [1, 2, 3, 5, 4]
    # d^2 = 0 + 0 + 0 + 1 + 1 = 2 -> rho = 1 - 12 / 120 = 0.9
    assert spearman([1, 2, 3, 4, 5], [5, 6, 7, 8, 7.5]) == pytest.approx(0.9)
    assert spearman([1, 2, 3], [30, 20, 10]) == pytest.approx(-1.0)
    # ties get average ranks: a = [1, 2, 2, 3] -> [1, 2.5, 2.5, 4], b ranks [1, 2, 3, 4]
    # pearson of [1, 2.5, 2.5, 4] and [1, 2, 3, 4]: centred [-1.5, 0, 0, 1.5] and
    # [-1.5, -0.5, 0.5, 1.5] -> 4.5 / sqrt(4.5 * 5) = 0.948683...
    assert spearman([1, 2, 2, 3], [1, 2, 3, 4]) == pytest.approx(4.5 / math.sqrt(22.5))


def test_spearman_nans_and_degenerate():
    # the NaN pair (position 2) is dropped
    assert spearman([1, 2, np.nan, 4], [1, 2, 0, 3]) == pytest.approx(1.0)
    assert math.isnan(spearman([1.0], [2.0]))
    assert math.isnan(spearman([1, 1, 1], [1, 2, 3]))
    assert math.isnan(spearman([], []))
    with pytest.raises(MetricInputError, match="same length"):
        spearman([1, 2], [1, 2, 3])


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5)), min_size=2, max_size=25))
def test_spearman_matches_scipy(pairs):
    a = np.array([p[0] for p in pairs], float)
    b = np.array([p[1] for p in pairs], float)
    got = spearman(a, b)
    if np.ptp(a) == 0 or np.ptp(b) == 0:
        assert math.isnan(got)
    else:
        assert got == pytest.approx(stats.spearmanr(a, b).statistic, abs=1e-12)


def test_regret_hand_computed():
    vsdns = [0.2, 0.1, np.nan, 0.3]
    score = [50.0, 40.0, 90.0, 60.0]
    # VSDNS (lower better) picks position 1, true score 40; best 90 -> regret 50
    assert regret(vsdns, score, higher_is_better=False) == (1, 40.0, 90.0, 50.0)
    # agreement (higher better) picks position 3, score 60 -> regret 30
    r = regret(vsdns, score, higher_is_better=True)
    assert (r.picked, r.picked_score, r.best_score, r.regret) == (3, 60.0, 90.0, 30.0)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(-10, 10), st.floats(-100, 100)), min_size=1, max_size=30), st.booleans())
def test_regret_properties(pairs, hib):
    m = [p[0] for p in pairs]
    s = [p[1] for p in pairs]
    r = regret(m, s, hib)
    assert r.regret >= 0.0 and r.best_score == max(s)
    assert m[r.picked] == (max(m) if hib else min(m))
    # a measure equal to the true score never regrets
    assert regret(s, s, True).regret == 0.0


def test_selection_errors():
    values, params = sweep()
    with pytest.raises(MetricInputError, match="same length"):
        histogram_choice(values[:3], params)
    with pytest.raises(MetricInputError, match="DataFrame"):
        histogram_choice(values, params.to_numpy())
    with pytest.raises(MetricInputError, match="'name'"):
        histogram_choice(values, params.assign(name=list("uvwxyz")))
    with pytest.raises(ParameterError, match="bins"):
        histogram_choice(values, params, bins=0)
    with pytest.raises(MetricInputError, match="infinities"):
        minimum_choice([0.1, np.inf])
    with pytest.raises(MetricInputError, match="1-D"):
        mean_choice([[0.1, 0.2]])
    with pytest.raises(MetricInputError, match="same length"):
        regret([0.1, 0.2], [1.0], False)
    with pytest.raises(MetricInputError, match="higher_is_better"):
        regret([0.1], [1.0], "no")


def test_selection_inputs_not_mutated():
    values, params = sweep()
    v = np.array(values)
    v0, p0 = v.copy(), params.copy()
    histogram_choice(v, params), minimum_choice(v), mean_choice(v)
    np.testing.assert_array_equal(v, v0)
    pd.testing.assert_frame_equal(params, p0)


def test_histogram_values_on_edges_follow_numpy():
    # every value is exactly an edge: bin 0 is [e0, e1) so holds only the minimum,
    # the last bin is closed and holds the last two
    v = np.linspace(0.0, 1.0, 15)
    edges, counts, rows, _ = histogram_choice(v, pd.DataFrame({"x": v}), bins=14)
    np.testing.assert_array_equal(counts, np.histogram(v, bins=14, range=(0, 1))[0])
    assert counts[0] == 1 and counts[-1] == 2
    assert list(rows) == [0]


def test_lexicographic_pick_on_a_hand_made_table():
    # the paper's rule: most agree_occupied, then fewest disagree_occupied
    table = pd.DataFrame({
        "agree_occupied":    [120, 150, 150, 149, np.nan, 150],
        "disagree_occupied": [10,   40,  35,   1,      0,  35],
    })
    pick = lexicographic_choice([table["agree_occupied"], table["disagree_occupied"]], [True, False])
    assert pick == 2  # 150 ties rows 1, 2, 5; fewest disagreements 35 ties 2 and 5; first in sweep order
    # the other way round the secondary key decides nothing unless the first ties
    assert lexicographic_choice([table["disagree_occupied"], table["agree_occupied"]], [False, True]) == 3
    assert lexicographic_choice([table["agree_occupied"]], [False]) == 0
    # a NaN in any key: never picked (row 4 has the fewest disagreements)
    assert lexicographic_choice([table["disagree_occupied"], table["agree_occupied"]], [False, False]) == 3


def test_lexicographic_pick_bad_inputs():
    with pytest.raises(MetricInputError, match="at least one"):
        lexicographic_choice([], [])
    with pytest.raises(MetricInputError, match="one bool per column"):
        lexicographic_choice([[1, 2], [3, 4]], [True])
    with pytest.raises(MetricInputError, match="sequence of bools"):
        lexicographic_choice([[1, 2]], True)
    with pytest.raises(MetricInputError, match="same length"):
        lexicographic_choice([[1, 2], [3]], [True, False])
    with pytest.raises(MetricInputError, match="no set has every key finite"):
        lexicographic_choice([[1, np.nan], [np.nan, 2]], [True, True])
