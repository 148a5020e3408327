"""Reading the project's YAML files (sweep configs, robots, worlds, drives) safely, with lines.

Every YAML file a user gives goes through :func:`load_yaml`: a bounded read of a regular
file, control characters (NUL...) refused with their line, aliases refused when their
expansions would add more than MAX_YAML_NODES nodes (a "billion laughs" document is under
1 KB) or refer to themselves, duplicate keys refused with their line, and the 1-based line
of every key and list item kept for error messages. A number with an exponent and no dot
(``1e6``, ``4e0``) is a float, as in YAML 1.2 (YAML 1.1 reads it as a string).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from .errors import InputError

MAX_YAML_BYTES = 4 * 1024 * 1024  # the project's YAML files are a few KB
MAX_YAML_NODES = 100_000  # nodes added by expanding aliases: far above any real file, far below a bomb


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading ``1e6`` and ``4e0`` as floats (YAML 1.1 would give strings)."""


_Loader.add_implicit_resolver(  # copies SafeLoader's resolvers first: SafeLoader itself is unchanged
    "tag:yaml.org,2002:float",
    re.compile(r"^(?:[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+|[-+]?\.[0-9][0-9_]*[eE][-+]?[0-9]+)$"),
    list("-+0123456789."))

#: What PyYAML's reader refuses: control characters other than tab, LF and CR, and the like.
_NON_PRINTABLE = yaml.reader.Reader.NON_PRINTABLE

Key = tuple  # a key path: ("parameters", "p2", "step") or ("segments", 3)


def dotted(key: Key) -> str:
    """``("segments", 3, "v_mm_s")`` as ``segments[3].v_mm_s``."""
    out = ""
    for k in key:
        if isinstance(k, int):
            out += f"[{k}]"
        else:
            out += ("." if out else "") + str(k)
    return out


@dataclass(frozen=True)
class YamlDocument:
    """A parsed YAML file: its data, and the line of each key path for messages."""

    path: str | Path | None
    data: object
    lines: dict = field(default_factory=dict)

    def line(self, key: Key) -> int | None:
        """The line of ``key``, or of its nearest parent that has one."""
        for n in range(len(key), -1, -1):
            if key[:n] in self.lines:
                return self.lines[key[:n]]
        return None

    def error(self, key: Key, reason: str) -> InputError:
        """An :class:`InputError` at ``key``: ``FILE:LINE: key.path: reason``."""
        return InputError(self.path, f"{dotted(key)}: {reason}" if key else reason, self.line(key))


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


def read_text_bounded(path: str | Path, what: str, limit: int = MAX_YAML_BYTES) -> str:
    """The UTF-8 text of the regular file ``path``, refusing devices, FIFOs and huge files."""
    p = Path(path)
    if p.is_dir():
        raise InputError(path, f"is a directory, not a {what} file")
    if not p.exists():
        raise InputError(path, f"no such {what} file")
    if not p.is_file():
        raise InputError(path, f"not a regular file (a device or a pipe), not a {what} file")
    try:
        with open(p, "rb") as f:
            raw = f.read(limit + 1)
    except OSError as exc:
        raise InputError(path, f"cannot read: {exc.strerror or exc}") from None
    if len(raw) > limit:
        raise InputError(path, f"larger than {limit // (1024 * 1024)} MiB: not a {what} file")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(path, f"not UTF-8 text: not a {what} file") from None


def _walk(node: yaml.Node, key: Key, lines: dict, path, budget: list[int], active: set[int],
          seen_nodes: set[int]) -> None:
    """Record lines, refuse duplicate keys, and count the nodes aliases add as they expand.

    A node met a second time is reached through an alias; only such visits count
    against the budget, so a large file without aliases is not taken for a bomb.
    """
    if id(node) in seen_nodes:
        budget[0] -= 1
        if budget[0] < 0:
            raise InputError(path, f"YAML aliases expand to more than {MAX_YAML_NODES} nodes; refused",
                             node.start_mark.line + 1)
    else:
        seen_nodes.add(id(node))
    if isinstance(node, yaml.ScalarNode):
        return
    if id(node) in active:
        raise InputError(path, "a YAML alias refers to itself; refused", node.start_mark.line + 1)
    active.add(id(node))
    if isinstance(node, yaml.MappingNode):
        seen: set = set()
        for knode, vnode in node.value:
            k = knode.value if isinstance(knode, yaml.ScalarNode) else None
            line = knode.start_mark.line + 1
            if k is not None:
                if k in seen and knode.tag != "tag:yaml.org,2002:merge":
                    raise InputError(path, f"{dotted(key + (k,))}: duplicate key", line)
                seen.add(k)
                lines.setdefault(key + (k,), line)
            _walk(knode, key, {}, path, budget, active, seen_nodes)
            _walk(vnode, key + (k,), lines, path, budget, active, seen_nodes)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines.setdefault(key + (i,), item.start_mark.line + 1)
            _walk(item, key + (i,), lines, path, budget, active, seen_nodes)
    active.discard(id(node))


def parse_scalar(text: str):
    """One value written on a command line as it would be in a YAML file (``4``, ``1e3``, ``true``, a word)."""
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError:
        return text


def check_printable(text: str, path: str | Path | None = None) -> None:
    """Refuse a control character (NUL, ESC...) that YAML does not allow, with its line and column."""
    bad = _NON_PRINTABLE.search(text)
    if bad is not None:
        at = bad.start()
        line = text.count("\n", 0, at) + 1
        column = at - (text.rfind("\n", 0, at) + 1) + 1
        raise InputError(path, f"control character U+{ord(bad.group()):04X} at column {column}: "
                         "not allowed in a YAML file", line)


def parse_yaml(text: str, path: str | Path | None = None) -> YamlDocument:
    """Parse YAML ``text`` (safe tags only) into a :class:`YamlDocument`, checked as above."""
    check_printable(text, path)
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        lines: dict = {}
        if node is not None:
            _walk(node, (), lines, path, [MAX_YAML_NODES], set(), set())
        data = None if node is None else loader.construct_document(node)
    except yaml.YAMLError as exc:
        problem, line = describe_yaml_error(exc)
        raise InputError(path, f"invalid YAML: {problem}", line) from None
    except RecursionError:
        raise InputError(path, "YAML nested too deeply; refused") from None
    finally:
        loader.dispose()
    return YamlDocument(path, data, lines)


def load_yaml(path: str | Path, what: str) -> YamlDocument:
    """Read and parse the YAML file ``path``; ``what`` names the kind of file in errors."""
    return parse_yaml(read_text_bounded(path, what), path)


def read_yaml_file(path: str | Path, what: str):
    """The parsed data of a YAML file (see :func:`load_yaml` for the checks)."""
    return load_yaml(path, what).data
