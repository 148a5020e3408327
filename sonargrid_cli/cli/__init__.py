"""The ``sonargrid`` command: a thin click layer over the library."""

from __future__ import annotations

import click

from .. import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="sonargrid")
def main() -> None:
    """Sonar occupancy-grid experiments: simulate or record sonar logs, build
    evidence-grid maps, sweep sensor-model parameters and judge the maps."""


def _register() -> None:
    from importlib import import_module

    for module_name, command_name in COMMANDS:
        try:
            module = import_module(f".{module_name}", __name__)
        except ModuleNotFoundError as exc:  # a command still being built
            if exc.name != f"{__name__}.{module_name}":
                raise
            continue
        main.add_command(getattr(module, command_name))


COMMANDS = [
    ("simulate_cmd", "simulate"),
    ("map_cmd", "map_command"),
]

_register()
