"""A study: the same sweep in several simulated worlds and seeds, and one cross-world verdict.

Data flow: study config -> per world and seed, simulate two runs -> sweep them (the
sweep package, resumable) -> per-case rows (``verdict.case_rows``) -> the cross-world
table (``verdict.across``) -> files (``write``). A sweep of several model x fusion runs
(``configs/study-peers.yaml``) adds, per case, each combination's best map and ground-free
picks (``peers.case_rows``) and across cases their paired comparison (``peers.across``).
"""

from .config import StudyCase, StudyConfig, load_study

__all__ = ["StudyCase", "StudyConfig", "load_study", "run_study"]


def __getattr__(name: str):
    """``run_study`` on first use: the runner imports the simulator (and scipy), which the report's
    use of ``study.peers`` and ``study.verdict`` does not need."""
    if name == "run_study":
        from .runner import run_study

        return run_study
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
