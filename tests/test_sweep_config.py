"""Sweep configuration: the paper's Table 1, ranges, ties, and every error message."""

from __future__ import annotations

import dataclasses
import itertools
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from sonargrid_cli.errors import InputError, SonargridError
from sonargrid_cli.sweep.config import MODELS, load_config, parse_config
from sonargrid_cli.sweep.expressions import ExpressionError, parse_expression

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

P5_VALUES = [6, 7, 8, 10, 13, 14, 15, 16, 17, 18, 20, 25, 27, 35, 40]


# --------------------------------------------------------------------------- helpers

def write(tmp_path: Path, text: str, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text).lstrip("\n"), encoding="utf-8")
    return path


BASE = """
name: t
logs:
  a: run-1.sonarlog
model: proposed
parameters:
  p4: [0.95, 0.98]
  p1: "1 - p4"
"""


def minimal(**overrides):
    """A valid config dict (files not checked) with top-level keys replaced."""
    data = {"name": "t", "logs": {"a": "run-1.sonarlog"}, "model": "proposed",
            "parameters": {"p4": [0.95, 0.98], "p1": "1 - p4"}}
    data.update(overrides)
    return data


def error_of(path: Path, **kw) -> str:
    with pytest.raises(InputError) as info:
        load_config(path, check_files=kw.pop("check_files", False), **kw)
    assert isinstance(info.value, SonargridError)
    return str(info.value)


# --------------------------------------------------------------------------- Table 1

def test_paper_yaml_is_table_1_exactly():
    cfg = load_config(CONFIGS / "paper.yaml", check_files=False)
    df = cfg.points()
    assert cfg.count_points() == 1440 == len(df)
    assert list(df.columns) == ["p1", "p2", "p3", "p4", "p5"]
    assert list(df.index) == list(range(1440))
    assert df.index.name == "point"

    p4 = [0.95, 0.96, 0.97, 0.98]
    p2 = [0.05, 0.10, 0.15, 0.20]
    p3 = [x / 2 for x in (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)]  # Table 1 lists 2*P3
    assert sorted(df["p4"].unique()) == p4
    assert sorted(df["p2"].unique()) == p2
    assert sorted(df["p3"].unique()) == p3
    assert sorted(df["p5"].unique()) == P5_VALUES
    assert sorted(df["p1"].unique()) == [0.02, 0.03, 0.04, 0.05]
    np.testing.assert_allclose(df["p1"], 1 - df["p4"], rtol=0, atol=1e-15)

    # independent expansion, in the order the free parameters are written
    expected = [(round(1 - a, 12), b, c, a, e) for a, b, c, e in itertools.product(p4, p2, p3, P5_VALUES)]
    got = [tuple(row) for row in df.itertuples(index=False)]
    assert got == expected
    assert len(set(got)) == 1440


def test_paper_yaml_other_fields():
    cfg = load_config(CONFIGS / "paper.yaml", check_files=False)
    data_dir = (CONFIGS / "data" / "paper-room").resolve()
    assert cfg.name == "paper"
    assert cfg.logs.a == data_dir / "run-1.sonarlog"
    assert cfg.logs.b == data_dir / "run-2.sonarlog"
    assert cfg.truth == data_dir / "world.yaml"
    assert cfg.grid.resolution == 0.1 and cfg.grid.size == (100, 100) and cfg.grid.origin is None
    assert cfg.model == "proposed" and cfg.max_range_policy == "drop"
    assert (cfg.metrics.threshold, cfg.metrics.window, cfg.metrics.bins) == (0.5, (3, 3), 14)
    assert cfg.backend == "threads" and cfg.scheduler is None


def test_standard_and_smoke_configs():
    std = load_config(CONFIGS / "standard.yaml", check_files=False)
    df = std.points()
    assert std.model == "standard"
    assert list(df.columns) == ["beta", "tolerance", "max_occupied"]  # max_range from the log
    assert len(df) == 15 * 6 * 4
    assert sorted(df["beta"].unique()) == P5_VALUES
    assert sorted(df["tolerance"].unique()) == [0.25, 0.5, 0.75, 1.0, 1.25, 1.5]
    assert sorted(df["max_occupied"].unique()) == [0.95, 0.96, 0.97, 0.98]

    smoke = load_config(CONFIGS / "smoke.yaml", check_files=False)
    paper = load_config(CONFIGS / "paper.yaml", check_files=False)
    assert smoke.count_points() == 32 == len(smoke.points())
    assert smoke.logs == paper.logs
    np.testing.assert_allclose(smoke.points()["p1"], 1 - smoke.points()["p4"], atol=1e-15)


