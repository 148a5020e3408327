"""A checked sweep config: the objects :func:`~sonargrid_cli.sweep.config.load_config` builds.

The runner, the report and the study read these; ``to_dict`` writes a run's ``config.yaml``,
which ``parse_config`` reads back unchanged.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..errors import ParameterError
from ..fusion import rules as _rules
from ..metrics.heldout import HeldoutOptions
from ..metrics.localisation import LocalisationOptions
from ..metrics.navigation import NavigationOptions
from ..models.registry import MODELS
from .parameters import ParameterSpec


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
    options: tuple[tuple[str, Any], ...]  # every option of the rule, defaults included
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
                "localisation": scalar_options(self.metrics.localisation),
                "navigation": scalar_options(self.metrics.navigation),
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


def scalar_options(options) -> dict:
    """A task-truth family's options that a config may set: its numbers (defaults in its module)."""
    return {f.name: getattr(options, f.name) for f in fields(options)
            if isinstance(getattr(options, f.name), (int, float)) and not isinstance(getattr(options, f.name), bool)}
