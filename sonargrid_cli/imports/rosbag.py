"""Import RosAria recordings (ROS 1 and ROS 2 bags) as sonar logs, without a ROS install.

RosAria publishes the odometry on ``/RosAria/pose`` (``nav_msgs/Odometry``) and, on
every robot cycle, the latest reading of every transducer on ``/RosAria/sonar``
(``sensor_msgs/PointCloud``: echo end points in the robot frame, metres; point ``i``
is transducer ``i``). A range is the distance from the transducer's mount to its end
point. Other drivers publish one ``sensor_msgs/Range`` topic per transducer; these
are read too, numbered by the trailing number of their frame id or topic name.

Each reading gets the odometry at its time stamp (linearly interpolated, or the
nearest earlier pose), expressed in the robot's start frame: the first pose is the
origin, as in recorded and simulated logs.
"""

from __future__ import annotations

import fnmatch
import math
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError, ParameterError
from ..logs import RobotProfile, new_header
from .poses import POSE_LOOKUPS, log_rows, poses_at, start_odometry, to_start_frame

DEFAULT_POSE_TOPIC = "/RosAria/pose"
DEFAULT_SONAR_TOPIC = "/RosAria/sonar"

ODOMETRY = "nav_msgs/msg/Odometry"
POINT_CLOUD = "sensor_msgs/msg/PointCloud"
RANGE = "sensor_msgs/msg/Range"

#: A recovered range this close to the maximum (float32 end points, rounding) is a max-range reading.
MAX_RANGE_TOLERANCE_MM = 1.0

#: An end point this close to the sensor frame's origin is no reading (RosAria's absent transducers).
ORIGIN_TOLERANCE_MM = 1.0
#: Odometry beyond this (in its own frame) is refused: far beyond any robot, well inside float range.
MAX_ODOMETRY_M = 1.0e9

STAMP_SOURCES = ("header", "bag")

_TRAILING_NUMBER = re.compile(r"(\d+)\s*$")


class RosbagImportWarning(UserWarning):
    """Something in the bag was skipped or guessed; the import carried on."""


@dataclass(frozen=True)
class RosbagImportOptions:
    """What to read from a bag and how.

    Parameters
    ----------
    pose_topic : str
        ``nav_msgs/Odometry`` topic.
    sonar_topic : str
        ``sensor_msgs/PointCloud`` topic of echo end points (RosAria's).
    range_topics : tuple of str, optional
        ``sensor_msgs/Range`` topics (names or shell-style patterns such as
        ``/sonar/*``) to read instead of the point cloud. ``None``: the point cloud,
        or every ``Range`` topic when the bag has no ``sonar_topic``.
    sonar_map : dict of {str: int}
        Frame id or topic name -> sonar number, for ``Range`` topics whose names do
        not end in the number.
    stamps : {'header', 'bag'}
        Time of a message: its header stamp, or when the bag recorded it.
    pose_lookup : {'interpolate', 'previous', 'nearest'}
        Odometry at a reading's time: interpolated linearly, the nearest earlier
        pose, or the nearest in time.
    changed_only : bool
        Keep a transducer's reading only when its range differs from its previous
        one (RosAria repeats every transducer's latest reading in each cloud).
    """

    pose_topic: str = DEFAULT_POSE_TOPIC
    sonar_topic: str = DEFAULT_SONAR_TOPIC
    range_topics: tuple[str, ...] | None = None
    sonar_map: dict = field(default_factory=dict)
    stamps: str = "header"
    pose_lookup: str = "interpolate"
    changed_only: bool = False

    def __post_init__(self):
        if self.stamps not in STAMP_SOURCES:
            raise ParameterError(f"stamps must be one of {', '.join(STAMP_SOURCES)} (got {self.stamps!r})")
        if self.pose_lookup not in POSE_LOOKUPS:
            raise ParameterError(f"pose_lookup must be one of {', '.join(POSE_LOOKUPS)} "
                                 f"(got {self.pose_lookup!r})")
        if self.range_topics is not None:
            object.__setattr__(self, "range_topics", tuple(self.range_topics))
            if not self.range_topics:
                raise ParameterError("range_topics must name at least one topic (or be None)")
        for name, number in self.sonar_map.items():
            if isinstance(number, bool) or not isinstance(number, (int, np.integer)) or number < 0:
                raise ParameterError(f"sonar_map[{name!r}] must be a sonar number >= 0 (got {number!r})")


