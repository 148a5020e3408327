"""Draw the report's figures in worker processes while the report computes the rest.

Drawing (matplotlib, pure Python for the most part) is about half of a report's CPU time
and holds the GIL, so threads would not overlap it; processes do. The workers are forked
(Linux): they start in milliseconds with every module the report imported, where a
spawned interpreter would import matplotlib, numpy and the package again (about 2 s of
CPU each). Elsewhere, or with ``workers=0``, each figure is drawn where it is asked for.
A figure's function gets only picklable data and writes its own PNG (``path=``).
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path

from .timing import timed_call

#: Worker processes at most: the report has about a dozen figures of a fraction of a second each.
MAX_WORKERS = 2


def default_workers() -> int:
    """One worker per core this process may run on, up to :data:`MAX_WORKERS`; 0 (draw in this
    process) where workers cannot be forked."""
    if not sys.platform.startswith("linux"):
        return 0
    return min(len(os.sched_getaffinity(0)), MAX_WORKERS)


class Drawer:
    """Runs figure functions ``fn(*args, path=PATH, **kwargs)``; a context manager that, on a clean
    exit, waits for every figure and raises the first error of a worker.

    ``seconds`` maps each figure written (its file's stem) to its wall and CPU seconds.
    """

    def __init__(self, workers: int | None = None):
        workers = default_workers() if workers is None else workers
        self._pool = (ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"))
                      if workers > 0 else None)
        self._pending: list[tuple[str, Future]] = []
        self.seconds: dict[str, tuple[float, float]] = {}

    def draw(self, fn, *args, path: Path, **kwargs) -> Path:
        """Draw ``fn``'s figure to ``path`` (now, or in a worker); returns ``path``."""
        if self._pool is None:
            self.seconds[Path(path).stem] = timed_call(fn, *args, path=path, **kwargs)
        else:
            self._pending.append((Path(path).stem, self._pool.submit(timed_call, fn, *args, path=path, **kwargs)))
        return path

    def wait(self) -> None:
        """Block until every figure asked for is written; a worker's error is raised here."""
        pending, self._pending = self._pending, []
        for name, future in pending:
            self.seconds[name] = future.result()

    def __enter__(self) -> "Drawer":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                self.wait()
        finally:
            if self._pool is not None:
                self._pool.shutdown(wait=True, cancel_futures=True)
