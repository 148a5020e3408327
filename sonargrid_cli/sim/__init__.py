"""The simulated AmigoBot experiment: worlds, the physical sonar model, drives, odometry.

``world`` loads walls and materials, ``beam`` tabulates the transducer pattern,
``sonar`` turns one firing into a reading (sonar-physics.md), ``drive`` and
``motion`` move the robot and integrate its odometry, and ``experiment`` puts them
together into one logged run.
"""

from .drive import Drive, VelocityCommand, drive_from_dict, load_drive
from .experiment import COLUMNS, simulate_run, true_map
from .motion import Calibration, OdometryNoise, draw_calibration, simulate_motion
from .sonar import Scene, SonarParams, build_scene, fire, fire_batch, params_with
from .world import Material, Wall, World, load_world, rasterize, transform_world, wedges, world_from_dict

__all__ = [
    "COLUMNS", "Calibration", "Drive", "Material", "OdometryNoise", "Scene", "SonarParams",
    "VelocityCommand", "Wall", "World", "build_scene", "draw_calibration", "drive_from_dict",
    "fire", "fire_batch", "load_drive", "load_world", "params_with", "rasterize",
    "simulate_motion", "simulate_run", "transform_world", "true_map", "wedges", "world_from_dict",
]
