"""Geometry: the grid, sensor poses and the precomputed reading/cell table."""

from .grid import Grid, fit_grid
from .poses import Readings, sensor_readings
from .table import GeometryTable, build_table

__all__ = ["GeometryTable", "Grid", "Readings", "build_table", "fit_grid", "sensor_readings"]
