"""Sweep configuration: read a YAML file, check every field, expand the points.

A sweep config names the logs, the grid, the sensor model, the parameter sweep,
the metrics and how to run. :func:`load_config` reads one from disk (with YAML
line numbers in its error messages), :func:`parse_config` checks an already
loaded mapping. Both return a frozen :class:`SweepConfig`; every problem is an
:class:`~sonargrid_cli.errors.InputError` whose message names the file, the line
(when known), the key path and what is wrong (the schemas below, on
:mod:`sonargrid_cli.validation`), e.g.::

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
``fusion`` (a registered rule: ``bayes``, ``dempster-shafer``, ``himm``, ``ros-layer``; default ``bayes``)
    Or a mapping ``{rule: himm, gro: true, increment: 4}`` with the rule's options (its
    schema: ``fusion/options.py``), each a switch, a number or a choice.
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

The parameter algebra (ranges, ties, the product of the free parameters, the models'
constraints) is :mod:`sonargrid_cli.sweep.parameters`.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Annotated, Any, ClassVar, Mapping, Union

from pydantic import AfterValidator, BeforeValidator, Discriminator, Field, PrivateAttr, Tag, ValidationInfo, \
    create_model, model_validator

from ..errors import ParameterError
from ..fusion import rules as _rules
from ..geometry.grid import MAX_CELLS
from ..metrics.heldout import BIN_RULES, HeldoutOptions
from ..metrics.localisation import LocalisationOptions
from ..metrics.navigation import NavigationOptions
from ..models import registry as _registry
from ..se2 import check_pose
from ..validation import Positive, Schema, choice, directory_name, fail, numbers, one_of, short, validate, within
from ..yamlfile import YamlDocument, load_yaml
from .expressions import ExpressionError, parse_expression
from .parameters import MAX_POINTS, ParameterProblem, ParameterSpec, expand, range_values, specs_of
from .spec import GridSpec, LogPaths, MetricsSpec, RunSpec, SweepConfig, scalar_options

__all__ = [
    "MODELS",
    "MAX_POINTS",
    "ParameterSpec",
    "LogPaths",
    "GridSpec",
    "MetricsSpec",
    "SweepConfig",
    "RunSpec",
    "check_scheduler",
    "load_config",
    "parse_config",
]

#: Worker processes at most (``jobs``, ``--jobs``): far above any machine's cores.
MAX_JOBS = 1024
#: VSDNS histogram bins at most: the report's figures hold bins x points values.
MAX_BINS = 10_000
#: Sonar numbers are one byte in ARCOS.
MAX_SONAR = 255
MAX_RANGE_POLICIES = ("drop", "free")
BACKENDS = ("threads", "loky", "dask")
_SCHEDULER_RE = re.compile(r"^tcp://(?P<host>[^\s:/]+|\[[0-9A-Fa-f:]+\]):(?P<port>\d{1,5})$")

#: The sensor models a config may name: the registry's entries (name, parameters in
#: model order, defaults, constraints).
MODELS = _registry.MODELS


def check_scheduler(value: Any) -> str:
    """A dask scheduler address, ``tcp://HOST:PORT``; ValueError saying what is wrong."""
    m = _SCHEDULER_RE.match(value) if isinstance(value, str) else None
    if m is None or not 1 <= int(m.group("port")) <= 65535:
        raise ValueError(f"must be tcp://HOST:PORT with a port in 1..65535, got {value!r}")
    return value


# --------------------------------------------------------------------------- value types

def _whole(value):
    """An integral float (``14.0``) as the integer it is."""
    return int(value) if isinstance(value, float) and value.is_integer() else value


def _within(lo: int, hi: int, what: str = "") -> type:
    """A whole number in ``lo..hi`` (``what`` says what it counts, in the message)."""
    def check(v: int) -> int:
        if not lo <= v <= hi:
            raise fail(f"must be in {lo}..{hi}{what} (got {short(v)})")
        return v
    return Annotated[int, BeforeValidator(_whole), AfterValidator(check)]


def _odd(v: int) -> int:
    if v < 1 or v % 2 == 0:
        raise fail(f"must be an odd integer >= 1 (got {v})")
    return v


def _window(w: tuple[int, int]) -> tuple[int, int]:
    if w == (1, 1):
        raise fail("[1, 1] has no neighbours; use at least [3, 1]")
    return w


