"""The simulated AmigoBot experiment: worlds, the physical sonar model, drives, odometry.

``world`` loads walls and materials, ``beam`` tabulates the transducer pattern,
``sonar`` turns one firing into a reading (sonar-physics.md), ``drive`` and
``motion`` move the robot and integrate its odometry, ``path`` gives the ideal path
of a drive and ``clearance`` refuses one that runs into a wall, and ``experiment``
puts them together into one logged run.
"""

from .clearance import Contact, check_clearance, first_contact
from ..formats.drive import Drive, VelocityCommand, drive_from_dict, load_drive
from .experiment import COLUMNS, simulate_run, true_map
from .motion import Calibration, OdometryNoise, draw_calibration, simulate_motion
from ..formats.path import advance, sample_path
from .sonar import Scene, build_scene, fire, fire_batch
from ..formats.sonar_params import SonarParams, params_with
from ..formats.world import (MATERIALS, Material, Wall, World, load_world, rasterize, transform_world, wedges,
                    world_from_dict)

__all__ = [
    "COLUMNS", "Calibration", "Contact", "Drive", "MATERIALS", "Material", "OdometryNoise", "Scene", "SonarParams",
    "VelocityCommand", "Wall", "World", "advance", "build_scene", "check_clearance", "draw_calibration", "drive_from_dict",
    "fire", "fire_batch", "first_contact", "load_drive", "load_world", "params_with", "rasterize",
    "sample_path", "simulate_motion", "simulate_run", "transform_world", "true_map", "wedges", "world_from_dict",
]
