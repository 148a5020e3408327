"""Where the bundled configs and data live, whether run from a checkout or installed."""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
DATA_DIR = PACKAGE_DIR / "data"
CONFIGS_DIR = PACKAGE_DIR.parent / "configs"
PAPER_RUN_DIR = DATA_DIR / "paper-room"
