"""The kernels give the same maps run as plain Python (NUMBA_DISABLE_JIT=1) as compiled."""

import math

import numpy as np
import pytest

from sonargrid_cli.fusion import bayes as maps, bayes_kernels as kernels
from sonargrid_cli.geometry import Grid, Readings, build_table
from sonargrid_cli.models import ParameterizedModel, StandardModel


def _python(function):
    """The function's Python source as run uncompiled (it is already that under NUMBA_DISABLE_JIT=1)."""
    return getattr(function, "py_func", function)


def _both(readings, grid, model, monkeypatch):
    table = build_table(readings, grid, model.cone_deg, model.region1_halfwidth)
    compiled = maps.build_map(table, model, parts=2)
    monkeypatch.setattr(maps.walk, "walk_one", _python(maps.walk.walk_one))
    monkeypatch.setattr(maps, "bayes_update", _python(kernels.bayes_update))
    plain = maps.build_map(table, model, parts=2)
    return compiled, plain


def test_log_of_zero_odds_is_minus_infinity_uncompiled():
    assert _python(kernels._log_odds)(0.0) == -math.inf
    assert _python(kernels._log_odds)(math.e) == pytest.approx(1.0)


@pytest.mark.parametrize("model", [StandardModel(beta=15, tolerance=0.5, max_occupied=0.98, max_range=50),
                                   ParameterizedModel(p1=0.02, p2=0.15, p3=1.0, p4=0.98, p5=15)])
def test_uncompiled_map_equals_compiled_with_a_zero_cell(model, monkeypatch):
    # a sensor exactly at a cell centre aiming along x gives that cell P = 0 under the
    # standard model (log-odds -inf); 200 readings also fold odds past 1e150
    grid = Grid(0.1, 12, 12, 0.0, 0.0)
    n = 200
    readings = Readings(np.full(n, 0.55), np.full(n, 0.55), np.zeros(n), np.full(n, 0.4), np.zeros(n, bool))
    compiled, plain = _both(readings, grid, model, monkeypatch)
    np.testing.assert_array_equal(plain.part_logodds, compiled.part_logodds)
    np.testing.assert_array_equal(plain.count, compiled.count)
    np.testing.assert_array_equal(plain.total_sq, compiled.total_sq)
    if isinstance(model, StandardModel):
        assert compiled.posterior()[5, 5] == 0.0
