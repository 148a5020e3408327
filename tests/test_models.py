"""The sensor models against hand-computed points and the properties of spec/sensor-models.md."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.models import ParameterizedModel, StandardModel, make_model

from .reference import proposed_p, standard_p

FIG6 = ParameterizedModel(p1=0.02, p2=0.15, p3=1.0, p4=0.98, p5=15)


def test_proposed_hand_computed_on_axis():
    # s = 7.5, P3 = 1: Region 2 is r < 6.5, rising from 0.02 to 0.5 - 0.15 = 0.35
    assert FIG6.p_occupied(0.0, 0.0, 7.5) == pytest.approx(0.02)
    assert FIG6.p_occupied(3.25, 0.0, 7.5) == pytest.approx(0.02 + 0.33 * 0.5)  # halfway: 0.185
    # Region 1: peak 0.98 at r = s, 0.65 at both edges, 0.815 halfway
    assert FIG6.p_occupied(7.5, 0.0, 7.5) == pytest.approx(0.98)
    assert FIG6.p_occupied(7.0, 0.0, 7.5) == pytest.approx(0.815)
    assert FIG6.p_occupied(8.0, 0.0, 7.5) == pytest.approx(0.815)
    assert FIG6.p_occupied(6.5, 0.0, 7.5) == pytest.approx(0.65)  # Region 1 wins at the boundary
    assert FIG6.p_occupied(8.5, 0.0, 7.5) == pytest.approx(0.65)
    assert FIG6.p_occupied(8.51, 0.0, 7.5) == 0.5  # Region 3


def test_proposed_off_axis_eq7():
    # alpha = 7.5 of 15: halfway to 0.5 -> 0.5 + 0.5 * (0.98 - 0.5) = 0.74
    assert FIG6.p_occupied(7.5, 7.5, 7.5) == pytest.approx(0.74)
    assert FIG6.p_occupied(0.0, 12.0, 7.5) == pytest.approx(0.5 + (3 / 15) * (0.02 - 0.5))
    assert FIG6.p_occupied(7.5, 15.0, 7.5) == 0.5
    assert FIG6.p_occupied(7.5, 15.1, 7.5) == 0.5


def test_proposed_no_region2_when_reading_within_p3():
    m = ParameterizedModel(p3=1.5)
    values = m.p_occupied(np.linspace(0, 1.0, 11), 0.0, 1.0)  # s - P3 < 0: all Region 1
    assert np.all(values >= 0.5 + m.p2 - 1e-12)


def test_proposed_broadcasts():
    r = np.linspace(0, 10, 7)[:, None]
    alpha = np.array([0.0, 5.0, 20.0])[None, :]
    out = FIG6.p_occupied(r, alpha, 5.0)
    assert out.shape == (7, 3)
    expected = [[proposed_p(ri, ai, 5.0, 0.02, 0.15, 1.0, 0.98, 15) for ai in alpha[0]] for ri in r[:, 0]]
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-15)


params = st.fixed_dictionaries({
    "p4": st.floats(0.66, 0.99),
    "p2": st.floats(0.0, 0.15),
    "p3": st.floats(0.1, 3.0),
    "p5": st.floats(1.0, 60.0),
}).map(lambda d: dict(d, p1=1 - d["p4"]))


@settings(max_examples=60, deadline=None)
@given(params, st.floats(0.2, 40.0))
def test_proposed_properties(kw, s):
    m = ParameterizedModel(**kw)
    r = np.linspace(0, s + 2 * m.p3, 301)
    alphas = np.linspace(0, m.p5 + 5, 41)
    values = m.p_occupied(r[:, None], alphas[None, :], s)
    region1 = np.abs(r - s) <= m.p3
    region2 = (r < s - m.p3) & ~region1
    assert np.all(values[region2] <= 0.5 + 1e-12)
    assert np.all(values[region1] >= 0.5 - 1e-12)
    # monotone towards 0.5 as alpha grows
    distance = np.abs(values - 0.5)
    assert np.all(np.diff(distance, axis=1) <= 1e-12)
    assert values.max() <= m.p4 + 1e-12
    assert m.p_occupied(s, 0.0, s) == pytest.approx(m.p4)
    expected = np.vectorize(lambda ri, ai: proposed_p(ri, ai, s, **kw))(r[:, None], alphas[None, :])
    np.testing.assert_allclose(values, expected, atol=1e-12)


def test_standard_hand_computed():
    m = StandardModel(beta=15, tolerance=1.0, max_occupied=0.98, max_range=50)
    # Region 1 at r = s = 5 on the axis: ((45/50) + 1) / 2 * 0.98 = 0.931
    assert m.p_occupied(5.0, 0.0, 5.0) == pytest.approx(0.931)
    # Region 2 at r = 2: P(E) = (48/50 + 1) / 2 = 0.98, P(O) = 0.02
    assert m.p_occupied(2.0, 0.0, 5.0) == pytest.approx(0.02)
    # the defect kept on purpose: exactly 0 at r = 0 on the axis
    assert m.p_occupied(0.0, 0.0, 5.0) == 0.0
    # off axis, alpha = 7.5: Region 1 at r = 4.5 -> ((45.5/50) + 0.5) / 2 * 0.98
    assert m.p_occupied(4.5, 7.5, 5.0) == pytest.approx((45.5 / 50 + 0.5) / 2 * 0.98)
    assert m.p_occupied(7.0, 0.0, 5.0) == 0.5
    assert m.p_occupied(3.0, 16.0, 5.0) == 0.5


def test_standard_region1_peaks_at_near_edge_figure3():
    # Figure 3: s = 5, Max_occupied = 0.9, tolerance 0.5: highest at the start of Region 1
    m = StandardModel(beta=15, tolerance=0.5, max_occupied=0.9, max_range=10)
    r = np.linspace(4.5, 5.5, 11)
    values = m.p_occupied(r, 0.0, 5.0)
    assert np.all(np.diff(values) < 0)


@settings(max_examples=40, deadline=None)
@given(st.floats(2, 40), st.floats(0.1, 2), st.floats(0.55, 0.99), st.floats(0.5, 30.0))
def test_standard_matches_reference(beta, tol, mo, s):
    m = StandardModel(beta=beta, tolerance=tol, max_occupied=mo, max_range=50)
    r = np.linspace(0, s + 2, 97)
    a = np.linspace(0, beta + 3, 13)
    expected = np.vectorize(lambda ri, ai: standard_p(ri, ai, s, beta, tol, mo, 50))(r[:, None], a[None, :])
    np.testing.assert_allclose(m.p_occupied(r[:, None], a[None, :], s), expected, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.floats(1, 40), st.floats(0.1, 3), st.floats(0.55, 0.99), st.floats(10, 60), st.floats(0.0, 1.2),
       st.booleans())
def test_standard_stays_a_probability_up_to_and_beyond_max_range(beta, tol, mo, max_range, frac, free):
    # readings near and past R (a user max_range below the echoes, or the free policy)
    m = StandardModel(beta=beta, tolerance=tol, max_occupied=mo, max_range=max_range)
    s = frac * max_range
    r = np.linspace(0, s + 2 * tol + 1, 301)
    a = np.linspace(0, beta, 21)
    values = m.p_occupied(r[:, None], a[None, :], s, free=free)
    assert np.all(values >= 0.0) and np.all(values < 1.0)
    assert np.all(values[r >= max_range] == 0.5)


def test_free_readings_give_empty_only():
    values = FIG6.p_occupied(np.linspace(0, 60, 200), 0.0, 50.0, free=True)
    assert np.all(values <= 0.5)
    assert FIG6.p_occupied(50.0, 0.0, 50.0, free=True) == 0.5


@pytest.mark.parametrize("kw, reason", [
    ({"p3": 0}, "p3: p3 > 0 must hold"), ({"p3": -1}, "p3: p3 > 0 must hold"), ({"p5": 0}, "p5: 0 < p5 <= 180"),
    ({"p5": 181}, "p5: 0 < p5 <= 180"), ({"p1": 0.0}, "p1: 0 < p1 < 0.5"), ({"p1": 0.6}, "p1: 0 < p1 < 0.5"),
    ({"p4": 1.0}, "p4: 0.5 < p4 < 1"), ({"p4": 0.5}, "p4: 0.5 < p4 < 1"), ({"p2": 0.5}, "p2: 0 <= p2 < 0.5"),
    ({"p2": -0.1}, "p2: 0 <= p2 < 0.5"), ({"p2": 0.4, "p4": 0.8}, r"p4: 0.5 \+ p2 <= p4 must hold \(got p4=0.8, p2=0.4\)"),
    ({"p2": 0.3, "p1": 0.3}, r"p1: p1 <= 0.5 - p2 must hold \(got p1=0.3, p2=0.3\)"), ({"p1": float("nan")}, "p1 must be a finite"),
])
def test_proposed_rejects_bad_parameters(kw, reason):
    # each case names the check that must refuse it: with that check removed, another one may
    # still refuse the set, but not with this reason
    with pytest.raises(ParameterError, match=reason):
        ParameterizedModel(**kw)


@pytest.mark.parametrize("kw", [{"beta": 0}, {"beta": 200}, {"tolerance": 0}, {"max_occupied": 1.0},
                                {"max_range": 0}])
def test_standard_rejects_bad_parameters(kw):
    with pytest.raises(ParameterError):
        StandardModel(**kw)


def test_make_model_names_unknown_parameter():
    with pytest.raises(ParameterError, match="unknown parameter 'beta'"):
        make_model("proposed", beta=3)
    with pytest.raises(ParameterError, match="unknown model"):
        make_model("himm")


def test_a_model_entry_that_contradicts_itself_is_refused():
    """The registry's own checks on an entry (found missing by the mutation check)."""
    import dataclasses
    import re

    from sonargrid_cli.models import registry

    entry = registry.get("proposed")
    for change, words in ((dict(raster=lambda table, model: table), "give raster and raster_key together"),
                          (dict(cone_parameter="p9"), "cone_parameter 'p9' is not a parameter"),
                          (dict(name="other"), "its class ParameterizedModel must have name = 'other'"),
                          (dict(n_coefficients=0), "n_coefficients must be a whole number >= 1"),
                          (dict(n_coefficients=2.0), "n_coefficients must be a whole number >= 1")):
        with pytest.raises(ValueError, match=re.escape(f"model {change.get('name', 'proposed')}: {words}")):
            dataclasses.replace(entry, **change)
    assert dataclasses.replace(entry, n_coefficients=1, cone_parameter="").n_coefficients == 1


def test_a_parameter_has_a_default_or_a_fact_of_the_log_never_both():
    from sonargrid_cli.models.registry import Parameter

    assert Parameter("r", None, "cells", "R", "range", from_log="max_range").default is None
    for default, from_log in ((None, None), (1.0, "max_range"), (None, "speed")):
        with pytest.raises(ValueError, match="parameter r: give a default or one of"):
            Parameter("r", default, "cells", "R", "range", from_log=from_log)


def test_a_models_help_line_lists_each_parameter_with_its_default_and_unit():
    from sonargrid_cli.models import registry

    assert registry.get("standard").help().startswith(
        "standard: beta (15 deg), tolerance (1 cells), max_occupied (0.98), max_range (from the log cells) "
        "(defaults: beta, tolerance, max_occupied: authors (the paper)")