# --------------------------------------------------------------------------- ranges

@pytest.mark.parametrize(
    "spec, expected",
    [
        ({"min": 0.05, "max": 0.2, "step": 0.05}, [0.05, 0.1, 0.15, 0.2]),
        ({"min": 0.1, "max": 0.3, "step": 0.1}, [0.1, 0.2, 0.3]),  # 0.1+0.2 drift
        ({"min": 0.01, "max": 0.45, "step": 0.01}, [round(0.01 * k, 2) for k in range(1, 46)]),
        ({"min": 0.1, "max": 0.1, "step": 0.5}, [0.1]),
        ({"min": 0.0, "max": 0.4, "step": 0.15}, [0.0, 0.15, 0.3]),  # max off the grid
    ],
)
def test_range_inclusive_and_drift_free(spec, expected):
    cfg = parse_config(minimal(parameters={"p2": spec}), check_files=False)
    values = list(cfg.parameter("p2").values)
    assert values == expected  # exact: no 0.15000000000000002
    assert [repr(v) for v in values] == [repr(float(v)) for v in expected]


def test_defaults_fill_missing_parameters_and_scalars():
    cfg = parse_config(minimal(parameters={"p5": 20}), check_files=False)
    df = cfg.points()
    assert len(df) == 1
    assert df.iloc[0].to_dict() == {"p1": 0.02, "p2": 0.15, "p3": 1.0, "p4": 0.98, "p5": 20.0}

    std = parse_config(minimal(model="standard", parameters={"max_range": 50}), check_files=False)
    assert list(std.points().columns) == ["beta", "tolerance", "max_occupied", "max_range"]
    assert std.points().iloc[0].tolist() == [15.0, 1.0, 0.98, 50.0]
    assert list(parse_config(minimal(model="standard", parameters={}), check_files=False)
                .points().columns) == ["beta", "tolerance", "max_occupied"]


def test_product_order_follows_written_order():
    cfg = parse_config(minimal(parameters={"p5": [10, 20], "p3": [0.5, 1.0, 2.0]}), check_files=False)
    df = cfg.points()
    assert list(zip(df["p5"], df["p3"])) == list(itertools.product([10, 20], [0.5, 1.0, 2.0]))
    assert list(df.columns) == ["p1", "p2", "p3", "p4", "p5"]


# --------------------------------------------------------------------------- ties

def test_tie_chain_evaluates_in_dependency_order():
    # written before their dependencies: p1 -> p2 -> p4
    params = {"p1": "p2 / 2", "p2": "(p4 - 0.5) / 2", "p4": [0.9, 0.95], "p3": "min(p2 * 4, abs(-1))"}
    df = parse_config(minimal(parameters=params), check_files=False).points()
    assert df["p2"].tolist() == [0.2, 0.225]
    assert df["p1"].tolist() == [0.1, 0.1125]
    assert df["p3"].tolist() == [0.8, 0.9]


@pytest.mark.parametrize(
    "params, needle",
    [
        ({"p1": "1 - p4", "p4": "p1 + 0.5"}, "ties form a cycle: p1 -> p4 -> p1"),
        ({"p1": "p1 / 2"}, "ties form a cycle: p1 -> p1"),
        ({"p1": "p2", "p2": "p3 / 10", "p3": "p1 * 5"}, "cycle"),
        ({"p1": "1 - p9"}, "unknown parameter 'p9'"),
        ({"p1": "1 - beta"}, "unknown parameter 'beta'"),
        ({"p1": "1 -"}, "invalid syntax"),
        ({"p1": "p4.real"}, "attribute access not allowed"),
        ({"p1": "__import__('os').getcwd()"}, "not allowed"),
        ({"p1": "__import__"}, "name '__import__' is not allowed"),
        ({"p1": "pow(p4, 2)"}, "call of 'pow' is not allowed"),
        ({"p1": "[p4][0]"}, "not allowed"),
        ({"p1": "p4 if p4 else 0"}, "not allowed"),
        ({"p1": "p4 > 0"}, "comparisons not allowed"),
        ({"p1": "'a'"}, "literal 'a' is not allowed"),
        ({"p1": "True"}, "literal True is not allowed"),
        ({"p1": "p4 // 2"}, "FloorDiv"),
        ({"p1": "1 / (p4 - 0.98)"}, "division by zero"),
    ],
)
def test_bad_ties(params, needle):
    with pytest.raises(InputError) as info:
        parse_config(minimal(parameters=params), source="conf.yaml", check_files=False)
    msg = str(info.value)
    assert msg.startswith("conf.yaml: parameters.p"), msg
    assert needle in msg


