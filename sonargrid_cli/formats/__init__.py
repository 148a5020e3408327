"""The simulated experiment's file formats: worlds (walls, materials, the echo model's
overrides), drives (segments compiled to velocity commands and their ideal path); and ROS
map_server maps (``rosmap``), read as a truth and written for RViz and nav2.

Below the simulator, so that scoring against a world (``sweep/truth.py``), recording a
drive (``record/``), the virtual robot (``robot/``) and the study read them without
importing the simulation.
"""
