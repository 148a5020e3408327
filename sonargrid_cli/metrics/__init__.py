"""Map goodness measures: pure numpy functions on posterior grids.

Grids are float arrays indexed ``grid[iy, ix]`` with values in [0, 1], 0.5 meaning
unknown. The exact definitions are in ``shared/spec/metrics.md``:

- ground-free, from the paper: :func:`vsdns` / :func:`vsdns_from_moments`
  (``vsdns``), :func:`derivative_noise` (``noise``), :func:`binary_agreement` /
  :func:`map_agreement` (``agreement``);
- ground-free, added: :func:`mean_entropy` (``entropy``);
- against a true map: :func:`map_score`, :func:`baron_correlation`,
  :func:`occupied_f1` (``truth``);
- over a sweep: :func:`histogram_choice`, :func:`minimum_choice`,
  :func:`mean_choice`, :func:`spearman`, :func:`regret` (``selection``).

Array problems raise :class:`MetricInputError`, bad options
:class:`~sonargrid_cli.errors.ParameterError`; both are ``ValueError`` and
``SonargridError``.
"""

from ._validate import MetricInputError
from .agreement import Agreement, binary_agreement, map_agreement
from .entropy import cell_entropy, mean_entropy
from .noise import derivative_cells, derivative_noise
from .selection import (
    DEFAULT_BINS,
    HistogramChoice,
    Regret,
    histogram_choice,
    mean_choice,
    minimum_choice,
    regret,
    spearman,
)
from .truth import (
    MAP_SCORE_CLIP,
    OccupiedScores,
    baron_correlation,
    map_score,
    map_score_cells,
    occupied_f1,
    occupied_scores,
)
from .vsdns import (
    MOMENT_RTOL,
    UNKNOWN_VALUE,
    cell_moments,
    sigma_from_moments,
    vsdns,
    vsdns_from_moments,
)

__all__ = [
    "MetricInputError",
    "Agreement",
    "binary_agreement",
    "map_agreement",
    "cell_entropy",
    "mean_entropy",
    "derivative_cells",
    "derivative_noise",
    "DEFAULT_BINS",
    "HistogramChoice",
    "Regret",
    "histogram_choice",
    "mean_choice",
    "minimum_choice",
    "regret",
    "spearman",
    "MAP_SCORE_CLIP",
    "OccupiedScores",
    "baron_correlation",
    "map_score",
    "map_score_cells",
    "occupied_f1",
    "occupied_scores",
    "MOMENT_RTOL",
    "UNKNOWN_VALUE",
    "cell_moments",
    "sigma_from_moments",
    "vsdns",
    "vsdns_from_moments",
]
