"""Sensor models: P(s|O) of a cell given a reading, as fixed in spec/sensor-models.md."""

from ..errors import ParameterError
from .proposed import ParameterizedModel
from .standard import StandardModel

MODELS = {"proposed": ParameterizedModel, "standard": StandardModel}
PARAMETER_NAMES = {
    "proposed": ("p1", "p2", "p3", "p4", "p5"),
    "standard": ("beta", "tolerance", "max_occupied", "max_range"),
}


def make_model(name: str, **params):
    """Build a model by name, naming an unknown model or parameter in the error."""
    if name not in MODELS:
        raise ParameterError(f"unknown model {name!r} (choose from {', '.join(MODELS)})")
    unknown = sorted(set(params) - set(PARAMETER_NAMES[name]))
    if unknown:
        raise ParameterError(
            f"unknown parameter {unknown[0]!r} for the {name} model "
            f"(its parameters: {', '.join(PARAMETER_NAMES[name])})")
    return MODELS[name](**{k: float(v) for k, v in params.items()})


__all__ = ["MODELS", "PARAMETER_NAMES", "ParameterizedModel", "StandardModel", "make_model"]
