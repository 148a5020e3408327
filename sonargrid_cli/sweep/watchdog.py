"""Workers that die with their sweep, and keep their warm state while it runs.

loky keeps idle workers alive for minutes and does not notice when the sweep's process is
killed (SIGKILL runs no clean-up), leaving each worker's memory-mapped tables and maps
(hundreds of MB) held. :func:`watch_parent`, the workers' initializer, starts a daemon
thread that polls the worker's parent pid and ends the worker as soon as the sweep is gone.
"""

from __future__ import annotations

import os
import threading
import time

POLL_S = 0.2


def _watch(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(POLL_S)
    os._exit(0)  # the sweep is gone: nobody will read this worker's results


def watch_parent(parent: int) -> None:
    """End this process when ``parent`` (the sweep's pid) is no longer its parent (a worker initializer)."""
    if os.getppid() != parent:  # not started by the sweep itself: nothing to watch
        return
    threading.Thread(target=_watch, args=(parent,), name="sonargrid-watchdog", daemon=True).start()



#: RSS growth (bytes) after a worker's first task that loky takes for a leak. The first
#: task is the warm-up (imports only); the memory-mapped tables the later tasks touch
#: count in RSS (93 MB for the paper's logs, 1.5 GB at 400 x 400 cells), and loky's
#: default, 300 MB, restarted workers mid-sweep, losing their loaded kernels and tables.
WORKER_GROWTH_ALLOWED = 2**40


def init_worker(parent: int) -> None:
    """The loky workers' initializer: watch the sweep (:func:`watch_parent`) and raise loky's
    leak threshold to :data:`WORKER_GROWTH_ALLOWED` (a worker is ended with its sweep instead)."""
    from joblib.externals.loky import process_executor

    process_executor._MAX_MEMORY_LEAK_SIZE = WORKER_GROWTH_ALLOWED
    watch_parent(parent)
