"""``python -m sonargrid_cli`` runs the ``sonargrid`` command; so does the console script (:func:`run`)."""

import os
import sys

from .cli import main
from .cli.common import EXIT_INTERRUPTED


def run() -> None:
    """The ``sonargrid`` command. One that was interrupted exits at once with 130.

    By then the command has left its state on disk (a sweep's chunks and manifest, its workers
    stopped). Left to finish normally, the interpreter killed itself with SIGINT afterwards in
    some runs (strace: ``kill(self, SIGINT)`` after the 'interrupted' line; 2 of 12 sweeps sent
    SIGTERM 2 s in), which a caller sees as death by the signal instead of exit 130.
    """
    try:
        main()
    except SystemExit as exc:
        if exc.code == EXIT_INTERRUPTED:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(EXIT_INTERRUPTED)
        raise


if __name__ == "__main__":
    run()
