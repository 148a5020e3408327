"""Models and fusion rules from other installed packages, through entry points.

A package declares a model under ``sonargrid.models`` and a rule under ``sonargrid.fusion``
(its ``entry_points.txt``, as ``pip install`` leaves it); each entry point names a module
that registers on import, or the registry's own object (registered here).
"""

from __future__ import annotations

import warnings
from importlib.metadata import entry_points


def discover(group: str, kind: str, registry: dict, entry_type: type, register) -> tuple[str, ...]:
    """Load ``group``'s entry points into ``registry`` (``name -> entry``) by ``register``.

    One that fails to load is a warning naming it (``kind`` says what it is), never the
    end of the program; a name already registered is left as it is. Returns the names added.
    """
    added = []
    for point in entry_points(group=group):
        before = set(registry)
        try:
            loaded = point.load()
            if isinstance(loaded, entry_type) and loaded.name not in registry:
                register(loaded)
        except Exception as exc:  # another package's bug must not stop sonargrid
            warnings.warn(f"{kind} plugin {point.name!r} ({point.value}) did not load: {type(exc).__name__}: {exc}",
                          RuntimeWarning, stacklevel=3)
            continue
        added += sorted(set(registry) - before)
    return tuple(added)
