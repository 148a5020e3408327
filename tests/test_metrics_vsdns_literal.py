"""The paper's literal VSDNS (results column ``vsdns``) and ``vsdns_seen``, against explicit stacks."""

import math

import numpy as np
import pytest

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.metrics import (
    MetricInputError,
    cell_moments,
    literal_sigma_from_moments,
    literal_vsdns,
    literal_vsdns_from_moments,
    vsdns_from_moments,
)

from .reference import reference_literal_vsdns, reference_seen_vsdns


def stack_moments(stack):
    """The kernel's accumulators of a stack (entries 0 are "no value"), and N."""
    ny, nx, n = stack.shape
    iy, ix, _ = np.nonzero(stack)
    values = stack[stack != 0.0]
    cells = (iy * nx + ix).astype(np.intp)
    # np.nonzero walks in C order, the same order as stack[stack != 0]
    return (*cell_moments(values, cells, n_cells=ny * nx), n)


def test_hand_computed_cell():
    # N = 3 readings; the cell got 0.9 and 0.7, the third reading gave it nothing:
    # entries 0.9, 0.7, 0; sum 1.6, sum of squares 1.3; M2 = 1.3 - 1.6**2 / 3 = 67/150.
    sigma = literal_sigma_from_moments(*cell_moments([0.9, 0.7], [0, 0]), n_readings=3)
    assert sigma[0] == pytest.approx(math.sqrt(67 / 300), rel=1e-12)
    assert literal_vsdns([0.9, 0.7], [0, 0], 3) == pytest.approx(math.sqrt(67 / 300), rel=1e-12)
    # the seen variant of the same cell: std of (0.9, 0.7)
    assert vsdns_from_moments(*cell_moments([0.9, 0.7], [0, 0])) == pytest.approx(math.sqrt(0.02), rel=1e-12)


def test_one_value_among_n_readings():
    # entries p, 0, ..., 0 (N - 1 zeros): variance p**2 / N. The seen variant has no sigma here.
    for n in (2, 5, 1000):
        sigma = literal_sigma_from_moments(*cell_moments([0.8], [0]), n_readings=n)
        assert sigma[0] == pytest.approx(0.8 / math.sqrt(n), rel=1e-12)
    assert math.isnan(vsdns_from_moments(*cell_moments([0.8], [0])))


def test_cells_whose_sigma_is_zero_do_not_count():
    # cell 0: nothing (N zeros); cell 1: the same value from all N readings; cell 2: P = 0 from
    # one reading, which is indistinguishable from "no value"; cell 3: 0.2 from one of the two.
    values = [0.9, 0.9, 0.0, 0.2]
    cells = [1, 1, 2, 3]
    count, total, total_sq = cell_moments(values, cells, n_cells=4)
    sigma = literal_sigma_from_moments(count, total, total_sq, n_readings=2)
    np.testing.assert_array_equal(sigma[:3], 0.0)
    assert sigma[3] == pytest.approx(math.sqrt(0.02), rel=1e-12)
    assert literal_vsdns_from_moments(count, total, total_sq, 2) == pytest.approx(math.sqrt(0.02), rel=1e-12)


def test_fewer_than_two_readings_has_no_vsdns():
    assert math.isnan(literal_vsdns([0.8], [0], 1))
    assert math.isnan(literal_vsdns([], np.array([], dtype=int), 0))
    assert math.isnan(literal_vsdns([0.5, 0.5], [0, 1], 2))  # 0.5 carries nothing: all entries 0


@pytest.mark.parametrize("seed", range(8))
def test_random_stacks_equal_numpy_std_over_the_third_axis(seed):
    rng = np.random.default_rng(seed)
    ny, nx, n = rng.integers(1, 6), rng.integers(1, 6), rng.integers(2, 30)
    stack = rng.uniform(0.0, 1.0, (ny, nx, n))
    stack[rng.uniform(size=stack.shape) < rng.uniform(0.2, 0.95)] = 0.0  # readings that gave nothing
    stack[0, 0, :] = 0.0  # a cell no reading reached
    if nx > 1:
        stack[0, 1, :] = 0.73  # every reading gave the same value: sigma 0 in both variants
    count, total, total_sq, n = stack_moments(stack)
    got = literal_vsdns_from_moments(count, total, total_sq, n)
    assert got == pytest.approx(reference_literal_vsdns(stack), rel=1e-10)
    sigma = literal_sigma_from_moments(count, total, total_sq, n).reshape(ny, nx)
    np.testing.assert_allclose(sigma, np.std(stack, axis=2, ddof=1), rtol=1e-10, atol=1e-12)
    assert sigma[0, 0] == 0.0 and (nx == 1 or sigma[0, 1] == 0.0)
    seen = vsdns_from_moments(count, total, total_sq)
    want = reference_seen_vsdns(stack)
    assert (math.isnan(seen) and math.isnan(want)) or seen == pytest.approx(want, rel=1e-10)


def test_no_cancellation_below_zero():
    # a million equal values in one cell: the moment formula must give exactly 0, not sqrt(-tiny) or noise
    n = 1_000_000
    count, total, total_sq = np.array([n]), np.array([n * 0.2]), np.array([n * 0.04])
    assert literal_sigma_from_moments(count, total, total_sq, n)[0] == 0.0
    assert math.isnan(literal_vsdns_from_moments(count, total, total_sq, n))
    # a summed accumulator with rounding error: still zero, never NaN
    total = np.array([sum([0.2] * 1000)])
    total_sq = np.array([sum([0.04] * 1000)])
    assert literal_sigma_from_moments(np.array([1000]), total, total_sq, 1000)[0] == 0.0
    # the same cell among more readings: a real, positive sigma (between-groups term only)
    s = literal_sigma_from_moments(np.array([1000]), total, total_sq, 2000)[0]
    assert s == pytest.approx(np.std(np.r_[np.full(1000, 0.7), np.zeros(1000)], ddof=1), rel=1e-12)


def test_shift_is_honoured():
    values, cells = [0.9, 0.7, 0.3], [0, 0, 1]
    # by hand, N = 4 layers: cell 0 holds [0.9, 0.7, 0, 0] (mean 0.4, squared deviations 0.66),
    # cell 1 [0.3, 0, 0, 0] (mean 0.075, squared deviations 0.0675); divisor N - 1 = 3
    expected = np.sqrt([0.66 / 3, 0.0675 / 3])
    plain = literal_sigma_from_moments(*cell_moments(values, cells), n_readings=4)
    shifted = literal_sigma_from_moments(*cell_moments(values, cells, shift=0.0), n_readings=4, shift=0.0)
    np.testing.assert_allclose(plain, expected, rtol=1e-12)
    np.testing.assert_allclose(shifted, expected, rtol=1e-12)
    # the zeros do not move with the shift: accumulators of one shift read with another are wrong
    misread = literal_sigma_from_moments(*cell_moments(values, cells, shift=0.0), n_readings=4)
    assert not np.allclose(misread, expected)


def test_bad_inputs():
    count, total, total_sq = cell_moments([0.9, 0.7, 0.2], [0, 0, 0])
    with pytest.raises(MetricInputError, match="n_readings = 2 is below the largest count 3"):
        literal_sigma_from_moments(count, total, total_sq, 2)
    for bad in (-1, 2.5, True, None):
        with pytest.raises(ParameterError, match="n_readings"):
            literal_vsdns_from_moments(count, total, total_sq, bad)
    with pytest.raises(MetricInputError, match="inconsistent moments"):
        literal_vsdns_from_moments([2], [1.0], [0.2], 5)
