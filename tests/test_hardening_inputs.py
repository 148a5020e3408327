"""Input holes of the hardening issue (20): each test fails without its fix.

Lengths of the sensor models, control characters and alias counts in YAML, drives of
astronomical duration, world coordinates and materials, repeated faults, study seeds,
the dry run's grid check, and SIGTERM early in a sweep.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from sonargrid_cli.errors import InputError, ParameterError, SonargridError
from sonargrid_cli.logs import write_log
from sonargrid_cli.models import make_model
from sonargrid_cli.models.registry import MAX_LENGTH_CELLS
from sonargrid_cli.sweep.config import parse_config

from .conftest import one_line_error, run_cli

HEADER = {"sonargrid-log": 1, "robot": "amigo-sh", "sonars": [[70, 100, 90], [144, 30, 15]], "max_range_mm": 5000}


def one_reading_log(path):
    frame = pd.DataFrame({"t_s": [0.04], "x_mm": [250.0], "y_mm": [-120.0], "th_deg": [20.0], "sonar": [1],
                          "range_mm": [1234.0]})
    write_log(path, HEADER, frame)
    return path


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- 1, 2: model lengths

@pytest.mark.parametrize("model,name,value", [
    ("proposed", "p3", "1e20"), ("proposed", "p3", "1e6"), ("standard", "tolerance", "1e20"),
    ("standard", "max_range", "1e300"), ("elfes", "epsilon", "1e20"), ("elfes", "epsilon", "1e6"),
    ("elfes", "r_min", "1e20"), ("ros", "max_range", "1e300"), ("ros", "phi_v", "1e300"),
])
def test_map_refuses_a_length_beyond_any_grid(tmp_path, model, name, value):
    log = one_reading_log(tmp_path / "one.sonarlog")
    result = run_cli("map", log, "--model", model, "--set", f"{name}={value}", "--npy", tmp_path / "x.npy")
    one_line_error(result, f"{name} must be at most")
    assert not (tmp_path / "x.npy").exists()


@pytest.mark.parametrize("model,name", [("proposed", "p3"), ("standard", "tolerance"), ("elfes", "epsilon"),
                                        ("elfes", "r_min"), ("ros", "phi_v")])
def test_sweep_config_refuses_a_length_beyond_any_grid_naming_the_key(model, name):
    data = {"name": "t", "logs": {"a": "run-1.sonarlog"}, "model": model, "parameters": {name: [0.5, 1.0e6]}}
    with pytest.raises(InputError) as info:
        parse_config(data, source="c.yaml", check_files=False)
    assert f"parameters.{name}: {name} <= " in str(info.value)


def test_the_longest_length_is_accepted_and_its_table_fits():
    """A Region 1 as long as allowed on a small grid: the cone table is sized by the grid, not by the reach."""
    from sonargrid_cli.geometry.cone import build_cone_table

    assert make_model("proposed", p3=MAX_LENGTH_CELLS).p3 == MAX_LENGTH_CELLS
    with pytest.raises(ParameterError):
        make_model("proposed", p3=MAX_LENGTH_CELLS * 1.01)
    n = 200  # 200 readings x pi 1e8 rows each would be terabytes
    ones = np.full(n, 5.0)
    offsets, cell, r, alpha = build_cone_table(ones, ones, np.zeros(n), np.full(n, MAX_LENGTH_CELLS + 10.0),
                                               15.0, 10, 10)
    assert offsets[-1] == cell.size and cell.size <= n * 100
