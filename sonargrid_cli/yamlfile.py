"""Reading the project's small YAML files (robots, worlds, drives) with one-line errors."""

from __future__ import annotations

from pathlib import Path

import yaml

from .errors import InputError


def describe_yaml_error(exc: yaml.YAMLError) -> tuple[str, int | None]:
    """A YAML syntax error as (one-line problem, 1-based line or None), for an :class:`InputError`.

    PyYAML's ``str(exc)`` spans several lines (context, snippet, caret); this keeps the
    problem (``expected ',' or ']', but got ':'``) and the line it was found on.
    """
    mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
    problem = getattr(exc, "problem", None) or getattr(exc, "context", None)
    if not problem:
        lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
        problem = lines[0] if lines else type(exc).__name__
    problem = " ".join(str(problem).split())
    return problem, None if mark is None else mark.line + 1


def read_yaml_file(path: str | Path, what: str):
    """The parsed document of a YAML file; ``what`` names the kind of file in errors."""
    path = Path(path)
    if path.is_dir():
        raise InputError(path, f"is a directory, not a {what} file")
    if not path.is_file():
        raise InputError(path, f"no such {what} file")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        problem, line = describe_yaml_error(exc)
        raise InputError(path, f"not valid YAML: {problem}", line) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, f"cannot read: {getattr(exc, 'strerror', None) or exc}") from None
