"""From received bytes to log rows: the part of recording that needs no port.

:class:`LogDecoder` is fed timestamped chunks of received bytes. It cuts packets
out of them (junk and bad checksums are skipped and counted by the receiver),
learns the robot from the SYNC2 reply (the subclass picks the profile, so
``amigo`` and ``amigo-sh`` get their own conversion factors), integrates odometry
from every SIP as ARIA does, and turns each new sonar reading into a row
``(t_s, x_mm, y_mm, th_deg, sonar, range_mm)`` with the pose of that SIP. A live
recording and ``record --replay`` run the same decoder on the same timestamps, so
they write the same rows.
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import arcos
from ..arcos import OdometryIntegrator, PacketReceiver, Sip
from ..errors import SonargridError
from ..logs.robots import RobotProfile, load_robot

__all__ = ["GAP_S", "Received", "LogDecoder", "profile_for_subclass", "ProtocolError"]

#: A pause this long in the stream abandons a partial frame (ARIA's 100 ms limit).
GAP_S = 0.1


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


@dataclass
class Received:
    """What one chunk of bytes brought: its packets, the SIPs among them, the new rows."""

    packets: list
    sips: list
    rows: list


class LogDecoder:
    """Decode a recording's byte stream into log rows.

    Parameters
    ----------
    profile : RobotProfile, optional
        Known robot (e.g. when appending); otherwise taken from the first SYNC2 reply.
    t_offset : float
        Added to every row's time (to continue an existing log).

    Attributes
    ----------
    sync2 : Sync2Reply or None
        The robot's last SYNC2 reply.
    sips, rows, skipped_sonars : int
        Counters: SIPs decoded, rows produced, readings of sonars the profile lacks.
    undecodable : int
        Verified packets that looked like SIPs but did not decode.
    pose : Pose
        Odometry at the last SIP.
    """

    def __init__(self, profile: RobotProfile | None = None, t_offset: float = 0.0):
        self.receiver = PacketReceiver()
        self.profile = profile
        self.odometry = OdometryIntegrator.for_robot(profile) if profile else None
        self.t_offset = float(t_offset)
        self.sync2 = None
        self.sips = 0
        self.rows = 0
        self.skipped_sonars = 0
        self.undecodable = 0
        self.last_sip: Sip | None = None
        self._last_rx: float | None = None

    @property
    def bad_packets(self) -> int:
        r = self.receiver
        return r.bad_checksums + r.bad_counts + r.abandoned

    @property
    def pose(self):
        return self.odometry.pose if self.odometry else arcos.Pose(0.0, 0.0, 0.0)

    def new_connection(self) -> None:
        """The port was (re)opened: drop partial frames, keep odometry and profile."""
        self.receiver.reset()
        self._last_rx = None

    def feed(self, data: bytes, t: float) -> Received:
        """Bytes received at session time ``t`` (seconds)."""
        packets = []
        if self._last_rx is not None and t - self._last_rx > GAP_S and self.receiver.pending:
            packets.extend(self.receiver.flush())
        self._last_rx = t
        packets.extend(self.receiver.data_received(data))
        sips, rows = [], []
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
                rows.extend(self._rows(sip, t))
        return Received(packets, sips, rows)

    def _set_robot(self, reply) -> None:
        self.sync2 = reply
        profile = profile_for_subclass(reply.subclass)
        if self.profile is None:
            self.profile = profile
            self.odometry = OdometryIntegrator.for_robot(profile)
        elif profile.name != self.profile.name:
            raise ProtocolError(f"the robot changed from {self.profile.name!r} to {profile.name!r} "
                                "between connections")

    def _rows(self, sip: Sip, t: float) -> list[tuple]:
        if self.profile is None:
            return []  # before our SYNC2 reply: not our session yet (ARIA ignores these too)
        self.sips += 1
        self.last_sip = sip
        pose = self.odometry.update_sip(sip)
        n = len(self.profile.sonars)
        range_conv = self.profile.conversion("range")
        out = []
        for reading in sip.sonars:
            if not 0 <= reading.number < n:
                self.skipped_sonars += 1
                continue
            out.append((round(t + self.t_offset, 6), round(pose.x_mm, 3), round(pose.y_mm, 3),
                        round(pose.th_deg, 4), int(reading.number), reading.range_mm(range_conv)))
        self.rows += len(out)
        return out
