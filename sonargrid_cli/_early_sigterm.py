"""SIGTERM noted from the first moment of ``sonargrid sweep``, acted on once the sweep can act.

Importing the package takes numba's import (half a second or more), and a SIGTERM then
would kill the sweep by the signal. The package's ``__init__`` calls :func:`install`
first thing when the process is the ``sonargrid sweep`` command (the console script or
``python -m sonargrid_cli``): the signal is only noted, and the sweep command, once its
own handler is in place, stops as interrupted (exit 130) if one came. Nothing of the
package is imported here.
"""

from __future__ import annotations

import os
import signal
import sys

received = False


def _note(signum, frame) -> None:
    global received
    received = True


def is_sweep_command(argv: list[str], orig_argv: list[str] | None = None) -> bool:
    """Whether ``argv`` is ``sonargrid sweep ...`` or ``python -m sonargrid_cli sweep ...``.

    (While ``python -m`` imports the package, ``argv[0]`` is ``-m``; ``orig_argv``, the
    interpreter's own command line, says which module.)
    """
    if argv[1:2] != ["sweep"]:
        return False
    program = os.path.basename(argv[0])
    if program == "-m":
        orig = list(orig_argv or [])
        return any(a == "-m" and b == "sonargrid_cli" for a, b in zip(orig, orig[1:]))
    return program in ("sonargrid", "sonargrid.exe", "sonargrid-script.py")


def install() -> None:
    """Note SIGTERM instead of dying by it, if this process is the sweep command."""
    if not is_sweep_command(sys.argv, getattr(sys, "orig_argv", None)):
        return
    try:
        signal.signal(signal.SIGTERM, _note)
    except (ValueError, OSError):  # not the main thread, or no such signal here
        pass
