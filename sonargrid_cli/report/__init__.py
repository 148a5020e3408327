"""``sonargrid report``: the paper's figures and tables from a sweep, and whether a
ground-free measure finds good maps where the truth is known.

Data flow: :mod:`.run` reads the run directory; :mod:`.tables` and
:mod:`.truth_analysis` compute the numbers; :mod:`.figures_models` and
:mod:`.figures_sweep` draw, in worker processes (:mod:`.drawing`), the model figures once per
installation (:mod:`.figure_cache`); :mod:`.document` holds
the sections, which :mod:`.html` and :mod:`.markdown` render; :mod:`.build` puts it together
(:mod:`.timing`: the seconds of its phases, for the benchmark).
"""

from .build import ReportOutcome, build_report
from .run import MapSource, Run, open_run

__all__ = ["MapSource", "ReportOutcome", "Run", "build_report", "open_run"]
