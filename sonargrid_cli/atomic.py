"""Write a file whole or not at all: into a temporary file beside it, then renamed into place.

A crash or Ctrl-C mid-write leaves the old file (or none), never a torn one.
"""

from __future__ import annotations

import os
from pathlib import Path


def write_atomically(path: str | Path, write) -> Path:
    """Call ``write(binary_file)`` on a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        with open(tmp, "wb") as out:
            write(out)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
