"""VSDNS: hand-computed cells, a per-cell-list reference, the cancellation rule."""

import math
import statistics

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli.errors import ParameterError, SonargridError
from sonargrid_cli.metrics import (
    MOMENT_RTOL,
    MetricInputError,
    cell_moments,
    sigma_from_moments,
    vsdns,
    vsdns_from_moments,
)


def reference_vsdns(values, cells):
    """Slow reference: per-cell Python lists and statistics.stdev."""
    per_cell = {}
    for v, c in zip(values, cells):
        if v != 0.5:
            per_cell.setdefault(int(c), []).append(float(v))
    sigmas = [statistics.stdev(xs) for xs in per_cell.values() if len(xs) >= 2]
    nonzero = [s for s in sigmas if s > 0.0]
    return statistics.fmean(nonzero) if nonzero else math.nan


def test_hand_computed_two_cells():
    # cell 0: 0.9, 0.7 -> mean 0.8, squared deviations 0.01 + 0.01 = 0.02, /(2-1)
    #         -> sigma = sqrt(0.02) = 0.141421356...
    # cell 3: 0.2, 0.4, 0.6 -> mean 0.4, deviations^2 0.04 + 0 + 0.04 = 0.08, /2
    #         -> sigma = sqrt(0.04) = 0.2
    # cell 5: a single sample 0.8 -> sigma 0 (does not count)
    # cell 7: 0.3, 0.3 -> sigma 0 (does not count)
    # the 0.5 samples carry no evidence and are ignored (else cell 0 would change)
    values = [0.9, 0.7, 0.5, 0.2, 0.4, 0.6, 0.8, 0.3, 0.3, 0.5]
    cells = [0, 0, 0, 3, 3, 3, 5, 7, 7, 5]
    expected = (math.sqrt(0.02) + 0.2) / 2
    assert vsdns(values, cells) == pytest.approx(expected, rel=1e-12)


def test_sigma_grid_shape_is_kept():
    # accumulators may be grid-shaped (ny, nx); sigma keeps the shape
    # cell [0, 1]: samples 0.9, 0.7 shifted by 0.5 -> d = 0.4, 0.2
    #   count 2, total 0.6, total_sq 0.16 + 0.04 = 0.20
    #   M2 = 0.20 - 0.36 / 2 = 0.02 -> sigma sqrt(0.02)
    count = np.array([[0, 2], [1, 0]])
    total = np.array([[0.0, 0.6], [0.3, 0.0]])
    total_sq = np.array([[0.0, 0.20], [0.09, 0.0]])
    sigma = sigma_from_moments(count, total, total_sq)
    assert sigma.shape == (2, 2)
    assert sigma[0, 1] == pytest.approx(math.sqrt(0.02), rel=1e-12)
    assert sigma[0, 0] == 0.0 and sigma[1, 0] == 0.0 and sigma[1, 1] == 0.0


def test_no_nonzero_sigma_is_nan():
    assert math.isnan(vsdns([], np.array([], dtype=int)))
    assert math.isnan(vsdns([0.7], [4]))  # one sample
    assert math.isnan(vsdns([0.7, 0.7, 0.2, 0.2], [1, 1, 2, 2]))  # all equal
    assert math.isnan(vsdns([0.5, 0.5, 0.5], [0, 0, 0]))  # only no-evidence samples


def test_cancellation_1000_identical_samples_is_exactly_zero():
    values = np.full(1000, 0.97)
    cells = np.zeros(1000, dtype=int)
    count, total, total_sq = cell_moments(values, cells)
    # the naive M2 is a rounding residue, not zero: make sure the case is a real one
    naive_m2 = total_sq[0] - total[0] ** 2 / count[0]
    assert naive_m2 != 0.0
    assert sigma_from_moments(count, total, total_sq)[0] == 0.0
    # with one genuinely varying cell next to it, only that cell counts
    values2 = np.concatenate([values, [0.9, 0.7]])
    cells2 = np.concatenate([cells, [1, 1]])
    assert vsdns(values2, cells2) == pytest.approx(math.sqrt(0.02), rel=1e-12)
    assert math.isnan(vsdns(values, cells))


@pytest.mark.parametrize("n", [3, 10, 1000, 100_000])
@pytest.mark.parametrize("value", [0.97, 0.03, 0.1, 0.51, 0.999, 1 / 3])
def test_cancellation_identical_samples_sequential_sum(n, value):
    # accumulate strictly sequentially, as a compiled kernel does
    d = value - 0.5
    total = np.cumsum(np.full(n, d))[-1]
    total_sq = np.cumsum(np.full(n, d * d))[-1]
    assert sigma_from_moments([n], [total], [total_sq])[0] == 0.0


def test_cancellation_tolerance_is_relative_to_count_and_total_sq():
    # just outside the tolerance, a residue is a (tiny) genuine variance
    eps = np.finfo(float).eps
    n, total_sq = 10, 2.0
    total = math.sqrt(n * total_sq)  # M2 = 0 exactly in exact arithmetic
    tol = MOMENT_RTOL * eps * n * total_sq
    assert sigma_from_moments([n], [total], [total_sq + tol / 2])[0] == 0.0
    s = sigma_from_moments([n], [total], [total_sq + 4 * tol])[0]
    assert s > 0.0


