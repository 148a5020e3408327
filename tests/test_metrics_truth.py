"""Scores against a true map: map score, Baron's correlation, occupied F1."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.metrics import (
    MAP_SCORE_CLIP,
    MetricInputError,
    baron_correlation,
    map_score,
    map_score_cells,
    occupied_f1,
    occupied_scores,
)


# ---------------------------------------------------------------- map score
def test_map_score_hand_computed():
    # p = [[0.5, 0.75], [0.25, 1.0]], t = [[1, 1], [1, 0]]
    # cell 0: 1 + log2(0.5)  = 0
    # cell 1: 1 + log2(0.75) = 1 - 0.415037... = 0.584962...
    # cell 2: 1 + log2(0.25) = -1
    # cell 3: p clipped to 1 - 1e-6, t = 0 -> 1 + log2(1e-6) = 1 - 19.931568... = -18.931568...
    p = [[0.5, 0.75], [0.25, 1.0]]
    t = [[1, 1], [1, 0]]
    expected = np.array([[0.0, 1 + math.log2(0.75)], [-1.0, 1 + math.log2(1e-6)]])
    np.testing.assert_allclose(map_score_cells(p, t), expected, rtol=1e-9)
    assert map_score(p, t) == pytest.approx(expected.sum(), rel=1e-9)
    assert MAP_SCORE_CLIP == 1e-6


def test_map_score_of_truth_itself():
    rng = np.random.default_rng(3)
    t = rng.uniform(size=(7, 11)) > 0.7
    # each cell scores 1 + log2(1 - 1e-6) = 1 - 1.4427e-6
    expected = 77 * (1 + math.log2(1 - 1e-6))
    assert map_score(t.astype(float), t) == pytest.approx(expected, rel=1e-12)
    assert 77 - 1e-3 < map_score(t.astype(float), t) < 77


def test_unknown_map_scores_zero_and_truth_dtypes():
    t = np.array([[True, False, True]])
    for truth in (t, t.astype(int), t.astype(float)):
        assert map_score(np.full((1, 3), 0.5), truth) == 0.0


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, (3, 4), elements=st.floats(0, 1)), arrays(np.bool_, (3, 4)))
def test_map_score_bounds_and_reference(p, t):
    s = map_score_cells(p, t)
    assert np.all(s <= 1.0) and np.all(s >= 1 + math.log2(MAP_SCORE_CLIP) - 1e-9)
    ref = sum(
        1 + math.log2(min(max(pv, 1e-6), 1 - 1e-6) if tv else 1 - min(max(pv, 1e-6), 1 - 1e-6))
        for pv, tv in zip(p.ravel(), t.ravel())
    )
    assert map_score(p, t) == pytest.approx(ref, rel=1e-9, abs=1e-9)


# ---------------------------------------------------------------- Baron
def test_baron_hand_computed():
    # p = [0.2, 0.4, 0.6, 1.0], t = [0, 0, 1, 1]
    # mean p = 0.55, mean t = 0.5
    # dp = [-0.35, -0.15, 0.05, 0.45], dt = [-0.5, -0.5, 0.5, 0.5]
    # sum dp*dt = 0.175 + 0.075 + 0.025 + 0.225 = 0.5
    # sum dp^2 = 0.1225 + 0.0225 + 0.0025 + 0.2025 = 0.35, sum dt^2 = 1
    # r = 0.5 / sqrt(0.35) = 0.845154...
    r = baron_correlation([[0.2, 0.4], [0.6, 1.0]], [[0, 0], [1, 1]])
    assert r == pytest.approx(0.5 / math.sqrt(0.35), rel=1e-12)


def test_baron_perfect_and_inverted():
    t = np.array([[1, 0, 0], [0, 1, 1]])
    assert baron_correlation(t.astype(float), t) == pytest.approx(1.0)
    assert baron_correlation(1.0 - t, t) == pytest.approx(-1.0)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, (3, 3), elements=st.floats(0, 1)), arrays(np.bool_, (3, 3)))
def test_baron_matches_numpy_corrcoef(p, t):
    r = baron_correlation(p, t)
    if np.ptp(p) == 0 or np.ptp(t.astype(float)) == 0:
        assert math.isnan(r)
    elif np.std(p) > 1e-6:
        assert r == pytest.approx(np.corrcoef(p.ravel(), t.ravel().astype(float))[0, 1], abs=1e-9)


def test_baron_constant_is_nan():
    assert math.isnan(baron_correlation(np.full((2, 2), 0.5), [[0, 1], [1, 0]]))
    assert math.isnan(baron_correlation([[0.1, 0.9]], [[1, 1]]))
    assert math.isnan(baron_correlation([[0.1]], [[1]]))


# ---------------------------------------------------------------- F1
def reference_scores(p, t, thr, k):
    """Slow reference: explicit Chebyshev-distance search."""
    pred = [(y, x) for y in range(p.shape[0]) for x in range(p.shape[1]) if p[y, x] > thr]
    true = [(y, x) for y in range(t.shape[0]) for x in range(t.shape[1]) if t[y, x]]
    near = lambda a, bs: any(max(abs(a[0] - b[0]), abs(a[1] - b[1])) <= k for b in bs)  # noqa: E731
    prec = sum(near(c, true) for c in pred) / len(pred) if pred else math.nan
    rec = sum(near(c, pred) for c in true) / len(true) if true else math.nan
    if not pred and not true:
        f1 = math.nan
    elif not pred or not true or prec + rec == 0:
        f1 = 0.0
    else:
        f1 = 2 * prec * rec / (prec + rec)
    return prec, rec, f1


def test_f1_hand_computed():
    # truth: a wall at column 2 of a 4x5 grid (rows 0-3) -> 4 true cells
    # prediction: column 3 rows 0-2 (one cell off), plus a stray cell at (3, 0)
    # tolerance 1: predicted (0..2, 3) each within 1 of the wall -> 3 of 4 precise
    #   precision = 3/4; true cells (0..3, 2): (0,2),(1,2),(2,2),(3,2) -- (3,2) is
    #   within 1 of (2,3) -> all 4 recalled, recall = 1
    #   F1 = 2 * 0.75 * 1 / 1.75 = 6/7
    # tolerance 0: no overlap -> precision 0, recall 0, F1 0
    t = np.zeros((4, 5), dtype=bool)
    t[:, 2] = True
    p = np.full((4, 5), 0.2)
    p[0:3, 3] = 0.9
    p[3, 0] = 0.8
    s = occupied_scores(p, t, tolerance=1)
    assert (s.precision, s.recall, s.n_predicted, s.n_true) == (0.75, 1.0, 4, 4)
    assert s.f1 == pytest.approx(6 / 7)
    assert occupied_f1(p, t, tolerance=0) == 0.0
    # tolerance 3 reaches the stray cell too: (3,0) to (3,2) is 2 -> precision 1
    assert occupied_f1(p, t, tolerance=3) == 1.0


def test_f1_unknown_is_not_occupied_and_edge_cases():
    t = np.array([[1, 0]])
    assert occupied_scores(np.full((1, 2), 0.5), t).n_predicted == 0
    assert occupied_f1(np.full((1, 2), 0.5), t) == 0.0  # nothing predicted, something true
    assert occupied_f1([[0.9, 0.1]], np.zeros((1, 2))) == 0.0  # predicted, nothing true
    assert math.isnan(occupied_f1([[0.1, 0.1]], np.zeros((1, 2))))  # neither
    assert occupied_f1(t.astype(float), t, tolerance=0) == 1.0


@settings(max_examples=60, deadline=None)
@given(
    arrays(np.float64, (4, 5), elements=st.sampled_from([0.1, 0.5, 0.9])),
    arrays(np.bool_, (4, 5)),
    st.integers(0, 2),
)
def test_f1_matches_reference(p, t, k):
    s = occupied_scores(p, t, tolerance=k)
    for got, want in zip((s.precision, s.recall, s.f1), reference_scores(p, t, 0.5, k)):
        assert (math.isnan(got) and math.isnan(want)) or got == pytest.approx(want)


def test_truth_inputs_not_mutated():
    p = np.array([[0.9, 0.2], [0.4, 0.7]])
    t = np.array([[1, 0], [0, 1]])
    p0, t0 = p.copy(), t.copy()
    map_score(p, t), baron_correlation(p, t), occupied_f1(p, t)
    np.testing.assert_array_equal(p, p0)
    np.testing.assert_array_equal(t, t0)


def test_truth_errors():
    with pytest.raises(MetricInputError, match="same shape"):
        map_score(np.zeros((2, 2)), np.zeros((2, 3)))
    with pytest.raises(MetricInputError, match="0 and 1"):
        map_score(np.zeros((1, 2)), [[0, 0.5]])
    with pytest.raises(MetricInputError, match="2-D"):
        baron_correlation(np.zeros((2, 2)), np.zeros(4))
    with pytest.raises(ParameterError, match="tolerance"):
        occupied_f1(np.zeros((2, 2)), np.zeros((2, 2)), tolerance=-1)
    with pytest.raises(ParameterError, match="tolerance"):
        occupied_f1(np.zeros((2, 2)), np.zeros((2, 2)), tolerance=1.5)


# --- observable cells only (spec/metrics.md: three-state truth) -------------------------------------

def test_painting_unobservable_cells_empty_earns_nothing():
    truth = np.array([[1, 0, 0, 0]])          # a wall, a free cell, then two cells behind the wall...
    observable = np.array([[1, 1, 0, 0]])     # ... that no sonar could see
    honest = np.array([[0.9, 0.1, 0.5, 0.5]])
    sprayed = np.array([[0.9, 0.1, 0.01, 0.01]])  # wide cones paint behind the wall as empty
    assert map_score(honest, truth, observable) == map_score(sprayed, truth, observable)
    assert map_score(sprayed, truth) > map_score(honest, truth)  # what the all-cells score rewarded
    expected = 2 + np.log2(0.9) + np.log2(0.9)
    assert map_score(honest, truth, observable) == pytest.approx(expected)


@pytest.mark.parametrize("seed", range(5))
def test_observable_scores_equal_the_scores_of_the_observable_cells(seed):
    rng = np.random.default_rng(seed)
    p = rng.uniform(0, 1, (12, 15))
    truth = rng.uniform(0, 1, (12, 15)) < 0.3
    observable = np.zeros((12, 15), dtype=bool)
    observable[2:9, 3:11] = True  # a block, so F1 with tolerance 0 can be checked on the block alone
    block = (slice(2, 9), slice(3, 11))
    assert map_score(p, truth, observable) == pytest.approx(map_score(p[block], truth[block]))
    assert baron_correlation(p, truth, observable) == pytest.approx(baron_correlation(p[block], truth[block]))
    assert occupied_f1(p, truth, tolerance=0, observable=observable) == pytest.approx(
        occupied_f1(p[block], truth[block], tolerance=0))


def test_observable_of_another_shape_is_refused():
    with pytest.raises(ValueError, match="observable"):
        map_score(np.full((2, 2), 0.5), np.zeros((2, 2)), np.ones((3, 2)))


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 2**31), st.integers(0, 3), st.integers(1, 4), st.integers(1, 9), st.integers(1, 9))
def test_dilate_equals_scipys_maximum_filter(seed, k, n_maps, ny, nx):
    from scipy import ndimage

    from sonargrid_cli.metrics.truth import dilate

    masks = np.random.default_rng(seed).random((n_maps, ny, nx)) < 0.15
    expected = ndimage.maximum_filter(masks.astype(np.uint8), size=(1, 2 * k + 1, 2 * k + 1),
                                      mode="constant", cval=0) > 0
    np.testing.assert_array_equal(dilate(masks, k), expected)
    np.testing.assert_array_equal(dilate(masks[0], k), expected[0])
