"""``sonargrid --help``: every command listed with the first line of its own help, none imported."""

from __future__ import annotations

import subprocess
import sys

import click
import pytest

from sonargrid_cli.cli import COMMANDS, main


@pytest.mark.parametrize("name", list(COMMANDS))
def test_the_listed_first_line_is_the_commands_own(name):
    command = main.get_command(click.Context(main), name)
    assert command.short_help is None  # else click would list that instead
    assert COMMANDS[name][2] == command.help.split("\n\n")[0].strip()


def test_the_top_level_help_lists_every_command_without_importing_one():
    code = ("import sys\nfrom click.testing import CliRunner\nfrom sonargrid_cli.cli import main\n"
            "out = CliRunner().invoke(main, ['--help']).output\n"
            "print(out)\nprint(sorted(m for m in sys.modules if m.endswith('_cmd')))")
    lines = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.splitlines()
    assert lines[-1] == "[]"  # no command module was imported for the list
    listed = [line.split()[0] for line in lines[lines.index("Commands:") + 1:-1] if line.startswith("  ")]
    assert listed == list(COMMANDS)
    assert "  map        Build one evidence-grid map of LOG with a sensor model." in lines
