"""The options of the bundled fusion rules: one schema per rule, each field with its default.

A light module (no numba): the sweep config and ``map --option`` check options against these
before any kernel is compiled, and the rules' builders take their defaults from here.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from ..validation import Schema


class NoOptions(Schema):
    """The options of a rule without any."""


class HimmOptions(Schema):
    """HIMM's growth-rate operator and Borenstein and Koren's constants (I+ = 3, I- = 1, CVs 0..15)."""

    gro: bool = False
    increment: Annotated[float, Field(gt=0)] = 3.0  # I+, added at the echo cell
    decrement: Annotated[float, Field(gt=0)] = 1.0  # I-, taken from the axis cells before it
    ceiling: Annotated[float, Field(gt=0)] = 15.0  # the largest certainty value (the map is CV / ceiling)


class RosLayerOptions(Schema):
    """ROS range_sensor_layer's ``clear_on_max_reading`` (off, as in its .cfg)."""

    clear_on_max_reading: bool = False
