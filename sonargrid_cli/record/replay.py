"""``record --raw`` captures and ``record --replay``: every byte, timestamped, decoded again offline.

A raw capture is text, one event per line, after a ``#`` header::

    # sonargrid-raw: 1
    # port: socket://127.0.0.1:8101
    0.000000 session 0
    0.000312 open socket://127.0.0.1:8101
    0.000410 tx fafb03000000
    0.001822 rx fafb03000000
    2.310000 lost no packet for 2 s
    ...

``T`` is seconds on the session clock (the same clock as the log's ``t_s``); kinds are
``session OFFSET [X Y TH]`` (a recording starts; OFFSET is added to its times in the log,
and an appended recording continues the log's frame from its last pose X Y TH),
``open PORT``, ``close REASON``, ``rx HEX`` and ``tx HEX`` (bytes received and sent,
one line per read or write) and ``lost``/``note TEXT``. Replay feeds the ``rx`` chunks
with their times to the same :class:`~.decoder.LogDecoder` the live recording used,
so it writes the same rows (and the same ``frame_joins``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from ..errors import InputError
from ..logs.sonarlog import SonarLogWriter, new_header, read_log
from .decoder import LogDecoder, ProtocolError
from .outputs import OutputClaim, check_distinct, replace_header

__all__ = ["RAW_VERSION", "RawWriter", "RawEvent", "read_raw", "replay", "log_header",
           "appended_heading_units"]

RAW_VERSION = 1
_KINDS = {"session", "open", "close", "rx", "tx", "lost", "note"}


@dataclass(frozen=True)
class RawEvent:
    t: float
    kind: str
    data: bytes | str


class RawWriter:
    """Append events to a raw capture, flushed per line."""

    def __init__(self, path: str | Path, port: str, append: bool = False):
        self.path = Path(path)
        fresh = not (append and self.path.exists() and self.path.stat().st_size > 0)
        self._file = open(self.path, "a" if not fresh else "w", encoding="ascii", newline="\n")
        if fresh:
            self._file.write(f"# sonargrid-raw: {RAW_VERSION}\n# port: {port}\n"
                             f"# started: {datetime.now(timezone.utc).isoformat(timespec='seconds')}\n")
            self._file.flush()

    def event(self, t: float, kind: str, data: bytes | str = "") -> None:
        payload = data.hex() if isinstance(data, (bytes, bytearray)) else str(data).replace("\n", " ")
        self._file.write(f"{t:.6f} {kind} {payload}".rstrip() + "\n")
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()


def read_raw(path: str | Path) -> tuple[dict, list[RawEvent]]:
    """Parse a raw capture: (header dict, events). Errors name the file and line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="ascii")
    except FileNotFoundError:
        raise InputError(path, "no such raw capture") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, f"cannot read the raw capture: {exc}") from None
    header, events = {}, []
    lines = text.split("\n")
    if not lines or not lines[0].startswith("# sonargrid-raw:"):
        raise InputError(path, "not a sonargrid raw capture (no '# sonargrid-raw:' first line)", 1)
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        if line.startswith("#"):
            key, _, value = line[1:].strip().partition(":")
            header[key.strip()] = value.strip()
            continue
        parts = line.split(" ", 2)
        try:
            t = float(parts[0])
            kind = parts[1]
        except (ValueError, IndexError):
            raise InputError(path, "expected 'TIME KIND [DATA]'", number) from None
        if kind not in _KINDS:
            raise InputError(path, f"unknown event {kind!r}", number)
        payload = parts[2] if len(parts) > 2 else ""
        if kind in ("rx", "tx"):
            try:
                data = bytes.fromhex(payload)
            except ValueError:
                raise InputError(path, f"{kind} data is not hex", number) from None
            events.append(RawEvent(t, kind, data))
        else:
            events.append(RawEvent(t, kind, payload))
    if header.get("sonargrid-raw") != str(RAW_VERSION):
        raise InputError(path, f"unsupported raw capture version {header.get('sonargrid-raw')!r}", 1)
    return header, events


def log_header(decoder: LogDecoder, source: str, **extra) -> dict:
    """The sonarlog header for what ``decoder`` learnt of the robot."""
    profile = decoder.profile
    header = new_header(profile, source)
    if decoder.sync2 is not None:
        header["robot_name"] = decoder.sync2.name
        header["robot_class"] = decoder.sync2.robot_class
        header["robot_subclass"] = decoder.sync2.subclass
    header["frame"] = "odometry, relative to the first SIP (as ARIA's getPose)"
    header.update(decoder.header_fields())
    header.update(extra)
    return header


