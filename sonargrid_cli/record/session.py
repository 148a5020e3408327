"""The recording loop: one thread owns the port, the log and the clock.

:class:`Recorder` opens the port (:func:`.link.open_port`), runs the ARIA handshake
(:class:`.link.Handshake`), sends OPEN, SONAR 1 and, when driving, ENABLE 1 and the
drive's limits, and then loops: read what arrived, decode it into rows
(:class:`.decoder.LogDecoder`), write them to the log, send a PULSE whenever nothing
went out for 500 ms and the scripted drive's commands when they fall due.

Outputs: checked to be distinct files, created exclusively and locked before the
robot is contacted (:mod:`.outputs`), so two recordings never share a file.

Faults: junk and bad checksums are skipped and counted by the decoder; no packet
for 2 s (or a read/write error) closes the port, warns, and reconnects with an
exponential backoff (0.5 s doubling up to 5 s), continuing the same log; the gap
shows in ``t_s``, and a robot whose odometry restarted meanwhile is joined onto the
log's frame (:class:`.decoder.FrameJoin`, said on stderr and in the header's
``frame_joins``). Without a robot (refused, closed at once, no SYNC reply) for
``give_up_after`` seconds the recording fails with the reason. A stop request
(Ctrl-C, SIGTERM, the duration, the end of the drive) sends STOP, ENABLE 0 and
CLOSE, reads what is still in flight and closes the log.
"""

from __future__ import annotations

import collections
import signal
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from .. import arcos
from ..errors import SonargridError
from ..logs.sonarlog import SonarLogWriter, read_log
from .decoder import FrameJoin, LogDecoder, profile_for_subclass
from .driver import ScriptedDriver
from .link import Handshake, LinkLost, PortError, open_port
from .outputs import OutputClaim, check_distinct, replace_header
from .replay import RawWriter, appended_heading_units, log_header

__all__ = ["Recorder", "RecordSummary", "KEEPALIVE_S", "LINK_TIMEOUT_S", "GIVE_UP_AFTER_S", "StatusLine",
           "backoff_s"]

KEEPALIVE_S = 0.5  # PULSE when no command went out for this long
LINK_TIMEOUT_S = 2.0  # no packet for this long: the link is lost
BACKOFF_FIRST_S, BACKOFF_CAP_S = 0.5, 5.0  # the wait before reconnect attempt k: 0.5 * 2**k, at most 5 s
GIVE_UP_AFTER_S = 30.0  # without a robot this long (refused, closed, no SYNC reply): fail
RESEND_S = 1.0  # repeat SONAR 1 / ENABLE 1 until the SIP flags show them
DRAIN_S = 0.3  # read this long after CLOSE


def backoff_s(attempt: int) -> float:
    """Seconds to wait before reconnect attempt ``attempt`` (0, 1, ...): doubling, capped."""
    return min(BACKOFF_CAP_S, BACKOFF_FIRST_S * 2.0 ** min(attempt, 32))


@dataclass
class RecordSummary:
    """How a recording went."""

    rows: int = 0
    sips: int = 0
    bad_packets: int = 0
    junk_bytes: int = 0
    reconnects: int = 0
    frame_joins: int = 0
    elapsed_s: float = 0.0
    stopped_by: str = ""
    safety_stop: str | None = None
    robot: str = ""


