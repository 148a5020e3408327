"""Import Player/Stage text logfiles (the ``writelog`` driver's, Player 2.x and 3.x) as sonar logs.

Player's data-logging tutorial: messages are newline-separated, a line starting with ``#``
is a comment (``## Player version 3.0.2`` and the format notes are such lines), and every
message starts ``time host robot interface index type subtype`` (time in seconds, type 1
data, 4 a reply to a request), followed by the payload. The payloads read here, per the
writelog format pages:

- ``position2d`` 1:1 (DATA_STATE): ``px py pa vx vy va stall`` (m, m, rad, ...): odometry;
- ``sonar`` 1:1 (DATA_RANGES): ``count range...`` (m); 1:2 (DATA_GEOM) and 4:1
  (REQ_GET_GEOM): ``count (x y yaw)...`` (m, m, rad), the transducers on the robot;
- ``ranger`` 1:1 (DATA_RANGE) and 1:2 (DATA_RANGESTAMPED, whose ranges come first):
  ``count range...``; 4:1 (REQ_GET_GEOM): the device's pose ``px py pz roll pitch yaw``,
  its size ``sw sl sh``, ``count`` element poses of six numbers each (in the device's
  frame), then ``count`` element sizes of three; 4:5 (REQ_GET_CONFIG): ``min_angle
  max_angle angular_res min_range max_range range_res frequency``, whose ``max_range`` is
  the log's maximum range.

Range i of a message is sonar i. The transducers' mounts come from the log's geometry
(the first geometry message) when it has one, else from a robot profile. Other interfaces
and message types are skipped (and counted). Every value is checked; a problem is one
error naming the file and the line.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError
from ..logs import new_header
from ..se2 import compose, wrap_deg
from .poses import log_rows, poses_at, start_odometry, to_start_frame

DATA, REPLY = 1, 4
SONARS = ("sonar", "ranger")
MAX_POSE_M = 1.0e9  # as the table import: beyond, float64 no longer holds the log's 0.1 mm
MAX_LOG_BYTES = 2 * 1024 ** 3


class PlayerImportWarning(UserWarning):
    """Something the import dropped or skipped; the command prints it as one ``warning:`` line."""


@dataclass
class _Device:
    """What the log holds of one device (``interface:index``)."""

    name: str
    times: list = field(default_factory=list)
    rows: list = field(default_factory=list)  # odometry (x, y, th) or the ranges of one message
    lines: list = field(default_factory=list)
    mounts: list | None = None  # [x_mm, y_mm, heading_deg] per element, from the log's geometry
    geometry_line: int | None = None
    max_range_m: float | None = None


class _Line:
    """One message: its tokens, and checked readers of its fields that name the file and line."""

    def __init__(self, path: Path, number: int, tokens: list[str]):
        self.path, self.number, self.tokens = path, number, tokens

    def error(self, reason: str) -> InputError:
        return InputError(self.path, reason, self.number)

    def number_at(self, i: int, what: str) -> float:
        if i >= len(self.tokens):
            raise self.error(f"the message ends before its {what} (field {i + 1}; it has {len(self.tokens)})")
        try:
            value = float(self.tokens[i])
        except ValueError:
            raise self.error(f"{what}: {self.tokens[i][:40]!r} is not a number") from None
        if not math.isfinite(value):
            raise self.error(f"{what}: {self.tokens[i]} is not a finite number")
        return value

    def count_at(self, i: int, what: str) -> int:
        value = self.number_at(i, what)
        if value < 0 or value != int(value):
            raise self.error(f"{what}: {self.tokens[i]} is not a count")
        return int(value)

    def numbers(self, start: int, n: int, what: str) -> list[float]:
        return [self.number_at(i, what) for i in range(start, start + n)]

    def ends_at(self, i: int, what: str) -> None:
        if len(self.tokens) != i:
            raise self.error(f"{what}: expected {i - 7} payload fields, found {len(self.tokens) - 7}")


def read_player_log(path: Path) -> tuple[dict[str, _Device], str | None, dict[str, int]]:
    """The log's devices by ``interface:index``, its Player version and the skipped messages' counts."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "no such Player logfile" if not path.exists() else "not a regular file")
    if path.stat().st_size > MAX_LOG_BYTES:
        raise InputError(path, f"larger than {MAX_LOG_BYTES // 1024 ** 3} GiB: not a Player logfile")
    devices: dict[str, _Device] = {}
    robots: dict[str, tuple] = {}
    version, skipped = None, {}
    with open(path, encoding="utf-8", errors="replace") as lines:
        for number, text in enumerate(lines, start=1):
            tokens = text.split()
            if not tokens:
                continue
            if tokens[0].startswith("#"):
                if tokens[:3] == ["##", "Player", "version"] and len(tokens) > 3:
                    version = tokens[3]
                continue
            line = _Line(path, number, tokens)
            if len(tokens) < 7:
                raise line.error("expected 'time host robot interface index type subtype' and a payload "
                                 f"(Player's logfile format), found {len(tokens)} fields")
            t = line.number_at(0, "time")
            host_robot = (tokens[1], tokens[2])
            kind = (line.count_at(5, "type"), line.count_at(6, "subtype"))
            name = f"{tokens[3]}:{line.count_at(4, 'index')}"
            if tokens[3] not in ("position2d", *SONARS):
                skipped[tokens[3]] = skipped.get(tokens[3], 0) + 1
                continue
            if robots.setdefault(name, host_robot) != host_robot:
                raise line.error(f"a second {name} (host {tokens[1]}, robot {tokens[2]}; the first is host "
                                 f"{robots[name][0]}, robot {robots[name][1]}): import one robot's log at a time")
            device = devices.setdefault(name, _Device(name))
            if not _parse(line, tokens[3], kind, t, device):
                key = f"{name} {kind[0]}:{kind[1]}"
                skipped[key] = skipped.get(key, 0) + 1
    return devices, version, skipped