# ---------------------------------------------------------------------------- pure maths


def yaw_from_quaternion(x, y, z, w) -> np.ndarray:
    """Rotation about z (rad, counter-clockwise) of unit quaternions ``(x, y, z, w)``.

    Examples
    --------
    >>> float(yaw_from_quaternion(0.0, 0.0, np.sin(0.25), np.cos(0.25)))  # doctest: +ELLIPSIS
    0.5...
    """
    x, y, z, w = (np.asarray(v, dtype=float) for v in (x, y, z, w))
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def cloud_ranges_mm(points_m: np.ndarray, mounts_mm: np.ndarray, max_range_mm: float) -> np.ndarray:
    """Ranges (mm) of echo end points ``(n, 2+)`` (metres, robot frame) from their mounts ``(n, 2+)`` (mm).

    A range within :data:`MAX_RANGE_TOLERANCE_MM` of ``max_range_mm``, or beyond it,
    is ``max_range_mm`` exactly.
    """
    points_m = np.asarray(points_m, dtype=float)
    mounts_mm = np.asarray(mounts_mm, dtype=float)
    if points_m.ndim != 2 or mounts_mm.ndim != 2 or len(points_m) != len(mounts_mm):
        raise ValueError(f"points {points_m.shape} and mounts {mounts_mm.shape} must pair row by row")
    ranges = np.hypot(points_m[:, 0] * 1000.0 - mounts_mm[:, 0], points_m[:, 1] * 1000.0 - mounts_mm[:, 1])
    ranges[ranges >= max_range_mm - MAX_RANGE_TOLERANCE_MM] = max_range_mm
    return ranges


def range_message_mm(range_m: float, msg_max_range_m: float, max_range_mm: float) -> float | None:
    """A ``sensor_msgs/Range`` reading in mm: at or beyond the maximum (or +inf) is the maximum.

    Returns ``None`` for readings that carry no range (NaN, -inf: "too close", negative).
    """
    r = float(range_m)
    if math.isnan(r) or r < 0:
        return None
    if math.isinf(r) or (msg_max_range_m > 0 and r >= msg_max_range_m):
        return float(max_range_mm)
    mm = r * 1000.0
    if mm >= max_range_mm - MAX_RANGE_TOLERANCE_MM:
        return float(max_range_mm)
    return mm


def sonar_number(frame_id: str, topic: str, sonar_map: dict | None = None) -> int | None:
    """The sonar a ``Range`` topic belongs to: from ``sonar_map`` (by frame id, then topic),
    else the trailing number of the frame id (``sonar_3``), else of the topic (``/sonar/3``).

    Examples
    --------
    >>> sonar_number("sonar_3", "/range_front"), sonar_number("", "/sonar/12")
    (3, 12)
    """
    sonar_map = sonar_map or {}
    for key in (frame_id, frame_id.lstrip("/"), topic, topic.lstrip("/")):
        if key and key in sonar_map:
            return int(sonar_map[key])
    for name in (frame_id, topic):
        match = _TRAILING_NUMBER.search(name)
        if match:
            return int(match.group(1))
    return None


# ---------------------------------------------------------------------------- reading a bag


def _warn(message: str) -> None:
    warnings.warn(message, RosbagImportWarning, stacklevel=3)


def _open_reader(path: Path):
    from rosbags.highlevel import AnyReader
    from rosbags.highlevel.anyreader import AnyReaderError
    from rosbags.typesys import Stores, get_typestore

    store = Stores.ROS1_NOETIC if path.suffix == ".bag" else Stores.ROS2_HUMBLE
    kind = "ROS 1 bag" if path.suffix == ".bag" else "ROS 2 bag (a directory with metadata.yaml)"
    try:
        reader = AnyReader([path], default_typestore=get_typestore(store))
        reader.open()
    except (AnyReaderError, FileNotFoundError, NotADirectoryError, KeyError, ValueError) as exc:
        reason = str(exc).strip() or type(exc).__name__
        raise InputError(path, f"not a readable {kind}: {reason}") from None
    return reader


def _describe_topics(topics: dict) -> str:
    if not topics:
        return "the bag has no topics"
    listed = ", ".join(f"{name} ({info.msgtype})" for name, info in sorted(topics.items()))
    return f"the bag has: {listed}"


