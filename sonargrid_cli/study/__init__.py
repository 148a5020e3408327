"""A study: the same sweep in several simulated worlds and seeds, and one cross-world verdict.

Data flow: study config -> per world and seed, simulate two runs -> sweep them (the
sweep package, resumable) -> per-case rows (``verdict.case_rows``) -> the cross-world
table (``verdict.across``) -> files (``write``). A sweep of several model x fusion runs
(``configs/study-peers.yaml``) adds, per case, each combination's best map and ground-free
picks (``peers.case_rows``) and across cases their paired comparison (``peers.across``).
"""

from .config import StudyCase, StudyConfig, load_study
from .runner import run_study

__all__ = ["StudyCase", "StudyConfig", "load_study", "run_study"]
