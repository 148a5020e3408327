"""The YAML schemas on pydantic v2, and their errors as the project's one-line :class:`InputError`.

A schema is a :class:`Schema` model (strict types, finite numbers, unknown keys refused
with a "did you mean"); :func:`validate` checks a :class:`YamlDocument` against one and
turns pydantic's first error into ``FILE:LINE: key.path: reason``: the error's ``loc`` is
the key path, ``YamlDocument.line`` gives its line. A check beyond the types raises
:func:`fail`, which may point below the value it checks (``fail(reason, "repeat")``).
"""

from __future__ import annotations

import difflib
from typing import ClassVar

from pydantic import BaseModel, ConfigDict, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from .errors import InputError
from .yamlfile import YamlDocument


def fail(reason: str, *at) -> PydanticCustomError:
    """A schema error with the project's wording, at the checked value (or at its key ``at``)."""
    return PydanticCustomError("sonargrid", reason, {"at": at})  # reason may hold braces: only {at} is filled


def suggest(word, choices) -> str:
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


class Schema(BaseModel):
    """A YAML mapping: strict types (a YAML string is no number), finite numbers, no unknown key."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True,
                              populate_by_name=True, arbitrary_types_allowed=True)
    what: ClassVar[str] = ""  # names the mapping in "unknown wall key"

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data):
        if isinstance(data, dict):
            known = [f.alias or name for name, f in cls.model_fields.items()]
            for k in data:
                if k not in known:
                    kind = f"{cls.what} key" if cls.what else "key"
                    raise fail(f"unknown {kind}{suggest(k, known)} (known: {', '.join(sorted(known))})", k)
        return data


def _got(value) -> str:
    text = repr(value)
    return f"(got {text if len(text) <= 60 else text[:57] + '...'})"


def _reason(err: dict) -> str:
    kind, ctx, value = err["type"], err.get("ctx") or {}, err.get("input")
    if kind == "sonargrid":
        return err["msg"]
    if kind == "missing":
        return f"missing the key '{err['loc'][-1]}'"
    if kind in ("float_type", "float_parsing", "int_type", "int_parsing", "int_from_float"):
        return f"expected a {'whole ' if kind.startswith('int') else ''}number {_got(value)}"
    if kind == "finite_number":
        return f"must be finite {_got(value)}"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}[kind]
        return f"must be {op} {next(iter(ctx.values())):g} {_got(value)}"
    if kind in ("bool_type", "bool_parsing"):
        return f"expected true or false {_got(value)}"
    if kind in ("string_type", "string_too_short"):
        return f"expected a non-empty text {_got(value)}"
    if kind in ("dict_type", "model_type", "model_attributes_type", "dataclass_type"):
        return f"must be a mapping {_got(value)}"
    if kind in ("list_type", "tuple_type", "too_short", "too_long"):
        least, kind = ctx.get("min_length", 0), "mapping" if isinstance(value, dict) else "list"
        return (f"expected a non-empty {kind}" if least == 1 else f"expected a list of at least {least} items"
                if least else "expected a list") + f" {_got(value)}"
    if kind == "literal_error":
        return f"must be one of {ctx['expected']} {_got(value)}"
    if kind == "value_error":
        return str(ctx["error"])
    return f"{err['msg']} {_got(value)}"


def _key(data, loc) -> tuple:
    """The key path of ``loc`` in ``data``: pydantic's union tags and validator names dropped."""
    key, node = [], data
    for k in loc:
        if isinstance(node, dict) and k in node or isinstance(node, list) and isinstance(k, int) \
                and 0 <= k < len(node):
            key.append(k)
            node = node[k]
    return tuple(key)


def input_error(exc: ValidationError, doc: YamlDocument, what: str = "") -> InputError:
    """The first error of ``exc`` as ``FILE:LINE: key.path: reason``.

    Of a union's errors (the same key, each member's), the one that got deepest into the value.
    """
    errors = exc.errors(include_url=False)
    keys = [_key(doc.data, e["loc"]) + tuple((e.get("ctx") or {}).get("at", ())) for e in errors]
    first = keys[0]
    best = max((i for i, k in enumerate(keys) if k[:len(first)] == first), key=lambda i: (len(keys[i]), -i))
    if not keys[best] and errors[best]["type"] in ("dict_type", "model_type"):
        return doc.error((), f"{f'a {what} file ' if what else ''}must be a YAML mapping {_got(doc.data)}")
    return doc.error(keys[best], _reason(errors[best]))


def validate(schema: type[BaseModel], doc: YamlDocument, **context):
    """``doc.data`` checked as ``schema``; ``context`` reaches validators as ``info.context``."""
    try:
        return schema.model_validate(doc.data, context=context)
    except ValidationError as exc:
        raise input_error(exc, doc, getattr(schema, "what", "")) from None