def test_tie_on_unresolved_max_range_is_an_error():
    with pytest.raises(InputError, match=r"parameters\.tolerance: .*'max_range'.*no value"):
        parse_config(minimal(model="standard", parameters={"tolerance": "max_range / 50"}),
                     source="s.yaml", check_files=False)


# --------------------------------------------------------------------------- expressions

def test_expression_grammar():
    e = parse_expression("-(p4 ** 2) + max(p1, 0.5, p2) * abs(-3) / 2")
    assert e.names == {"p4", "p1", "p2"}
    assert e.evaluate({"p4": 2.0, "p1": 1.0, "p2": 0.0}) == -(2.0 ** 2) + 1.0 * 3 / 2
    for bad in ["p4.x", "f(1)", "max(p4, key=abs)", "abs(1, 2)", "min(1)", "(lambda: 1)()",
                "__import__('os')", "_x + 1", "1j", "a[0]", "{1: 2}", "x := 1", "", "p4 % 2",
                "abs", "not p4", "p4 and 1", "(" * 300 + "1" + ")" * 300, "1" + "+1" * 400]:
        with pytest.raises(ExpressionError):
            parse_expression(bad).evaluate({"p4": 1.0, "a": 1.0, "x": 1.0})
    with pytest.raises(ExpressionError, match="not a real number"):
        parse_expression("(-8) ** 0.5").evaluate({})
    with pytest.raises(ExpressionError, match="overflow"):
        parse_expression("10.0 ** 400").evaluate({})
    with pytest.raises(ExpressionError, match="non-finite"):
        parse_expression("1e308 * 10").evaluate({})
    with pytest.raises(ExpressionError, match="has no value"):
        parse_expression("q + 1").evaluate({})


NAMES = {"a": 0.5, "b": -2.25, "c": 3.0}
_BUILTINS = {"__builtins__": {}, "min": min, "max": max, "abs": abs}

literal = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False).map(
    lambda x: repr(abs(x)) if x >= 0 else f"({x!r})"
)
leaf = st.one_of(literal, st.sampled_from(sorted(NAMES)))


def _extend(children):
    binary = st.tuples(children, st.sampled_from(["+", "-", "*", "/"]), children).map(
        lambda t: f"({t[0]} {t[1]} {t[2]})"
    )
    # a real power needs a base >= 0 (Python would go complex); complex results are tested apart
    power = st.tuples(children, children).map(lambda t: f"(abs({t[0]}) ** {t[1]})")
    unary = st.tuples(st.sampled_from(["-", "+"]), children).map(lambda t: f"{t[0]}{t[1]}")
    call = st.one_of(
        st.tuples(st.sampled_from(["min", "max"]), st.lists(children, min_size=2, max_size=3)).map(
            lambda t: f"{t[0]}({', '.join(t[1])})"
        ),
        children.map(lambda c: f"abs({c})"),
    )
    return st.one_of(binary, power, unary, call)


expressions = st.recursive(leaf, _extend, max_leaves=12)


@settings(max_examples=300, deadline=None)
@given(expressions)
def test_expressions_agree_with_python(text):
    try:
        expected = eval(text, _BUILTINS, dict(NAMES))  # the test's reference, never the library's
        ok = not isinstance(expected, complex) and math.isfinite(expected)
    except (ZeroDivisionError, OverflowError):
        ok = False
    if ok:
        got = parse_expression(text).evaluate(NAMES)
        assert got == pytest.approx(expected, rel=1e-12, abs=0.0) or got == expected
    else:
        with pytest.raises(ExpressionError):
            parse_expression(text).evaluate(NAMES)


