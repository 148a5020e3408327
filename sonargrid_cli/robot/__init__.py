"""A virtual AmigoBot that speaks ARCOS on a pseudo-terminal or TCP (``sonargrid sim-robot``).

- :mod:`.server`: the protocol state machine, fed bytes and time, no I/O;
- :mod:`.kinematics`: motion under acceleration limits, odometry, wall contact;
- :mod:`.faults`: corrupted, dropped and silenced packets, seeded;
- :mod:`.transport`: the pty and TCP endpoints and the real-time loop;
- :mod:`.truth`: the robot's truth log (what it fired where, what it sent intact).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..se2 import check_pose
from .faults import FaultInjector, FaultSpec, parse_faults
from .kinematics import Kinematics, MotionLimits
from .server import OPEN, WAITING, Outgoing, SentReading, VirtualAmigo
from .transport import PtyEndpoint, TcpEndpoint, parse_hostport, serve
from .truth import CommandLog, TruthLog

__all__ = [
    "FaultSpec", "FaultInjector", "parse_faults", "Kinematics", "MotionLimits", "VirtualAmigo",
    "Outgoing", "SentReading", "WAITING", "OPEN", "PtyEndpoint", "TcpEndpoint", "serve",
    "parse_hostport", "TruthLog", "CommandLog", "build_robot", "random_streams",
]


def random_streams(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """(sonar noise, faults) streams of ``seed``; independent of each other."""
    sonar, faults = (np.random.default_rng(s) for s in np.random.SeedSequence([seed, 4]).spawn(2))
    return sonar, faults


def build_robot(world: str | Path | None, robot: str | Path = "amigo-sh",
                start_pose: tuple[float, float, float] = (1.0, 2.0, 0.0),
                rng: np.random.Generator | None = None) -> VirtualAmigo:
    """A :class:`VirtualAmigo` in ``world`` (None: an empty world) at ``start_pose`` (m, m, deg)."""
    from ..logs.robots import load_robot
    from ..sim.sonar import build_scene
    from ..formats.sonar_params import SonarParams, params_with
    from ..formats.world import load_world

    profile = load_robot(robot)
    base = SonarParams(r_max_m=profile.max_range_mm / 1000)
    scene, walls = None, None
    if world is not None:
        w = load_world(world)
        params = params_with(w.sonar_overrides, base, source=w.path)
        scene = build_scene(w)
        walls = np.array([[*wall.start, *wall.end] for wall in w.walls], dtype=float).reshape(-1, 4)
    else:
        params = base
    try:
        start_pose = check_pose(start_pose)
    except ValueError as exc:
        raise ParameterError(f"start pose: {exc}") from None
    return VirtualAmigo(profile, scene, start_pose, params, rng, walls=walls)
