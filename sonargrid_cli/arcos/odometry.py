"""Odometry from SIPs, integrated the way ARIA's ``ArRobot::processMotorPacket`` does.

The robot reports x and y as 15-bit counters in its own odometric frame and the
heading in 4096 units per turn. ARIA never uses those values absolutely: it
takes the difference from the previous SIP, unwraps it (x/y at 15 bits, the
heading at one turn), converts it with the robot's DistConvFactor and
AngleConvFactor and adds it to an *encoder pose*. The deltas are already in the
odometric frame, so they are added without rotation. The pose a client sees is
the encoder pose seen from the pose of the first SIP: ARIA sets an
``ArTransform`` that maps the first encoder pose to (0, 0, 0), which translates
*and rotates* by the first heading.

Heading units (``/work/shared/spec/arcos.md``, "Headings"): the firmware's unit is a
4096th of a turn, :data:`TRUE_ANGLE_CONV` = 2 pi / 4096 rad, whatever a client's
parameter file says. ARIA's params/amigo*.p and p3dx.p carry :data:`ARIA_PARAMS_ANGLE_CONV`
= 0.00153, a rounding of it: ARIA reads every heading 0.26 % low (4096 units are
359.06 deg). Integrators decode true headings by default; ``heading_units="aria"``
(:meth:`OdometryIntegrator.for_robot`) reads them as ARIA does, to compare with ARIA logs.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from ..se2 import wrap_deg
from .errors import ParameterError

__all__ = [
    "ANGLE_CONV_FACTOR",
    "TRUE_ANGLE_CONV",
    "ARIA_PARAMS_ANGLE_CONV",
    "HEADING_UNITS",
    "HEADING_UNIT_CHOICES",
    "angle_conv_for",
    "Pose",
    "unwrap_xy_delta",
    "unwrap_heading_delta",
    "OdometryIntegrator",
]

#: Heading units per turn (the firmware's unit).
HEADING_UNITS = 4096
#: The firmware's heading unit, rad: exactly 2 pi / 4096, so 4096 units are one turn.
TRUE_ANGLE_CONV = 2 * math.pi / HEADING_UNITS
#: The default of :class:`OdometryIntegrator`: true headings.
ANGLE_CONV_FACTOR = TRUE_ANGLE_CONV
#: ARIA's params/amigo.p, amigo-sh.p and p3dx.p ``AngleConvFactor`` (rad per unit): a rounding
#: of 2 pi / 4096, 0.26 % low; what ``heading_units="aria"`` decodes with for those robots.
ARIA_PARAMS_ANGLE_CONV = 0.00153
#: How a client may read THPOS: ``"true"`` (2 pi / 4096) or ``"aria"`` (the profile's
#: ``angle_conv_factor``, ARIA's parameter-file value).
HEADING_UNIT_CHOICES = ("true", "aria")
_XY_MODULUS = 0x8000
_XY_WRAP = 0x1000


def unwrap_xy_delta(delta: int) -> int:
    """Unwrap a raw x or y difference of two 15-bit counters (ARIA's rule).

    ``if d > 0x1000: d -= 0x8000`` and then ``if d < -0x1000: d += 0x8000``,
    one after the other as in ARIA, so every true step within +-0x1000 units
    (4 m per SIP on an ``amigo-sh``) is recovered. A difference in
    (0x1000, 0x7000) comes out unchanged, as it does in ARIA.

    Examples
    --------
    >>> unwrap_xy_delta(0x7FCE - 0x0000)
    -50
    >>> unwrap_xy_delta(0x0010 - 0x7FF0)
    32
    """
    if delta > _XY_WRAP:
        delta -= _XY_MODULUS
    if delta < -_XY_WRAP:
        delta += _XY_MODULUS
    return delta


def angle_conv_for(heading_units: str, robot=None) -> float:
    """Rad per THPOS unit for a way of reading headings.

    Parameters
    ----------
    heading_units : {'true', 'aria'}
        ``'true'``: the firmware's unit, 2 pi / 4096 (:data:`TRUE_ANGLE_CONV`).
        ``'aria'``: as ARIA reads it, the robot profile's ``angle_conv_factor`` (its
        parameter file's AngleConvFactor, 0.00153 for the bundled robots).
    robot : RobotProfile, optional
        Needed for ``'aria'``.

    Examples
    --------
    >>> angle_conv_for("true") * 4096 == 2 * math.pi
    True
    """
    if heading_units == "true":
        return TRUE_ANGLE_CONV
    if heading_units == "aria":
        if robot is None:
            raise ParameterError("heading units 'aria' need a robot profile (its angle_conv_factor)")
        return float(robot.angle_conv_factor)
    raise ParameterError(f"heading units must be one of {', '.join(HEADING_UNIT_CHOICES)}, "
                         f"got {heading_units!r}")


def unwrap_heading_delta(delta: int) -> int:
    """Bring a heading difference into [-2048, 2048) units (wraps at 4096).

    Examples
    --------
    >>> unwrap_heading_delta(1 - 4095)
    2
    """
    return (delta + HEADING_UNITS // 2) % HEADING_UNITS - HEADING_UNITS // 2


@dataclass(frozen=True)
class Pose:
    """A planar pose: x, y in mm and heading in degrees, CCW, in (-180, 180]."""

    x_mm: float
    y_mm: float
    th_deg: float


class OdometryIntegrator:
    """Turn a stream of raw SIP positions into ARIA's pose.

    Parameters
    ----------
    dist_conv : float
        DistConvFactor, mm per position unit (``amigo`` 0.5083, ``amigo-sh`` 1.0).
    angle_conv : float, optional
        Rad per heading unit: by default the firmware's 2 pi / 4096 (true headings);
        ARIA reads with its parameter file's AngleConvFactor (0.00153).

    Notes
    -----
    The first SIP anchors the pose at (0, 0, 0). Raw deltas are summed as
    integers and converted once, so long runs do not drift in floating point.
    :attr:`encoder_pose` is ARIA's ``getEncoderPose()`` (odometric frame,
    starting at the first SIP's converted raw values); :attr:`pose` is
    ``getPose()``.

    Examples
    --------
    >>> odo = OdometryIntegrator(dist_conv=1.0)
    >>> odo.update(100, 0, 0)
    Pose(x_mm=0.0, y_mm=0.0, th_deg=0.0)
    >>> odo.update(150, 0, 0).x_mm
    50.0
    """

    def __init__(self, dist_conv: float, angle_conv: float = ANGLE_CONV_FACTOR):
        for name, v in (("dist_conv", dist_conv), ("angle_conv", angle_conv)):
            if not (isinstance(v, numbers.Real) and math.isfinite(v) and v > 0):
                raise ParameterError(f"{name} must be a positive finite number, got {v!r}")
        self.dist_conv = float(dist_conv)
        self.angle_conv = float(angle_conv)
        self.reset()

    @classmethod
    def for_robot(cls, robot, heading_units: str = "true") -> "OdometryIntegrator":
        """An integrator with a robot profile's factors.

        Parameters
        ----------
        robot : RobotProfile
            A profile from :func:`sonargrid_cli.logs.robots.load_robot` (anything with its
            ``conversion(name)`` and ``angle_conv_factor``): ``arcos`` reads bytes, the
            caller reads the profile's file.
        heading_units : {'true', 'aria'}, optional
            See :func:`angle_conv_for`: true headings (default) or as ARIA reads them.
        """
        return cls(robot.conversion("distance"), angle_conv_for(heading_units, robot))

    def reset(self) -> None:
        """Forget all SIPs; the next one anchors the pose again."""
        self._last: tuple[int, int, int] | None = None
        self._first: tuple[int, int, int] | None = None
        self._sum_x = 0
        self._sum_y = 0
        self._sum_th = 0
        self.updates = 0

    @property
    def anchored(self) -> bool:
        """Whether a first SIP has been seen."""
        return self._first is not None

    def update(self, x: int, y: int, th: int) -> Pose:
        """Add one SIP's raw position and return the new pose.

        Parameters
        ----------
        x, y : int
            XPOS, YPOS as sent (only the low 15 bits are used).
        th : int
            THPOS, heading units.

        Returns
        -------
        Pose
        """
        x, y, th = int(x) & 0x7FFF, int(y) & 0x7FFF, int(th)
        if self._last is None:
            self._first = (x, y, th)
        else:
            lx, ly, lth = self._last
            self._sum_x += unwrap_xy_delta(x - lx)
            self._sum_y += unwrap_xy_delta(y - ly)
            self._sum_th += unwrap_heading_delta(th - lth)
        self._last = (x, y, th)
        self.updates += 1
        return self.pose

    def update_sip(self, sip) -> Pose:
        """:meth:`update` from a decoded :class:`~sonargrid_cli.arcos.sip.Sip`."""
        return self.update(sip.x, sip.y, sip.th)

    def _deg(self, units: int) -> float:
        return math.degrees(self.angle_conv * units)

    @property
    def encoder_pose(self) -> Pose:
        """Pose in the robot's odometric frame (ARIA ``getEncoderPose``)."""
        if self._first is None:
            return Pose(0.0, 0.0, 0.0)
        fx, fy, fth = self._first
        return Pose(
            self.dist_conv * (fx + self._sum_x),
            self.dist_conv * (fy + self._sum_y),
            wrap_deg(self._deg(fth + self._sum_th)),
        )

    @property
    def pose(self) -> Pose:
        """Pose relative to the first SIP, in mm and degrees CCW (ARIA ``getPose``)."""
        if self._first is None:
            return Pose(0.0, 0.0, 0.0)
        th0 = math.radians(wrap_deg(self._deg(self._first[2])))
        dx = self.dist_conv * self._sum_x
        dy = self.dist_conv * self._sum_y
        c, s = math.cos(th0), math.sin(th0)
        return Pose(c * dx + s * dy, -s * dx + c * dy, wrap_deg(self._deg(self._sum_th)))
