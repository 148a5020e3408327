"""The parameter algebra of a sweep: values, ranges, ties, the product of the free parameters.

Plain code, apart from the config's schemas (``sweep/config.py``), which hand it checked
numbers and expressions. A grid that cannot be built raises :class:`ParameterProblem` with
the key path below the run (``("parameters", "p2", "step")``), which the schema reports at
that key of the file.

The points are the Cartesian product of the free (non-tied) parameters in the order they
are written (the first written varies slowest, as in :func:`itertools.product`); ties are
evaluated per point in dependency order and rounded like range values. Model constraints
are checked on every point.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..errors import ParameterError
from ..models.registry import ModelEntry
from ..validation import suggest
from .expressions import Expression, ExpressionError

#: Refuse sweeps larger than this (points).
MAX_POINTS = 1_000_000
#: Significant digits kept for range values and tie results.
SIGNIFICANT_DIGITS = 12


class ParameterProblem(ValueError):
    """A parameter grid that cannot be built: ``key`` below the run, and why."""

    def __init__(self, key: tuple, reason: str):
        super().__init__(reason)
        self.key, self.reason = key, reason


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


def round_value(x: float) -> float:
    """Round to :data:`SIGNIFICANT_DIGITS` significant digits (0.15000000000000002 -> 0.15)."""
    if x == 0 or not math.isfinite(x):
        return float(x)
    return float(f"{x:.{SIGNIFICANT_DIGITS}g}")


def range_values(lo: float, hi: float, step: float) -> tuple[float, ...]:
    """``lo, lo + step, ...`` up to ``hi`` (inclusive within 1e-9 steps), each rounded; ``lo <= hi``, ``step > 0``."""
    span = (hi - lo) / step
    n = round(span)
    if abs(span - n) > 1e-9 * max(1.0, span):
        n = math.floor(span)
    if n + 1 > MAX_POINTS:
        raise ParameterProblem((), f"range has {n + 1} values (more than {MAX_POINTS})")
    values = tuple(round_value(lo + i * step) for i in range(n + 1))
    if len(set(values)) != len(values):
        raise ParameterProblem(("step",), f"step {step!r} is too small for 12 significant digits")
    return values


def specs_of(written: Mapping[str, ParameterSpec], model: ModelEntry) -> dict[str, ParameterSpec]:
    """The written parameters in the order written (names checked), then the model's defaults."""
    for name in written:
        if name not in model.parameters:
            raise ParameterProblem(("parameters", name), f"unknown parameter {name!r} for model {model.name!r}"
                                   f"{suggest(name, model.parameters)}; allowed: {', '.join(model.parameters)}")
    defaults = {n: ParameterSpec(n, "default", values=(float(model.defaults[n]),)) for n in model.parameters
                if n not in written and model.defaults[n] is not None}
    return {**written, **defaults}


def tie_order(specs: Mapping[str, ParameterSpec], model: ModelEntry) -> list[str]:
    """Ties in dependency order; errors on unknown names and cycles."""
    ties = {n: p for n, p in specs.items() if p.is_tie}
    for n, p in ties.items():
        for ref in sorted(p.expression.names):  # type: ignore[union-attr]
            if ref not in model.parameters:
                raise ParameterProblem(("parameters", n), f"tie {p.expression.text!r} names unknown parameter "
                                       f"{ref!r}{suggest(ref, model.parameters)}; model {model.name!r} has "
                                       f"{', '.join(model.parameters)}")
            if ref not in specs:
                raise ParameterProblem(("parameters", n), f"tie {p.expression.text!r} uses {ref!r}, which has no "
                                       f"value in the config (it is resolved from the log later); give {ref} "
                                       "explicitly")
    order: list[str] = []
    state: dict[str, int] = {}  # 1 = visiting, 2 = done

    def visit(n: str, trail: list[str]) -> None:
        if state.get(n) == 2 or n not in ties:
            return
        if state.get(n) == 1:
            cycle = trail[trail.index(n):] + [n]
            raise ParameterProblem(("parameters", cycle[0]), f"ties form a cycle: {' -> '.join(cycle)}")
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


def expand(specs: Mapping[str, ParameterSpec], model: ModelEntry) -> np.ndarray:
    """All points as an (N, k) float array, columns in model order; checks constraints."""
    columns = [n for n in model.parameters if n in specs]
    free = [n for n in specs if not specs[n].is_tie]
    count = math.prod(len(specs[n].values) for n in free)
    if count > MAX_POINTS:
        raise ParameterProblem(("parameters",), f"sweep has {count} points (more than {MAX_POINTS})")
    order = tie_order(specs, model)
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
                    env[n] = round_value(expr.evaluate(env))  # type: ignore[union-attr]
                except ExpressionError as exc:
                    raise ParameterProblem(("parameters", n), f"tie cannot be evaluated at point {i} "
                                           f"({_fmt_point(env, free)}): {exc}") from None
                data[n][i] = env[n]
    for c in model.constraints:
        if not all(n in data for n in c.names):
            continue
        ok = np.asarray(c.test(data), dtype=bool)
        if not ok.all():
            i = int(np.argmin(ok))
            row = {n: float(data[n][i]) for n in columns}
            raise ParameterProblem(("parameters", c.names[0]), f"{c.text} fails at point {i} "
                                   f"({_fmt_point(row, columns)})")
    if not columns:
        return np.empty((count, 0))
    return np.column_stack([data[n] for n in columns]).astype(float, copy=False)
