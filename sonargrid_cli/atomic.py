"""Write a file whole or not at all: into a temporary file beside it, then renamed into place.

A crash, Ctrl-C or power loss mid-write leaves the old file (or none), never a torn one.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path


def write_atomically(path: str | Path, write) -> Path:
    """Call ``write(binary_file)`` on a temporary file beside ``path``, then rename it to ``path``.

    A symbolic link at ``path`` is written through (its target is replaced), as ``open``
    would; the temporary name is unique per call, so threads may write side by side.
    """
    path = Path(path)
    target = Path(os.path.realpath(path))
    tmp = target.with_name(f".{target.name}.tmp-{uuid.uuid4().hex[:12]}")
    try:
        with open(tmp, "wb") as out:
            write(out)
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
