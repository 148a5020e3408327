"""The YAML spec of ``sonargrid import table``: which files, columns, units and sentinels.

Every key is checked here, with its line, before any data file is read. See
``configs/imports/table-example.yaml`` for a commented example.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import InputError
from ..logs import RobotProfile, load_robot
from ..yamlfile import YamlDocument, load_yaml
from .poses import POSE_LOOKUPS

TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}  # -> seconds
LENGTH_UNITS = {"mm": 1.0, "cm": 10.0, "m": 1000.0}  # -> millimetres
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0, "tenths_deg": math.pi / 1800.0}  # -> radians
DELIMITERS = {",": ",", ";": ";", "tab": "\t", "whitespace": r"\s+"}

TOP_KEYS = ("robot", "sonars", "robot_name", "max_range_mm", "pose_lookup", "poses", "ranges")
POSE_COLUMNS = ("t", "x", "y", "th")


@dataclass(frozen=True)
class TableFile:
    """One delimited text file: where it is and how to split it."""

    path: Path
    delimiter: str  # a pandas ``sep``
    header: bool
    comment: str | None


@dataclass(frozen=True)
class TableSpec:
    """A checked spec. Columns are header names (str) or 0-based positions (int)."""

    path: Path
    robot: RobotProfile
    pose_lookup: str
    poses: TableFile
    pose_columns: dict  # t, x, y, th -> column
    pose_scale: tuple[float, float, float]  # t -> s, x/y -> mm, th -> rad
    ranges: TableFile
    time_column: object
    sonar_columns: dict  # sonar number -> column, in sonar order
    range_scale: tuple[float, float]  # t -> s, range -> mm
    no_echo: tuple  # sentinels (str, compared case-insensitively, or float), in the file's units
    no_reading: tuple
    robot_file: Path | None = None  # the robot profile's YAML file, when the spec names one

    def inputs(self) -> dict[str, Path]:
        """Every file this spec reads, by how a message names it: the output may be none of them."""
        files = {"SPEC": self.path, "the spec's poses file": self.poses.path,
                 "the spec's ranges file": self.ranges.path}
        if self.robot_file is not None:
            files["the spec's robot profile"] = self.robot_file
        return files


def load_table_spec(path: str | Path) -> TableSpec:
    """Read and check an import spec; errors are one line with the spec's file and line."""
    doc = load_yaml(path, "import spec")
    data = _mapping(doc, (), doc.data)
    _check_keys(doc, (), data, TOP_KEYS)
    for key in ("poses", "ranges"):
        if key not in data:
            raise doc.error((), f"missing the key '{key}'")
    base = Path(path).parent
    robot = _robot(doc, data, base)
    robot_file = base / data["robot"] if "robot" in data and Path(data["robot"]).suffix else None
    lookup = data.get("pose_lookup", "interpolate")
    if lookup not in POSE_LOOKUPS:
        raise doc.error(("pose_lookup",), f"must be one of {', '.join(POSE_LOOKUPS)} (got {lookup!r})")

    poses = _mapping(doc, ("poses",), data["poses"])
    _check_keys(doc, ("poses",), poses, ("file", "delimiter", "header", "comment", "columns", "units"))
    pose_file = _file(doc, ("poses",), poses, base)
    columns = _mapping(doc, ("poses", "columns"), _required(doc, ("poses",), poses, "columns"))
    _check_keys(doc, ("poses", "columns"), columns, POSE_COLUMNS)
    pose_columns = {name: _column(doc, ("poses", "columns", name), _required(doc, ("poses", "columns"),
                                                                              columns, name), pose_file)
                    for name in POSE_COLUMNS}
    units = _mapping(doc, ("poses", "units"), _required(doc, ("poses",), poses, "units"))
    _check_keys(doc, ("poses", "units"), units, ("t", "xy", "th"))
    pose_scale = (_unit(doc, ("poses", "units"), units, "t", TIME_UNITS),
                  _unit(doc, ("poses", "units"), units, "xy", LENGTH_UNITS),
                  _unit(doc, ("poses", "units"), units, "th", ANGLE_UNITS))

    ranges = _mapping(doc, ("ranges",), data["ranges"])
    _check_keys(doc, ("ranges",), ranges, ("file", "delimiter", "header", "comment", "columns", "units",
                                           "no_echo", "no_reading"))
    range_file = _file(doc, ("ranges",), ranges, base)
    columns = _mapping(doc, ("ranges", "columns"), _required(doc, ("ranges",), ranges, "columns"))
    _check_keys(doc, ("ranges", "columns"), columns, ("t", "sonars"))
    time_column = _column(doc, ("ranges", "columns", "t"), _required(doc, ("ranges", "columns"), columns, "t"),
                          range_file)
    sonar_columns = _sonar_columns(doc, _required(doc, ("ranges", "columns"), columns, "sonars"),
                                   range_file, len(robot.sonars))
    units = _mapping(doc, ("ranges", "units"), _required(doc, ("ranges",), ranges, "units"))
    _check_keys(doc, ("ranges", "units"), units, ("t", "range"))
    range_scale = (_unit(doc, ("ranges", "units"), units, "t", TIME_UNITS),
                   _unit(doc, ("ranges", "units"), units, "range", LENGTH_UNITS))
    no_echo = _sentinels(doc, ranges, "no_echo")
    no_reading = _sentinels(doc, ranges, "no_reading")
    both = set(map(repr, no_echo)) & set(map(repr, no_reading))
    if both:
        raise doc.error(("ranges", "no_reading"), f"{sorted(both)[0]} is also in no_echo")
    return TableSpec(Path(path), robot, lookup, pose_file, pose_columns, pose_scale, range_file, time_column,
                     sonar_columns, range_scale, no_echo, no_reading, robot_file)


