"""The ``*.sonarlog`` format: CSV rows under a YAML header of ``# ``-prefixed lines.

One format serves recorded, simulated and imported logs. The reader validates
everything and names the file, the line and the reason; the writer appends a line
at a time and flushes, so a crash loses at most the line being written, and the
reader drops such a torn final line with a warning.
"""

from __future__ import annotations

import io
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..atomic import write_atomically
from ..errors import InputError
from ..se2 import check_pose
from ..yamlfile import check_printable, parse_yaml

FORMAT_VERSION = 1
COLUMNS = ("t_s", "x_mm", "y_mm", "th_deg", "sonar", "range_mm")
TRUE_COLUMNS = ("true_x_mm", "true_y_mm", "true_th_deg")
REQUIRED_KEYS = ("sonargrid-log", "robot", "sonars", "max_range_mm")
HEADER_PREFIX = "#"


class TornLineWarning(UserWarning):
    """The last line of a log had no newline (a crash while appending) and was dropped."""


@dataclass(frozen=True)
class SonarLog:
    """A validated log: its header (a dict) and its rows (a DataFrame, one per reading)."""

    path: Path | None
    header: dict
    frame: pd.DataFrame

    @property
    def robot(self) -> str:
        return str(self.header["robot"])

    @property
    def mounts(self) -> np.ndarray:
        """Sonar mounts, shape (n_sonars, 3): x_mm, y_mm, heading_deg on the robot."""
        return np.asarray(self.header["sonars"], dtype=float).reshape(-1, 3)

    @property
    def max_range_mm(self) -> float:
        return float(self.header["max_range_mm"])

    @property
    def has_truth(self) -> bool:
        return all(c in self.frame.columns for c in TRUE_COLUMNS)

    def __len__(self) -> int:
        return len(self.frame)

    def select_sonars(self, sonars) -> "SonarLog":
        """The same log restricted to the given sonar numbers."""
        sonars = [int(s) for s in sonars]
        unknown = [s for s in sonars if not 0 <= s < len(self.mounts)]
        if unknown:
            raise InputError(self.path, f"sonar {unknown[0]} is not in the log's header "
                             f"(it has sonars 0-{len(self.mounts) - 1})")
        keep = self.frame["sonar"].isin(sonars).to_numpy()
        return SonarLog(self.path, self.header, self.frame[keep].reset_index(drop=True))


# ---------------------------------------------------------------------------- reading


