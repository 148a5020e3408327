"""The ``sonargrid`` command: a thin click layer over the library."""

from __future__ import annotations

import os

import click

from .. import __version__


class _Group(click.Group):
    """Turns an unexpected error (a bug) into one line; SONARGRID_DEBUG=1 shows the traceback."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except (click.ClickException, click.exceptions.Exit, click.Abort, SystemExit, KeyboardInterrupt):
            raise
        except Exception as exc:
            if os.environ.get("SONARGRID_DEBUG"):
                raise
            raise click.ClickException(
                f"internal error: {type(exc).__name__}: {exc} (set SONARGRID_DEBUG=1 for the traceback)"
            ) from None


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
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
    ("sweep_cmd", "sweep"),
    ("report_cmd", "report"),
    ("record_cmd", "record"),
    ("sim_robot_cmd", "sim_robot"),
    ("import_cmd", "import_group"),
]

_register()
