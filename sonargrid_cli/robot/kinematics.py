"""Kinematics of the virtual AmigoBot: velocity set-points reached under acceleration limits.

The robot keeps two poses: the *true* pose in the world (metres, radians) and its
*odometry* (mm, radians) in its own frame, which starts at (0, 0, 0) and is what the
SIP reports. Both integrate the same motion, so they differ only by the frame
(and by SETO, which resets the odometry alone). Besides velocity set-points it has
the two position modes of the firmware: a heading to reach (HEAD, DHEAD) and a
distance to drive (MOVE); each brakes so as to stop on its goal. Walls stop translation: a step that
would bring the robot's circle closer than its radius to a wall is refused and the
robot reports a stall and a bumper hit, as a real AmigoBot does against an obstacle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..se2 import in_frame, out_of_frame, wrap_deg

__all__ = ["MotionLimits", "Kinematics"]


@dataclass(frozen=True)
class MotionLimits:
    """Top speeds and default accelerations (ARIA ``amigo-sh.p`` and AmigOS defaults)."""

    trans_vel_top_mm_s: float = 1000.0
    rot_vel_top_deg_s: float = 300.0
    trans_accel_mm_s2: float = 300.0
    trans_decel_mm_s2: float = 300.0
    rot_accel_deg_s2: float = 100.0
    rot_decel_deg_s2: float = 100.0
    trans_vel_max_mm_s: float = 400.0  # SETV default
    rot_vel_max_deg_s: float = 100.0  # SETRV default


def _approach(value: float, target: float, accel: float, decel: float, dt: float) -> float:
    """Move ``value`` toward ``target``: ``accel`` when speeding up, ``decel`` when slowing down."""
    if value == target:
        return value
    speeding_up = abs(target) > abs(value) and (value == 0 or math.copysign(1, value) == math.copysign(1, target))
    step = (accel if speeding_up else decel) * dt
    if abs(target - value) <= step:
        return target
    return value + math.copysign(step, target - value)


def _brake_to(err: float, value: float, top: float, decel: float, dt: float, done: float,
              still: float) -> float:
    """Set-point that reaches ``err`` (distance to a goal) and stops there under ``decel``.

    0 once within ``done`` of the goal and slower than ``still``; otherwise the speed
    from which ``decel`` stops on the goal, capped by ``top`` and by one step's reach.
    The goal is planned from where this step will end (``value * dt`` nearer), so the
    one-step lag of the set-point does not overshoot it.
    """
    if abs(err) < done and abs(value) < still:
        return 0.0
    reach = math.sqrt(2 * decel * max(abs(err) - abs(value) * dt, 0.0))
    return math.copysign(min(top, reach, abs(err) / max(dt, 1e-6)), err)


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance from point ``p`` to the segments ``a[i] -> b[i]``."""
    if len(a) == 0:
        return math.inf
    d = b - a
    L2 = np.maximum((d * d).sum(axis=1), 1e-18)
    t = np.clip(((p - a) * d).sum(axis=1) / L2, 0.0, 1.0)
    q = a + t[:, None] * d
    return float(np.min(np.hypot(q[:, 0] - p[0], q[:, 1] - p[1])))