# --------------------------------------------------------------------------- errors with lines

ERROR_CASES = [
    # (yaml text, expected "line: keypath: reason" fragment)
    (BASE + "parameter:\n  p2: 0.1\n", "sweep.yaml:8: parameter: unknown key (did you mean 'parameters'?) (known: backend, fusion,"),
    (BASE + "grid:\n  resolutoin: 0.1\n", "sweep.yaml:9: grid.resolutoin: unknown grid key (did you mean 'resolution'?) (known: origin, resolution, size)"),
    (BASE + "metrics:\n  bin: 14\n", "sweep.yaml:9: metrics.bin: unknown metrics key (did you mean 'bins'?)"),
    (BASE + "  p2: {min: 0.05, max: 0.2, stp: 0.05}\n", "sweep.yaml:8: parameters.p2.stp: unknown range key (did you mean 'step'?) (known: max, min, step)"),
    (BASE + "  p6: [1, 2]\n", "sweep.yaml:8: parameters.p6: unknown parameter 'p6' for model 'proposed'"),
    (BASE.replace("  a: run-1.sonarlog", "  a: run-1.sonarlog\n  c: x"), "sweep.yaml:4: logs.c: unknown log key (known: a, b)"),
    (BASE + "  p2: {min: 0.05, max: 0.2, step: 0}\n", "sweep.yaml:8: parameters.p2.step: must be > 0 (got 0)"),
    (BASE + "  p2:\n    min: 0.05\n    max: 0.2\n    step: -0.05\n", "sweep.yaml:11: parameters.p2.step: must be > 0 (got -0.05)"),
    (BASE + "  p2: {min: 0.3, max: 0.2, step: 0.05}\n", "sweep.yaml:8: parameters.p2: min must be <= max"),
    (BASE + "  p2: {min: 0.05, max: 0.2}\n", "sweep.yaml:8: parameters.p2: missing the key 'step'"),
    (BASE + "  p2: []\n", "sweep.yaml:8: parameters.p2: must not be empty (got [])"),
    (BASE + "  p2: [0.1, 0.1]\n", "parameters.p2[1]: duplicate value"),
    (BASE + "  p2: [0.1, abc]\n", "sweep.yaml:8: parameters.p2[1]: expected a number (got 'abc')"),
    (BASE + "  p2: {min: '1e-3', max: 0.2, step: 0.05}\n", "parameters.p2.min: expected a number (got '1e-3': write a number without quotes)"),
    (BASE + "  p2: true\n", "sweep.yaml:8: parameters.p2: expected a number (got True)"),
    (BASE + "grid:\n  resolution: fine\n", "sweep.yaml:9: grid.resolution: expected a number (got 'fine')"),
    (BASE + "grid:\n  resolution: 0\n", "sweep.yaml:9: grid.resolution: must be > 0"),
    (BASE + "grid:\n  size: [100]\n", "sweep.yaml:9: grid.size: expected [nx, ny] in cells (got [100])"),
    (BASE + "grid:\n  size: [100, 0]\n", "grid.size[1]: must be in 1..50000000 cells (got 0)"),
    (BASE + "grid:\n  size: [100000, 100000]\n", "sweep.yaml:9: grid.size: 100000 x 100000 cells is more than 50,000,000"),
    (BASE + "grid:\n  size: [BIG, 1]\n", "sweep.yaml:9: grid.size[0]: must be in 1..50000000 cells (got 1000"),
    (BASE + "grid:\n  resolution: BIG\n", "sweep.yaml:9: grid.resolution: must be finite (got 100000000000000000000000000000000000000000000000000000000... (400 characters))"),
    (BASE + "  p2: [0.1, BIG]\n", "sweep.yaml:8: parameters.p2[1]: must be finite (got 1000"),
    (BASE + "  p2: {min: 0.05, max: BIG, step: 0.05}\n", "sweep.yaml:8: parameters.p2.max: must be finite (got 1000"),
    (BASE + "grid: 0.1\n", "sweep.yaml:8: grid: must be a mapping (got 0.1)"),
    (BASE + "metrics:\n  bins: 1.5\n", "sweep.yaml:9: metrics.bins: expected a whole number (got 1.5)"),
    (BASE + "metrics:\n  window: [3, 4]\n", "metrics.window[1]: must be an odd integer"),
    (BASE + "metrics:\n  threshold: 1.2\n", "metrics.threshold: must be in (0, 1)"),
    (BASE + "jobs: two\n", "sweep.yaml:8: jobs: expected a whole number (got 'two')"),
    (BASE + "jobs: 0\n", "sweep.yaml:8: jobs: must be in 1..1024 workers, or null for all cores (got 0)"),
    (BASE + "jobs: 1000000000000000000000000000000\n", "sweep.yaml:8: jobs: must be in 1..1024 workers"),
    (BASE + "jobs: BIG\n", "sweep.yaml:8: jobs: must be in 1..1024 workers"),
    (BASE + "metrics:\n  bins: 1000000000\n", "sweep.yaml:9: metrics.bins: must be in 1..10000 (got 1000000000)"),
    (BASE + "sonars: []\n", "sweep.yaml:8: sonars: empty list"),
    (BASE + "sonars: [0, 1, 1]\n", "sonars[2]: duplicate sonar 1"),
    (BASE + "sonars: [0, -1]\n", "sonars[1]: must be in 0..255 (a sonar number) (got -1)"),
    (BASE + "sonars: [0, BIG]\n", "sweep.yaml:8: sonars[1]: must be in 0..255"),
    (BASE.replace("model: proposed", "model: propsed"), "sweep.yaml:4: model: must be one of proposed, standard, elfes, ros, mrpt; got 'propsed' (did you mean 'proposed'?)"),
    (BASE + "max_range_policy: clamp\n", "sweep.yaml:8: max_range_policy: must be one of drop, free"),
    (BASE + "backend: ray\n", "sweep.yaml:8: backend: must be one of threads, loky, dask"),
    (BASE + "scheduler: tcp://h:8786\n", "sweep.yaml:8: scheduler: only applies to backend dask"),
    (BASE + "backend: dask\nscheduler: h:8786\n", "sweep.yaml:9: scheduler: must be tcp://HOST:PORT"),
    (BASE + "backend: dask\nscheduler: tcp://h:99999\n", "sweep.yaml:9: scheduler: must be tcp://HOST:PORT with a port in 1..65535"),
    (BASE + "name: a/b\n", "name: duplicate key"),
    (BASE.replace("name: t", "name: ../up"), "sweep.yaml:1: name: must be a directory name"),
    (BASE + "truth: world.png\n", "sweep.yaml:8: truth: must be a world .yaml or a truth raster .npy"),
    (BASE.replace("logs:\n  a: run-1.sonarlog\n", "logs:\n  b: run-2.sonarlog\n"), "sweep.yaml:2: logs: missing the key 'a'"),
    (BASE.replace("  a: run-1.sonarlog", "  a: run-1.sonarlog\n  b: ./run-1.sonarlog"), "sweep.yaml:4: logs.b: is the same file as logs.a"),
    (BASE.replace('"1 - p4"', '"1 - p9"'), "sweep.yaml:7: parameters.p1: tie '1 - p9' names unknown parameter 'p9'"),
    (BASE.replace('"1 - p4"', '"p4.real"'), "sweep.yaml:7: parameters.p1: bad tie: 'p4.real': attribute access not allowed"),
    (BASE.replace('"1 - p4"', '"1 - p4"\n  p4: "p1 + 0.5"').replace("  p4: [0.95, 0.98]\n", ""), "sweep.yaml:6: parameters.p1: ties form a cycle: p1 -> p4 -> p1"),
    # constraints: first offending point
    (BASE + "  p5: [90, 180, 181, 200]\n", "sweep.yaml:8: parameters.p5: 0 < p5 <= 180 fails at point 2 (p1=0.05, p2=0.15, p3=1, p4=0.95, p5=181)"),
    ("logs: {a: x}\nparameters:\n  p4: 0.6\n  p1: 0.02\n  p2: [0.05, 0.15]\n", "sweep.yaml:3: parameters.p4: 0.5 + p2 <= p4 fails at point 1 (p1=0.02, p2=0.15, p3=1, p4=0.6, p5=15)"),
    (BASE.replace('"1 - p4"', '"p4 - 0.5"'), "sweep.yaml:7: parameters.p1: p1 <= 0.5 - p2 fails at point 0 (p1=0.45, p2=0.15"),
    (BASE.replace("[0.95, 0.98]", "[0.95, 1.0]"), "sweep.yaml:7: parameters.p1: 0 < p1 < 0.5 fails at point 1 (p1=0, p2=0.15, p3=1, p4=1, p5=15)"),
    ("name: t\nlogs: {a: x}\nmodel: standard\nparameters:\n  beta: [10, 0]\n", "sweep.yaml:5: parameters.beta: 0 < beta <= 180 fails at point 1"),
    ("name: t\nlogs: {a: x}\nmodel: standard\nparameters:\n  max_occupied: 1\n", "sweep.yaml:5: parameters.max_occupied: 0 < max_occupied < 1 fails at point 0"),
    ("name: t\nlogs: {a: x}\nmodel: standard\nparameters:\n  p4: 0.9\n", "sweep.yaml:5: parameters.p4: unknown parameter 'p4' for model 'standard'"),
    (BASE + "fusion: {rule: himm, increment: lots}\n", "sweep.yaml:8: fusion.increment: expected a number (got 'lots')"),
    (BASE + "fusion:\n  rule: himm\n  gro: true\n  ceiling: 0\n", "sweep.yaml:11: fusion.ceiling: must be > 0 (got 0)"),
    (BASE + "fusion: {rule: himm, gro: 1}\n", "sweep.yaml:8: fusion.gro: expected true or false (got 1)"),
    (BASE + "fusion: {rule: himm, grow: true}\n", "sweep.yaml:8: fusion.grow: fusion 'himm' has no option 'grow' (did you mean 'gro'?) (its options: gro, increment, decrement, ceiling)"),
    (BASE + "fusion: {rule: bayes, gro: true}\n", "sweep.yaml:8: fusion.gro: fusion 'bayes' has no option 'gro' (it has none)"),
    (BASE + "fusion: {rule: hmm}\n", "sweep.yaml:8: fusion.rule: must be one of bayes, dempster-shafer, himm, ros-layer; got 'hmm' (did you mean 'himm'?)"),
    ("name: t\nlogs: [x]\n", "sweep.yaml:2: logs: must be a mapping (got ['x'])"),
    ("name: t\n", "sweep.yaml: missing the key 'logs'"),
    ("", "sweep.yaml: config is empty"),
    ("- 1\n- 2\n", "sweep.yaml: must be a YAML mapping (got [1, 2])"),
    ("name: t\nlogs: {a: x\n", "sweep.yaml:3: invalid YAML"),
]


