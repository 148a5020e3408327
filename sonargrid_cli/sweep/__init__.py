"""Parameter sweeps: the config (``config``), preparation, per-point evaluation, storage and the runner.

The names below are imported on first use: a worker process imports ``sweep.evaluate``
alone, without the config's and the runner's libraries (pandas, joblib).
"""

import importlib

_NAMES = {"SweepConfig": ".config", "load_config": ".config", "parse_config": ".config",
          "SweepOutcome": ".runner", "run_sweep": ".runner"}

__all__ = sorted(_NAMES)


def __getattr__(name: str):
    if name in _NAMES:
        return getattr(importlib.import_module(_NAMES[name], __name__), name)
    try:  # a submodule (``sweep.config``), as an eager import would have left it
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise  # the submodule exists, one of its imports is missing: say which
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def __dir__():
    return sorted({*globals(), *_NAMES})
