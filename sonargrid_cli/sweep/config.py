"""Sweep configuration: read a YAML file, check every field, expand the points.

A sweep config names the logs, the grid, the sensor model, the parameter sweep,
the metrics and how to run. :func:`load_config` reads one from disk (with YAML
line numbers in its error messages), :func:`parse_config` checks an already
loaded mapping. Both return a frozen :class:`SweepConfig`; every problem is an
:class:`~sonargrid_cli.errors.InputError` whose message names the file, the line
(when known), the key path and what is wrong, e.g.::

    configs/paper.yaml:12: parameters.p2.step: must be > 0 (got 0)

Keys
----
``name`` (str, default: the file's stem)
    Run directory name, ``runs/<name>/``: letters, digits, ``.``, ``_``, ``-``.
``logs`` (mapping, required)
    ``a``: the log to map (required); ``b``: a second run of the same drive for
    two-run agreement (optional; must be a different file). Relative paths are
    resolved against the config file's directory.
``sonars`` (list of distinct ints in 0..255, default: every sonar in the log)
``grid`` (mapping, optional)
    ``resolution`` metres per cell (> 0, default 0.1); ``size`` ``[nx, ny]``
    (ints > 0, at most 50 million cells) and ``origin`` ``[x0, y0]`` metres (lower-left corner): each is
    fitted to the log when left out (``None`` here).
``model`` (a registered model: ``proposed``, ``standard``, ``elfes``, ``ros``, ``mrpt``; default ``proposed``)
``fusion`` (``bayes`` | ``dempster-shafer`` | ``himm``, default ``bayes``)
    Or a mapping ``{rule: himm, gro: true}`` with the rule's options.
``runs`` (list, optional; instead of ``model``, ``fusion`` and ``parameters``)
    Several model/fusion combinations in one sweep, each ``{model, fusion,
    parameters}`` with its own grid; the points are the runs' points in order.
``max_range_policy`` (``drop`` | ``free``, default ``drop``)
``parameters`` (mapping, optional)
    One entry per model parameter (see :data:`MODELS`); each is a scalar, a
    non-empty list of distinct numbers, a range ``{min, max, step}`` (inclusive
    of ``max`` within 1e-9 steps, values rounded to 12 significant digits), or a
    tie: a string expression over other parameters (see
    :mod:`sonargrid_cli.sweep.expressions`). A parameter not given takes its
    default. A parameter the registry takes from the log (the standard and ROS
    models' ``max_range``, ROS's ``resolution``) has no default here (``None``):
    the runner fills it in from the log and grid; it is a column of
    :meth:`SweepConfig.points` only when the config gives it.
``metrics`` (mapping, optional)
    ``threshold`` in (0, 1), default 0.5; ``window`` ``[m, n]`` odd ints >= 1,
    not both 1, default ``[3, 3]``; ``bins`` int in 1..10000, default 14.
``truth`` (path, optional)
    A world YAML (``.yaml``/``.yml``), a ROS map_server map (its YAML, one with an
    ``image`` key) or a truth raster ``.npy`` with a ``.yaml`` of the same stem beside it.
``truth_pose`` (``[x_m, y_m, th_deg]``, optional; only with a world or map_server truth)
    Where log a's start pose is in the truth's frame (default: the log header's ``start_pose``).
``jobs`` (int in 1..1024 or null = all cores)
``backend`` (``threads`` | ``loky`` | ``dask``, default ``threads``)
    ``threads``: worker threads in this process (the map kernels and the measures'
    passes are compiled and release the GIL; no process to start, no table to share);
    ``loky``: worker processes, each a point's crash or memory blow-up apart from the
    sweep's; ``dask``: a dask.distributed cluster, e.g. many machines.
``scheduler`` (``tcp://HOST:PORT`` or null)
    Only with ``backend: dask``. ``backend: dask`` without a scheduler is
    allowed and means a local cluster started by the runner.

The points are the Cartesian product of the free (non-tied) parameters in the
order they are written (the first written varies slowest, as in
:func:`itertools.product`); ties are evaluated per point in dependency order
and rounded like range values. Model constraints are checked on every point.
"""

from __future__ import annotations

import difflib
import itertools
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import pandas as pd

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.sweep.expressions import (
    Expression,
    ExpressionError,
    parse_expression,
)

from ..fusion import rules as _rules
from ..geometry.grid import MAX_CELLS
from ..models import registry as _registry
from ..metrics.heldout import BIN_RULES, HeldoutOptions
from ..metrics.localisation import LocalisationOptions
from ..metrics.navigation import NavigationOptions
from ..models.registry import Constraint
from ..se2 import check_pose
from ..yamlfile import YamlDocument, dotted, load_yaml

__all__ = [
    "MODELS",
    "MAX_POINTS",
    "ModelSpec",
    "Constraint",
    "ParameterSpec",
    "LogPaths",
    "GridSpec",
    "MetricsSpec",
    "SweepConfig",
    "RunSpec",
    "load_config",
    "parse_config",
]

