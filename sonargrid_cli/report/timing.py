"""Wall and CPU seconds of the report's phases and figures, for ``benchmarks/bench_report.py``.

Kept on the :class:`~.build.ReportOutcome`, never written into the report: two reports of
one run stay byte for byte the same.
"""

from __future__ import annotations

import time
from contextlib import contextmanager


@contextmanager
def timed(into: dict, name: str):
    """Add the wall and CPU seconds (this process, every thread) of the ``with`` body to ``into[name]``."""
    wall, cpu = time.perf_counter(), time.process_time()
    try:
        yield
    finally:
        before = into.get(name, (0.0, 0.0))
        into[name] = (before[0] + time.perf_counter() - wall, before[1] + time.process_time() - cpu)


def timed_call(fn, *args, **kwargs) -> tuple[float, float]:
    """Call ``fn``; return its wall and CPU seconds (its result is dropped: a figure writes a file)."""
    seconds: dict = {}
    with timed(seconds, "call"):
        fn(*args, **kwargs)
    return seconds["call"]
