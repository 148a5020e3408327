"""Sensor models: P(s|O) of a cell given a reading, as fixed in spec/sensor-models.md.

Each model's module registers it (:mod:`.registry`); importing this package registers
the five built-in models.
"""

from . import proposed, standard, elfes, ros, mrpt  # noqa: F401, I001  (each registers its model, in this order)
from .elfes import ElfesModel
from .mrpt import MrptModel
from .proposed import ParameterizedModel
from . import registry
from .registry import MODELS, ModelEntry, Parameter, fill_log_facts, get, make_model, register
from .ros import RosRangeModel
from .standard import StandardModel

__all__ = ["MODELS", "ElfesModel", "ModelEntry", "MrptModel", "Parameter", "ParameterizedModel",
           "RosRangeModel", "StandardModel", "fill_log_facts", "get", "make_model", "register"]

registry.discover()  # models of other installed packages (entry-point group ``sonargrid.models``)
