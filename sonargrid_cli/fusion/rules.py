"""Fusion rules behind one interface: a rule is its cell state, its compiled accumulate and its readout.

Every rule's :meth:`FusionRule.build` takes a geometry table and a sensor model and
returns a :class:`FusedMap`: ``posterior()`` (the probability map shown and scored),
``part_posterior(part)`` (the map of the interleaved parts), ``moments`` (the per-cell
sums VSDNS needs, or None when the rule keeps none) and ``measures()`` (the rule's own
ground-free numbers, e.g. Dempster-Shafer's conflict); :meth:`FusionRule.build_many`
returns K sets' :class:`FusedMaps`, in one pass where the rule has a batched kernel. Nothing downstream branches on
the rule (as Cartographer's range-data inserters; conventions.md section 6).

- ``bayes``: summed log-odds (the paper's; ``bayes.build_map``), the default;
- ``dempster-shafer``: masses m(O), m(E), m(U), Dempster's rule, pignistic readout;
- ``himm``: certainty values 0..15 on the acoustic axis (its own sensor model: the
  chosen model only sets how wide a table is built), options ``gro``, ``increment``,
  ``decrement``, ``ceiling``;
- ``ros-layer``: ROS' ``range_sensor_layer`` update for the ``ros`` model (the echo cell
  set to 233, byte costs, the 1.2 x range box), option ``clear_on_max_reading``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol, runtime_checkable

import numpy as np
from pydantic import ValidationError

from ..errors import ParameterError
from ..validation import Schema, problem, suggest
from .options import HimmOptions, NoOptions, RosLayerOptions
from ..yamlfile import parse_scalar


@runtime_checkable
class FusedMap(Protocol):
    """What a rule's :meth:`FusionRule.build` returns: one parameter set's map of one log."""

    def posterior(self) -> np.ndarray:
        """The probability map shown and scored, (ny, nx)."""

    def part_posterior(self, part: int) -> np.ndarray:
        """The map of the readings of firing cycles ``part, part + parts, ...`` alone."""

    @property
    def moments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Per cell: count, sum and sum of squares of P(s|O) - 0.5 (VSDNS), or None if not kept."""

    @property
    def sampled_cells(self) -> int:
        """Cells the rule updated at least once."""

    def measures(self) -> dict:
        """The rule's own ground-free numbers, keyed as :attr:`FusionRule.measures`."""


@runtime_checkable
class FusedMaps(Protocol):
    """What a rule's :meth:`FusionRule.build_many` returns: K parameter sets' maps, set axis first."""

    def posteriors(self) -> np.ndarray:
        """The K maps, (K, ny, nx)."""

    def part_posteriors(self, part: int) -> np.ndarray:
        """The K maps of one interleaved part, (K, ny, nx)."""

    @property
    def moments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(K, cells) count, sum and sum of squares, or None if not kept."""

    @property
    def sampled_cells(self) -> np.ndarray:
        """Per map, the cells updated at least once, (K,)."""

    def measures(self) -> dict:
        """The rule's own numbers, each (K,)."""


@dataclass(frozen=True)
class FusionRule:
    """A registered fusion rule.

    ``options`` is the schema of its options (a :class:`~sonargrid_cli.validation.Schema`,
    each field with its default: a switch, a number, a choice); ``measures`` the result columns
    its ``measures()`` fills (name -> one-line doc); ``extent`` the (cone degrees,
    reach cells) the table must serve whatever the model; ``uses_model`` is False for
    a rule with its own sensor model (HIMM). ``build_many_fn``, where a rule has one,
    builds K parameter sets of one model in one pass over the table (the sweep's
    batches); its maps object has ``posteriors()``, ``part_posteriors(part)``,
    ``moments`` and ``measures()`` with a leading set axis.
    """

    name: str
    title: str
    build_fn: Callable = field(repr=False, compare=False)
    build_many_fn: Callable | None = field(default=None, repr=False, compare=False)
    options: type[Schema] = NoOptions
    measures: Mapping[str, tuple[str, str]] = field(default_factory=dict)  # name -> (dtype, doc)
    extent: tuple[float, float] = (0.0, 0.0)
    uses_model: bool = True

    def build(self, table, model, parts: int = 1, moments: bool = True, **options):
        return self.build_fn(table, model, parts, moments, **self.check_options(options))

    def check_options(self, options: Mapping[str, Any]) -> dict:
        """Every option, ``options`` checked by the rule's schema and the defaults filling the rest."""
        for name in options:
            if self.lacks(name):
                raise ParameterError(self.lacks(name))
        try:
            return self.options.model_validate(dict(options)).model_dump()
        except ValidationError as exc:
            raise ParameterError(f"fusion {self.name!r} option {problem(exc, dict(options))}") from None

    def lacks(self, name: str) -> str | None:
        """Why ``name`` is refused, when it is no option of the rule (the same words for map and a config)."""
        known = list(self.options.model_fields)
        return None if name in known else (f"fusion {self.name!r} has no option {name!r}{suggest(name, known)} "
                                           f"({'its options: ' + ', '.join(known) if known else 'it has none'})")

    @property
    def defaults(self) -> dict:
        """Option name -> default."""
        return self.options().model_dump()

    @property
    def batched(self) -> bool:
        """Whether the rule builds K parameter sets in one pass over the table (its own ``build_many_fn``)."""
        return self.build_many_fn is not None

    def build_many(self, table, models, parts: int = 1, moments: bool = True, **options):
        """:meth:`build` of each of ``models`` (one model, any parameters), set axis first: in one
        pass over ``table`` where the rule batches, else as a stack of single builds, so every
        caller has one path whatever the rule."""
        if self.build_many_fn is not None:
            return self.build_many_fn(table, models, parts, moments, **self.check_options(options))
        return StackedMaps(tuple(self.build(table, m, parts, moments, **options) for m in models))


