"""The sweep's loky workers keep their warm state: loky must not take the tables for a leak."""

from joblib import Parallel, delayed

from sonargrid_cli.sweep import runner
from sonargrid_cli.sweep.watchdog import WORKER_GROWTH_ALLOWED


def _leak_threshold() -> int:
    from joblib.externals.loky import process_executor

    return process_executor._MAX_MEMORY_LEAK_SIZE


def test_workers_allow_the_memory_mapped_tables_to_grow_their_rss():
    # loky's default (300 MB) restarted workers mid-sweep once the first task (the warm-up,
    # imports only) had set the reference and the later ones touched the tables' pages
    with runner._backend("loky", None, 2):
        seen = Parallel()(delayed(_leak_threshold)() for _ in range(4))
    assert seen == [WORKER_GROWTH_ALLOWED] * 4
    assert WORKER_GROWTH_ALLOWED >= 2 * 1024**3  # the 400 x 400 benchmark's tables are 1.5 GB
