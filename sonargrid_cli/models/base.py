"""What every sensor-model class shares, derived from its registry entry instead of written per model.

A model class is a frozen dataclass of its parameters (with their defaults and docs) and a
``name``; :class:`SensorModel` gives it the rest from the entry of that name: its
invariants checked on construction, the parameter vector the kernels take, the cone and
Region-1 extent the geometry table must serve, and P(s|O) anywhere.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .evaluate import evaluate
from .registry import check_parameters, get


class SensorModel:
    """Base of a model's dataclass (see the module)."""

    name: ClassVar[str] = ""

    def __post_init__(self) -> None:
        check_parameters(self)  # the entry's constraints: the invariants written once

    def params(self) -> np.ndarray:
        """The parameters in the entry's order: the vector every kernel and ``reading`` take."""
        return np.array([float(getattr(self, n)) for n in get(self.name).parameters], dtype=np.float64)

    def _extent(self) -> tuple[float, float]:
        columns = {n: np.asarray(float(getattr(self, n))) for n in get(self.name).parameters}
        cone, halfwidth = get(self.name).extent(columns)
        return float(cone), float(halfwidth)

    @property
    def cone_deg(self) -> float:
        """Half-width of the cone the table must serve, degrees (the entry's ``extent``)."""
        return self._extent()[0]

    @property
    def region1_halfwidth(self) -> float:
        """How far past the echo the table must reach, cells (the entry's ``extent``)."""
        return self._extent()[1]

    def p_occupied(self, r, alpha, s, free=False) -> np.ndarray:
        """P(s|O) with broadcasting: r and s in cells, alpha in degrees (0 <= alpha <= 180)."""
        return evaluate(self.name, self.params(), r, alpha, s, free)