@dataclass(frozen=True)
class StackedMaps:
    """K :class:`FusedMap` as one :class:`FusedMaps` (a rule without a batched pass)."""

    maps: tuple

    def posteriors(self) -> np.ndarray:
        return np.stack([m.posterior() for m in self.maps])

    def part_posteriors(self, part: int) -> np.ndarray:
        return np.stack([m.part_posterior(part) for m in self.maps])

    @property
    def moments(self):
        each = [m.moments for m in self.maps]
        return None if any(x is None for x in each) else tuple(np.stack(x) for x in zip(*each))

    @property
    def sampled_cells(self) -> np.ndarray:
        return np.array([m.sampled_cells for m in self.maps], dtype=np.int64)

    def measures(self) -> dict:
        each = [m.measures() for m in self.maps]
        return {name: np.array([x[name] for x in each], dtype=np.float64) for name in (each[0] if each else {})}


def _bayes(table, model, parts, moments):
    from .bayes import build_map

    return build_map(table, model, parts=parts, moments=moments)


def _bayes_many(table, models, parts, moments):
    from .bayes import build_maps

    return build_maps(table, models, parts=parts, moments=moments)


def _dempster(table, model, parts, moments):
    from .dempster import build_ds_map

    return build_ds_map(table, model, parts=parts)


def _dempster_many(table, models, parts, moments):
    from .dempster import build_ds_maps

    return build_ds_maps(table, models, parts=parts)


def _himm(table, model, parts, moments, **options):
    from .himm import build_himm_map

    return build_himm_map(table, parts=parts, **options)


def _ros_layer(table, model, parts, moments, clear_on_max_reading):
    from .ros_layer import build_layer_map

    return build_layer_map(table, model, parts=parts, clear_on_max_reading=clear_on_max_reading)


RULES: dict[str, FusionRule] = {}
#: Fusion rules of other installed packages: a :class:`FusionRule`, or a module registering one.
ENTRY_POINT_GROUP = "sonargrid.fusion"


def register(rule: FusionRule) -> FusionRule:
    if rule.name in RULES:
        raise ValueError(f"fusion rule {rule.name!r} is already registered")
    RULES[rule.name] = rule
    return rule


def unregister(name: str) -> None:
    """Remove a rule (tests that register a toy rule clean up with this)."""
    RULES.pop(name, None)


def discover() -> tuple[str, ...]:
    """Load the rules other installed packages declare under :data:`ENTRY_POINT_GROUP`
    (``plugins.discover``). Returns the names of the rules added."""
    from ..plugins import discover as load

    return load(ENTRY_POINT_GROUP, "fusion rule", RULES, FusionRule, register)


def get(name: str) -> FusionRule:
    try:
        return RULES[name]
    except KeyError:
        raise ParameterError(f"unknown fusion rule {name!r} (choose from {', '.join(RULES)})") from None


def _text(value) -> str:
    """An option's value as a label writes it, read back by :func:`parse_scalar` (``repr`` of a float: exact)."""
    return {True: "true", False: "false"}[value] if isinstance(value, bool) else repr(value) \
        if isinstance(value, float) else str(value)


def label(name: str, options: Mapping[str, Any] | None = None) -> str:
    """How results and the report name a rule with the options that differ from its defaults:
    ``himm``, ``himm+gro``, ``himm+gro+increment=4.0`` (a switch turned on by its name alone)."""
    defaults = get(name).defaults
    changed = sorted(k for k, v in (options or {}).items() if k not in defaults or v != defaults[k])
    return "+".join([name, *(k if options[k] is True and defaults.get(k) is False else f"{k}={_text(options[k])}"
                            for k in changed)])


def parse_options(items) -> dict:
    """``NAME`` (a switch on) or ``NAME=VALUE`` (a YAML scalar: ``4``, ``0.5``, ``true``, a word) as name -> value."""
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        out[name] = parse_scalar(value) if sep else True
    return out


def parse_label(text: str) -> tuple[FusionRule, dict[str, Any]]:
    """The rule and every option of a :func:`label`."""
    name, *items = re.split(r"\+(?=[A-Za-z_])", text)  # not the + of an exponent, 1e+20
    rule = get(name)
    return rule, rule.check_options(parse_options(items))


BAYES = register(FusionRule("bayes", "Bayes (summed log-odds)", _bayes, _bayes_many))
DEMPSTER_SHAFER = register(FusionRule(
    "dempster-shafer", "Dempster-Shafer (pignistic)", _dempster, _dempster_many,
    measures={"ds_total_conflict": ("float64", "Dempster-Shafer: sum of the conflict K over every cell update "
                                    "of map a"),
              "ds_mean_conflict": ("float64", "Dempster-Shafer: ds_total_conflict per cell update"),
              "ds_total_conflict_events": ("float64", "Dempster-Shafer: updates of map a with K = 1 "
                                           "(a count; float so rows of other rules hold NaN)")}))
HIMM = register(FusionRule("himm", "HIMM (certainty values / 15)", _himm, options=HimmOptions,
                           extent=(15.0, 0.5 ** 0.5), uses_model=False))
ROS_LAYER = register(FusionRule("ros-layer", "ROS range_sensor_layer (byte costs)", _ros_layer,
                                options=RosLayerOptions))