def _require_topic(path: Path, topics: dict, name: str, msgtype: str, what: str) -> None:
    if name not in topics:
        raise InputError(path, f"no {what} topic {name!r}; {_describe_topics(topics)}")
    if topics[name].msgtype != msgtype:
        raise InputError(path, f"topic {name!r} is {topics[name].msgtype}, not {msgtype}")


def _select_range_topics(path: Path, topics: dict, patterns) -> list[str]:
    selected: list[str] = []
    for pattern in patterns:
        matched = sorted(name for name in topics if fnmatch.fnmatchcase(name, pattern))
        if not matched:
            raise InputError(path, f"no Range topic matches {pattern!r}; {_describe_topics(topics)}")
        for name in matched:
            if topics[name].msgtype != RANGE:
                if any(ch in pattern for ch in "*?["):
                    continue  # a pattern may also match other topics
                raise InputError(path, f"topic {name!r} is {topics[name].msgtype}, not {RANGE}")
            if name not in selected:
                selected.append(name)
    if not selected:
        raise InputError(path, f"no {RANGE} topic matches {', '.join(patterns)}; {_describe_topics(topics)}")
    return selected


def _stamp_ns(msg) -> int:
    stamp = msg.header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def import_rosbag(bag: str | Path, robot: RobotProfile,
                  options: RosbagImportOptions | None = None) -> tuple[dict, pd.DataFrame]:
    """Read a RosAria bag into a sonar log's header and rows.

    Parameters
    ----------
    bag : str or Path
        A ROS 1 ``.bag`` file or a ROS 2 bag directory (or its storage file).
    robot : RobotProfile
        Gives the sonar mounts (to recover ranges from end points, and for the
        header) and the maximum range.
    options : RosbagImportOptions, optional

    Returns
    -------
    header : dict
        For :func:`sonargrid_cli.logs.write_log`.
    frame : DataFrame
        Columns ``t_s, x_mm, y_mm, th_deg, sonar, range_mm``, in time order.

    Raises
    ------
    InputError
        A missing or unreadable bag, missing topics (naming those the bag has), no
        odometry or no sonar readings; a value the log could not hold (non-finite
        odometry or cloud point, a zero quaternion), naming the topic and the
        message's number on it (counted from 1).

    Warns
    -----
    RosbagImportWarning
        Point clouds whose size differs from the robot's sonar count (once), cloud
        points at the sensor frame's origin (no reading: RosAria's absent
        transducers, left out of the header's ``used_sonars``), Range messages
        without a range, sonar numbers the robot does not have, readings before the
        first pose (dropped), zero header stamps (bag times used).
    """
    options = options or RosbagImportOptions()
    path = Path(bag)
    if not path.exists():
        raise InputError(path, "no such bag (expected a ROS 1 .bag file or a ROS 2 bag directory)")
    mounts = np.asarray(robot.sonars, dtype=float).reshape(-1, 3)
    max_range = float(robot.max_range_mm)

    reader = _open_reader(path)
    try:
        topics = reader.topics
        _require_topic(path, topics, options.pose_topic, ODOMETRY, "odometry")
        if options.range_topics is not None:
            sonar_topics = _select_range_topics(path, topics, options.range_topics)
            use_cloud = False
        elif options.sonar_topic in topics or not any(i.msgtype == RANGE for i in topics.values()):
            _require_topic(path, topics, options.sonar_topic, POINT_CLOUD, "sonar")
            sonar_topics = [options.sonar_topic]
            use_cloud = True
        else:
            sonar_topics = sorted(name for name, info in topics.items() if info.msgtype == RANGE)
            use_cloud = False
            _warn(f"no topic {options.sonar_topic!r}: reading the Range topics {', '.join(sonar_topics)}")
        rows = _read_messages(reader, path, options, sonar_topics, use_cloud, mounts, max_range)
    finally:
        reader.close()

    frame, start = _assemble(path, options, rows, max_range)
    header = new_header(
        robot, "rosbag",
        used_sonars=sorted(int(i) for i in frame["sonar"].unique()),  # those the bag has readings of
        max_range_mm=max_range,
        bag=str(path),
        pose_topic=options.pose_topic,
        sonar_topics=list(sonar_topics),
        stamps=rows["stamps"],
        pose_lookup=options.pose_lookup,
        start_odometry=start_odometry(start),
    )
    if options.changed_only:
        header["changed_only"] = True
    return header, frame


