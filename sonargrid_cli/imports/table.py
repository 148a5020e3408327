"""Import plain text / CSV logs: a poses file and a ranges file joined by time.

The spec (:mod:`.table_spec`) says which columns hold what, in which units, and which
values mean "no echo" (written as the maximum range) or "no reading" (dropped). Every
value is checked; a mismatch is one error naming the file, the line and the column.
Poses are expressed in the robot's start frame (the first pose is the origin), as in
recorded and simulated logs.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from ..logs import new_header
from ..yamlfile import read_text_bounded
from .poses import log_rows, poses_at, start_odometry, to_start_frame
from .table_spec import TableFile, TableSpec, load_table_spec

MAX_TABLE_BYTES = 512 * 1024 * 1024
_PANDAS_LINE = re.compile(r"Expected (\d+) fields in line (\d+), saw (\d+)")


@dataclass(frozen=True)
class Table:
    """The cells (text) of the data lines of one file, and each row's line in the file."""

    path: Path
    cells: pd.DataFrame  # columns are header names, or 0..n-1 without a header
    lines: np.ndarray
    header_line: int | None

    def column(self, column) -> pd.Series:
        """The cells of ``column`` (a header name or a 0-based number), stripped."""
        names = list(self.cells.columns)
        if isinstance(column, int) and not isinstance(column, bool):
            if column >= len(names):
                raise InputError(self.path, f"no column {column} (0-based): the file has {len(names)} columns",
                                 self.header_line or (int(self.lines[0]) if len(self.lines) else None))
            series = self.cells.iloc[:, column]
        elif column in names:
            series = self.cells[column]
        else:
            raise InputError(self.path, f"no column {column!r} (the header has: {', '.join(map(str, names))})",
                             self.header_line)
        return series.fillna("").astype(str).str.strip()

    def where(self, row: int) -> int:
        return int(self.lines[row])


def read_table(table: TableFile) -> Table:
    """Split a delimited text file into cells, keeping each data row's line number.

    Blank lines and lines starting with the comment character are skipped.
    """
    text = read_text_bounded(table.path, "table", MAX_TABLE_BYTES)
    kept = [(n, line) for n, line in enumerate(text.splitlines(), start=1)
            if line.strip() and not (table.comment and line.lstrip().startswith(table.comment))]
    if not kept:
        raise InputError(table.path, "no data: the file is empty")
    header_line = None
    names = None
    if table.header:
        header_line, first = kept.pop(0)
        names = [str(c).strip() for c in _split(table, [first]).iloc[0].tolist()]
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise InputError(table.path, f"the header names column {dup!r} twice", header_line)
        if not kept:
            raise InputError(table.path, "no data rows after the header line", header_line)
    # pandas reads the missing cells of a short (torn) row as empty ones, which no_reading may
    # then drop without a word: a row must have every field, as a wider row is refused
    width = len(names) if names is not None else _fields(table, kept[0][1])
    for n, line in kept:
        fields = _fields(table, line)
        if fields < width:
            against = "the header line has" if names is not None else "the first data line has"
            raise InputError(table.path, f"{fields} fields, but {against} {width} (a short or torn row)", n)
    lines = np.array([n for n, _ in kept], dtype=np.int64)
    cells = _split(table, [line for _, line in kept], lines)  # as wide as its first line
    if names is not None:
        if cells.shape[1] > len(names):
            raise InputError(table.path, f"{cells.shape[1]} fields, but the header line has {len(names)}",
                             int(lines[0]))
        cells = cells.reindex(columns=range(len(names)), fill_value="")  # every row is checked as wide
        cells.columns = names
    return Table(table.path, cells, lines, header_line)


def _fields(table: TableFile, line: str) -> int:
    """How many fields pandas splits ``line`` into (quotes and a trailing comment as it reads them)."""
    if table.delimiter == r"\s+":
        return len(_uncommented(line, table.comment).split())
    if '"' not in line and not (table.comment and table.comment in line):
        return line.count(table.delimiter) + 1  # the common case, without parsing
    import csv

    row = next(csv.reader([_uncommented(line, table.comment)], delimiter=table.delimiter,
                          skipinitialspace=True), [])
    return len(row)