#: Refuse sweeps larger than this (points).
MAX_POINTS = 1_000_000
#: Worker processes at most (``jobs``, ``--jobs``): far above any machine's cores.
MAX_JOBS = 1024
#: VSDNS histogram bins at most: the report's figures hold bins x points values.
MAX_BINS = 10_000
#: Sonar numbers are one byte in ARCOS.
MAX_SONAR = 255
#: Significant digits kept for range values and tie results.
SIGNIFICANT_DIGITS = 12
#: Slack on non-strict cross-parameter inequalities (float round-off).

TOP_KEYS = (
    "name", "logs", "sonars", "grid", "model", "fusion", "runs", "max_range_policy",
    "parameters", "metrics", "truth", "truth_pose", "jobs", "backend", "scheduler",
)
RUN_KEYS = ("model", "fusion", "parameters")
LOG_KEYS = ("a", "b")
GRID_KEYS = ("resolution", "size", "origin")
METRIC_KEYS = ("threshold", "window", "bins", "heldout", "localisation", "navigation")
RANGE_KEYS = ("min", "max", "step")
MAX_RANGE_POLICIES = ("drop", "free")
BACKENDS = ("threads", "loky", "dask")
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
_SCHEDULER_RE = re.compile(r"^tcp://(?P<host>[^\s:/]+|\[[0-9A-Fa-f:]+\]):(?P<port>\d{1,5})$")


# --------------------------------------------------------------------------- models

#: The sensor models a config may name: the registry's entries (name, parameters in
#: model order, defaults, constraints).
MODELS = _registry.MODELS
ModelSpec = _registry.ModelEntry

# --------------------------------------------------------------------------- pieces

@dataclass(frozen=True)
class ParameterSpec:
    """How one model parameter is swept.

    Attributes
    ----------
    name : str
    kind : {'list', 'range', 'scalar', 'tie', 'default'}
    values : tuple of float
        The values of a free parameter (one value for 'scalar' and 'default');
        empty for a tie.
    expression : Expression or None
        The tie, for kind 'tie'.
    """

    name: str
    kind: str
    values: tuple[float, ...] = ()
    expression: Expression | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("list", "range", "scalar", "tie", "default"):
            raise ParameterError(f"ParameterSpec.kind: unknown kind {self.kind!r}")
        if (self.kind == "tie") != (self.expression is not None):
            raise ParameterError(f"ParameterSpec {self.name}: a tie needs an expression, only a tie")
        if self.kind != "tie" and not self.values:
            raise ParameterError(f"ParameterSpec {self.name}: no values")

    @property
    def is_tie(self) -> bool:
        return self.kind == "tie"


@dataclass(frozen=True)
class LogPaths:
    """Absolute paths of the log to map (``a``) and the optional second run (``b``)."""

    a: Path
    b: Path | None = None


@dataclass(frozen=True)
class GridSpec:
    """Grid geometry; ``size`` and ``origin`` of ``None`` are fitted to the log."""

    resolution: float = 0.1
    size: tuple[int, int] | None = None
    origin: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ParameterError(f"grid.resolution must be > 0, got {self.resolution}")
        if self.size is not None and (len(self.size) != 2 or min(self.size) < 1):
            raise ParameterError(f"grid.size must be two ints >= 1, got {self.size}")
        if self.origin is not None and len(self.origin) != 2:
            raise ParameterError(f"grid.origin must be two numbers, got {self.origin}")


@dataclass(frozen=True)
class MetricsSpec:
    """Metric options: agreement threshold, derivative window, VSDNS histogram bins."""

    threshold: float = 0.5
    window: tuple[int, int] = (3, 3)
    bins: int = 14
    heldout: HeldoutOptions = field(default_factory=HeldoutOptions)  # defaults: metrics.heldout
    localisation: LocalisationOptions = field(default_factory=LocalisationOptions)  # metrics.localisation
    navigation: NavigationOptions = field(default_factory=NavigationOptions)  # metrics.navigation

    def measure_options(self):
        """The measure families' options, as the workers take them (``measures.MeasureOptions``)."""
        from .measures import MeasureOptions

        return MeasureOptions(heldout=self.heldout, localisation=self.localisation, navigation=self.navigation)

    def __post_init__(self) -> None:
        if not 0 < self.threshold < 1:
            raise ParameterError(f"metrics.threshold must be in (0, 1), got {self.threshold}")
        if len(self.window) != 2 or any(w < 1 or w % 2 == 0 for w in self.window) \
                or self.window == (1, 1):
            raise ParameterError(f"metrics.window must be two odd ints >= 1, not [1, 1]: {self.window}")
        if self.bins < 1:
            raise ParameterError(f"metrics.bins must be >= 1, got {self.bins}")