def _session(ev: RawEvent, raw_path) -> tuple[float, tuple | None]:
    """A ``session`` event's time offset and, for an appended recording, the pose it continues from."""
    fields = str(ev.data or "0").split()
    try:
        values = [float(v) for v in fields]
    except ValueError:
        values = []
    if len(values) not in (1, 4) or not all(map(math.isfinite, values)):
        raise InputError(raw_path, f"session {ev.data!r}: expected OFFSET or OFFSET X Y TH, finite numbers")
    return values[0], (tuple(values[1:]) if len(values) == 4 else None)


def replay(raw_path: str | Path, out_path: str | Path, append: bool = False,
           start_pose: tuple[float, float, float] | None = None, force: bool = False,
           heading_units: str | None = None) -> dict:
    """Decode a raw capture into a sonarlog at ``out_path``.

    ``start_pose`` (x_m, y_m, th_deg of the robot's start in a world file's frame), when
    given, goes into the new log's header. The output is claimed as ``record``'s is
    (:mod:`.outputs`): never the capture itself, never an existing file without
    ``force`` or ``append``. ``heading_units`` (``"true"`` or ``"aria"``, see
    :class:`~.decoder.LogDecoder`; None: ``"true"``, or an appended log's own) says how
    THPOS is read.

    Returns
    -------
    dict
        Counters: ``rows``, ``sips``, ``bad_packets``, ``junk_bytes``, ``sessions``, ``frame_joins``.
    """
    check_distinct({"--out": out_path}, {"--replay": raw_path})
    header, events = read_raw(raw_path)
    claim = OutputClaim(out_path, force=force, append=append)
    try:
        units = appended_heading_units(out_path, heading_units) if append else (heading_units or "true")
        return _replay(raw_path, out_path, header, events, append, start_pose, claim, units)
    finally:
        claim.release()


def appended_heading_units(log_path, asked: str | None) -> str:
    """The heading units of a log being continued: its header's, which ``asked`` must match.

    A log without ``heading_units`` in its header (or an empty or new file) takes
    ``asked`` (default ``"true"``).
    """
    path = Path(log_path)
    have = None
    if path.is_file() and path.stat().st_size > 0:
        have = read_log(path).header.get("heading_units")
    if have is None:
        return asked or "true"
    if asked is not None and asked != have:
        raise InputError(path, f"its headings are in {have!r} units (heading_units in the header); "
                         f"--append cannot add {asked!r} ones: drop --heading-units or write a new log")
    return str(have)


def _replay(raw_path, out_path, header, events, append, start_pose, claim, heading_units) -> dict:
    decoder = None
    writer = None
    sessions = 0
    joins = []
    totals = {"rows": 0, "sips": 0, "bad_packets": 0, "junk_bytes": 0}
    base = None
    if append and Path(out_path).stat().st_size > 0:
        f = read_log(out_path).frame
        if len(f):
            base = tuple(float(f[c].iloc[-1]) for c in ("x_mm", "y_mm", "th_deg"))

    def finish(dec):
        if dec is not None:
            totals["sips"] += dec.sips
            totals["bad_packets"] += dec.bad_packets
            totals["junk_bytes"] += dec.receiver.junk_bytes

    try:
        for ev in events:
            if ev.kind == "session":
                finish(decoder)
                sessions += 1
                offset, pose = _session(ev, raw_path)
                decoder = LogDecoder(profile=decoder.profile if decoder else None, t_offset=offset,
                                     base_pose=pose if pose is not None else base,
                                     heading_units=heading_units)
                base = None
                continue
            if decoder is None:
                decoder = LogDecoder(base_pose=base, heading_units=heading_units)
                sessions += 1
            if ev.kind == "open":
                decoder.new_connection()
            elif ev.kind == "rx":
                try:
                    got = decoder.feed(ev.data, ev.t)
                except ProtocolError as exc:
                    raise InputError(raw_path, str(exc)) from None
                if writer is None and decoder.profile is not None:
                    extra = {"port": header.get("port", ""), "raw": str(raw_path)}
                    if start_pose is not None:
                        extra["start_pose"] = [float(v) for v in start_pose]
                    writer = SonarLogWriter(out_path, log_header(decoder, "record --replay", **extra),
                                            append=append)
                for row in got.rows:
                    writer.write(*row)
                    totals["rows"] += 1
                joins.extend(got.joins)
        finish(decoder)
    finally:
        if writer is not None:
            writer.close()
    if writer is None:
        raise InputError(raw_path, "the capture holds no SYNC2 reply, so the robot is unknown; nothing to decode")
    if joins:
        log_head = read_log(out_path).header
        log_head["frame_joins"] = [*log_head.get("frame_joins", []), *(j.to_header() for j in joins)]
        replace_header(out_path, log_head, claim)
    totals["sessions"] = sessions
    totals["frame_joins"] = len(joins)
    return totals
