"""Where sonargrid keeps what it can always make again: ``$XDG_CACHE_HOME/sonargrid``, else
``~/.cache/sonargrid`` (numba's compiled kernels, the report's model figures)."""

from __future__ import annotations

import os
from pathlib import Path


def user_cache_dir() -> Path:
    """The user's sonargrid cache directory (not made here)."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "sonargrid"
