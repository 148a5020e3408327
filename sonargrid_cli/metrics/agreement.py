"""Agreement of two binary maps of the same path (metrics.md, section 3).

Moravec-Elfes scoring: threshold both maps, then count equal and unequal cells
over the cells known in both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import as_grid, check_same_shape, check_threshold
from .vsdns import UNKNOWN_VALUE as UNKNOWN

__all__ = ["Agreement", "binary_agreement", "map_agreement"]


@dataclass(frozen=True)
class Agreement:
    """Counts from comparing two thresholded maps.

    Attributes
    ----------
    positive : int
        Cells known in both maps with the same binary value.
    negative : int
        Cells known in both maps with different binary values.
    agreement : float
        ``positive / (positive + negative)``; NaN when no cell is known in both.
    only_a, only_b : int
        Cells known in ``a`` but unknown in ``b``, and the reverse.
    """

    positive: int
    negative: int
    agreement: float
    only_a: int
    only_b: int


def map_agreement(a, b, threshold: float = 0.5) -> Agreement:
    """Compare two maps cell by cell after thresholding them.

    Parameters
    ----------
    a, b : (ny, nx) array_like of float
        Posterior grids of the same shape, values in [0, 1].
    threshold : float, optional
        A known cell above it is occupied (1), otherwise empty (0). Unknown means
        never updated: exactly the prior, 0.5, whatever the threshold
        (spec/metrics.md section 3).

    Returns
    -------
    Agreement
        Positive, negative, agreement and the cells known in only one map.

    Examples
    --------
    >>> map_agreement([[0.9, 0.1, 0.5]], [[0.8, 0.7, 0.2]])
    Agreement(positive=1, negative=1, agreement=0.5, only_a=0, only_b=1)
    """
    ga = as_grid(a, "a")
    gb = as_grid(b, "b")
    check_same_shape(ga, gb, "a", "b")
    t = check_threshold(threshold)
    known_a = ga != UNKNOWN
    known_b = gb != UNKNOWN
    both = known_a & known_b
    occ_a = ga > t
    occ_b = gb > t
    positive = int(np.count_nonzero(both & (occ_a == occ_b)))
    negative = int(np.count_nonzero(both & (occ_a != occ_b)))
    n = positive + negative
    return Agreement(
        positive=positive,
        negative=negative,
        agreement=positive / n if n else float("nan"),
        only_a=int(np.count_nonzero(known_a & ~known_b)),
        only_b=int(np.count_nonzero(known_b & ~known_a)),
    )


def binary_agreement(a, b, threshold: float = 0.5) -> tuple[int, int, float]:
    """Positive, negative and agreement of two maps; see :func:`map_agreement`.

    Returns
    -------
    positive : int
    negative : int
    agreement : float
        NaN when no cell is known in both maps. Higher is better.
    """
    r = map_agreement(a, b, threshold)
    return r.positive, r.negative, r.agreement