@pytest.mark.parametrize("text, fragment", ERROR_CASES, ids=[str(i) for i in range(len(ERROR_CASES))])
def test_error_messages_name_file_line_and_key(tmp_path, text, fragment):
    msg = error_of(write(tmp_path, text.replace("BIG", "1" + "0" * 399)))  # BIG: a 400-digit number
    assert str(tmp_path / "sweep.yaml") in msg
    assert fragment in msg, msg


def test_parse_config_message_without_lines():
    data = minimal(parameters={"p2": {"min": 0.05, "max": 0.2, "step": 0}})
    with pytest.raises(InputError) as info:
        parse_config(data, source="configs/paper.yaml", check_files=False)
    assert str(info.value) == "configs/paper.yaml: parameters.p2.step: must be > 0 (got 0)"
    assert info.value.line is None and info.value.path == "configs/paper.yaml"


def test_missing_logs_resolved_relative_to_config(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "configs").mkdir()
    (tmp_path / "data" / "run-1.sonarlog").write_text("x")
    text = "name: t\nlogs:\n  a: ../data/run-1.sonarlog\n  b: ../data/run-2.sonarlog\n"
    path = write(tmp_path / "configs", text)
    msg = error_of(path, check_files=True)
    assert msg == f"{path}:4: logs.b: file not found: {tmp_path / 'data' / 'run-2.sonarlog'}"
    cfg = load_config(path, check_files=False)  # a --dry-run that skips file checks still loads
    assert cfg.logs.a == tmp_path / "data" / "run-1.sonarlog"
    (tmp_path / "data" / "run-2.sonarlog").write_text("x")
    assert load_config(path).logs.b == tmp_path / "data" / "run-2.sonarlog"


