"""The YAML spec of ``sonargrid import table``: which files, columns, units and sentinels.

Every key is checked here, with its line, before any data file is read. See
``configs/imports/table-example.yaml`` for a commented example.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BeforeValidator, Field, PrivateAttr, ValidationInfo, model_validator

from ..errors import InputError
from ..logs import RobotProfile, load_robot
from ..logs.robots import Mount
from ..validation import Positive, Schema, fail, validate
from ..yamlfile import load_yaml
from .poses import POSE_LOOKUPS

TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}  # -> seconds
LENGTH_UNITS = {"mm": 1.0, "cm": 10.0, "m": 1000.0}  # -> millimetres
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0, "tenths_deg": math.pi / 1800.0}  # -> radians
DELIMITERS = {",": ",", ";": ";", "tab": "\t", "whitespace": r"\s+"}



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


def _one_of(choices: dict):
    """A key of ``choices``, given as its value (a unit as its scale, a delimiter as a pandas ``sep``)."""
    def check(value):
        if not isinstance(value, str) or value not in choices:
            raise fail(f"must be one of {', '.join(map(repr, choices) if choices is DELIMITERS else choices)} "
                       f"(got {value!r})")
        return choices[value]
    return BeforeValidator(check)


def _data_file(name, info: ValidationInfo) -> Path:
    if not isinstance(name, str) or not name:
        raise fail(f"must be a file name (got {name!r})")
    if not (info.context["base"] / name).is_file():
        raise fail(f"{info.context['base'] / name}: no such file")
    return info.context["base"] / name


def _comment(value):
    if not isinstance(value, str) or len(value) != 1:
        raise fail(f"must be one character, e.g. '#' (got {value!r})")
    return value


def _column(value):
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise fail(f"must be a column name or a 0-based column number (got {value!r})")
    if isinstance(value, int) and value < 0:
        raise fail(f"a column number must be >= 0 (got {value})")
    return value


def _sonars(value):
    if not isinstance(value, (list, dict)):
        raise fail("must be a list (sonar i in the i-th column) or a mapping sonar -> column")
    return dict(enumerate(value)) if isinstance(value, list) else value


def _sentinels(values) -> tuple:
    out = []
    for i, v in enumerate(values if isinstance(values, list) else [values]):
        if isinstance(v, str):
            out.append(v.strip().lower())
        elif isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isnan(v):
            out.append(float(v))
        else:
            raise fail(f"must be a number or a text such as '' or '-' (got {v!r})", i)
    return tuple(out)


Column = Annotated[str | int, BeforeValidator(_column)]
Text = Annotated[str, Field(min_length=1)]


class TableFile(Schema):
    """One delimited text file: where it is (its ``file:``) and how to split it."""

    path: Annotated[Path, BeforeValidator(_data_file)] = Field(alias="file")
    delimiter: Annotated[str, _one_of(DELIMITERS)] = DELIMITERS[","]  # a pandas ``sep``
    header: bool = True
    comment: Annotated[str, BeforeValidator(_comment)] | None = None

    @model_validator(mode="after")
    def _numbered_without_header(self):
        columns = self.columns.model_dump()
        for key, column in [((k,), c) for k, c in columns.items() if k != "sonars"] + \
                [(("sonars", n), c) for n, c in columns.get("sonars", {}).items()]:
            if isinstance(column, str) and not self.header:
                raise fail(f"names column {column!r}, but the file has no header line (header: false): "
                           "give a 0-based column number", "columns", *key)
        return self


class PoseColumns(Schema):
    t: Column
    x: Column
    y: Column
    th: Column


class PoseUnits(Schema):
    t: Annotated[float, _one_of(TIME_UNITS)]
    xy: Annotated[float, _one_of(LENGTH_UNITS)]
    th: Annotated[float, _one_of(ANGLE_UNITS)]


class Poses(TableFile):
    columns: PoseColumns
    units: PoseUnits


class RangeColumns(Schema):
    t: Column
    sonars: Annotated[dict[int, Column], BeforeValidator(_sonars), Field(min_length=1)]

    @model_validator(mode="after")
    def _distinct(self):
        if len(set(self.sonars.values())) != len(self.sonars):
            raise fail("two sonars read the same column", "sonars")
        return self


class RangeUnits(Schema):
    t: Annotated[float, _one_of(TIME_UNITS)]
    range: Annotated[float, _one_of(LENGTH_UNITS)]


class Ranges(TableFile):
    columns: RangeColumns
    units: RangeUnits
    no_echo: Annotated[tuple, BeforeValidator(_sentinels)] = ()
    no_reading: Annotated[tuple, BeforeValidator(_sentinels)] = ()

    @model_validator(mode="after")
    def _apart(self):
        both = set(map(repr, self.no_echo)) & set(map(repr, self.no_reading))
        if both:
            raise fail(f"{sorted(both)[0]} is also in no_echo", "no_reading")
        return self


class SpecSchema(Schema):
    robot: Text | None = None
    sonars: Annotated[list[Mount], Field(min_length=1)] | None = None
    robot_name: Text | None = None
    max_range_mm: Positive | None = None
    pose_lookup: Literal[POSE_LOOKUPS] = "interpolate"
    poses: Poses
    ranges: Ranges
    _robot: RobotProfile = PrivateAttr()

    @model_validator(mode="after")
    def _the_robot(self, info: ValidationInfo):
        if (self.robot is None) == (self.sonars is None):
            raise fail("give either 'robot' (a robot profile) or 'sonars' (the mounts), not both or neither")
        if self.robot is not None:
            if self.robot_name is not None:
                raise fail("only with 'sonars' (the profile names the robot)", "robot_name")
            try:
                self._robot = load_robot(info.context["base"] / self.robot if Path(self.robot).suffix else self.robot)
            except InputError as exc:
                if exc.path is not None:
                    raise
                raise fail(exc.reason, "robot") from None
            if self.max_range_mm is not None:
                self._robot = self._robot.model_copy(update={"max_range_mm": self.max_range_mm})
        elif self.max_range_mm is None:
            raise fail("with 'sonars', give 'max_range_mm' too", "sonars")
        else:
            self._robot = RobotProfile(name=self.robot_name or "table", sonars=tuple(self.sonars),
                                       used_sonars=tuple(range(len(self.sonars))), max_range_mm=self.max_range_mm)
        n = len(self._robot.sonars)
        for number in self.ranges.columns.sonars:
            if not 0 <= number < n:
                raise fail(f"sonar {number!r} is not on the robot (it has sonars 0-{n - 1})",
                           "ranges", "columns", "sonars", number)
        return self


def load_table_spec(path: str | Path) -> TableSpec:
    """Read and check an import spec; errors are one line with the spec's file and line."""
    base = Path(path).parent
    spec = validate(SpecSchema, load_yaml(path, "import spec"), base=base)
    poses, ranges = spec.poses, spec.ranges
    return TableSpec(Path(path), spec._robot, spec.pose_lookup, poses, poses.columns.model_dump(),
                     (poses.units.t, poses.units.xy, poses.units.th), ranges, ranges.columns.t,
                     dict(sorted(ranges.columns.sonars.items())), (ranges.units.t, ranges.units.range),
                     ranges.no_echo, ranges.no_reading,
                     base / spec.robot if spec.robot is not None and Path(spec.robot).suffix else None)