def _unit(v: float) -> float:
    if not 0 < v < 1:
        raise fail(f"must be in (0, 1) (got {short(v)})")
    return v


def _path(v, info: ValidationInfo) -> Path:
    """A path string, resolved against the config file's directory."""
    if not isinstance(v, str) or not v.strip():
        raise fail(f"expected a path (got {short(v)})")
    p = Path(v).expanduser()
    return Path(os.path.normpath(p if p.is_absolute() else info.context["base"] / p))


def _must_exist(p: Path, key: str) -> None:
    if not p.exists():
        raise fail(f"file not found: {p}", key)
    if not p.is_file():
        raise fail(f"not a file: {p}", key)


def _pose(v):
    try:
        return check_pose(v)
    except ValueError as exc:
        raise fail(f"{exc} (x_m, y_m, th_deg of log a's start in the truth's frame)") from None


def _scheduler(v):
    try:
        return check_scheduler(v)
    except ValueError as exc:
        raise fail(str(exc)) from None


Whole = Annotated[int, BeforeValidator(_whole)]
FilePath = Annotated[Path, BeforeValidator(_path)]


# --------------------------------------------------------------------------- parameters

def _tie(text: str) -> ParameterSpec:
    try:
        return ParameterSpec("", "tie", expression=parse_expression(text))
    except ExpressionError as exc:
        raise fail(f"bad tie: {exc}") from None


def _distinct(values: list[float]) -> ParameterSpec:
    seen: dict[float, int] = {}
    for i, x in enumerate(values):
        if x in seen:
            raise fail(f"duplicate value {x!r} (also at [{seen[x]}])", i)
        seen[x] = i
    return ParameterSpec("", "list", values=tuple(values))


class Range(Schema):
    what: ClassVar[str] = "range"
    min: float
    max: float
    step: Positive

    def spec(self) -> ParameterSpec:
        if self.min > self.max:
            raise fail(f"min must be <= max (got min {self.min!r} > max {self.max!r})")
        try:
            return ParameterSpec("", "range", values=range_values(self.min, self.max, self.step))
        except ParameterProblem as exc:
            raise fail(exc.reason, *exc.key) from None


def _kind(v) -> str | None:
    """Which form a parameter is written in (the union's tag: no key of a file)."""
    return None if v is None else "tie" if isinstance(v, str) else "list" if isinstance(v, list) \
        else "range" if isinstance(v, dict) else "scalar"


Parameter = Annotated[Union[
    Annotated[Annotated[str, AfterValidator(_tie)], Tag("tie")],
    Annotated[Annotated[list[float], Field(min_length=1), AfterValidator(_distinct)], Tag("list")],
    Annotated[Annotated[Range, AfterValidator(Range.spec)], Tag("range")],
    Annotated[Annotated[float, AfterValidator(lambda x: ParameterSpec("", "scalar", values=(x,)))], Tag("scalar")],
], Discriminator(_kind, custom_error_type="sonargrid",
                 custom_error_message="has no value (leave it out to use the default)")]


def _named(written: dict) -> dict[str, ParameterSpec]:
    return {k: ParameterSpec(k, p.kind, p.values, p.expression) for k, p in written.items()}


def _fusion(v) -> tuple[str, tuple[tuple[str, Any], ...]]:
    """``fusion: NAME`` or ``fusion: {rule: NAME, OPTION: VALUE, ...}``, the options checked by the rule's schema."""
    if not isinstance(v, dict):
        rule = _rules.RULES[one_of(v, list(_rules.RULES))]
        return rule.name, tuple(rule.defaults.items())
    if "rule" not in v:
        raise fail(f"a fusion mapping needs 'rule' (one of {', '.join(_rules.RULES)})")
    rule = _rules.RULES[one_of(v["rule"], list(_rules.RULES), "rule")]
    options = {k: x for k, x in v.items() if k != "rule"}
    for k in options:
        if rule.lacks(k):
            raise fail(rule.lacks(k), k)
    options = within(rule.options, options)
    return rule.name, tuple(options.model_dump().items())


