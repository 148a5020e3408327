"""From received bytes to log rows: the part of recording that needs no port.

:class:`LogDecoder` is fed timestamped chunks of received bytes. It cuts packets
out of them (junk and bad checksums are skipped and counted by the receiver),
learns the robot from the SYNC2 reply (the subclass picks the profile, so
``amigo`` and ``amigo-sh`` get their own conversion factors), integrates odometry
from every SIP as ARIA does (headings in true degrees, 2 pi / 4096 per unit, unless
``heading_units="aria"`` reads them with the profile's AngleConvFactor as ARIA does),
and turns each new sonar reading into a row
``(t_s, x_mm, y_mm, th_deg, sonar, range_mm)`` with the pose of that SIP. A live
recording and ``record --replay`` run the same decoder on the same timestamps, so
they write the same rows.

Frame joins: when the robot's odometry starts again at 0 (it restarted while the link
was down: the first SIP of a new connection is back at the origin, far from the last
one), the decoder does not let the log jump. It composes the new odometry onto the
last pose (:func:`~sonargrid_cli.se2.compose`), so the log stays in one
frame, and reports a :class:`FrameJoin`; so does a decoder that continues a log
(``base_pose``, for ``--append``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .. import arcos
from ..arcos import (HEADING_UNIT_CHOICES, OdometryIntegrator, PacketReceiver, Sip, angle_conv_for,
                     unwrap_heading_delta, unwrap_xy_delta)
from ..errors import SonargridError
from ..se2 import compose
from ..logs.robots import RobotProfile, load_robot

__all__ = ["GAP_S", "ORIGIN_TOL_MM", "ORIGIN_TOL_DEG", "JUMP_MM", "JUMP_DEG", "Received", "FrameJoin",
           "LogDecoder", "odometry_restarted", "profile_for_subclass", "ProtocolError"]

#: A pause this long in the stream abandons a partial frame (ARIA's 100 ms limit).
GAP_S = 0.1
#: A restarted robot reports its raw odometry within this of (0, 0, 0) ...
ORIGIN_TOL_MM, ORIGIN_TOL_DEG = 50.0, 5.0
#: ... and the jump from the last SIP is more than this (below it, the frames hardly differ).
JUMP_MM, JUMP_DEG = 100.0, 10.0


class ProtocolError(SonargridError):
    """The robot said something the recorder cannot work with (e.g. an unknown subclass)."""


def profile_for_subclass(subclass: str) -> RobotProfile:
    """The robot profile a SYNC2 subclass names (``amigo``, ``amigo-sh``, ``p3dx``...)."""
    name = subclass.strip().lower()
    if not name:
        raise ProtocolError("the robot's SYNC2 reply names no subclass (is this an ARCOS robot? "
                            "loop:// only echoes what is sent)")
    try:
        return load_robot(name)
    except SonargridError:
        raise ProtocolError(f"the robot's subclass {subclass!r} has no robot profile in configs/robots") from None


def odometry_restarted(last: Sip, new: Sip, dist_conv: float, angle_conv: float) -> bool:
    """Whether ``new`` (the first SIP of a new connection) comes from a restarted odometry.

    True when its raw pose is at the origin (within ``ORIGIN_TOL_MM`` and ``ORIGIN_TOL_DEG``,
    15-bit wrap included) and it is far from ``last`` (more than ``JUMP_MM`` or ``JUMP_DEG``).
    """
    def mm(units):
        return abs(unwrap_xy_delta(units)) * dist_conv

    def deg(units):
        return abs(math.degrees(unwrap_heading_delta(units) * angle_conv))

    at_origin = (mm(new.x & 0x7FFF) <= ORIGIN_TOL_MM and mm(new.y & 0x7FFF) <= ORIGIN_TOL_MM
                 and deg(new.th) <= ORIGIN_TOL_DEG)
    jump_mm = math.hypot(mm((new.x & 0x7FFF) - (last.x & 0x7FFF)), mm((new.y & 0x7FFF) - (last.y & 0x7FFF)))
    return at_origin and (jump_mm > JUMP_MM or deg(new.th - last.th) > JUMP_DEG)


@dataclass(frozen=True)
class FrameJoin:
    """The odometry started again at ``t_s``; from there poses continue from ``pose``."""

    t_s: float
    pose: tuple[float, float, float]
    reason: str

    def to_header(self) -> dict:
        """The entry of the log header's ``frame_joins`` list."""
        return {"t_s": round(self.t_s, 6), "pose": [round(v, 3) for v in self.pose], "reason": self.reason}


@dataclass
class Received:
    """What one chunk of bytes brought: its packets, the SIPs among them, the new rows, frame joins."""

    packets: list
    sips: list
    rows: list
    joins: list = field(default_factory=list)


