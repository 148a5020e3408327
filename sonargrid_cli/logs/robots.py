"""Robot profiles: sonar mounts and ARCOS conversion factors, from ``configs/robots``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, ClassVar

from pydantic import BeforeValidator, Field, model_validator

from ..errors import InputError
from ..resources import CONFIGS_DIR
from ..validation import Positive, Schema, as_tuple, fail, numbers, validate
from ..yamlfile import load_yaml

ROBOTS_DIR = CONFIGS_DIR / "robots"

#: ARIA's built-in AngleConvFactor (2 pi / 4096 rounded to 0.001534, ``ArRobotParams``), for a
#: profile that names none; ARIA's params files override it (``amigo*.p``, ``p3dx.p``: 0.00153).
#: A profile's factor is how ARIA reads headings (``record --heading-units aria``); the robot
#: itself counts 4096 units per turn (``arcos.TRUE_ANGLE_CONV``), and sim-robot encodes so.
ARIA_DEFAULT_ANGLE_CONV = 0.001534


def _angle_conv(value, *, at=()):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise fail(f"must be a positive finite number (got {value!r})", *at)
    return float(value)


Mount = numbers(3, "[x_mm, y_mm, heading_deg]")


class RobotProfile(Schema):
    """What the rest of the tool needs to know about one robot model (and the schema of its file)."""

    what: ClassVar[str] = "robot"
    name: str
    sonars: Annotated[tuple[Mount, ...], BeforeValidator(as_tuple), Field(min_length=1)]  # x_mm, y_mm, heading_deg
    used_sonars: Annotated[tuple[Annotated[int, Field(ge=0)], ...], BeforeValidator(as_tuple)]  # default: all
    conversions: dict[str, float] = {}
    radius_mm: Positive = 180.0
    width_mm: Positive | None = None  # documented, unused
    length_mm: Positive | None = None
    max_velocity_mm_s: Positive = 1000.0
    max_rot_velocity_deg_s: Positive = 300.0
    max_range_mm: Positive = 5000.0
    sonar_cycle_ms: Positive = 40.0
    description: str = ""
    # ARIA's AngleConvFactor, rad per unit (as ARIA reads); a file may give it as conversions.angle
    angle_conv_factor: Annotated[float, BeforeValidator(_angle_conv)] = ARIA_DEFAULT_ANGLE_CONV

    @model_validator(mode="before")
    @classmethod
    def _defaults(cls, data):
        if isinstance(data, dict) and "used_sonars" not in data and isinstance(data.get("sonars"), list):
            data = data | {"used_sonars": list(range(len(data["sonars"])))}
        conversions = data.get("conversions") if isinstance(data, dict) else None
        if isinstance(conversions, dict) and "angle" in conversions:
            if "angle_conv_factor" in data:
                raise fail("give angle_conv_factor or conversions.angle, not both", "angle_conv_factor")
            angle = _angle_conv(conversions["angle"], at=("conversions", "angle"))
            data = data | {"angle_conv_factor": angle, "conversions": {k: v for k, v in conversions.items() if k != "angle"}}
        return data

    @model_validator(mode="after")
    def _used_sonars_exist(self):
        for i, k in enumerate(self.used_sonars):
            if k >= len(self.sonars):
                raise fail(f"sonar {k} is not on the robot (it has sonars 0-{len(self.sonars) - 1})", "used_sonars", i)
        return self

    def conversion(self, key: str) -> float:
        """A conversion factor; ``"angle"`` is :attr:`angle_conv_factor`."""
        if key == "angle":
            return self.angle_conv_factor
        return float(self.conversions[key])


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
    return validate(RobotProfile, load_yaml(path, "robot"))
