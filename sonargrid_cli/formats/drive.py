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

from ..errors import InputError
from ..geometry.grid import MAX_COORDINATE_M
from ..se2 import check_pose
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


_SEGMENT_KEYS = (
    ({"forward_mm", "speed_mm_s"}, set(), "forward"),
    ({"turn_deg", "rate_deg_s"}, set(), "turn"),
    ({"v_mm_s", "w_deg_s", "duration_s"}, set(), "velocity"),
    ({"pause_s"}, set(), "pause"),
    ({"goto"}, {"speed_mm_s", "rate_deg_s"}, "goto"),
)


def _value(value, key, doc: YamlDocument, positive=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise doc.error(key, f"expected a number, got {value!r}")
    if positive and value <= 0:
        raise doc.error(key, "must be > 0")
    return float(value)


def _num(seg, name, key, doc: YamlDocument, positive=False) -> float:
    return _value(seg[name], key + (name,), doc, positive)


def _kind(seg, key, doc: YamlDocument) -> str:
    if not isinstance(seg, dict):
        raise doc.error(key, "expected a mapping")
    for required, optional, kind in _SEGMENT_KEYS:
        if required <= set(seg) <= required | optional:
            return kind
    shapes = "; ".join("{" + ", ".join(sorted(r) + [f"[{o}]" for o in sorted(opt)]) + "}"
                       for r, opt, _ in _SEGMENT_KEYS)
    raise doc.error(key, f"unknown segment {sorted(seg)} (one of: {shapes})")


def _goto(seg, key, doc: YamlDocument, pose) -> list[VelocityCommand]:
    """Turn toward ``seg['goto']`` from ``pose`` (x_m, y_m, th_rad), then drive to it."""
    target = seg["goto"]
    if not isinstance(target, list) or len(target) != 2:
        raise doc.error(key + ("goto",), f"expected [x, y] in metres, got {target!r}")
    gx, gy = (_value(v, key + ("goto", j), doc) for j, v in enumerate(target))
    speed = _num(seg, "speed_mm_s", key, doc, positive=True) if "speed_mm_s" in seg else GOTO_SPEED_MM_S
    rate = _num(seg, "rate_deg_s", key, doc, positive=True) if "rate_deg_s" in seg else GOTO_RATE_DEG_S
    dx, dy = gx - pose[0], gy - pose[1]
    dist = math.hypot(dx, dy)
    out = []
    if dist > _NO_MOTION:
        turn = math.remainder(math.atan2(dy, dx) - pose[2], 2 * math.pi)
        if abs(turn) > _NO_MOTION:
            out.append(VelocityCommand(0.0, math.copysign(rate, turn), math.degrees(abs(turn)) / rate))
        out.append(VelocityCommand(speed, 0.0, dist * 1000 / speed))
    return out


def _segment(seg, kind, key, doc: YamlDocument, pose) -> list[VelocityCommand]:
    if kind == "goto":
        return _goto(seg, key, doc, pose)
    if kind == "forward":
        dist = _num(seg, "forward_mm", key, doc)
        speed = _num(seg, "speed_mm_s", key, doc, positive=True)
        return [VelocityCommand(math.copysign(speed, dist), 0.0, abs(dist) / speed)]
    if kind == "turn":
        angle = _num(seg, "turn_deg", key, doc)
        rate = _num(seg, "rate_deg_s", key, doc, positive=True)
        return [VelocityCommand(0.0, math.copysign(rate, angle), abs(angle) / rate)]
    if kind == "velocity":
        return [VelocityCommand(_num(seg, "v_mm_s", key, doc), _num(seg, "w_deg_s", key, doc),
                                _num(seg, "duration_s", key, doc, positive=True))]
    return [VelocityCommand(0.0, 0.0, _num(seg, "pause_s", key, doc, positive=True))]


def drive_from_dict(doc, path: str | Path | None = None) -> Drive:
    """Validate a parsed drive (a :class:`YamlDocument` or plain data).

    Errors are ``FILE:LINE: key.path: reason`` (the line when ``doc`` is a YamlDocument).
    """
    if not isinstance(doc, YamlDocument):
        doc = YamlDocument(path, doc)
    path, data = doc.path, doc.data
    if not isinstance(data, dict):
        raise doc.error((), "a drive file must be a YAML mapping")
    allowed = {"name", "start_pose", "repeat", "segments"}
    unknown = sorted(set(data) - allowed, key=str)
    if unknown:
        raise doc.error((unknown[0],), f"unknown drive key (known: {', '.join(sorted(allowed))})")
    try:
        pose = check_pose(data.get("start_pose", [0.0, 0.0, 0.0]))
    except ValueError as exc:
        raise doc.error(("start_pose",), str(exc)) from None
    repeat = data.get("repeat", 1)
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise doc.error(("repeat",), f"expected a whole number >= 1, got {repeat!r}")
    segments = data.get("segments")
    if not isinstance(segments, list) or not segments:
        raise doc.error(("segments",), "expected a non-empty list")
    if repeat * len(segments) > MAX_DRIVE_SEGMENTS:
        raise doc.error(("repeat",), f"{repeat} x {len(segments)} segments is more than {MAX_DRIVE_SEGMENTS:,} "
                        "segments to drive")
    kinds = [_kind(s, ("segments", i), doc) for i, s in enumerate(segments)]
    commands: list[VelocityCommand] = []
    segment_of: list[int] = []
    ideal = (pose[0], pose[1], math.radians(pose[2]))
    total_s = 0.0
    for n in range(repeat):
        for i, (seg, kind) in enumerate(zip(segments, kinds)):
            for c in _segment(seg, kind, ("segments", i), doc, ideal):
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
        name=str(data.get("name", Path(path).stem if path else "drive")),
        path=None if path is None else str(path),
        segment_of=tuple(segment_of),
        doc=doc,
    )


def load_drive(path: str | Path) -> Drive:
    """Read and validate a drive YAML file."""
    return drive_from_dict(load_yaml(path, "drive"))