@dataclass
class Kinematics:
    """Unicycle motion with acceleration limits, in robot units (mm, deg).

    Parameters
    ----------
    start_pose : (x_m, y_m, th_deg)
        True pose in the world at power-on; odometry starts at (0, 0, 0) there.
    walls : (W, 4) array, optional
        Wall segments x0, y0, x1, y1 in metres that stop the robot.
    radius_mm : float
        The robot's radius for wall contact.
    limits : MotionLimits
    """

    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    walls: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    radius_mm: float = 180.0
    limits: MotionLimits = MotionLimits()

    def __post_init__(self):
        lim = self.limits
        self.x_m, self.y_m = float(self.start_pose[0]), float(self.start_pose[1])
        self.th_rad = math.radians(self.start_pose[2])
        self.odo_x_mm = self.odo_y_mm = self.odo_th_rad = 0.0
        self.v = 0.0  # mm/s
        self.w = 0.0  # deg/s
        self.v_target = 0.0
        self.w_target = 0.0
        self.head_target_rad: float | None = None  # HEAD/DHEAD mode (odometric heading)
        self.move_left_mm: float | None = None  # MOVE mode: signed distance still to drive
        self.trans_accel, self.trans_decel = lim.trans_accel_mm_s2, lim.trans_decel_mm_s2
        self.rot_accel, self.rot_decel = lim.rot_accel_deg_s2, lim.rot_decel_deg_s2
        self.v_max, self.w_max = lim.trans_vel_max_mm_s, lim.rot_vel_max_deg_s
        self.stalled = False
        self.bumped_front = False
        self.bumped_rear = False
        w = np.asarray(self.walls, dtype=float).reshape(-1, 4)
        self._wa, self._wb = w[:, :2], w[:, 2:]

    # ------------------------------------------------------------ commands
    def set_velocity(self, v_mm_s: float) -> None:
        """VEL: translational set-point, capped by SETV; ends a MOVE."""
        self.move_left_mm = None
        self.v_target = max(-self.v_max, min(self.v_max, float(v_mm_s)))

    def set_rot_velocity(self, w_deg_s: float) -> None:
        """RVEL: rotational set-point, capped by SETRV; leaves heading mode."""
        self.head_target_rad = None
        self.w_target = max(-self.w_max, min(self.w_max, float(w_deg_s)))

    def turn_to(self, th_rad: float) -> None:
        """Turn to the odometric heading ``th_rad`` (not wrapped: 2 pi more is one more turn)."""
        self.head_target_rad = float(th_rad)

    def move_by(self, distance_mm: float) -> None:
        """MOVE: drive ``distance_mm`` (negative: backwards) from here at up to SETV, then stop."""
        self.move_left_mm = float(distance_mm)

    def turn_by(self, dth_deg: float) -> None:
        """DHEAD: turn relative to the current heading."""
        self.head_target_rad = self.odo_th_rad + math.radians(dth_deg)

    def stop(self) -> None:
        """STOP (and the watchdog): decelerate to rest."""
        self.v_target = self.w_target = 0.0
        self.head_target_rad = None
        self.move_left_mm = None

    def emergency_stop(self) -> None:
        """E_STOP: stop at once, ignoring the deceleration limits."""
        self.stop()
        self.v = self.w = 0.0

    def reset_odometry(self) -> None:
        """SETO: odometry back to (0, 0, 0); the true pose is unchanged."""
        self.odo_x_mm = self.odo_y_mm = self.odo_th_rad = 0.0
        self.head_target_rad = None

    def set_max_velocity(self, v: float) -> None:
        self.v_max = max(0.0, min(self.limits.trans_vel_top_mm_s, abs(float(v))))
        self.v_target = max(-self.v_max, min(self.v_max, self.v_target))

    def set_max_rot_velocity(self, w: float) -> None:
        self.w_max = max(0.0, min(self.limits.rot_vel_top_deg_s, abs(float(w))))
        self.w_target = max(-self.w_max, min(self.w_max, self.w_target))

    def set_accel(self, a: float) -> None:
        """SETA: positive sets the acceleration, negative the deceleration; 0 is ignored."""
        if a > 0:
            self.trans_accel = float(a)
        elif a < 0:
            self.trans_decel = float(-a)

    def set_rot_accel(self, a: float) -> None:
        if a > 0:
            self.rot_accel = float(a)
        elif a < 0:
            self.rot_decel = float(-a)

    # ------------------------------------------------------------ state
    @property
    def moving(self) -> bool:
        """Wheels turning, or a MOVE or HEAD goal not yet reached (SIP type 0x33)."""
        return (self.v != 0.0 or self.w != 0.0 or self.move_left_mm is not None
                or (self.head_target_rad is not None and self.w_target != 0.0))

    @property
    def true_pose(self) -> tuple[float, float, float]:
        """x_m, y_m, th_rad in the world."""
        return self.x_m, self.y_m, self.th_rad

    def true_pose_in_start_frame(self) -> tuple[float, float, float]:
        """x_mm, y_mm, th_deg of the true pose in the frame of the start pose."""
        origin = (self.start_pose[0], self.start_pose[1], math.radians(self.start_pose[2]))
        x, y = in_frame(origin, self.x_m, self.y_m)
        return 1000 * float(x), 1000 * float(y), wrap_deg(math.degrees(self.th_rad - origin[2]))

    def sensor_pose(self, mount: tuple[float, float, float]) -> tuple[tuple[float, float], float]:
        """World position (m) and acoustic-axis direction (rad) of a transducer."""
        mx, my, mth = mount[0] / 1000, mount[1] / 1000, math.radians(mount[2])
        x, y = out_of_frame((self.x_m, self.y_m, self.th_rad), mx, my)
        return (float(x), float(y)), self.th_rad + mth

    # ------------------------------------------------------------ integration
    def step(self, dt: float) -> None:
        """Advance ``dt`` seconds."""
        if self.head_target_rad is not None:
            err = math.degrees(self.head_target_rad - self.odo_th_rad)
            self.w_target = _brake_to(err, self.w, self.w_max, self.rot_decel, dt, 0.05, 1.0)
        if self.move_left_mm is not None:
            left = self.move_left_mm
            self.v_target = _brake_to(left, self.v, self.v_max, self.trans_decel, dt, 0.5, 5.0)
            if self.v_target == 0.0 and abs(self.v) < 5.0:
                self.v = 0.0  # arrived: the MOVE is done
                self.move_left_mm = None
        v0, w0 = self.v, self.w
        self.v = _approach(self.v, self.v_target, self.trans_accel, self.trans_decel, dt)
        self.w = _approach(self.w, self.w_target, self.rot_accel, self.rot_decel, dt)
        ds = 0.5 * (v0 + self.v) * dt  # mm
        dth = math.radians(0.5 * (w0 + self.w) * dt)
        mid = self.th_rad + dth / 2
        nx = self.x_m + ds / 1000 * math.cos(mid)
        ny = self.y_m + ds / 1000 * math.sin(mid)
        self.stalled = self.bumped_front = self.bumped_rear = False
        if ds != 0.0:
            r = self.radius_mm / 1000
            here = _segment_distance(np.array([self.x_m, self.y_m]), self._wa, self._wb)
            there = _segment_distance(np.array([nx, ny]), self._wa, self._wb)
            if there < r and there < here:
                self.stalled = True
                self.bumped_front, self.bumped_rear = ds > 0, ds < 0
                self.v = 0.0
                ds = 0.0
        if self.move_left_mm is not None:
            self.move_left_mm -= ds
        if ds != 0.0:
            self.x_m += ds / 1000 * math.cos(mid)
            self.y_m += ds / 1000 * math.sin(mid)
            omid = self.odo_th_rad + dth / 2
            self.odo_x_mm += ds * math.cos(omid)
            self.odo_y_mm += ds * math.sin(omid)
        self.th_rad += dth
        self.odo_th_rad += dth
