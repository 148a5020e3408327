"""Map goodness measures: pure numpy functions on posterior grids.

Grids are float arrays indexed ``grid[iy, ix]`` with values in [0, 1], 0.5 meaning
unknown. The exact definitions are in ``shared/spec/metrics.md``:

- ground-free, from the paper: :func:`literal_vsdns_from_moments` (results
  column ``vsdns``) and :func:`vsdns` / :func:`vsdns_from_moments` (column
  ``vsdns_seen``) (``vsdns``), :func:`derivative_noise` /
  :func:`derivative_noise_known` (``noise``), :func:`binary_agreement` /
  :func:`map_agreement` / :func:`occupied_agreement` (``agreement``);
- ground-free, added: :func:`mean_entropy` (``entropy``);
- against a true map: :func:`map_score`, :func:`baron_correlation`,
  :func:`occupied_f1`, :func:`truth_auc`, :func:`truth_ll` (``truth``);
- held-out prediction (readings a map was not built from): module ``heldout``;
- over a sweep: :func:`histogram_choice`, :func:`minimum_choice`,
  :func:`mean_choice`, :func:`lexicographic_choice`, :func:`spearman` (and its :func:`average_ranks`), :func:`regret` (``selection``);
- task truth, what a robot can do with a map: :func:`localisation_scores` with
  :class:`LocalisationOptions` (``localisation``, Monte Carlo localisation of log b in each
  map) and :func:`navigation_scores` with :class:`NavigationOptions` (``navigation``, paths
  planned on each map, judged in the truth);
- the paper's printed results beside ours, for a report: module ``reproduction``.

Array problems raise :class:`MetricInputError`, bad options
:class:`~sonargrid_cli.errors.ParameterError`; both are ``ValueError`` and
``SonargridError``.

The ``selection`` names (pandas) are imported on first use: a sweep's workers score maps
and never rank them, so they start without pandas. The task-truth names are imported on
first use too (scipy.ndimage and their compiled kernels are needed only when asked for).
"""

import importlib

from ._validate import MetricInputError
from .agreement import Agreement, OccupiedAgreement, binary_agreement, map_agreement, occupied_agreement
from .entropy import cell_entropy, mean_entropy
from .noise import derivative_cells, derivative_noise, derivative_noise_known
from .truth import (
    FREE,
    MAP_SCORE_CLIP,
    OCCUPIED,
    UNOBSERVABLE,
    OccupiedScores,
    baron_correlation,
    map_score,
    map_score_cells,
    occupied_f1,
    occupied_scores,
    split_truth,
    truth_auc,
    truth_ll,
)
from .vsdns import (
    MOMENT_RTOL,
    UNKNOWN_VALUE,
    cell_moments,
    literal_sigma_from_moments,
    literal_vsdns,
    literal_vsdns_from_moments,
    sigma_from_moments,
    vsdns,
    vsdns_from_moments,
)

__all__ = [
    "MetricInputError",
    "Agreement",
    "OccupiedAgreement",
    "binary_agreement",
    "map_agreement",
    "occupied_agreement",
    "cell_entropy",
    "mean_entropy",
    "derivative_cells",
    "derivative_noise",
    "derivative_noise_known",
    "DEFAULT_BINS",
    "HistogramChoice",
    "Regret",
    "average_ranks",
    "histogram_choice",
    "lexicographic_choice",
    "mean_choice",
    "minimum_choice",
    "regret",
    "spearman",
    "MAP_SCORE_CLIP",
    "OccupiedScores",
    "baron_correlation",
    "map_score",
    "split_truth",
    "OCCUPIED",
    "FREE",
    "UNOBSERVABLE",
    "map_score_cells",
    "occupied_f1",
    "truth_auc",
    "truth_ll",
    "occupied_scores",
    "MOMENT_RTOL",
    "UNKNOWN_VALUE",
    "cell_moments",
    "literal_sigma_from_moments",
    "literal_vsdns",
    "literal_vsdns_from_moments",
    "sigma_from_moments",
    "vsdns",
    "vsdns_from_moments",
    "LOCALISATION_COLUMNS",
    "LocalisationOptions",
    "localisation_scores",
    "NAVIGATION_COLUMNS",
    "NavigationOptions",
    "navigation_scores",
]

_SELECTION = ("DEFAULT_BINS", "HistogramChoice", "Regret", "average_ranks", "histogram_choice", "lexicographic_choice",
              "mean_choice", "minimum_choice", "regret", "spearman")
_TASK_TRUTH = {name: ".localisation" for name in ("LOCALISATION_COLUMNS", "LocalisationOptions", "localisation_scores")}
_TASK_TRUTH.update({name: ".navigation" for name in ("NAVIGATION_COLUMNS", "NavigationOptions", "navigation_scores")})
_LAZY = {**{name: ".selection" for name in _SELECTION}, **_TASK_TRUTH}


def __dir__():
    return sorted({*globals(), *_LAZY})


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
