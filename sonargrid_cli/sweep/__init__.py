"""Parameter sweeps: the config (``config``), preparation, per-point evaluation, storage and the runner."""

from .config import SweepConfig, load_config, parse_config
from .runner import SweepOutcome, run_sweep

__all__ = ["SweepConfig", "SweepOutcome", "load_config", "parse_config", "run_sweep"]