def test_truth_raster_needs_its_yaml(tmp_path):
    (tmp_path / "run.sonarlog").write_text("x")
    (tmp_path / "truth.npy").write_bytes(b"")
    path = write(tmp_path, "logs: {a: run.sonarlog}\ntruth: truth.npy\n")
    assert "truth: file not found:" in error_of(path, check_files=True)
    assert str(tmp_path / "truth.yaml") in error_of(path, check_files=True)
    (tmp_path / "truth.yaml").write_text("resolution: 0.1\n")
    cfg = load_config(path)
    assert cfg.truth == tmp_path / "truth.npy" and cfg.name == "sweep"  # name from the file stem


def test_dask_without_scheduler_means_local_cluster():
    cfg = parse_config(minimal(backend="dask"), check_files=False)
    assert cfg.backend == "dask" and cfg.scheduler is None
    cfg = parse_config(minimal(backend="dask", scheduler="tcp://10.0.0.5:8786"), check_files=False)
    assert cfg.scheduler == "tcp://10.0.0.5:8786"


def test_unreadable_file(tmp_path):
    with pytest.raises(InputError, match="no such sweep config file"):
        load_config(tmp_path / "nope.yaml")


# --------------------------------------------------------------------------- the object

def test_config_is_frozen_and_points_are_a_copy():
    cfg = load_config(CONFIGS / "smoke.yaml", check_files=False)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.name = "other"  # type: ignore[misc]
    df = cfg.points()
    df.iloc[0, 0] = 99.0
    assert cfg.points().iloc[0, 0] != 99.0