def _parse(line: _Line, interface: str, kind: tuple[int, int], t: float, device: _Device) -> bool:
    """Read one message into its device; False for a message type this import does not use."""
    if interface == "position2d":
        if kind != (DATA, 1):
            return False
        x, y, th = line.numbers(7, 3, "px, py, pa")
        line.number_at(13, "stall")  # the whole state is there: a torn line is no pose
        if max(abs(x), abs(y)) > MAX_POSE_M:
            raise line.error(f"odometry ({x:g}, {y:g}) m is beyond the {MAX_POSE_M:g} m a pose may be")
        device.times.append(t)
        device.rows.append((x, y, th))
        device.lines.append(line.number)
        return True
    if kind == (DATA, 1) or interface == "ranger" and kind == (DATA, 2):  # sonar 1:2 is geometry
        n = line.count_at(7, "range count")
        ranges = line.numbers(8, n, "range")
        if interface == "sonar" or kind == (DATA, 1):
            line.ends_at(8 + n, f"{n} ranges")
        bad = [r for r in ranges if r < 0]
        if bad:
            raise line.error(f"range {bad[0]:g} m is negative")
        device.times.append(t)
        device.rows.append(ranges)
        device.lines.append(line.number)
        return True
    if interface == "sonar" and kind in ((DATA, 2), (REPLY, 1)):
        n = line.count_at(7, "pose count")
        line.ends_at(8 + 3 * n, f"{n} sonar poses of x, y, yaw")
        poses = [line.numbers(8 + 3 * k, 3, "sonar pose") for k in range(n)]
        _set_mounts(line, device, [(x, y, math.degrees(yaw)) for x, y, yaw in poses])
        return True
    if interface == "ranger" and kind == (REPLY, 1):
        px, py, _, _, _, pyaw = line.numbers(7, 6, "device pose")
        n = line.count_at(16, "element pose count")
        elements = [line.numbers(17 + 6 * k, 6, "element pose") for k in range(n)]
        sizes = line.count_at(17 + 6 * n, "element size count")
        line.ends_at(18 + 6 * n + 3 * sizes, f"{n} element poses and {sizes} sizes")
        device_pose = (px, py, math.degrees(pyaw))
        _set_mounts(line, device, [compose(device_pose, (e[0], e[1], math.degrees(e[5]))) for e in elements])
        return True
    if interface == "ranger" and kind == (REPLY, 5):
        max_range = line.number_at(11, "max_range")
        line.ends_at(14, "the ranger's config")
        if max_range <= 0:
            raise line.error(f"max_range {max_range:g} m: must be > 0")
        if device.max_range_m is None:
            device.max_range_m = max_range
        return True
    return False


def _set_mounts(line: _Line, device: _Device, poses: list[tuple[float, float, float]]) -> None:
    """The first geometry message, poses ``(x_m, y_m, th_deg)``, sets the mounts (writelog logs it
    at the start; a driver that publishes it as data may repeat it)."""
    if device.mounts is not None or not poses:
        return
    device.mounts = [[round(x * 1000.0, 1), round(y * 1000.0, 1), round(wrap_deg(th), 3)] for x, y, th in poses]
    device.geometry_line = line.number