class StatusLine:
    """The live status line on a stream: rewritten in place on a terminal, else every few seconds."""

    def __init__(self, stream, interval_s: float | None = None):
        self.stream = stream
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.interval = interval_s if interval_s is not None else (0.5 if self.tty else 5.0)
        self._last = -1e9 if self.tty else 0.0  # in a log file, the first line after one interval
        self._width = 0

    def update(self, now: float, text: str, force: bool = False) -> None:
        if not force and now - self._last < self.interval:
            return
        self._last = now
        if self.tty:
            pad = max(0, self._width - len(text))
            self.stream.write("\r" + text + " " * pad)
            self._width = len(text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def message(self, text: str) -> None:
        """A line of its own (a warning), without breaking the status line."""
        if self.tty and self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self._width = 0
        self.stream.write(text + "\n")
        self.stream.flush()
        self._last = -1e9

    def close(self) -> None:
        if self.tty and self._width:
            self.stream.write("\n")
            self.stream.flush()


class Recorder:
    """Record a sonar log from an ARCOS robot.

    Parameters
    ----------
    port : str
        Device or pyserial URL.
    out : path
        The ``*.sonarlog`` to write.
    baud : int
    duration : float, optional
        Stop after this many seconds (default: at the end of the drive, or never).
    drive : Drive, optional
        Drive the robot with this pattern (ENABLE 1, VEL/RVEL); without it, only listen.
    raw : path, optional
        Keep a timestamped capture of every byte (:mod:`.replay`).
    append, force : bool
        Continue an existing log / overwrite it; without either an existing log is refused.
    status : StatusLine, optional
    start_pose : (x_m, y_m, th_deg), optional
        Where the robot started in a world file's frame; written to a new log's header as
        ``start_pose``, which places a world-file truth in the log's (odometry) frame.
    give_up_after : float
        Fail after this many seconds without a robot (the port refused, every connection
        closed, no SYNC reply), from the start or from the loss of the link.
    heading_units : {'true', 'aria'}, optional
        How THPOS is read (:class:`~.decoder.LogDecoder`); None: ``"true"``, or with
        ``append`` the log's own (a different choice is refused). Written to the header.
    opener : callable, optional
        Stand-in for ``serial.serial_for_url``.
    """

    def __init__(self, port: str, out, *, baud: int = 9600, duration: float | None = None,
                 drive=None, raw=None, append: bool = False, force: bool = False,
                 status: StatusLine | None = None, opener=None, clock=time.monotonic,
                 start_pose: tuple[float, float, float] | None = None,
                 give_up_after: float = GIVE_UP_AFTER_S, heading_units: str | None = None):
        if append and force:
            raise SonargridError("--append and --force exclude each other")
        self.port = port
        self.out = Path(out)
        self.baud = baud
        self.duration = duration
        self.drive = drive
        self.raw_path = None if raw is None else Path(raw)
        self.append = append
        self.force = force
        self.status = status
        self.start_pose = None if start_pose is None else [float(v) for v in start_pose]
        self.opener = opener
        self.clock = clock
        self.give_up_after = float(give_up_after)
        self.heading_units = heading_units
        self._claims: list[OutputClaim] = []
        self.summary = RecordSummary()
        self._stop_reason: str | None = None
        self._ser = None
        self._writer: SonarLogWriter | None = None
        self._raw: RawWriter | None = None
        self.link_state = "connecting"
        self._sip_times: collections.deque = collections.deque()
        self._last_tx = 0.0
        self._last_packet = 0.0
        self._driver = None
        self._attempt = 0
        self._next_attempt = 0.0
        self._down_since: float | None = 0.0  # session time the robot was last lost (None: it is open)
        self._ever_open = False
        self._peer = _PeerStats()

    # ------------------------------------------------------------ control
    def request_stop(self, reason: str = "stop requested") -> None:
        """Ask the loop to stop the robot and close the log (safe from a signal handler)."""
        if self._stop_reason is None:
            self._stop_reason = reason

    def _now(self) -> float:
        return round(self.clock() - self._t0, 6)

    def _warn(self, text: str) -> None:
        if self.status is not None:
            self.status.message(f"record: {text}")

    # ------------------------------------------------------------ main
    def run(self) -> RecordSummary:
        """Record until stopped; returns the summary. Raises SonargridError on fatal problems."""
        driver = None
        if self.drive is not None:
            driver = ScriptedDriver(self.drive)
        self._driver = driver
        t_offset, base = self._claim_outputs()
        handlers = {}
        try:
            self._decoder = LogDecoder(t_offset=t_offset, base_pose=base, heading_units=self.heading_units)
            self._t0 = self.clock()
            handlers = self._install_signals()
            self._ser = open_port(self.port, self.baud, opener=self.opener)  # fatal if it fails
            if self.raw_path is not None:
                self._raw = RawWriter(self.raw_path, self.port, append=self.append)
                session = f"{t_offset:.6f}" + ("" if base is None else " " + " ".join(f"{v!r}" for v in base))
                self._raw.event(0.0, "session", session)
            self._connected(self._now())
            try:
                self._loop()
            except KeyboardInterrupt:
                self.request_stop("interrupted")
            finally:
                self._shutdown()
        finally:
            self._restore_signals(handlers)
            if self._writer is not None:
                self._writer.close()
            if self._raw is not None:
                self._raw.close()
            for claim in self._claims:
                claim.release()
            if self.status is not None:
                self.status.close()
        if not self._ever_open:  # the duration ended before any robot answered
            raise SonargridError(f"{self.port}: no robot in the {self._now():.1f} s recorded "
                                 f"({self._peer.diagnosis()})")
        s = self.summary
        d = self._decoder
        s.rows, s.sips = d.rows, d.sips
        s.bad_packets, s.junk_bytes = d.bad_packets, d.receiver.junk_bytes
        s.elapsed_s = self._now()
        s.stopped_by = self._stop_reason or ""
        s.safety_stop = driver.safety_stop if driver else None
        s.robot = d.profile.name if d.profile else ""
        return s

    def _claim_outputs(self):
        """Take the log and the capture exclusively (refusing to overwrite without --force, and
        one file for two roles); with --append return the time and pose to continue from."""
        drive_path = getattr(self.drive, "path", None)
        check_distinct({"--out": self.out, "--raw": self.raw_path}, {"--drive": drive_path})
        for path in (self.out, self.raw_path):
            if path is not None and not path.parent.is_dir():
                raise SonargridError(f"{path.parent}: no such directory for {path.name}")
        try:
            for path in (self.out, self.raw_path):
                if path is not None:
                    self._claims.append(OutputClaim(path, force=self.force, append=self.append))
            self.heading_units = (appended_heading_units(self.out, self.heading_units) if self.append
                                  else self.heading_units or "true")
            if self.append and self.out.stat().st_size > 0:
                f = read_log(self.out).frame
                if len(f):
                    last = f.iloc[-1]
                    return float(last["t_s"]), (float(last["x_mm"]), float(last["y_mm"]), float(last["th_deg"]))
        except BaseException:
            for claim in self._claims:
                claim.release()
            raise
        return 0.0, None

    def _install_signals(self):
        if threading.current_thread() is not threading.main_thread():
            return {}
        handlers = {}
        for sig, why in ((signal.SIGINT, "interrupted (Ctrl-C)"), (signal.SIGTERM, "terminated (SIGTERM)")):
            handlers[sig] = signal.signal(sig, lambda signum, frame, why=why: self.request_stop(why))
        return handlers

    @staticmethod
    def _restore_signals(handlers) -> None:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)

    # ------------------------------------------------------------ link events
    def _connected(self, now: float) -> None:
        self.link_state = "syncing"
        self._peer.connections += 1
        self._decoder.new_connection()
        if self._raw is not None:
            self._raw.event(now, "open", self.port)
        self._handshake = Handshake()
        self._last_packet = now
        self._send(self._handshake.start(now), now)

    def _lost(self, now: float, reason: str) -> None:
        if self.link_state == "syncing":
            self._peer.closed += 1
        if self._down_since is None:
            self._down_since = now
        wait = self._schedule(now)
        self._warn(f"{reason}; reconnecting in {wait:g} s")
        if self._raw is not None:
            self._raw.event(now, "lost", reason)
        self._close_port()
        self.summary.reconnects += 1
        self.link_state = "reconnecting"

    def _schedule(self, now: float) -> float:
        wait = backoff_s(self._attempt)
        self._attempt += 1
        self._next_attempt = now + wait
        return wait

    def _back(self, now: float) -> None:
        """The robot streams SIPs again: the backoff and the give-up clock start afresh."""
        self._attempt = 0
        self._down_since = None
        self._ever_open = True
        self._peer = _PeerStats()

    def _give_up(self, now: float) -> None:
        """No robot for give_up_after seconds: fail, saying what the peer did."""
        kept = self._decoder.rows
        where = f"; {kept} readings kept in {self.out}" if kept else ""
        raise SonargridError(f"{self.port}: gave up after {now - self._down_since:.1f} s without the robot "
                             f"({self._peer.diagnosis()}){where}")

    def _close_port(self) -> None:
        if self._ser is not None:
            try:
                self._ser.close()
            except Exception:  # noqa: BLE001 - a dead port may fail to close; it is gone either way
                pass
            self._ser = None

    def _send(self, packets, now: float) -> None:
        for data in packets:
            if self._ser is None:
                return
            try:
                self._ser.write(data)
            except Exception as exc:  # noqa: BLE001 - pyserial raises SerialException, OSError...
                raise LinkLost(f"write failed: {exc}") from None
            if self._raw is not None:
                self._raw.event(now, "tx", data)
            self._last_tx = now

    def _opened(self, now: float) -> None:
        """The handshake finished: OPEN, sonar on, motors on when driving."""
        reply = self._handshake.reply
        profile_for_subclass(reply.subclass)  # an unknown robot is fatal before anything is written
        if self._writer is None:
            self._ensure_writer()
            self._warn(f"connected to {reply.name!r} ({reply.robot_class} {reply.subclass}) on {self.port}")
        else:
            self._warn(f"reconnected to {reply.name!r} ({reply.subclass})")
        cmds = [arcos.open(), arcos.sonar(1)]
        if self._driver is not None and not self._driver_done():
            cmds += [arcos.enable(1), *self._driver.setup_commands()]
            self._driver.link_restored()
        self._send(cmds, now)
        self.link_state = "open"
        self._opened_at = now
        self._sonar_asked = self._enable_asked = now
        self._peer.opened += 1

    def _ensure_writer(self) -> None:
        if self._writer is None:
            extra = {"port": self.port, "baud": self.baud,
                     "drive": (self.drive.path or self.drive.name) if self.drive else None}
            if self.start_pose is not None:
                extra["start_pose"] = self.start_pose
            self._writer = SonarLogWriter(self.out, log_header(self._decoder, "record", **extra),
                                          append=self.append)

    def _joined(self, join: FrameJoin) -> None:
        """Say that the odometry was joined onto the log's frame, on stderr and in the header."""
        self.summary.frame_joins += 1
        x, y, th = join.pose
        self._warn(f"frame join at {join.t_s:.1f} s: {join.reason} "
                   f"(x {x:.0f} mm y {y:.0f} mm th {th:.1f} deg; frame_joins in the header)")
        self._ensure_writer()
        self._writer.close()
        header = read_log(self.out).header
        header["frame_joins"] = [*header.get("frame_joins", []), join.to_header()]
        replace_header(self.out, header, self._claims[0])
        self._writer = SonarLogWriter(self.out, header, append=True)

    def _driver_done(self) -> bool:
        d = self._driver
        return d is None or d.finished or d.safety_stop is not None

    # ------------------------------------------------------------ loop
    def _loop(self) -> None:
        last_sip = None
        while True:
            now = self._now()
            if self._stop_reason is not None:
                return
            if self.duration is not None and now >= self.duration:
                self.request_stop("duration reached")
                return
            d = self._driver
            if d is not None and self.duration is None and self._driver_done() and d.started_at is not None:
                self.request_stop("drive finished" if d.finished else f"safety stop ({d.safety_stop})")
                return
            if self._down_since is not None and now - self._down_since >= self.give_up_after:
                self._give_up(now)
            if self._ser is None:
                self._reconnect(now)
                continue
            try:
                last_sip = self._step(now, last_sip)
            except LinkLost as exc:
                self._lost(self._now(), str(exc))
            self._show(self._now())

    def _reconnect(self, now: float) -> None:
        if now < self._next_attempt:
            time.sleep(min(0.05, self._next_attempt - now))
            self._show(now)
            return
        try:
            self._ser = open_port(self.port, self.baud, opener=self.opener)
        except PortError as exc:
            self._peer.port_error = str(exc)
            self._warn(f"{exc}; next try in {self._schedule(now):g} s")
            return
        try:
            self._connected(self._now())
        except LinkLost as exc:
            self._lost(self._now(), str(exc))

    def _step(self, now: float, last_sip):
        try:
            chunk = self._read_chunk()
        except Exception as exc:  # noqa: BLE001 - SerialException, OSError: the link is gone
            raise LinkLost(f"read failed: {str(exc).removeprefix('read failed: ')}") from None
        t = self._now()
        if chunk:
            sip = self._received(chunk, t)
            last_sip = sip or last_sip
        else:
            sip = None
        t = self._now()
        if self.link_state == "syncing":
            self._send(self._handshake.tick(t), t)
            if self._handshake.failed:
                if self._writer is None and self.summary.reconnects == 0:
                    raise SonargridError(f"no robot answered on {self.port} ({self._peer.diagnosis()}; "
                                         "is the robot on and the baud rate right?)")
                raise LinkLost("the robot did not answer the handshake")
        elif self.link_state == "open":
            if t - self._last_packet > LINK_TIMEOUT_S:
                raise LinkLost(f"no packet for {LINK_TIMEOUT_S:g} s")
            self._keep_open(t, sip, last_sip)
        return last_sip

    def _read_chunk(self, limit: int = 4096) -> bytes:
        """Wait up to the read timeout for a byte, then take whatever else is already there."""
        ser = self._ser
        chunk = ser.read(ser.in_waiting or 1)
        while chunk and len(chunk) < limit:
            waiting = ser.in_waiting  # a socket:// port reports 1 while anything is readable
            if not waiting:
                break
            more = ser.read(min(waiting, limit - len(chunk)))
            if not more:
                break
            chunk += more
        return chunk

    def _received(self, chunk: bytes, t: float):
        if self._raw is not None:
            self._raw.event(t, "rx", chunk)
        got = self._decoder.feed(chunk, t)
        self._peer.heard(chunk, got.packets)
        if got.packets:
            self._last_packet = t
        self._write(got)
        if got.sips and self.link_state == "open" and self._down_since is not None:
            self._back(t)
        for s in got.sips:
            self._sip_times.append(t)
        if self.link_state == "syncing":
            for packet in got.packets:
                self._send(self._handshake.on_packet(packet, t), t)
                if self._handshake.done:
                    self._opened(t)
                    break
        return got.sips[-1] if got.sips else None

    def _keep_open(self, t: float, sip, last_sip) -> None:
        d = self._driver
        want_motors = d is not None and not self._driver_done()
        if last_sip is not None and t - self._opened_at > 0.3:
            if not last_sip.sonar_enabled and t - self._sonar_asked >= RESEND_S:
                self._sonar_asked = t
                self._send([arcos.sonar(1)], t)
            if want_motors and not last_sip.motors_enabled and t - self._enable_asked >= RESEND_S:
                self._enable_asked = t
                self._send([arcos.enable(1)], t)
        if d is not None:
            if d.started_at is None and sip is not None and sip.motors_enabled:
                d.start(t)
                self._warn(f"driving {d.drive.name!r} ({d.duration_s:.0f} s)")
            before = d.safety_stop
            self._send(d.commands(t, sip), t)
            if d.safety_stop and not before:
                self._warn(f"safety stop: {d.safety_stop}; the drive is abandoned")
        if t - self._last_tx >= KEEPALIVE_S:
            self._send([arcos.pulse()], t)

    def _show(self, now: float, force: bool = False) -> None:
        if self.status is None:
            return
        while self._sip_times and now - self._sip_times[0] > 1.0:
            self._sip_times.popleft()
        d = self._decoder
        p = d.pose
        text = (f"{self.link_state} | {len(self._sip_times):.0f} SIP/s | {d.rows} readings | "
                f"{d.bad_packets} bad | {now:.1f} s | x {p.x_mm:.0f} mm y {p.y_mm:.0f} mm th {p.th_deg:.1f} deg")
        self.status.update(now, text, force)

    # ------------------------------------------------------------ shutdown
    def _shutdown(self) -> None:
        """STOP, ENABLE 0, CLOSE (ARIA waits 100 ms before CLOSE); read what is in flight."""
        if self._ser is None:
            return
        now = self._now()
        try:
            self._send([arcos.stop(), arcos.enable(0)], now)
            self._drain(0.1)
            self._send([arcos.close()], self._now())
            self._drain(DRAIN_S)
        except (LinkLost, SonargridError):
            pass
        if self._raw is not None:
            self._raw.event(self._now(), "close", self._stop_reason or "")
        self._close_port()
        self.link_state = "closed"
        if self._writer is not None:
            self._show(self._now(), force=True)

    def _drain(self, seconds: float) -> None:
        end = self._now() + seconds
        while self._ser is not None and self._now() < end:
            try:
                chunk = self._read_chunk()
            except Exception:  # noqa: BLE001
                return
            if chunk:
                t = self._now()
                if self._raw is not None:
                    self._raw.event(t, "rx", chunk)
                self._write(self._decoder.feed(chunk, t))

    def _write(self, got) -> None:
        if got.rows:
            self._ensure_writer()
            for row in got.rows:
                self._writer.write(*row)
        for join in got.joins:
            self._joined(join)