# ---------------------------------------------------------------------------- checks


def _mapping(doc: YamlDocument, key, value) -> dict:
    if not isinstance(value, dict):
        raise doc.error(key, f"must be a mapping (got {type(value).__name__} {value!r})")
    return value


def _required(doc: YamlDocument, key, data: dict, name: str):
    if name not in data:
        raise doc.error(key, f"missing the key '{name}'")
    return data[name]


def _check_keys(doc: YamlDocument, key, data: dict, allowed) -> None:
    for name in data:
        if name not in allowed:
            raise doc.error(key + (name,), f"unknown key (allowed: {', '.join(allowed)})")


def _number(doc: YamlDocument, key, value, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise doc.error(key, f"must be a finite number (got {value!r})")
    if positive and value <= 0:
        raise doc.error(key, f"must be > 0 (got {value!r})")
    return float(value)


def _robot(doc: YamlDocument, data: dict, base: Path) -> RobotProfile:
    if ("robot" in data) == ("sonars" in data):
        raise doc.error((), "give either 'robot' (a robot profile) or 'sonars' (the mounts), not both or neither")
    if "robot" in data:
        name = data["robot"]
        if not isinstance(name, str) or not name:
            raise doc.error(("robot",), f"must be a robot profile name or YAML file (got {name!r})")
        if "robot_name" in data:
            raise doc.error(("robot_name",), "only with 'sonars' (the profile names the robot)")
        try:
            robot = load_robot(base / name if Path(name).suffix else name)
        except InputError as exc:
            if exc.path is not None:
                raise
            raise doc.error(("robot",), exc.reason) from None
        if "max_range_mm" in data:
            robot = replace(robot, max_range_mm=_number(doc, ("max_range_mm",), data["max_range_mm"], True))
        return robot
    mounts = data["sonars"]
    if not isinstance(mounts, list) or not mounts:
        raise doc.error(("sonars",), "must be a list of [x_mm, y_mm, heading_deg] mounts")
    sonars = []
    for i, mount in enumerate(mounts):
        if not isinstance(mount, list) or len(mount) != 3:
            raise doc.error(("sonars", i), f"must be [x_mm, y_mm, heading_deg] (got {mount!r})")
        sonars.append(tuple(_number(doc, ("sonars", i), v) for v in mount))
    if "max_range_mm" not in data:
        raise doc.error(("sonars",), "with 'sonars', give 'max_range_mm' too")
    name = data.get("robot_name", "table")
    if not isinstance(name, str) or not name:
        raise doc.error(("robot_name",), f"must be a name (got {name!r})")
    return RobotProfile(name=name, sonars=tuple(sonars), used_sonars=tuple(range(len(sonars))),
                        max_range_mm=_number(doc, ("max_range_mm",), data["max_range_mm"], True))


def _file(doc: YamlDocument, key, data: dict, base: Path) -> TableFile:
    name = _required(doc, key, data, "file")
    if not isinstance(name, str) or not name:
        raise doc.error(key + ("file",), f"must be a file name (got {name!r})")
    path = base / name
    if not path.is_file():
        raise doc.error(key + ("file",), f"{path}: no such file")
    delimiter = data.get("delimiter", ",")
    if delimiter not in DELIMITERS:
        raise doc.error(key + ("delimiter",), f"must be one of {', '.join(map(repr, DELIMITERS))} "
                        f"(got {delimiter!r})")
    header = data.get("header", True)
    if not isinstance(header, bool):
        raise doc.error(key + ("header",), f"must be true or false (got {header!r})")
    comment = data.get("comment")
    if comment is not None and (not isinstance(comment, str) or len(comment) != 1):
        raise doc.error(key + ("comment",), f"must be one character, e.g. '#' (got {comment!r})")
    return TableFile(path, DELIMITERS[delimiter], header, comment)


def _column(doc: YamlDocument, key, value, table: TableFile):
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise doc.error(key, f"must be a column name or a 0-based column number (got {value!r})")
    if isinstance(value, int) and value < 0:
        raise doc.error(key, f"a column number must be >= 0 (got {value})")
    if isinstance(value, str) and not table.header:
        raise doc.error(key, f"names column {value!r}, but the file has no header line (header: false): "
                        "give a 0-based column number")
    return value


def _sonar_columns(doc: YamlDocument, value, table: TableFile, n_sonars: int) -> dict:
    key = ("ranges", "columns", "sonars")
    if isinstance(value, list):
        items = list(enumerate(value))
    elif isinstance(value, dict):
        items = list(value.items())
    else:
        raise doc.error(key, "must be a list (sonar i in the i-th column) or a mapping sonar -> column")
    if not items:
        raise doc.error(key, "name at least one sonar column")
    columns = {}
    for number, column in items:
        if isinstance(number, bool) or not isinstance(number, int) or not 0 <= number < n_sonars:
            raise doc.error(key + (number,), f"sonar {number!r} is not on the robot (it has sonars "
                            f"0-{n_sonars - 1})")
        columns[number] = _column(doc, key + (number,), column, table)
    if len(set(columns.values())) != len(columns):
        raise doc.error(key, "two sonars read the same column")
    return dict(sorted(columns.items()))


def _sentinels(doc: YamlDocument, data: dict, name: str) -> tuple:
    values = data.get(name, [])
    if not isinstance(values, list):
        values = [values]
    out = []
    for i, v in enumerate(values):
        if isinstance(v, str):
            out.append(v.strip().lower())
        elif isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isnan(v):
            out.append(float(v))
        else:
            raise doc.error(("ranges", name, i), f"must be a number or a text such as '' or '-' (got {v!r})")
    return tuple(out)


def _unit(doc: YamlDocument, key, units: dict, name: str, choices: dict) -> float:
    unit = _required(doc, key, units, name)
    if unit not in choices:
        raise doc.error(key + (name,), f"must be one of {', '.join(choices)} (got {unit!r})")
    return choices[unit]