def _choose(path: Path, devices: dict[str, _Device], wanted: str | None, kinds: tuple[str, ...],
            option: str, what: str) -> _Device:
    """The device named ``wanted`` (``interface:index``), else the only one of ``kinds`` with messages."""
    found = [d for d in devices.values() if d.name.split(":")[0] in kinds and d.rows]
    if wanted is not None:
        for d in found:
            if d.name == wanted:
                return d
        raise InputError(path, f"no {what} messages from {wanted} (found: {_names(found)}); choose with {option}")
    if not found:
        raise InputError(path, f"no {what} messages ({' or '.join(kinds)} data) in the log")
    if len(found) > 1:
        raise InputError(path, f"several {what} devices ({_names(found)}): choose one with {option}")
    return found[0]


def _names(devices) -> str:
    return ", ".join(d.name for d in devices) or "none"


def _warn(message: str) -> None:
    warnings.warn(message, PlayerImportWarning, stacklevel=3)


def import_player(path: str | Path, robot, position: str | None = None, sonar: str | None = None,
                  pose_lookup: str = "interpolate") -> tuple[dict, pd.DataFrame]:
    """A Player logfile's odometry and sonar (or ranger) ranges as a sonar log's header and rows.

    ``robot`` (a ``RobotProfile``) gives the mounts when the log has no geometry, and the
    maximum range unless a ranger's config gives it; ``position`` and ``sonar`` name the
    devices (``position2d:0``, ``sonar:0``, ``ranger:1``) when the log has several.
    """
    path = Path(path)
    devices, version, skipped = read_player_log(path)
    odometry = _choose(path, devices, position, ("position2d",), "--position", "odometry")
    ranges = _choose(path, devices, sonar, SONARS, "--sonar", "sonar")
    t_pose = np.asarray(odometry.times)
    back = np.flatnonzero(np.diff(t_pose) < 0)
    if len(back):
        raise InputError(path, f"{odometry.name} time {t_pose[back[0] + 1]:.6f} s goes back from "
                         f"{t_pose[back[0]]:.6f} s (line {odometry.lines[back[0]]})", odometry.lines[back[0] + 1])
    poses = np.asarray(odometry.rows, dtype=float)

    mounts = ranges.mounts if ranges.mounts is not None else [list(m) for m in robot.sonars]
    widest = max(len(r) for r in ranges.rows)
    if widest > len(mounts):
        k = next(i for i, r in enumerate(ranges.rows) if len(r) == widest)
        source = f"the log's geometry (line {ranges.geometry_line})" if ranges.mounts is not None \
            else f"robot profile {robot.name!r}"
        raise InputError(path, f"{ranges.name}: a message of {widest} ranges, but {source} has {len(mounts)} "
                         "sonars" + ("" if ranges.mounts is not None else ": give the right one with --robot"),
                         ranges.lines[k])
    max_range_mm = (ranges.max_range_m * 1000.0 if ranges.max_range_m is not None else float(robot.max_range_mm))

    t = np.repeat(np.asarray(ranges.times, dtype=float), [len(r) for r in ranges.rows])
    sonar_numbers = np.concatenate([np.arange(len(r)) for r in ranges.rows]).astype(np.int64)
    range_mm = np.concatenate([np.asarray(r, dtype=float) for r in ranges.rows]) * 1000.0
    order = np.argsort(t, kind="stable")
    t, sonar_numbers, range_mm = t[order], sonar_numbers[order], range_mm[order]
    outside = (t < t_pose[0]) | (t > t_pose[-1])
    if outside.all():
        raise InputError(path, f"no {ranges.name} reading lies within the odometry's time "
                         f"({t_pose[0]:.3f}..{t_pose[-1]:.3f} s)")
    if outside.any():
        _warn(f"{path}: dropped {int(outside.sum())} reading(s) from before the first or after the last "
              f"{odometry.name} pose")
    t, sonar_numbers, range_mm = t[~outside], sonar_numbers[~outside], range_mm[~outside]
    for name, count in skipped.items():
        _warn(f"{path}: skipped {count} {name} message(s)")

    at = poses_at(t_pose, poses, t, pose_lookup)
    frame = log_rows(t - t_pose[0], to_start_frame(at, poses[0]), sonar_numbers, range_mm, max_range_mm)
    profile = robot.model_copy(update={"sonars": tuple(tuple(m) for m in mounts)})
    header = new_header(
        profile, "player", used_sonars=sorted(set(int(s) for s in sonar_numbers)), max_range_mm=max_range_mm,
        logfile=str(path), player_version=version, position_device=odometry.name, sonar_device=ranges.name,
        mounts_from=(f"log line {ranges.geometry_line}" if ranges.mounts is not None else f"robot {robot.name}"),
        pose_lookup=pose_lookup,
        start_odometry=start_odometry(poses[0]),
    )
    return header, frame