class LogDecoder:
    """Decode a recording's byte stream into log rows.

    Parameters
    ----------
    profile : RobotProfile, optional
        Known robot (e.g. when appending); otherwise taken from the first SYNC2 reply.
    t_offset : float
        Added to every row's time (to continue an existing log).
    base_pose : (x_mm, y_mm, th_deg), optional
        Continue an existing log's frame from this pose (its last row): the first SIP is
        placed there, with a :class:`FrameJoin`.
    heading_units : {'true', 'aria'}
        How THPOS is read: the firmware's 2 pi / 4096 (true headings, the default) or
        the profile's ``angle_conv_factor`` (ARIA's parameter file: 0.00153), to compare
        with ARIA or RosAria logs. :meth:`header_fields` says which, for the log header.

    Attributes
    ----------
    sync2 : Sync2Reply or None
        The robot's last SYNC2 reply.
    sips, rows, skipped_sonars : int
        Counters: SIPs decoded, rows produced, readings of sonars the profile lacks.
    undecodable : int
        Verified packets that looked like SIPs but did not decode.
    pose : Pose
        The log's pose at the last SIP.
    joins : list of FrameJoin
    """

    def __init__(self, profile: RobotProfile | None = None, t_offset: float = 0.0,
                 base_pose: tuple[float, float, float] | None = None, heading_units: str = "true"):
        if heading_units not in HEADING_UNIT_CHOICES:
            angle_conv_for(heading_units)  # raises, naming the choices
        self.heading_units = heading_units
        self.receiver = PacketReceiver()
        self.profile = profile
        self.odometry = OdometryIntegrator.for_robot(profile, heading_units) if profile else None
        self.t_offset = float(t_offset)
        self.sync2 = None
        self.sips = 0
        self.rows = 0
        self.skipped_sonars = 0
        self.undecodable = 0
        self.last_sip: Sip | None = None
        self._last_rx: float | None = None
        self.joins: list[FrameJoin] = []
        self._base = (0.0, 0.0, 0.0) if base_pose is None else tuple(float(v) for v in base_pose)
        self._pose = self._base
        self._appending = base_pose is not None
        self._new_link = False

    def header_fields(self) -> dict:
        """What the log header says about the headings: ``heading_units`` and the factor used."""
        conv = angle_conv_for(self.heading_units, self.profile)
        how = ("true headings: 4096 THPOS units per turn (2 pi / 4096 rad each)"
               if self.heading_units == "true" else
               f"as ARIA reads them: the parameter file's AngleConvFactor {conv:g} rad per THPOS "
               f"unit, {math.degrees(conv * 4096):.2f} deg per turn of the robot")
        return {"heading_units": self.heading_units, "angle_conv_factor": conv, "headings": how}

    @property
    def bad_packets(self) -> int:
        r = self.receiver
        return r.bad_checksums + r.bad_counts + r.abandoned

    @property
    def pose(self):
        return arcos.Pose(*self._pose)

    def new_connection(self) -> None:
        """The port was (re)opened: drop partial frames, keep odometry and profile; the
        first SIP is checked for a restarted odometry."""
        self.receiver.reset()
        self._last_rx = None
        self._new_link = self.last_sip is not None

    def feed(self, data: bytes, t: float) -> Received:
        """Bytes received at session time ``t`` (seconds)."""
        packets = []
        if self._last_rx is not None and t - self._last_rx > GAP_S and self.receiver.pending:
            packets.extend(self.receiver.flush())
        self._last_rx = t
        packets.extend(self.receiver.data_received(data))
        sips, rows, joins = [], [], []
        for packet in packets:
            if packet.id == arcos.SYNC2_ID and packet.data:
                self._set_robot(arcos.decode_sync2_reply(packet))
            elif arcos.is_sip(packet):
                try:
                    sip = arcos.decode_sip(packet)
                except arcos.ArcosError:
                    self.undecodable += 1
                    continue
                sips.append(sip)
                n_joins = len(self.joins)
                rows.extend(self._rows(sip, t))
                joins.extend(self.joins[n_joins:])
        return Received(packets, sips, rows, joins)

    def _set_robot(self, reply) -> None:
        self.sync2 = reply
        profile = profile_for_subclass(reply.subclass)
        if self.profile is None:
            self.profile = profile
            self.odometry = OdometryIntegrator.for_robot(profile, self.heading_units)
        elif profile.name != self.profile.name:
            raise ProtocolError(f"the robot changed from {self.profile.name!r} to {profile.name!r} "
                                "between connections")

    def _rows(self, sip: Sip, t: float) -> list[tuple]:
        if self.profile is None:
            return []  # before our SYNC2 reply: not our session yet (ARIA ignores these too)
        self.sips += 1
        t_log = round(t + self.t_offset, 6)
        if self._appending:
            self._appending = False
            self.joins.append(FrameJoin(t_log, self._base, "--append: the log continues from its last pose"))
        elif self._new_link and odometry_restarted(self.last_sip, sip, self.odometry.dist_conv,
                                                   self.odometry.angle_conv):
            self._base = self._pose
            self.odometry.reset()
            self.joins.append(FrameJoin(t_log, self._base, "the robot's odometry restarted at 0 "
                                        "after a reconnect; the log continues from its last pose"))
        self._new_link = False
        self.last_sip = sip
        odo = self.odometry.update_sip(sip)
        self._pose = pose = compose(self._base, (odo.x_mm, odo.y_mm, odo.th_deg))
        n = len(self.profile.sonars)
        range_conv = self.profile.conversion("range")
        out = []
        for reading in sip.sonars:
            if not 0 <= reading.number < n:
                self.skipped_sonars += 1
                continue
            out.append((t_log, round(pose[0], 3), round(pose[1], 3),
                        round(pose[2], 4), int(reading.number), reading.range_mm(range_conv)))
        self.rows += len(out)
        return out