def _check_odometry(path: Path, where: str, values: tuple) -> None:
    """Refuse a pose the log could not hold: a non-finite or far-off position, a bad quaternion."""
    x, y, qx, qy, qz, qw = values
    if not all(math.isfinite(v) for v in values):
        raise InputError(path, f"{where}: odometry is not finite (position ({x:g}, {y:g}), "
                         f"orientation ({qx:g}, {qy:g}, {qz:g}, {qw:g}))")
    if max(abs(x), abs(y)) > MAX_ODOMETRY_M:
        raise InputError(path, f"{where}: odometry position ({x:g}, {y:g}) m is beyond "
                         f"{MAX_ODOMETRY_M:g} m")
    if math.hypot(qx, qy, qz, qw) < 1e-6:
        raise InputError(path, f"{where}: odometry orientation is the zero quaternion (no rotation at all)")


def _cloud_points(path: Path, where: str, points, n: int) -> np.ndarray:
    """The first ``n`` points of a cloud as ``(n, 2)`` metres, refusing non-finite ones."""
    xy = np.array([(pt.x, pt.y) for pt in points[:n]], dtype=float).reshape(-1, 2)
    bad = ~np.isfinite(xy).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(path, f"{where}: point {i} (sonar {i}) is ({xy[i, 0]:g}, {xy[i, 1]:g}), "
                         "not a finite position")
    return xy


def _read_messages(reader, path: Path, options: RosbagImportOptions, sonar_topics: list[str],
                   use_cloud: bool, mounts: np.ndarray, max_range: float) -> dict:
    from rosbags.highlevel.anyreader import AnyReaderError

    n_sonars = len(mounts)
    wanted = {options.pose_topic, *sonar_topics}
    connections = [c for c in reader.connections if c.topic in wanted]
    pose_stamps: list[tuple[int, int]] = []  # (header ns, bag ns)
    pose_values: list[tuple[float, float, float, float, float, float]] = []
    reading_stamps: list[tuple[int, int]] = []
    reading_sonar: list[int] = []
    reading_range: list[float] = []
    sonar_by_topic: dict[tuple[str, str], int | None] = {}
    counts: dict[str, int] = {}  # messages seen per topic, for "topic message k" in errors
    warned_count = False
    unknown_sonars: set[int] = set()
    no_range = 0
    at_origin = np.zeros(n_sonars, dtype=np.int64)  # cloud points at the sensor frame's origin, per sonar

    for connection, bag_ns, raw in reader.messages(connections=connections):
        counts[connection.topic] = counts.get(connection.topic, 0) + 1
        where = f"{connection.topic} message {counts[connection.topic]}"
        try:
            msg = reader.deserialize(raw, connection.msgtype)
        except AnyReaderError as exc:
            raise InputError(path, f"{where}: cannot decode a {connection.msgtype} message: {exc}") from None
        stamps = (_stamp_ns(msg), int(bag_ns))
        if connection.topic == options.pose_topic:
            p, q = msg.pose.pose.position, msg.pose.pose.orientation
            values = tuple(float(v) for v in (p.x, p.y, q.x, q.y, q.z, q.w))
            _check_odometry(path, where, values)
            pose_stamps.append(stamps)
            pose_values.append(values)
        elif use_cloud:
            points = msg.points
            n = len(points)
            if n != n_sonars and not warned_count:
                _warn(f"{connection.topic}: a point cloud has {n} points but the robot {len(mounts)} "
                      f"sonars; using the first {min(n, n_sonars)} (point i is sonar i)")
                warned_count = True
            n = min(n, n_sonars)
            if n == 0:
                continue
            xy = _cloud_points(path, where, points, n)
            origin = np.hypot(xy[:, 0], xy[:, 1]) * 1000.0 < ORIGIN_TOLERANCE_MM
            at_origin[:n] += origin
            ranges = cloud_ranges_mm(xy, mounts[:n, :2], max_range)
            sonars = np.flatnonzero(~origin)
            reading_stamps.extend([stamps] * len(sonars))
            reading_sonar.extend(sonars.tolist())
            reading_range.extend(ranges[sonars].tolist())
        else:
            key = (connection.topic, msg.header.frame_id)
            if key not in sonar_by_topic:
                number = sonar_number(msg.header.frame_id, connection.topic, options.sonar_map)
                if number is None:
                    raise InputError(path, f"cannot tell which sonar {connection.topic!r} (frame "
                                     f"{msg.header.frame_id!r}) is: neither ends in a number; "
                                     "map it with --sonar-map NAME=N")
                sonar_by_topic[key] = number
            number = sonar_by_topic[key]
            if not 0 <= number < n_sonars:
                if number not in unknown_sonars:
                    _warn(f"{connection.topic}: sonar {number} is not on the robot "
                          f"(it has sonars 0-{n_sonars - 1}); its readings are skipped")
                    unknown_sonars.add(number)
                continue
            value = range_message_mm(msg.range, msg.max_range, max_range)
            if value is None:
                no_range += 1
                continue
            reading_stamps.append(stamps)
            reading_sonar.append(number)
            reading_range.append(value)

    if no_range:
        _warn(f"skipped {no_range} Range message(s) without a range (NaN, -inf or negative)")
    if at_origin.any():
        _warn(_origin_message(sonar_topics[0], at_origin, set(reading_sonar)))
    if not pose_stamps:
        raise InputError(path, f"topic {options.pose_topic!r} has no messages: there is no odometry")
    if not reading_stamps:
        raise InputError(path, f"no sonar readings on {', '.join(sonar_topics)}")

    pose_stamps_arr = np.asarray(pose_stamps, dtype=np.int64)
    reading_stamps_arr = np.asarray(reading_stamps, dtype=np.int64)
    column = 0
    stamps_used = options.stamps
    if stamps_used == "header":
        if (pose_stamps_arr[:, 0] == 0).any() or (reading_stamps_arr[:, 0] == 0).any():
            _warn("some messages have no header stamp (zero); using the bag's record times instead")
            stamps_used = "bag"
    if stamps_used == "bag":
        column = 1
    values = np.asarray(pose_values, dtype=float)
    yaw = yaw_from_quaternion(values[:, 2], values[:, 3], values[:, 4], values[:, 5])
    return {
        "stamps": stamps_used,
        "pose_ns": pose_stamps_arr[:, column],
        "poses": np.column_stack((values[:, 0], values[:, 1], yaw)),
        "reading_ns": reading_stamps_arr[:, column],
        "sonar": np.asarray(reading_sonar, dtype=np.int64),
        "range_mm": np.asarray(reading_range, dtype=float),
    }