def read_log(path: str | Path) -> SonarLog:
    """Read and validate a ``*.sonarlog`` file.

    Raises
    ------
    InputError
        Naming the file, the line and what is wrong.
    """
    path = Path(path)
    if path.exists() and not path.is_dir() and not path.is_file():
        raise InputError(path, "not a regular file (a device or a pipe), not a log file")
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(path, "no such log file") from None
    except IsADirectoryError:
        raise InputError(path, "is a directory, not a log file") from None
    except OSError as exc:
        raise InputError(path, f"cannot read: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(path, f"not a text file (byte {exc.start} is not UTF-8)") from None
    return parse_log(text, path)


def parse_log(text: str, path: str | Path | None = None) -> SonarLog:
    """Parse log text (see :func:`read_log`); ``path`` is used in messages only."""
    path = None if path is None else Path(path)
    lines = text.split("\n")
    header_lines = 0
    while header_lines < len(lines) and lines[header_lines].startswith(HEADER_PREFIX):
        header_lines += 1
    header = _parse_header(lines[:header_lines], path)
    n_sonars = len(header["sonars"])

    column_lineno = header_lines + 1
    if header_lines >= len(lines) or not lines[header_lines].strip():
        raise InputError(path, "missing the column line after the header", column_lineno)
    columns = [c.strip() for c in lines[header_lines].split(",")]
    _check_columns(columns, path, column_lineno)

    body_lines = lines[header_lines + 1:]
    if text.endswith("\n"):
        body_lines = body_lines[:-1]  # the empty string after the final newline
    elif body_lines:
        torn = body_lines.pop()
        if torn.strip():
            warnings.warn(
                f"{path or '<input>'}:{header_lines + 1 + len(body_lines) + 1}: "
                "dropped a torn final line (no newline: a crash while appending?)",
                TornLineWarning,
                stacklevel=2,
            )
    first_row_lineno = header_lines + 2
    frame = _parse_rows(body_lines, columns, path, first_row_lineno)
    _check_rows(frame, n_sonars, path, first_row_lineno)
    return SonarLog(path, header, frame)


def _parse_header(lines: list[str], path: Path | None) -> dict:
    if not lines:
        raise InputError(path, "missing the '# '-prefixed YAML header", 1)
    check_printable("\n".join(lines), path)  # before the "# " is cut: the column is the file's
    body = "\n".join(line[2:] if line.startswith("# ") else line[1:] for line in lines)
    doc = parse_yaml(body, path)  # duplicate keys and alias bombs refused, with their line
    header = doc.data
    if not isinstance(header, dict):
        raise InputError(path, "the header must be a YAML mapping", 1)
    for key in REQUIRED_KEYS:
        if key not in header:
            raise InputError(path, f"header is missing the required key '{key}'")
    version = header["sonargrid-log"]
    if type(version) is not int or version != FORMAT_VERSION:  # not True, which equals 1
        raise InputError(path, f"unsupported log format version {_shown(version)} "
                         f"(this sonargrid reads version {FORMAT_VERSION})", doc.line(("sonargrid-log",)))
    sonars = header["sonars"]
    if (not isinstance(sonars, list) or not sonars
            or not all(isinstance(m, list) and len(m) == 3 and all(map(_is_finite_number, m)) for m in sonars)):
        raise InputError(path, "header 'sonars' must be a non-empty list of [x_mm, y_mm, heading_deg]",
                         doc.line(("sonars",)))
    max_range = header["max_range_mm"]
    if not _is_finite_number(max_range) or max_range <= 0:
        raise InputError(path, f"header 'max_range_mm' must be a positive number (got {_shown(max_range)})",
                         doc.line(("max_range_mm",)))
    if "start_pose" in header:
        try:
            check_pose(header["start_pose"])
        except ValueError as exc:
            raise InputError(path, f"header 'start_pose': {exc}", doc.line(("start_pose",))) from None
    return header


def _is_finite_number(value) -> bool:
    """A real number (not a bool) that is finite as a float; a 400-digit integer is not."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _shown(value, limit: int = 40) -> str:
    """``repr(value)`` cut to ``limit`` characters, so a huge field is not echoed whole."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def _check_columns(columns: list[str], path: Path | None, lineno: int) -> None:
    required = list(COLUMNS)
    allowed = (required, required + list(TRUE_COLUMNS))
    if columns not in allowed:
        raise InputError(
            path,
            f"wrong columns {','.join(columns)!r}: expected {','.join(required)!r}"
            f" optionally followed by {','.join(TRUE_COLUMNS)!r}",
            lineno,
        )


def _parse_rows(body: list[str], columns: list[str], path: Path | None, first_lineno: int) -> pd.DataFrame:
    n_fields = len(columns)
    if not body:
        return pd.DataFrame({c: np.empty(0, dtype=np.int64 if c == "sonar" else float) for c in columns})
    if body[0].count(",") != n_fields - 1:  # pandas would take extra leading fields for an index
        _raise_first_bad_line(body[:1], n_fields, path, first_lineno)
    try:
        frame = pd.read_csv(
            io.StringIO("\n".join(body)),
            names=columns,
            header=None,
            engine="c",
            skip_blank_lines=False,
        )
    except pd.errors.ParserError:
        frame = None
    if frame is None or len(frame) != len(body):
        _raise_first_bad_line(body, n_fields, path, first_lineno)
    for name in columns:
        column = frame[name]
        if column.dtype.kind not in "if":
            # as text: pandas keeps a 400-digit field as a Python int, which to_numeric cannot convert
            numeric = pd.to_numeric(column.astype(str), errors="coerce")
            bad = numeric.isna() & column.notna()
            if bad.any():
                row = int(np.argmax(bad.to_numpy()))
                raise InputError(path, f"column '{name}': {_shown(column.iloc[row])} is not a number",
                                 first_lineno + row)
            frame[name] = numeric
        missing = frame[name].isna().to_numpy()
        if missing.any():
            row = int(np.argmax(missing))
            _raise_first_bad_line(body[row:row + 1], n_fields, path, first_lineno + row,
                                  f"column '{name}' is empty or NaN")
    frame = frame.astype({c: float for c in columns if c != "sonar"})
    return frame


def _raise_first_bad_line(body: list[str], n_fields: int, path: Path | None, first_lineno: int,
                          otherwise: str = "unreadable rows") -> None:
    for offset, line in enumerate(body):
        fields = line.split(",")
        if len(fields) != n_fields:
            raise InputError(path, f"expected {n_fields} comma-separated fields, found {len(fields)}",
                             first_lineno + offset)
    raise InputError(path, otherwise, first_lineno)


def _check_rows(frame: pd.DataFrame, n_sonars: int, path: Path | None, first_lineno: int) -> None:
    if frame.empty:
        return
    values = frame[list(COLUMNS)].to_numpy(dtype=float)
    finite = np.isfinite(values)
    if not finite.all():
        row, col = np.argwhere(~finite)[0]
        raise InputError(path, f"column '{COLUMNS[col]}' is not finite ({values[row, col]})",
                         first_lineno + int(row))
    sonar = frame["sonar"].to_numpy(dtype=float)
    bad = (sonar != np.round(sonar)) | (sonar < 0) | (sonar >= n_sonars)
    if bad.any():
        row = int(np.argmax(bad))
        raise InputError(path, f"sonar {sonar[row]:g} is not in the header "
                         f"(it lists sonars 0-{n_sonars - 1})", first_lineno + row)
    frame["sonar"] = sonar.astype(np.int64)
    rng = frame["range_mm"].to_numpy()
    if (rng < 0).any():
        row = int(np.argmax(rng < 0))
        raise InputError(path, f"negative range {rng[row]:g} mm", first_lineno + row)
    t = frame["t_s"].to_numpy()
    backwards = np.diff(t) < 0
    if backwards.any():
        row = int(np.argmax(backwards)) + 1
        raise InputError(path, f"time goes backwards ({t[row - 1]:g} s then {t[row]:g} s)",
                         first_lineno + row)


# ---------------------------------------------------------------------------- writing


class _FlowListDumper(yaml.SafeDumper):
    """Writes lists of scalars inline (``- [70, 100, 90]``) and everything else in block style."""


def _represent_list(dumper: yaml.SafeDumper, data: list):
    flow = all(not isinstance(v, (list, dict)) for v in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_FlowListDumper.add_representer(list, _represent_list)
_FlowListDumper.add_representer(tuple, _represent_list)


def format_header(header: dict) -> str:
    """The header block, every line prefixed with ``# ``, ending in a newline."""
    for key in REQUIRED_KEYS:
        if key not in header:
            raise ValueError(f"log header needs the key {key!r}")
    ordered = {k: header[k] for k in REQUIRED_KEYS}
    ordered.update({k: v for k, v in header.items() if k not in ordered})
    body = yaml.dump(ordered, Dumper=_FlowListDumper, sort_keys=False, default_flow_style=False)
    return "".join(f"# {line}\n" for line in body.splitlines())


def format_row(values) -> str:
    """One CSV line; floats in their shortest exact form, so a log round-trips bit for bit."""
    return ",".join(_format_value(v) for v in values) + "\n"


def _format_value(value) -> str:
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    value = float(value)
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def new_header(robot, source: str, *, used_sonars=None, max_range_mm=None, **extra) -> dict:
    """The header every new log starts with, for ``robot`` (a ``RobotProfile``).

    Format version, robot name and mounts, the sonars in use (the profile's unless
    given), the maximum range (the profile's unless given), the firing cycle, where the
    log comes from and when; then ``extra`` in order.
    """
    from datetime import datetime, timezone

    return {
        "sonargrid-log": 1,
        "robot": robot.name,
        "sonars": [list(m) for m in robot.sonars],
        "used_sonars": [int(i) for i in (robot.used_sonars if used_sonars is None else used_sonars)],
        "max_range_mm": float(robot.max_range_mm if max_range_mm is None else max_range_mm),
        "sonar_cycle_ms": float(robot.sonar_cycle_ms),
        "source": source,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        **extra,
    }


def write_log(path: str | Path, header: dict, frame: pd.DataFrame) -> None:
    """Write a whole log atomically (:func:`~sonargrid_cli.atomic.write_atomically`)."""
    columns = list(frame.columns)
    _check_columns(columns, Path(path), 0)
    rows = "".join(format_row(row) for row in frame.itertuples(index=False, name=None))
    text = format_header(header) + ",".join(columns) + "\n" + rows
    write_atomically(path, lambda out: out.write(text.encode("utf-8")))


class SonarLogWriter:
    """Append readings to a log a line at a time, flushed, so a crash loses at most one line.

    Use as a context manager. With ``append=True`` an existing log is continued (its
    header and columns must match); a torn final line left by a crash is cut off first.
    """

    def __init__(self, path: str | Path, header: dict, columns=COLUMNS, append: bool = False,
                 fsync_every: int = 50):
        self.path = Path(path)
        self.columns = list(columns)
        _check_columns(self.columns, self.path, 0)
        self._fsync_every = fsync_every
        self._since_sync = 0
        self.rows_written = 0
        if append and self.path.exists() and self.path.stat().st_size > 0:
            existing = read_log(self.path)  # validates, and warns about a torn line
            if list(existing.frame.columns) != self.columns:
                raise InputError(self.path, "cannot append: the existing log has other columns")
            if existing.mounts.tolist() != np.asarray(header["sonars"], float).reshape(-1, 3).tolist():
                raise InputError(self.path, "cannot append: the existing log has other sonar mounts")
            self._truncate_torn_line()
            self._file = open(self.path, "a", encoding="utf-8", newline="\n")
        else:
            self._file = open(self.path, "w", encoding="utf-8", newline="\n")
            self._file.write(format_header(header))
            self._file.write(",".join(self.columns) + "\n")
            self._sync()

    def _truncate_torn_line(self) -> None:
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            with open(self.path, "r+b") as f:
                f.truncate(data.rfind(b"\n") + 1)

    def write(self, *values) -> None:
        if len(values) != len(self.columns):
            raise ValueError(f"expected {len(self.columns)} values, got {len(values)}")
        self._file.write(format_row(values))
        self._file.flush()
        self.rows_written += 1
        self._since_sync += 1
        if self._since_sync >= self._fsync_every:
            self._sync()

    def _sync(self) -> None:
        self._file.flush()
        os.fsync(self._file.fileno())
        self._since_sync = 0

    def close(self) -> None:
        if not self._file.closed:
            self._sync()
            self._file.close()

    def __enter__(self) -> "SonarLogWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