class RunSchema(Schema):
    """One model, one fusion rule and its parameter grid (the top level, or one entry of ``runs``)."""

    what: ClassVar[str] = "run"
    model: choice(lambda: MODELS) = "proposed"
    fusion: Annotated[Any, BeforeValidator(_fusion)] = Field("bayes", validate_default=True)
    parameters: Annotated[dict[str, Parameter], AfterValidator(_named)] | None = None

    def spec(self) -> RunSpec:
        """The run's points (errors at their key below the run)."""
        entry = MODELS[self.model]
        try:
            specs = specs_of(self.parameters or {}, entry)
            points = expand(specs, entry)
        except ParameterProblem as exc:
            raise fail(exc.reason, *exc.key) from None
        return RunSpec(self.model, *self.fusion, tuple(specs.values()), points)


class LogsSchema(Schema):
    what: ClassVar[str] = "log"
    a: FilePath
    b: FilePath | None = None

    @model_validator(mode="after")
    def _two_runs(self, info: ValidationInfo):
        if self.b == self.a:
            raise fail(f"is the same file as logs.a ({self.a}); two-run agreement needs two runs", "b")
        if info.context["check_files"]:
            _must_exist(self.a, "a")
            if self.b is not None:
                _must_exist(self.b, "b")
        return self


Cells = _within(1, MAX_CELLS, " cells")


class GridSchema(Schema):
    what: ClassVar[str] = "grid"
    resolution: Positive = GridSpec.resolution
    size: numbers(2, "[nx, ny] in cells", Cells) | None = None
    origin: numbers(2, "[x0, y0] in metres") | None = None

    @model_validator(mode="after")
    def _not_too_many(self):
        if self.size is not None and self.size[0] * self.size[1] > MAX_CELLS:
            raise fail(f"{self.size[0]} x {self.size[1]} cells is more than {MAX_CELLS:,}", "size")
        return self


class HeldoutSchema(Schema):
    what: ClassVar[str] = "metrics.heldout"
    cone_deg: float = HeldoutOptions.cone_deg
    floor: float = HeldoutOptions.floor
    bin_rule: choice(BIN_RULES) = HeldoutOptions.bin_rule

    def options(self) -> HeldoutOptions:
        problem = HeldoutOptions.problem_of(self.cone_deg, self.floor, self.bin_rule)
        if problem is not None:
            raise fail(problem[1], problem[0])
        return HeldoutOptions(self.cone_deg, self.floor, self.bin_rule)


def _family(cls, key: str) -> type:
    """``metrics.localisation`` / ``metrics.navigation``: the numbers of the family's options class
    (its module holds the defaults), checked by the class itself."""
    defaults = scalar_options(cls())
    schema = create_model(f"{cls.__name__}Schema", __base__=Schema, what=(ClassVar[str], f"metrics.{key}"),
                          **{k: (Whole if isinstance(v, int) else float, v) for k, v in defaults.items()})

    def build(s):
        try:
            return cls(**s.model_dump())
        except (ValueError, ParameterError) as exc:  # the options' own check names the field first
            reason = str(exc)
            name = reason.split(" ", 1)[0]
            raise fail(reason, *([name] if name in defaults else [])) from None
    return Annotated[schema, AfterValidator(build)]


class MetricsSchema(Schema):
    what: ClassVar[str] = "metrics"
    threshold: Annotated[float, AfterValidator(_unit)] = MetricsSpec.threshold
    window: Annotated[numbers(2, "[m, n] odd whole numbers", Annotated[Whole, AfterValidator(_odd)]),
                      AfterValidator(_window)] = MetricsSpec.window
    bins: _within(1, MAX_BINS) = MetricsSpec.bins
    heldout: Annotated[HeldoutSchema, AfterValidator(HeldoutSchema.options)] = Field(default_factory=HeldoutOptions)
    localisation: _family(LocalisationOptions, "localisation") = Field(default_factory=LocalisationOptions)
    navigation: _family(NavigationOptions, "navigation") = Field(default_factory=NavigationOptions)

    def spec(self) -> MetricsSpec:
        return MetricsSpec(self.threshold, self.window, self.bins, self.heldout, self.localisation, self.navigation)


def _sonars(raw: list[int]) -> tuple[int, ...]:
    if not raw:
        raise fail("empty list (leave it out to use every sonar)")
    for i, s in enumerate(raw):
        if s in raw[:i]:
            raise fail(f"duplicate sonar {s}", i)
    return tuple(raw)


