"""sonargrid: sonar occupancy-grid experiments.

Data flow, one sub-package per stage: ``logs`` (sonar logs and robot profiles) ->
``geometry`` (grids, sensor poses, the reading/cell table) -> ``models`` (sensor
models) -> ``fusion`` (evidence combination) -> ``metrics`` (map goodness) ->
``sweep`` (parameter sweeps) -> ``render``/``report``; ``sim`` and ``arcos`` produce
logs; ``cli`` is the thin command-line layer.
"""

__version__ = "0.1.0"

from . import _early_sigterm  # noqa: E402

_early_sigterm.install()  # before numba's import: a SIGTERM in it is noted, not fatal (``sonargrid sweep`` only)

from . import compiled_cache as _compiled_cache  # noqa: E402

_compiled_cache.configure_when_imported()  # as numba is imported: before any compiled function is defined