def _uncommented(line: str, comment: str | None) -> str:
    """``line`` up to its first comment character outside double quotes."""
    if not comment:
        return line
    quoted = False
    for i, ch in enumerate(line):
        if ch == '"':
            quoted = not quoted
        elif ch == comment and not quoted:
            return line[:i]
    return line


def _split(table: TableFile, lines: list[str], line_numbers=None) -> pd.DataFrame:
    try:
        return pd.read_csv(io.StringIO("\n".join(lines)), sep=table.delimiter, header=None,
                           dtype=str, keep_default_na=False, skip_blank_lines=False, comment=table.comment,
                           skipinitialspace=True, engine="c" if table.delimiter != r"\s+" else "python")
    except pd.errors.ParserError as exc:
        match = _PANDAS_LINE.search(str(exc))
        if match and line_numbers is not None:
            expected, line, saw = (int(g) for g in match.groups())
            raise InputError(table.path, f"{saw} fields, but the first data line has {expected}",
                             int(line_numbers[line - 1])) from None
        raise InputError(table.path, f"cannot split into columns: {' '.join(str(exc).split())}") from None


def numbers(table: Table, column) -> np.ndarray:
    """The finite numbers of a column; any other cell is an error naming its line."""
    text = table.column(column)
    values = pd.to_numeric(text, errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if bad.any():
        row = int(np.argmax(bad))
        what = "empty" if not text.iloc[row] else f"{text.iloc[row][:40]!r} is not a finite number"
        raise InputError(table.path, f"column {column!r}: {what}", table.where(row))
    return values


def increasing_times(table: Table, column, scale: float) -> np.ndarray:
    """A time column in seconds, refusing rows that repeat or go back in time."""
    t = numbers(table, column) * scale
    step = np.diff(t)
    if (step <= 0).any():
        row = int(np.argmax(step <= 0)) + 1
        what = "repeats the previous row's time" if step[row - 1] == 0 else "goes back in time from"
        raise InputError(table.path, f"column {column!r}: time {t[row]:g} s {what} "
                         f"({t[row - 1]:g} s, line {table.where(row - 1)}); times must increase", table.where(row))
    return t


def sonar_ranges(table: Table, column, spec: TableSpec) -> tuple[np.ndarray, np.ndarray]:
    """One transducer's column as (ranges in mm, NaN for no reading; mask of no-echo cells)."""
    text = table.column(column)
    lower = text.str.lower()
    values = pd.to_numeric(text, errors="coerce").to_numpy(dtype=float)

    def matches(sentinels) -> np.ndarray:
        words = [s for s in sentinels if isinstance(s, str)]
        nums = [s for s in sentinels if not isinstance(s, str)]
        return lower.isin(words).to_numpy() | np.isin(values, nums)

    no_reading, no_echo = matches(spec.no_reading), matches(spec.no_echo)
    sentinel = no_reading | no_echo
    bad = ~sentinel & ~np.isfinite(values)
    if bad.any():
        row = int(np.argmax(bad))
        what = ("empty (list '' in no_reading or no_echo if that means no reading)" if not text.iloc[row]
                else f"{text.iloc[row][:40]!r} is not a finite number")
        raise InputError(table.path, f"column {column!r}: {what}", table.where(row))
    negative = ~sentinel & (values < 0)
    if negative.any():
        row = int(np.argmax(negative))
        raise InputError(table.path, f"column {column!r}: negative range {text.iloc[row]}", table.where(row))
    ranges = np.where(no_echo, spec.robot.max_range_mm, values * spec.range_scale[1])
    return np.where(no_reading, np.nan, ranges), no_echo


def import_table(spec_path: str | Path | TableSpec) -> tuple[dict, pd.DataFrame]:
    """Read the files a spec (its path, or the spec already loaded) names into a sonar log's header and rows.

    Raises
    ------
    InputError
        A bad spec (its file and line), or a data mismatch (a missing column, a
        non-numeric value, times that repeat or go back, ranges outside the poses'
        time span), naming the data file, the line and the column.
    """
    spec = spec_path if isinstance(spec_path, TableSpec) else load_table_spec(spec_path)
    poses_table = read_table(spec.poses)
    ranges_table = poses_table if spec.ranges == spec.poses else read_table(spec.ranges)

    t_scale, xy_scale, th_scale = spec.pose_scale
    t_pose = increasing_times(poses_table, spec.pose_columns["t"], t_scale)
    poses = np.column_stack((numbers(poses_table, spec.pose_columns["x"]) * xy_scale / 1000.0,
                             numbers(poses_table, spec.pose_columns["y"]) * xy_scale / 1000.0,
                             numbers(poses_table, spec.pose_columns["th"]) * th_scale))
    _check_pose_bounds(poses_table, spec, poses)
    t_range = increasing_times(ranges_table, spec.time_column, spec.range_scale[0])
    _check_within_poses(ranges_table, spec, t_range, poses_table, t_pose)

    per_sonar = [sonar_ranges(ranges_table, column, spec)[0] for column in spec.sonar_columns.values()]
    grid = np.column_stack(per_sonar)  # rows x sonars, NaN = no reading
    row, k = np.nonzero(~np.isnan(grid))  # row-major: time order, then sonar order
    if len(row) == 0:
        raise InputError(spec.ranges.path, "no readings: every range cell is a no_reading value")
    sonar = np.array(list(spec.sonar_columns), dtype=np.int64)[k]
    at = poses_at(t_pose, poses, t_range[row], spec.pose_lookup)
    frame = log_rows(t_range[row] - t_pose[0], to_start_frame(at, poses[0]), sonar, grid[row, k],
                     spec.robot.max_range_mm)
    robot = spec.robot
    header = new_header(
        robot, "table", used_sonars=spec.sonar_columns,
        spec=str(spec.path), poses_file=str(spec.poses.path), ranges_file=str(spec.ranges.path),
        pose_lookup=spec.pose_lookup,
        start_odometry=start_odometry(poses[0]),
    )
    return header, frame


#: |x|, |y| of a pose in the file at most, m: beyond, float64 no longer holds the log's 0.1 mm.
MAX_POSE_M = 1.0e9


def _check_pose_bounds(table: Table, spec: TableSpec, poses: np.ndarray) -> None:
    """Every pose where a log can hold it: within MAX_POSE_M in the file, and within the
    MAX_COORDINATE_M that ``map`` accepts of the first pose (the log's start frame)."""
    from ..geometry.grid import MAX_COORDINATE_M

    for k, axis in ((0, "x"), (1, "y")):
        column = spec.pose_columns[axis]
        beyond = np.abs(poses[:, k]) > MAX_POSE_M
        if beyond.any():
            row = int(np.argmax(beyond))
            raise InputError(table.path, f"column {column!r}: {table.column(column).iloc[row][:40]} is "
                             f"{abs(poses[row, k]):.3g} m, beyond the {MAX_POSE_M:g} m a pose may be",
                             table.where(row))
    distance = np.hypot(poses[:, 0] - poses[0, 0], poses[:, 1] - poses[0, 1])  # as in the start frame
    far = distance > MAX_COORDINATE_M
    if far.any():
        row = int(np.argmax(far))
        x, y = (table.column(spec.pose_columns[a]).iloc[row][:40] for a in ("x", "y"))
        raise InputError(table.path, f"columns {spec.pose_columns['x']!r}, {spec.pose_columns['y']!r}: the pose "
                         f"({x}, {y}) is {distance[row]:.3g} m from the first pose (line {table.where(0)}), "
                         f"beyond the {MAX_COORDINATE_M:g} m a map can hold", table.where(row))


def _check_within_poses(ranges: Table, spec: TableSpec, t_range: np.ndarray, poses: Table,
                        t_pose: np.ndarray) -> None:
    """A range needs a pose on both sides in time (or at its time): no extrapolation."""
    column = spec.time_column
    for bad, side, k in ((t_range < t_pose[0], "before the first", 0),
                         (t_range > t_pose[-1], "after the last", len(t_pose) - 1)):
        if bad.any():
            row = int(np.argmax(bad))
            raise InputError(ranges.path, f"column {column!r}: time {t_range[row]:g} s is {side} pose "
                             f"({t_pose[k]:g} s, {poses.path.name} line {poses.where(k)}); "
                             f"{int(bad.sum())} range row(s) have no pose", ranges.where(row))
