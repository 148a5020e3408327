"""A scripted drive for ``record --drive``: VEL/RVEL on schedule, a safety stop on contact.

The drive file is the one ``simulate`` uses (:mod:`sonargrid_cli.formats.drive`); each
segment becomes one VEL and one RVEL command, held for its duration. The schedule
runs on the session clock from the moment the motors report enabled. A bumper or
a stall in any SIP stops the robot at once (STOP) and ends the drive; the recording
goes on.
"""

from __future__ import annotations

import itertools

from .. import arcos
from ..formats.drive import Drive

__all__ = ["ScriptedDriver"]


class ScriptedDriver:
    """Turn a :class:`~sonargrid_cli.formats.drive.Drive` into timed commands.

    Parameters
    ----------
    drive : Drive
    max_velocity_mm_s, max_rot_velocity_deg_s : float
        The robot's limits; the drive is refused (ValueError) if it asks for more.

    Attributes
    ----------
    started_at : float or None
        Session time the drive started.
    finished : bool
        The last segment ended (the robot was told to STOP).
    safety_stop : str or None
        Why the drive was stopped early (bumper / stall).
    """

    def __init__(self, drive: Drive, max_velocity_mm_s: float = 1000.0, max_rot_velocity_deg_s: float = 300.0):
        self.drive = drive
        self.ends = list(itertools.accumulate(c.duration_s for c in drive.commands))
        self.v_max = max((abs(c.v_mm_s) for c in drive.commands), default=0.0)
        self.w_max = max((abs(c.w_deg_s) for c in drive.commands), default=0.0)
        if self.v_max > max_velocity_mm_s or self.w_max > max_rot_velocity_deg_s:
            raise ValueError(f"drive {drive.name!r} asks for {self.v_max:g} mm/s and {self.w_max:g} deg/s; "
                             f"the robot allows {max_velocity_mm_s:g} and {max_rot_velocity_deg_s:g}")
        self.started_at: float | None = None
        self.finished = False
        self.safety_stop: str | None = None
        self._segment = -1
        self._resend = False

    @property
    def duration_s(self) -> float:
        return self.ends[-1] if self.ends else 0.0

    @property
    def active(self) -> bool:
        return self.started_at is not None and not self.finished and self.safety_stop is None

    def setup_commands(self) -> list[bytes]:
        """Limits to send once the link is open (so the robot does not cap the drive)."""
        out = []
        if self.v_max > 0:
            out.append(arcos.setv(int(round(self.v_max))))
        if self.w_max > 0:
            out.append(arcos.setrv(int(round(self.w_max))))
        return out

    def start(self, now: float) -> None:
        if self.started_at is None:
            self.started_at = now

    def link_restored(self) -> None:
        """After a reconnect the robot has stopped (watchdog): resend the current segment."""
        self._resend = True

    def segment_at(self, now: float) -> int:
        """Index of the segment running at ``now`` (len(commands) when the drive is over)."""
        if self.started_at is None:
            return -1
        elapsed = now - self.started_at
        for i, end in enumerate(self.ends):
            if elapsed < end:
                return i
        return len(self.ends)

    def commands(self, now: float, sip=None) -> list[bytes]:
        """Commands due at ``now``, given the latest SIP (for the safety stop)."""
        if self.started_at is None or self.finished or self.safety_stop is not None:
            return []
        if sip is not None:
            reasons = []
            if sip.front_bumpers:
                reasons.append("front bumper")
            if sip.rear_bumpers:
                reasons.append("rear bumper")
            if sip.left_stall or sip.right_stall:
                reasons.append("stall")
            if reasons:
                self.safety_stop = " and ".join(reasons)
                return [arcos.stop()]
        i = self.segment_at(now)
        if i >= len(self.ends):
            self.finished = True
            return [arcos.stop()]
        if i != self._segment or self._resend:
            self._segment, self._resend = i, False
            c = self.drive.commands[i]
            return [arcos.vel(int(round(c.v_mm_s))), arcos.rvel(int(round(c.w_deg_s)))]
        return []
