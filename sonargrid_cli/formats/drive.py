"""Drive patterns: a timed sequence of (v, w) velocity commands from a start pose.

A drive file is YAML::

    name: uturn
    start_pose: [1.0, 2.0, 0.0]     # x_m, y_m, th_deg of the robot in the world
    repeat: 6                       # the segment list is driven this many times
    segments:
      - {forward_mm: 4000, speed_mm_s: 200}          # straight (negative: backwards)
      - {turn_deg: 180, rate_deg_s: 36}              # in place, + is CCW
      - {v_mm_s: 100, w_deg_s: 30, duration_s: 6}    # a raw velocity command
      - {pause_s: 1.0}
      - {goto: [3.0, 1.5]}                           # a waypoint in the world, metres
      - {goto: [1.0, 2.0], speed_mm_s: 150, rate_deg_s: 30}

A ``goto`` turns in place toward the point (the shorter way, at ``rate_deg_s``,
default 36) and then drives straight to it (at ``speed_mm_s``, default 200), planned
from the ideal pose the segments before it reach. Every segment becomes velocity
commands, so the same file can drive a real robot with VEL / RVEL commands
(``sonargrid record --drive``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, ClassVar, Union

from pydantic import BeforeValidator, Discriminator, Field, Tag, model_validator

from ..errors import InputError
from ..geometry.grid import MAX_COORDINATE_M
from ..se2 import check_pose
from ..validation import Positive, Schema, fail, numbers, validate
from ..yamlfile import YamlDocument, load_yaml
from .path import advance

GOTO_SPEED_MM_S = 200.0  # default speed of a goto: the paper's 200 mm/s
GOTO_RATE_DEG_S = 36.0  # default turn rate of a goto: the U-turns' 36 deg/s
_NO_MOTION = 1e-9  # turns (rad) and distances (m) below this are dropped from a goto
#: The longest drive, seconds (12 times the bundled ~5-minute drives; 90,000 firings at 40 ms):
#: a longer one is refused before anything is simulated or sent to a robot.
MAX_DRIVE_S = 3600.0
#: The most segments a drive may have once its ``repeat`` is unrolled.
MAX_DRIVE_SEGMENTS = 100_000


@dataclass(frozen=True)
class VelocityCommand:
    """Hold translational ``v_mm_s`` and rotational ``w_deg_s`` (CCW) for ``duration_s``."""

    v_mm_s: float
    w_deg_s: float
    duration_s: float


@dataclass(frozen=True)
class Drive:
    commands: tuple[VelocityCommand, ...]  # the whole drive, repeats unrolled
    start_pose: tuple[float, float, float]  # x_m, y_m, th_deg in the world
    name: str = "drive"
    path: str | None = None
    segment_of: tuple[int, ...] = field(default=(), compare=False)  # file segment of each command
    doc: YamlDocument | None = field(default=None, compare=False, repr=False)

    @property
    def duration_s(self) -> float:
        return sum(c.duration_s for c in self.commands)

    def error(self, key: tuple, reason: str) -> InputError:
        """An error at ``key`` of the drive file (``FILE:LINE: key: reason``)."""
        return (self.doc or YamlDocument(self.path, None)).error(key, reason)


class Forward(Schema):
    forward_mm: float  # negative: backwards
    speed_mm_s: Positive

    def commands(self, pose) -> list[VelocityCommand]:
        speed = math.copysign(self.speed_mm_s, self.forward_mm)
        return [VelocityCommand(speed, 0.0, abs(self.forward_mm) / self.speed_mm_s)]


class Turn(Schema):
    turn_deg: float  # + is CCW
    rate_deg_s: Positive

    def commands(self, pose) -> list[VelocityCommand]:
        return [VelocityCommand(0.0, math.copysign(self.rate_deg_s, self.turn_deg), abs(self.turn_deg) / self.rate_deg_s)]


class Velocity(Schema):
    v_mm_s: float
    w_deg_s: float
    duration_s: Positive

    def commands(self, pose) -> list[VelocityCommand]:
        return [VelocityCommand(self.v_mm_s, self.w_deg_s, self.duration_s)]


class Pause(Schema):
    pause_s: Positive

    def commands(self, pose) -> list[VelocityCommand]:
        return [VelocityCommand(0.0, 0.0, self.pause_s)]


class Goto(Schema):
    goto: numbers(2, "[x, y] in metres")
    speed_mm_s: Positive = GOTO_SPEED_MM_S
    rate_deg_s: Positive = GOTO_RATE_DEG_S

    def commands(self, pose) -> list[VelocityCommand]:
        """Turn toward the goal from ``pose`` (x_m, y_m, th_rad), then drive to it."""
        dx, dy = self.goto[0] - pose[0], self.goto[1] - pose[1]
        dist = math.hypot(dx, dy)
        out = []
        if dist > _NO_MOTION:
            turn = math.remainder(math.atan2(dy, dx) - pose[2], 2 * math.pi)
            if abs(turn) > _NO_MOTION:
                out.append(VelocityCommand(0.0, math.copysign(self.rate_deg_s, turn),
                                           math.degrees(abs(turn)) / self.rate_deg_s))
            out.append(VelocityCommand(self.speed_mm_s, 0.0, dist * 1000 / self.speed_mm_s))
        return out


SEGMENTS = {shape: ({k for k, f in shape.model_fields.items() if f.is_required()}, set(shape.model_fields))
            for shape in (Forward, Turn, Velocity, Pause, Goto)}  # segment kind -> (required keys, all keys)


def _kind(seg) -> str | None:
    """The name of the segment kind whose keys ``seg`` has (the union's tag: no key of a file)."""
    return next((shape.__name__ for shape, (required, keys) in SEGMENTS.items()
                 if isinstance(seg, dict) and required <= set(seg) <= keys), None)


Segment = Annotated[Union[tuple(Annotated[shape, Tag(shape.__name__)] for shape in SEGMENTS)], Discriminator(
    _kind, custom_error_type="unknown_segment", custom_error_message="unknown segment, not one of: " + "; ".join(
        "{" + ", ".join(sorted(r) + [f"[{o}]" for o in sorted(keys - r)]) + "}" for r, keys in SEGMENTS.values()))]


class DriveSchema(Schema):
    what: ClassVar[str] = "drive"
    name: Any = None
    start_pose: Annotated[tuple[float, float, float], BeforeValidator(check_pose)] = (0.0, 0.0, 0.0)
    repeat: Annotated[int, Field(ge=1)] = 1
    segments: Annotated[list[Segment], Field(min_length=1)]

    @model_validator(mode="after")
    def _not_too_many(self):
        if self.repeat * len(self.segments) > MAX_DRIVE_SEGMENTS:
            raise fail(f"{self.repeat} x {len(self.segments)} segments is more than {MAX_DRIVE_SEGMENTS:,} "
                       "segments to drive", "repeat")
        return self


def drive_from_dict(doc, path: str | Path | None = None) -> Drive:
    """Validate a parsed drive (a :class:`YamlDocument` or plain data).

    Errors are ``FILE:LINE: key.path: reason`` (the line when ``doc`` is a YamlDocument).
    """
    if not isinstance(doc, YamlDocument):
        doc = YamlDocument(path, doc)
    path, drive = doc.path, validate(DriveSchema, doc)
    pose, repeat = drive.start_pose, drive.repeat
    commands: list[VelocityCommand] = []
    segment_of: list[int] = []
    ideal = (pose[0], pose[1], math.radians(pose[2]))
    total_s = 0.0
    for n in range(repeat):
        for i, seg in enumerate(drive.segments):
            kind = type(seg).__name__.lower()
            for c in seg.commands(ideal):
                total_s += c.duration_s
                where = f" (repeat {n + 1} of {repeat})" if repeat > 1 else ""
                if total_s > MAX_DRIVE_S:
                    raise doc.error(("segments", i), f"the drive would last {total_s:.4g} s by this {kind} "
                                    f"segment{where}: more than {MAX_DRIVE_S:g} s, the longest drive")
                commands.append(c)
                segment_of.append(i)
                ideal = advance(ideal, c.v_mm_s / 1000, math.radians(c.w_deg_s), c.duration_s)
                if max(abs(ideal[0]), abs(ideal[1])) > MAX_COORDINATE_M:
                    raise doc.error(("segments", i), f"this {kind} segment{where} drives the robot beyond "
                                    f"{MAX_COORDINATE_M:g} m of the origin")
    if not commands:
        raise doc.error(("segments",), "the robot never moves: every goto is to where it already is")
    return Drive(
        commands=tuple(commands),
        start_pose=pose,
        name=str(drive.name if drive.name is not None else Path(path).stem if path else "drive"),
        path=None if path is None else str(path),
        segment_of=tuple(segment_of),
        doc=doc,
    )


def load_drive(path: str | Path) -> Drive:
    """Read and validate a drive YAML file."""
    return drive_from_dict(load_yaml(path, "drive"))