class SweepSchema(RunSchema):
    """A sweep config file: one run written at the top level (``RunSchema``'s keys), or ``runs``."""

    what: ClassVar[str] = ""
    name: Annotated[str, BeforeValidator(directory_name)] | None = None
    logs: LogsSchema
    sonars: Annotated[list[_within(0, MAX_SONAR, " (a sonar number)")], AfterValidator(_sonars)] | None = None
    grid: GridSchema = Field(default_factory=GridSchema)
    runs: Annotated[list[Annotated[RunSchema, AfterValidator(RunSchema.spec)]], Field(min_length=1)] | None = None
    max_range_policy: choice(MAX_RANGE_POLICIES) = "drop"
    metrics: MetricsSchema = Field(default_factory=MetricsSchema)
    truth: FilePath | None = None
    truth_pose: Annotated[tuple[float, float, float], BeforeValidator(_pose)] | None = None
    jobs: _within(1, MAX_JOBS, " workers, or null for all cores") | None = None
    backend: choice(BACKENDS) = "threads"
    scheduler: Annotated[str, BeforeValidator(_scheduler)] | None = None
    _runs: tuple = PrivateAttr(())  # the RunSpecs, from runs or the top level

    @model_validator(mode="before")
    @classmethod
    def _not_beside_runs(cls, data):
        if isinstance(data, dict):
            data = {k: v for k, v in data.items() if v is not None or k in ("logs", "name")}  # null: the default
            if "runs" in data:
                for k in ("model", "fusion", "parameters"):
                    if k in data:
                        raise fail("give it inside each entry of runs, not beside runs", k)
        return data

    @model_validator(mode="after")
    def _consistent(self, info: ValidationInfo):
        if self.name is None and info.context["stem"] is None:
            raise fail("missing (required without a source file)", "name")
        if self.truth is not None:
            suffix = self.truth.suffix.lower()
            if suffix not in (".yaml", ".yml", ".npy"):
                raise fail(f"must be a world .yaml or a truth raster .npy, got {self.truth.name!r}", "truth")
            if info.context["check_files"]:
                _must_exist(self.truth, "truth")
                if suffix == ".npy":
                    _must_exist(self.truth.with_suffix(".yaml"), "truth")
        if self.truth_pose is not None and (self.truth is None or self.truth.suffix.lower() == ".npy"):
            raise fail("places a world or map_server truth; a raster's .yaml already places it in the log's "
                       "frame" if self.truth is not None else "needs a truth", "truth_pose")
        if self.scheduler is not None and self.backend != "dask":
            raise fail(f"only applies to backend dask (backend is {self.backend!r})", "scheduler")
        self._runs = (self.spec(),) if self.runs is None else tuple(self.runs)
        seen: dict[tuple, int] = {}
        for i, run in enumerate(self._runs):
            for j, row in enumerate(run.points):
                key = (run.model, run.fusion_label, tuple(row))
                if key in seen:
                    raise fail(f"point {j} repeats a point of runs[{seen[key]}]", "runs", i)
                seen.setdefault(key, i)
        total = sum(len(r.points) for r in self._runs)
        if total > MAX_POINTS:
            raise fail(f"sweep has {total} points (more than {MAX_POINTS})", "runs")
        return self


def parse_config(
    data: Any,
    source: Path | str | None = None,
    *,
    check_files: bool = True,
    lines: Mapping[tuple, int] | None = None,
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
    doc = YamlDocument(source, data, dict(lines or {}))
    if data is None:
        raise doc.error((), "config is empty; expected a mapping of keys")
    base = Path.cwd() if source is None else Path(os.path.abspath(Path(source).expanduser())).parent
    stem = None if source is None else Path(source).stem
    cfg = validate(SweepSchema, doc, base=base, stem=stem, check_files=check_files)
    runs = cfg._runs
    return SweepConfig(
        name=cfg.name or stem,
        logs=LogPaths(a=cfg.logs.a, b=cfg.logs.b),
        sonars=cfg.sonars,
        grid=GridSpec(cfg.grid.resolution, cfg.grid.size, cfg.grid.origin),
        model=runs[0].model,
        max_range_policy=cfg.max_range_policy,
        parameters=runs[0].parameters,
        metrics=cfg.metrics.spec(),
        truth=cfg.truth,
        jobs=cfg.jobs,
        backend=cfg.backend,
        scheduler=cfg.scheduler,
        source=None if source is None else Path(source),
        runs=runs,
        several=cfg.runs is not None,
        truth_pose=cfg.truth_pose,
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
