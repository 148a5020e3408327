"""Summed log-odds against the sequential Bayes rule (eq. 6)."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli.fusion import logit, posterior, sequential_update

probabilities = st.floats(0.001, 0.999)


@settings(max_examples=200, deadline=None)
@given(st.lists(probabilities, min_size=1, max_size=30))
def test_summed_logodds_equals_exact_sequential_bayes(ps):
    # eq. 6 applied in exact rational arithmetic: no rounding, no saturation near 0 or 1
    exact = Fraction(1, 2)
    for p in ps:
        q = Fraction(p)
        exact = q * exact / (q * exact + (1 - q) * (1 - exact))
    exact_logodds = math.log(exact.numerator) - math.log(exact.denominator) - math.log(1 - exact)
    summed = float(np.sum(logit(np.array(ps))))
    assert summed == pytest.approx(exact_logodds, rel=1e-9, abs=1e-9)
    # the posterior is right to a relative 1e-9 on its smaller side, where floats can say it
    got = float(posterior(summed))
    if exact < Fraction(1, 2):
        assert got == pytest.approx(float(exact), rel=1e-9)
    else:
        assert 1 - got == pytest.approx(float(1 - exact), rel=1e-6, abs=1e-15)


@settings(max_examples=100, deadline=None)
@given(st.lists(probabilities, min_size=2, max_size=10), st.randoms())
def test_order_does_not_matter(ps, rnd):
    shuffled = list(ps)
    rnd.shuffle(shuffled)
    a = b = 0.5
    for p, q in zip(ps, shuffled):
        a = sequential_update(a, p)
        b = sequential_update(b, q)
    assert abs(a - b) < 1e-9


def test_zero_probability_gives_zero_not_nan():
    total = logit(np.array([0.0, 0.9, 0.95]))
    assert np.isneginf(total[0])
    result = posterior(np.sum(total))
    assert result == 0.0 and not np.isnan(result)
    seq = 0.5
    for p in (0.0, 0.9, 0.95):
        seq = sequential_update(seq, p)
    assert seq == 0.0


def test_single_reading_posterior_is_the_model_value():
    ps = np.linspace(0.01, 0.99, 99)
    np.testing.assert_allclose(posterior(logit(ps)), ps, atol=1e-15)


def test_hand_computed_two_readings():
    # 0.8 then 0.7: 0.56 / (0.56 + 0.06) = 0.9032258...
    assert abs(posterior(logit(0.8) + logit(0.7)) - 0.56 / 0.62) < 1e-12
    assert abs(sequential_update(sequential_update(0.5, 0.8), 0.7) - 0.56 / 0.62) < 1e-12


def test_clamp_is_off_by_default_and_bounds_when_asked():
    assert posterior(50.0) > 0.999999
    assert posterior(50.0, clamp=(0.12, 0.97)) == 0.97
    assert posterior(-np.inf, clamp=(0.12, 0.97)) == 0.12


def test_sequential_update_keeps_the_prior_where_certain_evidence_contradicts_it():
    """0/0 in eq. 6: a cell known free (prior 0) meeting P(s|O) = 1, or known occupied meeting
    P(s|O) = 0, keeps its prior (no NaN); certain evidence on an unknown cell decides it."""
    out = sequential_update([0.0, 1.0, 0.5, 0.5], [1.0, 0.0, 1.0, 0.0])
    np.testing.assert_array_equal(out, [0.0, 1.0, 1.0, 0.0])
    assert out.dtype == np.float64