@pytest.mark.parametrize("name", ["paper.yaml", "standard.yaml", "smoke.yaml"])
def test_to_dict_round_trips(name):
    cfg = load_config(CONFIGS / name, check_files=False)
    d = cfg.to_dict()
    text = yaml.safe_dump(d, sort_keys=False)  # plain data only
    again = parse_config(yaml.safe_load(text), source=CONFIGS / name, check_files=False)
    assert again.to_dict() == d
    assert again.points().equals(cfg.points())
    assert (again.logs, again.grid, again.metrics, again.truth) == (cfg.logs, cfg.grid, cfg.metrics, cfg.truth)
    assert set(d["parameters"]) == set(MODELS[cfg.model].parameters) - ({"max_range"} if cfg.model == "standard" else set())


def test_a_grid_that_holds_none_of_the_readings_is_an_error(tmp_path):
    """grid.origin far from the logs (they are in the robot's start frame): every map would be unknown."""
    from sonargrid_cli.resources import PAPER_RUN_DIR

    from .conftest import one_line_error, run_cli

    cfg = tmp_path / "far.yaml"
    cfg.write_text(f"logs: {{a: {PAPER_RUN_DIR / 'run-1.sonarlog'}}}\n"
                   "grid: {resolution: 0.1, size: [20, 20], origin: [500.0, 500.0]}\n"
                   "parameters: {p4: 0.98, p1: '1 - p4', p2: 0.1, p3: 0.5, p5: 10}\n")
    one_line_error(run_cli("sweep", cfg, "--out", tmp_path / "run", "--quiet"), str(cfg), "holds none of log a's",
                   "grid.origin is in the logs' frame")


def test_a_rules_numeric_option_from_yaml_is_in_its_label_and_round_trips(tmp_path):
    path = write(tmp_path, BASE + "fusion: {rule: himm, increment: 4, gro: true}\n")
    cfg = load_config(path, check_files=False)
    run = cfg.runs[0]
    assert dict(run.options) == {"gro": True, "increment": 4.0, "decrement": 1.0, "ceiling": 15.0}
    assert run.fusion_label == "himm+gro+increment=4.0"
    assert set(cfg.labels()["fusion"]) == {"himm+gro+increment=4.0"}
    d = cfg.to_dict()
    assert d["fusion"] == {"rule": "himm", "gro": True, "increment": 4.0, "decrement": 1.0, "ceiling": 15.0}
    assert parse_config(yaml.safe_load(yaml.safe_dump(d)), source=path, check_files=False).to_dict() == d
    plain = parse_config(minimal(fusion="himm"), check_files=False).runs[0]
    assert plain.fusion_label == "himm" and dict(plain.options)["increment"] == 3.0
