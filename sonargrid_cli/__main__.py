"""``python -m sonargrid_cli`` runs the ``sonargrid`` command."""

from .cli import main

main()