@dataclass(frozen=True)
class RunSpec:
    """One model with one fusion rule and its parameter grid.

    ``parameters`` lists every model parameter: those written in the config in the
    order written, then the defaults in model order (parameters taken from the log,
    such as the standard model's ``max_range``, are left out when not given);
    ``points`` is (N, k), columns in model order.
    """

    model: str
    fusion: str
    options: tuple[tuple[str, bool], ...]
    parameters: tuple[ParameterSpec, ...]
    points: np.ndarray = field(repr=False, compare=False)

    @property
    def fusion_label(self) -> str:
        """The rule with its options on, as results name it: ``bayes``, ``himm+gro``."""
        return _rules.label(self.fusion, dict(self.options))

    @property
    def parameter_names(self) -> tuple[str, ...]:
        present = {p.name for p in self.parameters}
        return tuple(n for n in MODELS[self.model].parameters if n in present)

    def to_dict(self) -> dict[str, Any]:
        params: dict[str, Any] = {}
        for p in self.parameters:
            if p.is_tie:
                params[p.name] = p.expression.text  # type: ignore[union-attr]
            elif len(p.values) == 1 and p.kind in ("scalar", "default"):
                params[p.name] = _plain(p.values[0])
            else:
                params[p.name] = [_plain(v) for v in p.values]
        fusion: Any = self.fusion if not self.options else {"rule": self.fusion, **dict(self.options)}
        return {"model": self.model, "fusion": fusion, "parameters": params}


@dataclass(frozen=True)
class SweepConfig:
    """A checked sweep configuration. Build it with :func:`load_config` or :func:`parse_config`.

    ``runs`` holds one :class:`RunSpec` per model/fusion combination (one for a config
    written with a top-level ``model:``); ``model`` and ``parameters`` are the first's.
    The points are the runs' points in order; :meth:`points` gives their parameters
    (NaN where a point's model has no such parameter), :meth:`labels` their model and rule.
    """

    name: str
    logs: LogPaths
    sonars: tuple[int, ...] | None
    grid: GridSpec
    model: str
    max_range_policy: str
    parameters: tuple[ParameterSpec, ...]
    metrics: MetricsSpec
    truth: Path | None
    jobs: int | None
    backend: str
    scheduler: str | None
    source: Path | None = None
    runs: tuple[RunSpec, ...] = ()
    several: bool = False  # written with ``runs:``
    truth_pose: tuple[float, float, float] | None = None  # log a's start in the truth's frame

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Columns of :meth:`points`: each run's parameters in model order, first runs first."""
        names: list[str] = []
        for run in self.runs:
            names += [n for n in run.parameter_names if n not in names]
        return tuple(names)

    def parameter(self, name: str) -> ParameterSpec:
        """The :class:`ParameterSpec` called ``name`` (of the first run that has it)."""
        for run in self.runs:
            for p in run.parameters:
                if p.name == name:
                    return p
        raise KeyError(name)

    def count_points(self) -> int:
        """Number of points: per run, the product of the free parameters' value counts."""
        return sum(math.prod(len(p.values) for p in r.parameters if not p.is_tie) for r in self.runs)

    def points(self) -> pd.DataFrame:
        """One row per point (index ``point`` 0..N-1), parameter columns, float64."""
        names = list(self.parameter_names)
        frames = [pd.DataFrame(r.points.copy(), columns=list(r.parameter_names)) for r in self.runs]
        frame = pd.concat(frames, ignore_index=True).reindex(columns=names).astype(float) \
            if len(frames) > 1 else frames[0]
        frame.index.name = "point"
        return frame

    def labels(self) -> pd.DataFrame:
        """One row per point: its ``model`` and ``fusion`` (rule label), same index as :meth:`points`."""
        model = [r.model for r in self.runs for _ in range(len(r.points))]
        fusion = [r.fusion_label for r in self.runs for _ in range(len(r.points))]
        frame = pd.DataFrame({"model": model, "fusion": fusion})
        frame.index.name = "point"
        return frame

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as plain YAML-safe data (absolute paths, ranges expanded
        to lists, defaults filled in). :func:`parse_config` accepts it back unchanged."""
        logs: dict[str, Any] = {"a": str(self.logs.a)}
        if self.logs.b is not None:
            logs["b"] = str(self.logs.b)
        grid: dict[str, Any] = {"resolution": self.grid.resolution}
        if self.grid.size is not None:
            grid["size"] = list(self.grid.size)
        if self.grid.origin is not None:
            grid["origin"] = list(self.grid.origin)
        out: dict[str, Any] = {
            "name": self.name,
            "logs": logs,
            "sonars": None if self.sonars is None else list(self.sonars),
            "grid": grid,
        }
        if self.several:
            out["runs"] = [r.to_dict() for r in self.runs]
        else:
            out.update(self.runs[0].to_dict())
        out.update({
            "max_range_policy": self.max_range_policy,
            "metrics": {
                "threshold": self.metrics.threshold,
                "window": list(self.metrics.window),
                "bins": self.metrics.bins,
                "heldout": self.metrics.heldout.to_dict(),
                "localisation": _scalar_options(self.metrics.localisation),
                "navigation": _scalar_options(self.metrics.navigation),
            },
            "truth": None if self.truth is None else str(self.truth),
            **({} if self.truth_pose is None else {"truth_pose": list(self.truth_pose)}),
            "jobs": self.jobs,
            "backend": self.backend,
            "scheduler": self.scheduler,
        })
        return out


def _plain(v: float) -> float:
    """A plain Python float (never a numpy scalar), so yaml.safe_dump can write it."""
    return float(v)


def _round(x: float) -> float:
    """Round to :data:`SIGNIFICANT_DIGITS` significant digits (0.15000000000000002 -> 0.15)."""
    if x == 0 or not math.isfinite(x):
        return float(x)
    return float(f"{x:.{SIGNIFICANT_DIGITS}g}")


# --------------------------------------------------------------------------- errors

Key = tuple  # a key path: ("parameters", "p2", "step") or ("sonars", 3)


def _Ctx(source: Path | str | None, lines: Mapping[Key, int] | None) -> YamlDocument:
    """Where we are reading from: the source and YAML line marks, for ``ctx.error(key, reason)``."""
    return YamlDocument(source, None, dict(lines or {}))


def _suggest(word: str, choices: Sequence[str]) -> str:
    close = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _check_keys(ctx: _Ctx, key: Key, data: Mapping, allowed: Sequence[str], what: str) -> None:
    for k in data:
        if not isinstance(k, str):
            raise ctx.error(key, f"keys must be strings, got {k!r}")
        if k not in allowed:
            raise ctx.error(
                key + (k,),
                f"unknown {what} {k!r}{_suggest(k, allowed)}; allowed: {', '.join(allowed)}",
            )


def _type_name(v: Any) -> str:
    return {type(None): "null", bool: "a boolean", str: "a string", list: "a list",
            dict: "a mapping", int: "an integer", float: "a number"}.get(type(v), type(v).__name__)


def _parse_heldout(ctx: _Ctx, key: Key, v: Any) -> HeldoutOptions:
    """``metrics.heldout``: the held-out measures' options (defaults in ``metrics.heldout``)."""
    if v is None:
        return HeldoutOptions()
    raw = _mapping(ctx, key, v)
    _check_keys(ctx, key, raw, HeldoutOptions.keys(), "metrics.heldout key")
    values: dict[str, Any] = {}
    for name in ("cone_deg", "floor"):
        if raw.get(name) is not None:
            values[name] = _number(ctx, (*key, name), raw[name])
    if raw.get("bin_rule") is not None:
        values["bin_rule"] = _choice(ctx, (*key, "bin_rule"), raw["bin_rule"], BIN_RULES)
    options = {**HeldoutOptions().to_dict(), **values}
    problem = HeldoutOptions.problem_of(**options)
    if problem is not None:
        raise ctx.error((*key, problem[0]), problem[1])
    return HeldoutOptions(**options)


