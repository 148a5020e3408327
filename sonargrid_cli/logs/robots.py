"""Robot profiles: sonar mounts and ARCOS conversion factors, from ``configs/robots``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError
from ..resources import CONFIGS_DIR
from ..yamlfile import read_yaml_file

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


def _angle_conv(doc: dict) -> float:
    """AngleConvFactor: ``angle_conv_factor`` (or ``conversions.angle``), else ARIA's default."""
    conversions = doc.get("conversions") or {}
    if "angle_conv_factor" in doc and "angle" in conversions:
        raise ValueError("give angle_conv_factor or conversions.angle, not both")
    value = doc.get("angle_conv_factor", conversions.get("angle", ARIA_DEFAULT_ANGLE_CONV))
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"angle_conv_factor must be a positive finite number, got {value!r}")
    return float(value)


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
    doc = read_yaml_file(path, "robot")
    if not isinstance(doc, dict):
        raise InputError(path, "a robot file must be a YAML mapping")
    try:
        sonars = tuple(tuple(float(v) for v in mount) for mount in doc["sonars"])
        if any(len(m) != 3 for m in sonars):
            raise ValueError("each sonar needs [x_mm, y_mm, heading_deg]")
        used = tuple(int(i) for i in doc.get("used_sonars", range(len(sonars))))
        if any(not 0 <= i < len(sonars) for i in used):
            raise ValueError("used_sonars names a sonar the robot does not have")
        return RobotProfile(
            name=str(doc["name"]),
            sonars=sonars,
            used_sonars=used,
            conversions={k: v for k, v in dict(doc.get("conversions") or {}).items() if k != "angle"},
            angle_conv_factor=_angle_conv(doc),
            radius_mm=float(doc.get("radius_mm", 180)),
            max_velocity_mm_s=float(doc.get("max_velocity_mm_s", 1000)),
            max_rot_velocity_deg_s=float(doc.get("max_rot_velocity_deg_s", 300)),
            max_range_mm=float(doc.get("max_range_mm", 5000)),
            sonar_cycle_ms=float(doc.get("sonar_cycle_ms", 40)),
            description=str(doc.get("description", "")),
        )
    except KeyError as exc:
        raise InputError(path, f"bad robot profile: missing the key {exc}") from None
    except (TypeError, ValueError) as exc:
        raise InputError(path, f"bad robot profile: {exc}") from None
