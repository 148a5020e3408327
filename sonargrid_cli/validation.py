"""The YAML schemas on pydantic v2, and their errors as the project's one-line :class:`InputError`.

A schema is a :class:`Schema` model (strict types, finite numbers, unknown keys refused
with a "did you mean"); :func:`validate` checks a :class:`YamlDocument` against one and
turns pydantic's first error into ``FILE:LINE: key.path: reason``: the error's ``loc`` is
the key path, ``YamlDocument.line`` gives its line. A check beyond the types raises
:func:`fail`, which may point below the value it checks (``fail(reason, "repeat")``).
"""

from __future__ import annotations

import difflib
import re
import math
from typing import Annotated, ClassVar

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from .errors import InputError
from .yamlfile import YamlDocument, dotted


def fail(reason: str, *at) -> PydanticCustomError:
    """A schema error with the project's wording, at the checked value (or at its key ``at``)."""
    return PydanticCustomError("sonargrid", reason, {"at": at})  # reason may hold braces: only {at} is filled


def numbers(n: int, shape: str, item=float):
    """A list of ``n`` numbers (each an ``item``) read as a tuple: ``numbers(2, "[x, y] in metres")``."""
    def check(value):
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise fail(f"expected {shape} (got {short(value)})")
        return tuple(value)
    return Annotated[tuple[(item,) * n], BeforeValidator(check)]


Positive = Annotated[float, Field(gt=0)]


def as_tuple(value):
    """A YAML list as the tuple a ``tuple[...]`` field wants (strict mode takes no list)."""
    return tuple(value) if isinstance(value, list) else value


def suggest(word, choices) -> str:
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


class Schema(BaseModel):
    """A YAML mapping: strict types (a YAML string is no number), finite numbers, no unknown key."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)
    what: ClassVar[str] = ""  # names the mapping in "unknown wall key"

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data):
        if isinstance(data, dict):
            known = [f.alias or name for name, f in cls.model_fields.items()]
            for k in data:
                if k not in known:
                    kind = f"{cls.what} key" if cls.what else "key"
                    raise fail(f"unknown {kind}{suggest(k, known)} (known: {', '.join(sorted(known)) or 'none'})", k)
        return data


#: A name that becomes a directory (a run's, a study's, a case's): no path, nothing hidden.
DIRECTORY_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


def directory_name(value):
    """``value`` when it can name a directory of its own (:data:`DIRECTORY_NAME`), else a schema error."""
    if not isinstance(value, str) or not DIRECTORY_NAME.match(value):
        raise fail(f"must be a directory name of letters, digits, '.', '_', '-'; got {short(value)}")
    return value


def short(value, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters for a message (a 400-digit seed, a long list)."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit - 3]}... ({len(text)} characters)"


_REASONS = {  # pydantic's error type -> the project's words, filled from the error's ctx
    "float_type": "expected a number", "float_parsing": "expected a number", "int_type": "expected a whole number",
    "int_from_float": "expected a whole number", "finite_number": "must be finite", "bool_type": "expected true or false",
    "greater_than": "must be > {gt:g}", "greater_than_equal": "must be >= {ge:g}", "less_than": "must be < {lt:g}",
    "less_than_equal": "must be <= {le:g}", "string_type": "expected a text", "dict_type": "must be a mapping",
    "model_type": "must be a mapping", "list_type": "expected a list", "tuple_type": "expected a list",
    "string_too_short": "must not be empty", "too_short": "needs at least {min_length} items",
    "literal_error": "must be one of {expected}",
}


def one_of(value, known, *at) -> str:
    """``value`` if it is one of ``known``, else the error naming them (and the nearest), at ``at``."""
    if not isinstance(value, str) or value not in known:
        hint = suggest(value, known) if isinstance(value, str) else ""
        raise fail(f"must be one of {', '.join(known)}; got {short(value)}{hint}", *at)
    return value


def choice(names) -> type:
    """A text that is one of ``names`` (a sequence, or a function giving it: a registry plugins add to)."""
    return Annotated[str, BeforeValidator(lambda v: one_of(v, list(names() if callable(names) else names)))]


def _quoted_number(value) -> bool:
    try:
        return isinstance(value, str) and math.isfinite(float(value))
    except ValueError:
        return False


def _reason(err: dict) -> str:
    kind, ctx, value = err["type"], err.get("ctx") or {}, err.get("input")
    if kind == "float_type" and isinstance(value, int) and not isinstance(value, bool):
        kind = "finite_number"  # an integer too large for a float
    if kind in ("float_type", "int_type") and _quoted_number(value):
        return f"{_REASONS[kind]} (got {short(value)}: write a number without quotes)"
    if kind == "sonargrid":
        return err["msg"]
    if kind == "missing":
        return f"missing the key '{err['loc'][-1]}'"
    if kind == "value_error":
        return str(ctx["error"])
    if kind == "too_short" and ctx["min_length"] == 1:
        kind = "string_too_short"
    text = _REASONS[kind].format(**ctx) if kind in _REASONS else err["msg"]
    return f"{text} (got {short(value)})"


def _key(data, loc) -> tuple:
    """The key path of ``loc`` in ``data``: pydantic's union tags and validator names dropped."""
    key, node = [], data
    for k in loc:
        if isinstance(node, dict) and k in node or isinstance(node, list) and isinstance(k, int) \
                and 0 <= k < len(node):
            key.append(k)
            node = node[k]
    return tuple(key)


def _first(exc: ValidationError, data) -> tuple[tuple, dict]:
    """The key path in ``data`` and the error of ``exc`` to report.

    Of a union's errors (the same key, each member's), the one that got deepest into the value.
    """
    errors = exc.errors(include_url=False)
    keys = [_key(data, e["loc"]) + tuple((e.get("ctx") or {}).get("at", ())) for e in errors]
    first = keys[0]
    best = max((i for i, k in enumerate(keys) if k[:len(first)] == first), key=lambda i: (len(keys[i]), -i))
    return keys[best], errors[best]


def input_error(exc: ValidationError, doc: YamlDocument, what: str = "") -> InputError:
    """The first error of ``exc`` as ``FILE:LINE: key.path: reason``."""
    key, err = _first(exc, doc.data)
    if not key and err["type"] in ("dict_type", "model_type"):
        return doc.error((), f"{f'a {what} file ' if what else ''}must be a YAML mapping (got {short(doc.data)})")
    return doc.error(key, _reason(err))


def within(schema: type[BaseModel], data, *at):
    """``data`` checked as ``schema`` inside another schema's validator (a schema chosen by the
    data, e.g. a fusion rule's options): its first error keeps its key path, below ``at``."""
    try:
        return schema.model_validate(data)
    except ValidationError as exc:
        key, err = _first(exc, data)
        raise fail(_reason(err), *at, *key) from None


def problem(exc: ValidationError, data) -> str:
    """The first error of ``exc`` as ``key.path: reason``, for values not from a file (a command's option)."""
    key, err = _first(exc, data)
    return f"{dotted(key)}: {_reason(err)}" if key else _reason(err)


def validate(schema: type[BaseModel], doc: YamlDocument, **context):
    """``doc.data`` checked as ``schema``; ``context`` reaches validators as ``info.context``."""
    try:
        return schema.model_validate(doc.data, context=context)
    except ValidationError as exc:
        raise input_error(exc, doc, getattr(schema, "what", "")) from None