def _scalar_options(options) -> dict:
    """A task-truth family's options that a config may set: its numbers (defaults in its module)."""
    from dataclasses import fields

    return {f.name: getattr(options, f.name) for f in fields(options)
            if isinstance(getattr(options, f.name), (int, float)) and not isinstance(getattr(options, f.name), bool)}


def _parse_scalar_options(ctx: _Ctx, key: Key, v: Any, cls):
    """``metrics.localisation`` / ``metrics.navigation``: numbers overriding the family's defaults
    (``metrics/localisation.py``, ``metrics/navigation.py``), checked by the options' own class."""
    if v is None:
        return cls()
    raw = _mapping(ctx, key, v)
    defaults = _scalar_options(cls())
    _check_keys(ctx, key, raw, tuple(defaults), f"{dotted(key)} key")
    values = {}
    for name, value in raw.items():
        number = _number(ctx, (*key, name), value)
        values[name] = int(number) if isinstance(defaults[name], int) and float(number).is_integer() else number
    try:
        return cls(**values)
    except (ValueError, ParameterError) as exc:  # the options' own check names the field first
        reason = str(exc)
        field_name = reason.split(" ", 1)[0]
        raise ctx.error((*key, field_name) if field_name in defaults else key, reason) from None


def check_scheduler(value: Any) -> str:
    """A dask scheduler address, ``tcp://HOST:PORT``; ValueError saying what is wrong."""
    m = _SCHEDULER_RE.match(value) if isinstance(value, str) else None
    if m is None or not 1 <= int(m.group("port")) <= 65535:
        raise ValueError(f"must be tcp://HOST:PORT with a port in 1..65535, got {value!r}")
    return value