def _origin_message(topic: str, at_origin: np.ndarray, reported: set[int]) -> str:
    """One line: how many points were at the origin, and which transducers never reported."""
    silent = [int(i) for i in np.flatnonzero(at_origin) if i not in reported]
    message = (f"{topic}: {int(at_origin.sum())} point(s) at the sensor frame's origin (0, 0) are "
               "no reading and were dropped")
    if silent:
        message += (f"; {len(silent)} transducer(s) never reported (sonars {_ranges_text(silent)}) "
                    "and are left out of used_sonars")
    return message


def _ranges_text(numbers: list[int]) -> str:
    """``[0, 1, 2, 5, 8, 9]`` as ``0-2,5,8-9``."""
    parts: list[str] = []
    start = prev = numbers[0]
    for n in numbers[1:] + [None]:
        if n is not None and n == prev + 1:
            prev = n
            continue
        parts.append(str(start) if start == prev else f"{start}-{prev}")
        if n is not None:
            start = prev = n
    return ",".join(parts)


def _assemble(path: Path, options: RosbagImportOptions, rows: dict,
              max_range: float) -> tuple[pd.DataFrame, np.ndarray]:
    pose_order = np.argsort(rows["pose_ns"], kind="stable")
    pose_ns = rows["pose_ns"][pose_order]
    poses = rows["poses"][pose_order]
    t0 = min(int(pose_ns[0]), int(rows["reading_ns"].min()))
    t_pose = (pose_ns - t0) / 1e9

    order = np.argsort(rows["reading_ns"], kind="stable")
    t = (rows["reading_ns"][order] - t0) / 1e9
    sonar = rows["sonar"][order]
    range_mm = rows["range_mm"][order]

    at = poses_at(t_pose, poses, t, options.pose_lookup)
    before = np.isnan(at[:, 0])
    if before.any():
        _warn(f"dropped {int(before.sum())} reading(s) from before the first pose")
        if before.all():
            raise InputError(path, "every sonar reading is from before the first odometry message")
    keep = ~before
    frame = log_rows(t[keep], to_start_frame(at[keep], poses[0]), sonar[keep], range_mm[keep], max_range)
    if options.changed_only:
        previous = frame.groupby("sonar")["range_mm"].shift()
        frame = frame[previous.isna() | (previous != frame["range_mm"])].reset_index(drop=True)
    return frame, poses[0]
