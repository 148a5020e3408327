"""Mean entropy of the known cells."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from sonargrid_cli.metrics import MetricInputError, cell_entropy, mean_entropy


def ref_h(p):
    return sum(-q * math.log2(q) for q in (p, 1 - p) if q > 0)


def test_hand_computed():
    # known cells 0.0 (H 0), 0.25, 1.0 (H 0); 0.5 is unknown and left out
    # H(0.25) = -0.25 log2 0.25 - 0.75 log2 0.75 = 0.5 + 0.311278... = 0.811278...
    h = 0.5 - 0.75 * math.log2(0.75)
    assert mean_entropy([[0.0, 0.25], [0.5, 1.0]]) == pytest.approx(h / 3, rel=1e-12)


def test_cell_entropy_values():
    np.testing.assert_allclose(cell_entropy([[0.0, 0.5, 1.0, 0.1]]), [[0.0, 1.0, 0.0, ref_h(0.1)]])


def test_no_known_cell_is_nan():
    assert math.isnan(mean_entropy(np.full((3, 3), 0.5)))
    assert math.isnan(mean_entropy(np.zeros((0, 4))))


@settings(max_examples=50, deadline=None)
@given(arrays(np.float64, (3, 5), elements=st.floats(0, 1)))
def test_matches_reference_and_bounds(g):
    known = [v for v in g.ravel() if v != 0.5]
    got = mean_entropy(g)
    if not known:
        assert math.isnan(got)
        return
    assert got == pytest.approx(sum(map(ref_h, known)) / len(known), rel=1e-9, abs=1e-12)
    assert 0.0 <= got <= 1.0
    # symmetric in occupied/empty
    assert mean_entropy(1.0 - g) == pytest.approx(got, abs=1e-12)


def test_errors():
    with pytest.raises(MetricInputError):
        mean_entropy([0.2, 0.3])
    with pytest.raises(MetricInputError):
        mean_entropy([[-0.1]])