def _number(ctx: _Ctx, key: Key, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        hint = ""
        if isinstance(v, str):
            try:
                float(v)
                hint = " (a quoted number: write it without quotes)"
            except ValueError:
                pass
        raise ctx.error(key, f"must be a number, got {_type_name(v)} {_short(v)}{hint}")
    try:
        x = float(v)
    except OverflowError:  # an integer of hundreds of digits
        x = math.inf
    if not math.isfinite(x):
        raise ctx.error(key, f"must be a finite number, got {_short(v)}")
    return x


def _short(v: Any, limit: int = 40) -> str:
    """``repr(v)``, cut to ``limit`` characters for a message (a 400-digit number, a long string)."""
    text = repr(v)
    return text if len(text) <= limit else f"{text[:limit - 3]}... ({len(text)} characters)"


def _integer(ctx: _Ctx, key: Key, v: Any) -> int:
    if isinstance(v, float) and v.is_integer():
        v = int(v)
    if isinstance(v, bool) or not isinstance(v, int):
        raise ctx.error(key, f"must be an integer, got {_type_name(v)} {_short(v)}")
    return v


def _bounded(ctx: _Ctx, key: Key, v: int, lo: int, hi: int, what: str = "") -> int:
    if not lo <= v <= hi:
        raise ctx.error(key, f"must be in {lo}..{hi}{what} (got {_short(v)})")
    return v


def _mapping(ctx: _Ctx, key: Key, v: Any) -> Mapping:
    if not isinstance(v, Mapping):
        raise ctx.error(key, f"must be a mapping, got {_type_name(v)} {v!r}")
    return v


def _choice(ctx: _Ctx, key: Key, v: Any, choices: Sequence[str]) -> str:
    if not isinstance(v, str) or v not in choices:
        hint = _suggest(v, choices) if isinstance(v, str) else ""
        raise ctx.error(key, f"must be one of {', '.join(choices)}; got {v!r}{hint}")
    return v


def _pair(ctx: _Ctx, key: Key, v: Any, conv: Callable) -> tuple:
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ctx.error(key, f"must be a list of two values, got {v!r}")
    return (conv(ctx, key + (0,), v[0]), conv(ctx, key + (1,), v[1]))


# --------------------------------------------------------------------------- paths

def _base_dir(source: Path | str | None) -> Path:
    if source is None:
        return Path.cwd()
    return Path(os.path.abspath(Path(source).expanduser())).parent


def _path(ctx: _Ctx, key: Key, v: Any, base: Path) -> Path:
    if not isinstance(v, str) or not v.strip():
        raise ctx.error(key, f"must be a path string, got {_type_name(v)} {v!r}")
    p = Path(v).expanduser()
    if not p.is_absolute():
        p = base / p
    return Path(os.path.normpath(p))


def _must_exist(ctx: _Ctx, key: Key, p: Path) -> None:
    if not p.exists():
        raise ctx.error(key, f"file not found: {p}")
    if not p.is_file():
        raise ctx.error(key, f"not a file: {p}")


# --------------------------------------------------------------------------- parameters

def _parse_parameter(ctx: _Ctx, key: Key, name: str, v: Any) -> ParameterSpec:
    if isinstance(v, str):
        try:
            expr = parse_expression(v)
        except ExpressionError as exc:
            raise ctx.error(key, f"bad tie: {exc}") from None
        return ParameterSpec(name, "tie", expression=expr)
    if isinstance(v, list):
        if not v:
            raise ctx.error(key, "empty list (give at least one value)")
        values = tuple(_number(ctx, key + (i,), x) for i, x in enumerate(v))
        seen: dict[float, int] = {}
        for i, x in enumerate(values):
            if x in seen:
                raise ctx.error(key + (i,), f"duplicate value {v[i]!r} (also at [{seen[x]}])")
            seen[x] = i
        return ParameterSpec(name, "list", values=values)
    if isinstance(v, Mapping):
        _check_keys(ctx, key, v, RANGE_KEYS, "range key")
        for k in RANGE_KEYS:
            if k not in v:
                raise ctx.error(key, f"range needs min, max and step; {k!r} is missing")
        lo = _number(ctx, key + ("min",), v["min"])
        hi = _number(ctx, key + ("max",), v["max"])
        step = _number(ctx, key + ("step",), v["step"])
        if step <= 0:
            raise ctx.error(key + ("step",), f"must be > 0 (got {v['step']!r})")
        if lo > hi:
            raise ctx.error(key, f"min must be <= max (got min {v['min']!r} > max {v['max']!r})")
        span = (hi - lo) / step
        n = round(span)
        if abs(span - n) > 1e-9 * max(1.0, span):
            n = math.floor(span)
        if n + 1 > MAX_POINTS:
            raise ctx.error(key, f"range has {n + 1} values (more than {MAX_POINTS})")
        values = tuple(_round(lo + i * step) for i in range(n + 1))
        if len(set(values)) != len(values):
            raise ctx.error(key + ("step",), f"step {step!r} is too small for 12 significant digits")
        return ParameterSpec(name, "range", values=values)
    return ParameterSpec(name, "scalar", values=(_number(ctx, key, v),))


def _tie_order(ctx: _Ctx, specs: Mapping[str, ParameterSpec], spec: ModelSpec, prefix: Key = ()) -> list[str]:
    """Ties in dependency order; errors on unknown names and cycles."""
    ties = {n: p for n, p in specs.items() if p.is_tie}
    for n, p in ties.items():
        for ref in sorted(p.expression.names):  # type: ignore[union-attr]
            if ref not in spec.parameters:
                raise ctx.error(
                    prefix + ("parameters", n),
                    f"tie {p.expression.text!r} names unknown parameter {ref!r}"  # type: ignore[union-attr]
                    f"{_suggest(ref, spec.parameters)}; model {spec.name!r} has "
                    f"{', '.join(spec.parameters)}",
                )
            if ref not in specs:
                raise ctx.error(
                    prefix + ("parameters", n),
                    f"tie {p.expression.text!r} uses {ref!r}, which has no value in the config "  # type: ignore[union-attr]
                    f"(it is resolved from the log later); give {ref} explicitly",
                )
    order: list[str] = []
    state: dict[str, int] = {}  # 1 = visiting, 2 = done

    def visit(n: str, trail: list[str]) -> None:
        if state.get(n) == 2 or n not in ties:
            return
        if state.get(n) == 1:
            cycle = trail[trail.index(n):] + [n]
            raise ctx.error(prefix + ("parameters", cycle[0]), f"ties form a cycle: {' -> '.join(cycle)}")
        state[n] = 1
        for ref in sorted(ties[n].expression.names):  # type: ignore[union-attr]
            visit(ref, trail + [n])
        state[n] = 2
        order.append(n)

    for n in ties:
        visit(n, [])
    return order


def _fmt_point(row: Mapping[str, float], names: Sequence[str]) -> str:
    return ", ".join(f"{n}={row[n]:.12g}" for n in names)


def _expand(ctx: _Ctx, specs: dict[str, ParameterSpec], spec: ModelSpec, prefix: Key = ()) -> np.ndarray:
    """All points as an (N, k) float array, columns in model order; checks constraints."""
    columns = [n for n in spec.parameters if n in specs]
    free = [n for n in specs if not specs[n].is_tie]
    count = math.prod(len(specs[n].values) for n in free)
    if count > MAX_POINTS:
        raise ctx.error(prefix + ("parameters",), f"sweep has {count} points (more than {MAX_POINTS})")
    order = _tie_order(ctx, specs, spec, prefix)
    data: dict[str, np.ndarray] = {}
    if free:
        grids = np.array(list(itertools.product(*(specs[n].values for n in free))), dtype=float)
        grids = grids.reshape(count, len(free))
        for j, n in enumerate(free):
            data[n] = grids[:, j]
    for n in order:
        data[n] = np.empty(count)
    if order:
        expressions = [(n, specs[n].expression) for n in order]
        for i in range(count):
            env = {n: float(data[n][i]) for n in free}
            for n, expr in expressions:
                try:
                    env[n] = _round(expr.evaluate(env))  # type: ignore[union-attr]
                except ExpressionError as exc:
                    raise ctx.error(
                        prefix + ("parameters", n),
                        f"tie cannot be evaluated at point {i} ({_fmt_point(env, free)}): {exc}",
                    ) from None
                data[n][i] = env[n]
    for c in spec.constraints:
        if not all(n in data for n in c.names):
            continue
        ok = np.asarray(c.test(data), dtype=bool)
        if not ok.all():
            i = int(np.argmin(ok))
            row = {n: float(data[n][i]) for n in columns}
            raise ctx.error(
                prefix + ("parameters", c.names[0]),
                f"{c.text} fails at point {i} ({_fmt_point(row, columns)})",
            )
    if not columns:
        return np.empty((count, 0))
    return np.column_stack([data[n] for n in columns]).astype(float, copy=False)


# --------------------------------------------------------------------------- top level

def _parse_fusion(ctx: _Ctx, key: Key, v: Any) -> tuple[str, tuple[tuple[str, bool], ...]]:
    """``fusion: NAME`` or ``fusion: {rule: NAME, OPTION: true|false}``."""
    if v is None or isinstance(v, str):
        rule = _rules.RULES.get("bayes" if v is None else v)
        if rule is None:
            _choice(ctx, key, v, tuple(_rules.RULES))
        return rule.name, tuple(rule.options.items())
    raw = _mapping(ctx, key, v)
    if "rule" not in raw:
        raise ctx.error(key, f"a fusion mapping needs 'rule' (one of {', '.join(_rules.RULES)})")
    name = _choice(ctx, key + ("rule",), raw["rule"], tuple(_rules.RULES))
    rule = _rules.RULES[name]
    _check_keys(ctx, key, raw, ("rule", *rule.options), f"option of fusion {name!r}")
    options = dict(rule.options)
    for k in rule.options:
        if k in raw:
            if not isinstance(raw[k], bool):
                raise ctx.error(key + (k,), f"must be true or false (got {_short(raw[k])})")
            options[k] = raw[k]
    return name, tuple(options.items())


def _parse_run(ctx: _Ctx, prefix: Key, data: Mapping) -> "RunSpec":
    """One model, one fusion rule and its parameter grid (the top level, or one entry of ``runs``)."""
    model = _choice(ctx, prefix + ("model",), data.get("model", "proposed"), tuple(MODELS))
    mspec = MODELS[model]
    fusion, options = _parse_fusion(ctx, prefix + ("fusion",), data.get("fusion"))
    praw = data.get("parameters")
    praw = {} if praw is None else _mapping(ctx, prefix + ("parameters",), praw)
    for k in praw:
        if k not in mspec.parameters:
            raise ctx.error(
                prefix + ("parameters", k),
                f"unknown parameter {k!r} for model {model!r}{_suggest(str(k), mspec.parameters)}; "
                f"allowed: {', '.join(mspec.parameters)}",
            )
    specs: dict[str, ParameterSpec] = {}
    for k, v in praw.items():
        if v is None:
            raise ctx.error(prefix + ("parameters", k), "has no value (leave it out to use the default)")
        specs[k] = _parse_parameter(ctx, prefix + ("parameters", k), k, v)
    for k in mspec.parameters:
        if k not in specs and mspec.defaults[k] is not None:
            specs[k] = ParameterSpec(k, "default", values=(float(mspec.defaults[k]),))  # type: ignore[arg-type]
    points = _expand(ctx, specs, mspec, prefix)
    return RunSpec(model, fusion, options, tuple(specs.values()), points)



def parse_config(
    data: Any,
    source: Path | str | None = None,
    *,
    check_files: bool = True,
    lines: Mapping[Key, int] | None = None,
) -> SweepConfig:
    """Check a loaded config mapping and build a :class:`SweepConfig`.

    Parameters
    ----------
    data : mapping
        The config, as :func:`yaml.safe_load` returns it.
    source : path, optional
        The config file: named in error messages; relative paths in the config
        are resolved against its directory (the working directory if None).
    check_files : bool, optional
        Also check that ``logs.a``, ``logs.b`` and ``truth`` exist (default True).
        Turn off to validate a config whose data has not been generated yet.
    lines : mapping, optional
        Key path (tuple) -> 1-based YAML line, for messages (:func:`load_config`
        fills it in).

    Raises
    ------
    InputError
        On anything wrong, naming the source, line, key path and reason.
    """
    ctx = _Ctx(source, lines)
    if data is None:
        raise ctx.error((), "config is empty; expected a mapping of keys")
    data = _mapping(ctx, (), data)
    _check_keys(ctx, (), data, TOP_KEYS, "key")
    base = _base_dir(source)

    # name
    if "name" in data:
        name = data["name"]
        if not isinstance(name, str) or not _NAME_RE.match(name) or name in (".", ".."):
            raise ctx.error(("name",), f"must be a directory name of letters, digits, '.', '_', '-'; got {name!r}")
    elif source is not None:
        name = Path(source).stem
    else:
        raise ctx.error(("name",), "missing (required without a source file)")

    # logs
    if "logs" not in data:
        raise ctx.error((), "logs: missing (give at least logs.a)")
    logs_raw = _mapping(ctx, ("logs",), data["logs"])
    _check_keys(ctx, ("logs",), logs_raw, LOG_KEYS, "log")
    if "a" not in logs_raw:
        raise ctx.error(("logs",), "a: missing (the log to map)")
    log_a = _path(ctx, ("logs", "a"), logs_raw["a"], base)
    log_b = None
    if logs_raw.get("b") is not None:
        log_b = _path(ctx, ("logs", "b"), logs_raw["b"], base)
        if log_b == log_a:
            raise ctx.error(("logs", "b"), f"is the same file as logs.a ({log_a}); two-run agreement needs two runs")
    if check_files:
        _must_exist(ctx, ("logs", "a"), log_a)
        if log_b is not None:
            _must_exist(ctx, ("logs", "b"), log_b)

    # sonars
    sonars = None
    if data.get("sonars") is not None:
        raw = data["sonars"]
        if not isinstance(raw, list):
            raise ctx.error(("sonars",), f"must be a list of sonar numbers, got {_type_name(raw)} {raw!r}")
        if not raw:
            raise ctx.error(("sonars",), "empty list (leave it out to use every sonar)")
        got: list[int] = []
        for i, s in enumerate(raw):
            s = _integer(ctx, ("sonars", i), s)
            _bounded(ctx, ("sonars", i), s, 0, MAX_SONAR, " (a sonar number)")
            if s in got:
                raise ctx.error(("sonars", i), f"duplicate sonar {s}")
            got.append(s)
        sonars = tuple(got)

    # grid
    grid_raw = _mapping(ctx, ("grid",), data["grid"]) if data.get("grid") is not None else {}
    _check_keys(ctx, ("grid",), grid_raw, GRID_KEYS, "grid key")
    resolution = 0.1
    if grid_raw.get("resolution") is not None:
        resolution = _number(ctx, ("grid", "resolution"), grid_raw["resolution"])
        if resolution <= 0:
            raise ctx.error(("grid", "resolution"), f"must be > 0 (got {grid_raw['resolution']!r})")
    size = None
    if grid_raw.get("size") is not None:
        size = _pair(ctx, ("grid", "size"), grid_raw["size"], _integer)
        for i, s in enumerate(size):
            _bounded(ctx, ("grid", "size", i), s, 1, MAX_CELLS, " cells")
        if size[0] * size[1] > MAX_CELLS:
            raise ctx.error(("grid", "size"), f"{size[0]} x {size[1]} cells is more than {MAX_CELLS:,}")
    origin = None
    if grid_raw.get("origin") is not None:
        origin = _pair(ctx, ("grid", "origin"), grid_raw["origin"], _number)
    grid = GridSpec(resolution=resolution, size=size, origin=origin)

    policy = _choice(ctx, ("max_range_policy",), data.get("max_range_policy", "drop"), MAX_RANGE_POLICIES)

    # model(s), fusion rule(s) and parameters
    if data.get("runs") is not None:
        for k in RUN_KEYS:
            if k in data:
                raise ctx.error((k,), "give it inside each entry of runs, not beside runs")
        raw_runs = data["runs"]
        if not isinstance(raw_runs, list) or not raw_runs:
            raise ctx.error(("runs",), "must be a non-empty list of {model, fusion, parameters}")
        runs = []
        for i, raw in enumerate(raw_runs):
            raw = _mapping(ctx, ("runs", i), raw)
            _check_keys(ctx, ("runs", i), raw, RUN_KEYS, "run key")
            runs.append(_parse_run(ctx, ("runs", i), raw))
        seen: dict[tuple, int] = {}
        for i, run in enumerate(runs):
            for j, row in enumerate(run.points):
                key = (run.model, run.fusion_label, tuple(row))
                if key in seen:
                    raise ctx.error(("runs", i), f"point {j} repeats a point of runs[{seen[key]}]")
                seen.setdefault(key, i)
        total = sum(len(r.points) for r in runs)
        if total > MAX_POINTS:
            raise ctx.error(("runs",), f"sweep has {total} points (more than {MAX_POINTS})")
    else:
        runs = [_parse_run(ctx, (), data)]
    runs = tuple(runs)

    # metrics
    mraw = _mapping(ctx, ("metrics",), data["metrics"]) if data.get("metrics") is not None else {}
    _check_keys(ctx, ("metrics",), mraw, METRIC_KEYS, "metrics key")
    threshold = 0.5
    if mraw.get("threshold") is not None:
        threshold = _number(ctx, ("metrics", "threshold"), mraw["threshold"])
        if not 0 < threshold < 1:
            raise ctx.error(("metrics", "threshold"), f"must be in (0, 1) (got {mraw['threshold']!r})")
    window = (3, 3)
    if mraw.get("window") is not None:
        window = _pair(ctx, ("metrics", "window"), mraw["window"], _integer)
        for i, w in enumerate(window):
            if w < 1 or w % 2 == 0:
                raise ctx.error(("metrics", "window", i), f"must be an odd integer >= 1 (got {w})")
        if window == (1, 1):
            raise ctx.error(("metrics", "window"), "[1, 1] has no neighbours; use at least [3, 1]")
    bins = 14
    if mraw.get("bins") is not None:
        bins = _bounded(ctx, ("metrics", "bins"), _integer(ctx, ("metrics", "bins"), mraw["bins"]), 1, MAX_BINS)
    heldout = _parse_heldout(ctx, ("metrics", "heldout"), mraw.get("heldout"))
    localisation = _parse_scalar_options(ctx, ("metrics", "localisation"), mraw.get("localisation"),
                                         LocalisationOptions)
    navigation = _parse_scalar_options(ctx, ("metrics", "navigation"), mraw.get("navigation"), NavigationOptions)
    metrics = MetricsSpec(threshold=threshold, window=window, bins=bins, heldout=heldout,
                          localisation=localisation, navigation=navigation)

    # truth
    truth = None
    if data.get("truth") is not None:
        truth = _path(ctx, ("truth",), data["truth"], base)
        suffix = truth.suffix.lower()
        if suffix not in (".yaml", ".yml", ".npy"):
            raise ctx.error(("truth",), f"must be a world .yaml or a truth raster .npy, got {truth.name!r}")
        if check_files:
            _must_exist(ctx, ("truth",), truth)
            if suffix == ".npy":
                _must_exist(ctx, ("truth",), truth.with_suffix(".yaml"))
    truth_pose = None
    if data.get("truth_pose") is not None:
        if truth is None or truth.suffix.lower() == ".npy":
            raise ctx.error(("truth_pose",), "places a world or map_server truth; a raster's .yaml already "
                            "places it in the log's frame" if truth is not None else "needs a truth")
        try:
            truth_pose = check_pose(data["truth_pose"])
        except ValueError as exc:
            raise ctx.error(("truth_pose",), f"{exc} (x_m, y_m, th_deg of log a's start in the truth's frame)") \
                from None

    # running
    jobs = None
    if data.get("jobs") is not None:
        jobs = _bounded(ctx, ("jobs",), _integer(ctx, ("jobs",), data["jobs"]), 1, MAX_JOBS,
                        " workers, or null for all cores")
    backend = _choice(ctx, ("backend",), data.get("backend", "threads"), BACKENDS)
    scheduler = data.get("scheduler")
    if scheduler is not None:
        if backend != "dask":
            raise ctx.error(("scheduler",), f"only applies to backend dask (backend is {backend!r})")
        try:
            check_scheduler(scheduler)
        except ValueError as exc:
            raise ctx.error(("scheduler",), str(exc)) from None

    return SweepConfig(
        name=name,
        logs=LogPaths(a=log_a, b=log_b),
        sonars=sonars,
        grid=grid,
        model=runs[0].model,
        max_range_policy=policy,
        parameters=runs[0].parameters,
        metrics=metrics,
        truth=truth,
        jobs=jobs,
        backend=backend,
        scheduler=scheduler,
        source=None if source is None else Path(source),
        runs=runs,
        several="runs" in data and data["runs"] is not None,
        truth_pose=truth_pose,
    )


def load_config(path: Path | str, *, check_files: bool = True) -> SweepConfig:
    """Read and check a sweep config YAML file.

    Parameters
    ----------
    path : path
        The config file. Error messages name it as given.
    check_files : bool, optional
        Check that the logs (and truth) exist; see :func:`parse_config`.

    Returns
    -------
    SweepConfig

    Raises
    ------
    InputError
        Unreadable file, invalid YAML, or any invalid field (with its line).
    """
    doc = load_yaml(path, "sweep config")
    return parse_config(doc.data, source=path, check_files=check_files, lines=doc.lines)
