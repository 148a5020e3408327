"""The ``sonargrid`` command: a thin click layer over the library.

Subcommands are imported only when used (click's lazy-loading pattern), so
``sonargrid map`` does not pay for the simulator's or the report's imports.
"""

from __future__ import annotations

import os
import warnings
from importlib import import_module

import click

from .. import __version__
from .common import one_line

# command name -> (module in this package, click object in it, the first line of its help: what
# `sonargrid --help` lists without importing every command; a test keeps it equal to the command's)
COMMANDS = {
    "simulate": ("simulate_cmd", "simulate", "Simulate RUNS sonar logs of an AmigoBot driving through WORLD."),
    "record": ("record_cmd", "record",
               "Record sonar readings and odometry poses from an ARCOS robot into a sonarlog."),
    "sim-robot": ("sim_robot_cmd", "sim_robot",
                  "Serve a virtual AmigoBot over the ARCOS protocol until Ctrl-C or SIGTERM."),
    "import": ("import_cmd", "import_group", "Turn recordings made by other tools into sonar logs."),
    "map": ("map_cmd", "map_command", "Build one evidence-grid map of LOG with a sensor model."),
    "stats": ("stats_cmd", "stats", "Per-sonar facts of LOG (and LOG2 beside it, with their difference)."),
    "sweep": ("sweep_cmd", "sweep", "Sweep a sensor model's parameters over a log (CONFIG, default the bundled paper)."),
    "report": ("report_cmd", "report", "Write the report of a sweep (RUN_DIR, default runs/paper)."),
    "study": ("study_cmd", "study",
              "Simulate, sweep and judge every world and seed of a study (CONFIG, default configs/study.yaml)."),
}


def _one_line_warnings(previous):
    """A ``warnings.showwarning`` printing a ``UserWarning`` (the library's warnings to the
    user, e.g. a torn final log line) as ``warning: MESSAGE`` on stderr, without the
    source line; other categories go to ``previous``."""

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, UserWarning):
            click.echo(f"warning: {one_line(str(message))}", err=True)
        else:
            previous(message, category, filename, lineno, file, line)

    return show


class _Group(click.Group):
    """Loads subcommands lazily, and turns an unexpected error (a bug) into one line.

    ``SONARGRID_DEBUG=1`` shows the traceback instead. While a command runs, the
    library's warnings print as one line each (``warning: ...``); the previous
    ``warnings.showwarning`` is restored afterwards, so library use is unaffected.
    """

    def list_commands(self, ctx):
        return list(COMMANDS)

    def get_command(self, ctx, name):
        if name not in COMMANDS:
            return None
        module_name, attribute, _ = COMMANDS[name]
        return getattr(import_module(f".{module_name}", __name__), attribute)

    def format_commands(self, ctx, formatter):
        """The command list of ``sonargrid --help`` as click writes it, from :data:`COMMANDS`' first
        lines: importing every command for its help took 2 s."""
        from click.utils import make_default_short_help

        limit = formatter.width - 6 - max(len(name) for name in COMMANDS)
        with formatter.section("Commands"):
            formatter.write_dl([(name, make_default_short_help(summary, limit))
                                for name, (_, _, summary) in COMMANDS.items()])

    def invoke(self, ctx):
        with warnings.catch_warnings():  # restores showwarning (and the filters) on the way out
            warnings.showwarning = _one_line_warnings(warnings.showwarning)
            return self._invoke(ctx)

    def _invoke(self, ctx):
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