def test_float32_accumulators_use_float32_epsilon():
    n = 1000
    d = np.float32(0.97 - 0.5)
    total = np.float32(0)
    total_sq = np.float32(0)
    for _ in range(n):
        total = np.float32(total + d)
        total_sq = np.float32(total_sq + d * d)
    assert sigma_from_moments(
        np.array([n]), np.array([total], np.float32), np.array([total_sq], np.float32)
    )[0] == 0.0


def test_shift_does_not_change_sigma():
    values = np.array([0.9, 0.7, 0.2, 0.4, 0.6])
    cells = np.array([0, 0, 1, 1, 1])
    a = sigma_from_moments(*cell_moments(values, cells, shift=0.5), shift=0.5)
    b = sigma_from_moments(*cell_moments(values, cells, shift=0.0), shift=0.0)
    np.testing.assert_allclose(a, b, rtol=1e-12)
    np.testing.assert_allclose(a, [math.sqrt(0.02), 0.2], rtol=1e-12)


@settings(max_examples=150, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.sampled_from([0.05, 0.2, 0.5, 0.7, 0.93]) | st.floats(0.0, 1.0),
            st.integers(0, 6),
        ),
        max_size=60,
    )
)
def test_matches_per_cell_reference(samples):
    values = np.array([v for v, _ in samples], dtype=float)
    cells = np.array([c for _, c in samples], dtype=np.int64)
    got = vsdns(values, cells)
    want = reference_vsdns(values, cells)
    ref_sigmas = _reference_sigmas(values, cells)
    if any(0.0 < s < 1e-6 for s in ref_sigmas):
        # a rounding-level spread (e.g. 0 and 1e-45, equal after the 0.5 shift):
        # whether it counts is the cancellation rule's call, tested separately
        return
    if math.isnan(want):
        assert math.isnan(got)
    else:
        # sigma comes from M2 = total_sq - total**2/n, whose absolute rounding error
        # is ~ n * eps * total_sq: at most a few 1e-9 in sigma for sigma >= 1e-6
        assert got == pytest.approx(want, rel=1e-7, abs=1e-8)


def _reference_sigmas(values, cells):
    per_cell = {}
    for v, c in zip(values, cells):
        if v != 0.5:
            per_cell.setdefault(int(c), []).append(float(v))
    return [statistics.stdev(xs) for xs in per_cell.values() if len(xs) >= 2]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=40), st.integers(0, 5))
def test_per_cell_sigma_matches_stdev(xs, cell):
    xs = [x for x in xs if x != 0.5]
    count, total, total_sq = cell_moments(xs, [cell] * len(xs), n_cells=6)
    sigma = sigma_from_moments(count, total, total_sq)
    assert sigma.shape == (6,)
    assert np.all(np.delete(sigma, cell) == 0.0)
    if len(xs) >= 2:
        assert sigma[cell] == pytest.approx(statistics.stdev(xs), rel=1e-6, abs=1e-7)
    else:
        assert sigma[cell] == 0.0


def test_inputs_not_mutated():
    values = np.array([0.9, 0.7, 0.5])
    cells = np.array([2, 2, 2])
    v0, c0 = values.copy(), cells.copy()
    vsdns(values, cells)
    np.testing.assert_array_equal(values, v0)
    np.testing.assert_array_equal(cells, c0)
    count, total, total_sq = cell_moments(values, cells)
    saved = [a.copy() for a in (count, total, total_sq)]
    vsdns_from_moments(count, total, total_sq)
    for a, b in zip((count, total, total_sq), saved):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "values, cells, match",
    [
        ([0.2, 0.3], [0], "same length"),
        ([[0.2]], [0], "1-D"),
        ([0.2], [-1], "non-negative"),
        ([0.2], [0.0], "integers"),
        ([1.2], [0], r"\[0, 1\]"),
        ([np.nan], [0], "finite"),
    ],
)
def test_bad_samples(values, cells, match):
    with pytest.raises(MetricInputError, match=match):
        vsdns(values, cells)


def test_bad_moments():
    with pytest.raises(ValueError, match="same shape"):
        vsdns_from_moments([1, 2], [0.1], [0.1])
    with pytest.raises(ValueError, match="count"):
        vsdns_from_moments([-1], [0.0], [0.0])
    with pytest.raises(ValueError, match="count"):
        vsdns_from_moments([1.5], [0.0], [0.0])
    with pytest.raises(ValueError, match="total_sq"):
        vsdns_from_moments([2], [0.0], [-0.1])
    with pytest.raises(ValueError, match="count 0"):
        vsdns_from_moments([0], [0.3], [0.09])
    # two samples summing to 1.0 need total_sq >= 0.5; 0.2 is impossible
    with pytest.raises(ValueError, match="inconsistent"):
        vsdns_from_moments([2], [1.0], [0.2])
    with pytest.raises(ParameterError, match="shift"):
        vsdns_from_moments([2], [0.0], [0.1], shift=float("nan"))
    with pytest.raises(ParameterError, match="n_cells"):
        cell_moments([0.2], [0], n_cells=-1)
    with pytest.raises(MetricInputError, match="n_cells"):
        cell_moments([0.2], [3], n_cells=2)


def test_errors_are_sonargrid_errors():
    with pytest.raises(SonargridError):
        vsdns([0.2, 0.3], [0])