@dataclass
class _PeerStats:
    """What the peer did since the robot was last open: enough to say why there is no robot."""

    connections: int = 0
    closed: int = 0  # connections lost during the handshake
    opened: int = 0  # handshakes completed
    bytes: int = 0
    packets: int = 0
    sync_replies: int = 0
    port_error: str = ""

    def heard(self, chunk: bytes, packets) -> None:
        self.bytes += len(chunk)
        self.packets += len(packets)
        self.sync_replies += sum(1 for p in packets if p.id in (0, 1, 2) or arcos.is_sip(p))

    def diagnosis(self) -> str:
        if not self.connections:
            return self.port_error or "no connection"
        if self.opened:
            return f"the robot answered the handshake {self.opened} times but sent no SIP"
        if self.sync_replies:
            return f"{self.connections} connections; the robot answered but the handshake never completed"
        n = self.connections
        if self.packets:
            return f"not a robot: no SYNC reply among the {self.packets} packets it sent ({n} connections)"
        if self.bytes:
            return f"not a robot: no SYNC reply, and the {self.bytes} bytes it sent hold no ARCOS packet"
        if self.closed:
            return (f"not a robot? it closed {self.closed} of {n} connections at once, "
                    "without a SYNC reply")
        return "no SYNC reply: nothing was received"
