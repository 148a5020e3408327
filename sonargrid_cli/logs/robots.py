"""Robot profiles: sonar mounts and ARCOS conversion factors, from ``configs/robots``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, ClassVar

from pydantic import BeforeValidator, Field, model_validator

from ..errors import InputError
from ..resources import CONFIGS_DIR
from ..validation import Positive, Schema, fail, numbers, validate
from ..yamlfile import load_yaml

ROBOTS_DIR = CONFIGS_DIR / "robots"

#: ARIA's built-in AngleConvFactor (2 pi / 4096 rounded to 0.001534, ``ArRobotParams``), for a
#: profile that names none; ARIA's params files override it (``amigo*.p``, ``p3dx.p``: 0.00153).
#: A profile's factor is how ARIA reads headings (``record --heading-units aria``); the robot
#: itself counts 4096 units per turn (``arcos.TRUE_ANGLE_CONV``), and sim-robot encodes so.
ARIA_DEFAULT_ANGLE_CONV = 0.001534


@dataclass(frozen=True)
class RobotProfile:
    """What the rest of the tool needs to know about one robot model."""

    name: str
    sonars: tuple[tuple[float, float, float], ...]  # (x_mm, y_mm, heading_deg) per sonar
    used_sonars: tuple[int, ...]
    conversions: dict = field(default_factory=dict)
    radius_mm: float = 180.0
    max_velocity_mm_s: float = 1000.0
    max_rot_velocity_deg_s: float = 300.0
    max_range_mm: float = 5000.0
    sonar_cycle_ms: float = 40.0
    description: str = ""
    angle_conv_factor: float = ARIA_DEFAULT_ANGLE_CONV  # ARIA's AngleConvFactor, rad per unit (as ARIA reads)

    def conversion(self, key: str) -> float:
        """A conversion factor; ``"angle"`` is :attr:`angle_conv_factor`."""
        if key == "angle":
            return self.angle_conv_factor
        return float(self.conversions[key])


def _angle_conv(value, *, at=()):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise fail(f"must be a positive finite number (got {value!r})", *at)
    return float(value)


Mount = numbers(3, "[x_mm, y_mm, heading_deg]")


class RobotSchema(Schema):
    """A robot profile file; ``angle_conv_factor`` may also be given as ``conversions.angle``."""

    what: ClassVar[str] = "robot"
    name: str
    description: str = RobotProfile.description
    sonars: Annotated[list[Mount], Field(min_length=1)]
    used_sonars: list[Annotated[int, Field(ge=0)]] | None = None
    conversions: dict[str, float] = {}
    angle_conv_factor: Annotated[float, BeforeValidator(_angle_conv)] | None = None
    radius_mm: Positive = RobotProfile.radius_mm
    width_mm: Positive | None = None  # documented, unused
    length_mm: Positive | None = None
    max_velocity_mm_s: Positive = RobotProfile.max_velocity_mm_s
    max_rot_velocity_deg_s: Positive = RobotProfile.max_rot_velocity_deg_s
    max_range_mm: Positive = RobotProfile.max_range_mm
    sonar_cycle_ms: Positive = RobotProfile.sonar_cycle_ms

    @model_validator(mode="after")
    def _consistent(self):
        for i, k in enumerate(self.used_sonars or ()):
            if k >= len(self.sonars):
                raise fail(f"sonar {k} is not on the robot (it has sonars 0-{len(self.sonars) - 1})", "used_sonars", i)
        if "angle" in self.conversions:
            if self.angle_conv_factor is not None:
                raise fail("give angle_conv_factor or conversions.angle, not both", "angle_conv_factor")
            _angle_conv(self.conversions["angle"], at=("conversions", "angle"))
        return self

    def profile(self) -> RobotProfile:
        conversions = dict(self.conversions)
        angle = conversions.pop("angle", self.angle_conv_factor or ARIA_DEFAULT_ANGLE_CONV)
        used = range(len(self.sonars)) if self.used_sonars is None else self.used_sonars
        return RobotProfile(**self.model_dump(exclude={"width_mm", "length_mm", "sonars", "used_sonars", "conversions",
                                                       "angle_conv_factor"}), sonars=tuple(self.sonars),
                            used_sonars=tuple(used), conversions=conversions, angle_conv_factor=float(angle))


def available_robots() -> list[str]:
    return sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml"))


def load_robot(name_or_path: str | Path) -> RobotProfile:
    """Load a profile by name (``amigo-sh``) or by path to a YAML file."""
    path = Path(name_or_path)
    if not path.suffix:
        path = ROBOTS_DIR / f"{name_or_path}.yaml"
        if not path.is_file():
            raise InputError(None, f"robot profile: unknown robot {str(name_or_path)!r} (known: "
                             f"{', '.join(available_robots())}; or give a profile's .yaml path)")
    return validate(RobotSchema, load_yaml(path, "robot")).profile()
