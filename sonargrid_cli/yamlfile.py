"""Reading the project's small YAML files (robots, worlds, drives) with one-line errors."""

from __future__ import annotations

from pathlib import Path

import yaml

from .errors import InputError


def read_yaml_file(path: str | Path, what: str):
    """The parsed document of a YAML file; ``what`` names the kind of file in errors."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, f"no such {what} file")
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        raise InputError(path, f"not valid YAML: {problem}", None if mark is None else mark.line + 1) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, f"cannot read: {exc}") from None
