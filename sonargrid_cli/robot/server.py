"""The virtual AmigoBot's protocol state machine: bytes in, packets out, no I/O.

:class:`VirtualAmigo` is fed the client's bytes with :meth:`~VirtualAmigo.data_received`
and the passing of time with :meth:`~VirtualAmigo.advance`; both return the packets
the robot sends (:class:`Outgoing`). Time is an argument, never read from a clock,
so a test can drive the robot through simulated time and a transport
(:mod:`.transport`) drives it in real time.

What it does, as an AmigoBot does (``/work/shared/spec/arcos.md``):

- *waiting*: SYNC0 and SYNC1 are echoed, SYNC2 is answered with name, class and
  subclass; anything out of order restarts the handshake; OPEN starts the servers;
- *open*: a SIP every 100 ms with the odometry (15-bit x/y; the true heading in the
  firmware's unit, 2 pi / 4096, wrapping at 4096 = one turn: never the profile's
  AngleConvFactor, which is how ARIA *reads* it), the wheel velocities, flags, the
  sonar readings new since the last SIP and the tail up to FAULTFLAGS; PULSE, ENABLE,
  SETA, SETV, SETO, SETRV, SETRA, VEL, RVEL, MOVE, HEAD, DHEAD, SONAR, SONAR_CYCLE,
  STOP, E_STOP, CONFIG (answered with a CONFIGpac); HOSTBAUD, BATTERYINFO (62) and
  unknown numbers are ignored (62 is the old simulator "exit": it must not stop anything);
- the sonar is on from OPEN, as MobileSim does, because ARIA assumes so and never
  sends SONAR 1 at connect; SONAR 0 and SONAR 1 turn it off and on;
- a 2 s watchdog: no packet from the client for 2 s stops the motion;
- a frame whose bytes pause for more than 100 ms is given up (ARIA's gap limit), so a
  client dripping bytes never completes a packet;
- CLOSE (or the connection going away) stops the robot and goes back to waiting.

The sonar fires one transducer at a time, every ``sonar_cycle_ms``, starting at #0,
with :func:`sonargrid_cli.sim.sonar.fire_batch` at the true pose of that moment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import arcos
from ..arcos import Command, CommandPacket, ConfigPacket, PacketReceiver, Sip, SonarReading
from ..logs.robots import RobotProfile
from .kinematics import Kinematics, MotionLimits

__all__ = ["SentReading", "Outgoing", "VirtualAmigo", "WAITING", "OPEN", "SIP_PERIOD_S", "WATCHDOG_S", "GAP_S"]

WAITING, OPEN = "waiting", "open"
SIP_PERIOD_S = 0.1
WATCHDOG_S = 2.0
#: A pause this long within a frame abandons it (the receiver's 100 ms gap limit).
GAP_S = 0.1
STEP_S = 0.01


@dataclass(frozen=True)
class SentReading:
    """One sonar reading as the robot fired it.

    ``t_fired_s`` is robot time; ``true_*`` is the true pose at firing in the start
    frame (mm, deg).
    """

    sonar: int
    range_mm: int
    t_fired_s: float
    true_x_mm: float
    true_y_mm: float
    true_th_deg: float


@dataclass(frozen=True)
class Outgoing:
    """A packet the robot sends, with what it carried.

    ``odometry`` is the exact (unquantised) odometric pose x_mm, y_mm, th_deg the SIP
    encodes; ``readings`` the sonar readings in it.
    """

    data: bytes
    kind: str  # "sync", "sip", "config"
    t_s: float
    readings: tuple[SentReading, ...] = ()
    odometry: tuple[float, float, float] | None = None


# the commands that set a limit, always obeyed, and those that move the robot (motors on only)
_LIMITS = {Command.SETA: Kinematics.set_accel, Command.SETRA: Kinematics.set_rot_accel,
           Command.SETV: Kinematics.set_max_velocity, Command.SETRV: Kinematics.set_max_rot_velocity}
_MOTIONS = {
    Command.VEL: lambda bot, v: bot.kin.set_velocity(v),
    Command.RVEL: lambda bot, w: bot.kin.set_rot_velocity(w),
    Command.MOVE: lambda bot, d: bot.kin.move_by(d),
    Command.HEAD: lambda bot, deg: bot.kin.turn_to(bot._head_target_rad(deg)),
    Command.DHEAD: lambda bot, deg: bot.kin.turn_by(deg),
}


def _fix_deg(deg: float) -> float:
    deg = (deg + 180.0) % 360.0 - 180.0
    return 180.0 if deg == -180.0 else deg


class VirtualAmigo:
    """A simulated AmigoBot speaking ARCOS.

    Parameters
    ----------
    robot : RobotProfile
        Sonar mounts, conversion factors, radius, sonar cycle; its name is the SYNC2
        subclass (``amigo`` or ``amigo-sh``).
    scene : sim.sonar.Scene or None
        What the sonar sees (None: every reading is max range).
    start_pose : (x_m, y_m, th_deg)
        True pose in the world at power-on.
    sonar_params : formats.sonar_params.SonarParams
    rng : numpy.random.Generator
        The sonar's noise stream.
    walls : (W, 4) array, optional
        Segments (m) the robot bumps into.
    name, robot_class : str
        The first two strings of the SYNC2 reply.

    Attributes
    ----------
    state : str
        ``"waiting"`` or ``"open"``.
    commands : list of (t_s, CommandPacket)
        Every command received while open or synced, for tests and logs.
    opens : int
        How many times the servers were opened.
    """

    def __init__(self, robot: RobotProfile, scene=None, start_pose=(0.0, 0.0, 0.0), sonar_params=None,
                 rng: np.random.Generator | None = None, walls=None, name: str = "sonargrid",
                 robot_class: str = "Pioneer", limits: MotionLimits = MotionLimits()):
        from ..formats.sonar_params import SonarParams

        self.robot = robot
        self.scene = scene
        self.params = sonar_params or SonarParams(r_max_m=robot.max_range_mm / 1000)
        self.rng = rng if rng is not None else np.random.default_rng()
        self.name, self.robot_class = name, robot_class
        self.kin = Kinematics(start_pose=tuple(start_pose),
                              walls=np.zeros((0, 4)) if walls is None else walls,
                              radius_mm=robot.radius_mm, limits=limits)
        self.dist_conv = robot.conversion("distance")
        self.vel_conv = robot.conversion("velocity")
        self.range_conv = robot.conversion("range")
        self.diff_conv = robot.conversion("diff")
        # the firmware's unit, a 4096th of a turn, whatever a client's parameter file says
        # (arcos.md, "Headings"); ARIA's 0.00153 would wrap at 359.06 deg
        self.angle_conv = arcos.TRUE_ANGLE_CONV
        self.receiver = PacketReceiver()
        self._last_rx: float | None = None
        self.t = 0.0
        self.state = WAITING
        self.sync_step = 0
        self.synced = False
        self.motors = False
        self.sonar_on = False
        self.sonar_cycle_s = robot.sonar_cycle_ms / 1000
        self.sonar_index = 0
        self.next_fire = math.inf
        self.next_sip = math.inf
        self.pending: list[SentReading] = []
        self.last_packet_t = 0.0
        self.watchdog_tripped = False
        self.commands: list[tuple[float, CommandPacket]] = []
        self.opens = 0
        self.readings_fired = 0
        self.sips_made = 0

    # ------------------------------------------------------------ transport events
    def connection_made(self, now: float) -> None:
        """A new client (TCP accept): the handshake starts over."""
        self.connection_lost(now)

    def connection_lost(self, now: float) -> None:
        """The client went away: as CLOSE."""
        self.advance(now)
        self._to_waiting()
        self.receiver.reset()
        self._last_rx = None

    def data_received(self, data: bytes, now: float) -> list[Outgoing]:
        """Bytes from the client at robot time ``now``: the packets sent in reply.

        Time is advanced to ``now`` first, so SIPs that fell due come first. Bytes that
        arrive more than :data:`GAP_S` after the previous ones do not complete a frame
        begun before the pause.
        """
        out = self.advance(now)
        packets = []
        if self._last_rx is not None and now - self._last_rx > GAP_S and self.receiver.pending:
            packets.extend(self.receiver.flush())
        self._last_rx = now
        packets.extend(self.receiver.data_received(data))
        for packet in packets:
            try:
                cmd = arcos.decode_command(packet)
            except arcos.ArcosError:
                continue
            self.last_packet_t = now
            self.watchdog_tripped = False
            out.extend(self._handle(cmd, now))
        return out

    def advance(self, now: float) -> list[Outgoing]:
        """Run the robot up to robot time ``now``: motion, sonar firings, SIPs due."""
        out: list[Outgoing] = []
        while self.t + STEP_S <= now + 1e-9:
            self.kin.step(STEP_S)
            self.t = round(self.t + STEP_S, 9)
            while self.sonar_on and self.t + 1e-9 >= self.next_fire:
                self._fire()
                self.next_fire += self.sonar_cycle_s
            if self.state == OPEN and self.t + 1e-9 >= self.next_sip:
                out.append(self._sip())
                self.next_sip += SIP_PERIOD_S
            if (self.state == OPEN and not self.watchdog_tripped
                    and self.t - self.last_packet_t > WATCHDOG_S):
                self.watchdog_tripped = True
                self.kin.stop()
        return out

    @property
    def next_event_s(self) -> float:
        """Robot time of the next SIP or firing (to size a transport's wait)."""
        return min(self.next_sip, self.next_fire, self.t + 0.05)

    # ------------------------------------------------------------ protocol
    def _to_waiting(self) -> None:
        self.state = WAITING
        self.sync_step = 0
        self.synced = False
        self.motors = False
        self.sonar_on = False
        self.next_fire = self.next_sip = math.inf
        self.pending.clear()
        self.kin.stop()

    def _handle(self, cmd: CommandPacket, now: float) -> list[Outgoing]:
        n = cmd.number
        if self.state == WAITING:
            return self._handle_sync(cmd, now)
        self.commands.append((now, cmd))
        if n == Command.CLOSE:
            self._to_waiting()
        elif n == Command.ENABLE:
            self.motors = bool(cmd.argument)
            if not self.motors:
                self.kin.stop()
        elif n in _LIMITS and isinstance(cmd.argument, int):
            _LIMITS[n](self.kin, cmd.argument)
        elif n == Command.SETO:
            self.kin.reset_odometry()
        elif n in _MOTIONS and isinstance(cmd.argument, int):
            if self.motors:  # motion only with the motors enabled
                _MOTIONS[n](self, cmd.argument)
        elif n == Command.STOP:
            self.kin.stop()
        elif n == Command.ESTOP:
            self.kin.emergency_stop()
        elif n == Command.SONAR:
            on = bool(cmd.argument) if cmd.argument is not None else True
            if on and not self.sonar_on:
                self.next_fire = self.t
            if not on:
                self.next_fire = math.inf
            self.sonar_on = on
        elif n == Command.SONAR_CYCLE and isinstance(cmd.argument, int) and cmd.argument > 0:
            self.sonar_cycle_s = cmd.argument / 1000
        elif n == Command.CONFIG:
            return [Outgoing(self._config(), "config", now)]
        # PULSE, OPEN while open, HOSTBAUD, BATTERYINFO (62), unknown: nothing
        return []

    def _handle_sync(self, cmd: CommandPacket, now: float) -> list[Outgoing]:
        n = cmd.number
        if self.synced:
            if n == Command.OPEN:
                self.commands.append((now, cmd))
                self._open(now)
                return []
            self.synced = False
            self.sync_step = 0
        if n == Command.SYNC0 and cmd.argument is None:
            self.sync_step = 1
            return [Outgoing(arcos.sync0(), "sync", now)]
        if n == Command.SYNC1 and cmd.argument is None and self.sync_step == 1:
            self.sync_step = 2
            return [Outgoing(arcos.sync1(), "sync", now)]
        if n == Command.SYNC2 and cmd.argument is None and self.sync_step == 2:
            self.sync_step = 0
            self.synced = True
            reply = arcos.encode_sync2_reply(self.name, self.robot_class, self.robot.name)
            return [Outgoing(reply, "sync", now)]
        self.sync_step = 0  # out of order (e.g. a client's CLOSE first): start over
        return []

    def _open(self, now: float) -> None:
        self.state = OPEN
        self.synced = False
        self.opens += 1
        self.last_packet_t = now
        self.watchdog_tripped = False
        self.pending.clear()
        self.next_sip = self.t + SIP_PERIOD_S
        # Sonar on from OPEN, as MobileSim does (EmulatePioneer turns it on at the start of
        # each session): ARIA never sends SONAR 1 at connect (ArRobot sends SONAR only from
        # enableSonar()/disableSonar()), it assumes the sonar is on.
        self.sonar_on = True
        self.sonar_index = 0
        self.next_fire = self.t

    # ------------------------------------------------------------ headings
    def _units(self, th_rad: float) -> float:
        """Heading units (4096 per turn) of an odometric heading."""
        return th_rad / self.angle_conv

    def _head_target_rad(self, head_deg: int) -> float:
        """The odometric heading HEAD ``head_deg`` asks for, reached the shorter way round.

        HEAD is in the robot's raw frame, true degrees of the firmware's heading (the
        SIP's wrapped THPOS). ARIA sends it so: ``ArRobot::stateReflector`` turns the
        heading asked for (by ``setHeading``, and by ``setDeltaHeading``, which adds the
        delta to ``getTh()`` and is sent as HEAD, never DHEAD) into ``rawTh``, the degrees
        of ``AngleConvFactor x THPOS``, rounded to whole degrees. Read with ARIA's 0.00153
        that is 0.26 % off the true heading (under 0.5 deg), well within ``isHeadingDone``'s
        3 deg.
        """
        now = self._units(self.kin.odo_th_rad)
        goal = self._units(math.radians(head_deg))
        turn = arcos.unwrap_heading_delta(goal - arcos.unwrap_heading_delta(now))
        return self.kin.odo_th_rad + turn * self.angle_conv

    # ------------------------------------------------------------ sonar and SIPs
    def _fire(self) -> None:
        k = self.sonar_index
        mount = self.robot.sonars[k]
        self.sonar_index = (k + 1) % len(self.robot.sonars)
        if self.scene is None:
            mm = self.params.r_max_m * 1000
        else:
            from ..sim.sonar import fire_batch

            xy, heading = self.kin.sensor_pose(mount)
            mm = float(fire_batch(np.array([xy]), np.array([heading]), self.scene, self.params, self.rng)[0])
        raw = int(round(mm / self.range_conv))
        tx, ty, tth = self.kin.true_pose_in_start_frame()
        self.pending.append(SentReading(k, raw, self.t, tx, ty, tth))
        self.readings_fired += 1

    def odometry(self) -> tuple[float, float, float]:
        """Exact odometric pose x_mm, y_mm, th_deg (-180, 180]."""
        k = self.kin
        return k.odo_x_mm, k.odo_y_mm, _fix_deg(math.degrees(k.odo_th_rad))

    def _sip(self) -> Outgoing:
        k = self.kin
        x_raw = int(round(k.odo_x_mm / self.dist_conv)) & 0x7FFF
        y_raw = int(round(k.odo_y_mm / self.dist_conv)) & 0x7FFF
        th_raw = arcos.unwrap_heading_delta(int(round(self._units(k.odo_th_rad))))
        w_rad = math.radians(k.w)
        left = (k.v - w_rad / self.diff_conv) / self.vel_conv
        right = (k.v + w_rad / self.diff_conv) / self.vel_conv
        stall = 0
        if k.stalled:
            stall |= 0x0001 | 0x0100
        if k.bumped_rear:
            stall |= 0x0002
        if k.bumped_front:
            stall |= 0x0200
        flags = (0x01 if self.motors else 0) | (0x02 if self.sonar_on else 0)
        control = 0
        if k.head_target_rad is not None:
            control = arcos.unwrap_heading_delta(int(round(self._units(k.head_target_rad))))
        readings = tuple(self.pending)
        self.pending.clear()
        sip = Sip(
            moving=k.moving, x=x_raw, y=y_raw, th=th_raw,
            left_vel=int(round(left)), right_vel=int(round(right)),
            battery=130, stall_and_bumps=stall, control=control, flags=flags, compass=0,
            sonars=tuple(SonarReading(r.sonar, min(r.range_mm, 0xFFFF)) for r in readings),
            grip_state=0, anport=0, analog=0, digin=0, digout=0, battery_x10=130,
            charge_state=0, rot_vel=int(round(k.w * 10)), fault_flags=0,
        )
        self.sips_made += 1
        return Outgoing(arcos.encode_sip(sip), "sip", self.t, readings, self.odometry())

    def _config(self) -> bytes:
        k, lim = self.kin, self.kin.limits
        cfg = ConfigPacket(
            robot_type=self.robot_class, subtype=self.robot.name, serial_number="SG-0001", four_mots=0,
            rot_vel_top=int(lim.rot_vel_top_deg_s), trans_vel_top=int(lim.trans_vel_top_mm_s),
            rot_accel_top=300, trans_accel_top=1000, pwm_max=1000, name=self.name,
            sip_cycle_time=int(SIP_PERIOD_S * 1000), host_baud=0, aux1_baud=0, has_gripper=0,
            front_sonar=1, rear_sonar=0, low_battery=110, rev_count=16384,
            watchdog=int(WATCHDOG_S * 1000), normal_mpacs=0, stall_val=255, stall_count=0,
            joy_vel=300, joy_rot_vel=50, rot_vel_max=int(k.w_max), trans_vel_max=int(k.v_max),
            rot_accel=int(k.rot_accel), rot_decel=int(k.rot_decel), rot_kp=0, rot_kv=0, rot_ki=0,
            trans_accel=int(k.trans_accel), trans_decel=int(k.trans_decel), trans_kp=0, trans_kv=0,
            trans_ki=0, front_bumps=1, rear_bumps=1, has_charger=0,
            sonar_cycle=int(round(self.sonar_cycle_s * 1000)), reset_baud=0, gyro_type=0,
            drift_factor=0, aux2_baud=0, aux3_baud=0, ticks_mm=0, shutdown_voltage=110,
            firmware_version="sonargrid-sim",
        )
        return arcos.encode_config(cfg)
