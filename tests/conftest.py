"""What every test module shares: running the CLI and checking its one-line errors.

CliRunner never prints a traceback (it keeps the exception in ``result.exception``),
so ``"Traceback" not in result.output`` cannot fail. ``one_line_error`` checks what a
user would see instead: the exit code, exactly one line on stderr, ``Error: ...``,
never ``internal error``, and the words (file, key, reason) the line must name.
"""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from sonargrid_cli.cli import main


def run_cli(*args, input=None, env=None):
    """``sonargrid ARGS...`` in-process; arguments are turned into strings."""
    return CliRunner().invoke(main, [str(a) for a in args], input=input, env=env)


def one_line_error(result, *words, code=1) -> str:
    """The error line of a failed command: exit ``code``, one ``Error:`` line on stderr besides
    any ``warning:`` lines (for a usage error, exit 2, the last line), no internal error,
    naming ``words``."""
    assert result.exit_code == code, (result.exit_code, result.output)
    assert not isinstance(result.exception, Exception) or isinstance(result.exception, SystemExit), \
        repr(result.exception)
    lines = [line for line in result.stderr.strip().splitlines() if not line.startswith("warning: ")]
    assert lines, "nothing on stderr"
    if code == 1:
        assert len(lines) == 1, result.stderr
    line = lines[-1]
    assert line.startswith("Error: "), line
    assert "internal error" not in line, line
    for w in words:
        assert str(w) in line, (w, line)
    return line


@pytest.fixture
def cli():
    """The CLI runner as a fixture: ``cli(*args)``."""
    return run_cli


@pytest.fixture
def expect_error():
    """``expect_error(result, *words, code=1)``: see ``one_line_error``."""
    return one_line_error


@pytest.fixture(autouse=True, scope="session")
def _figure_cache_of_the_session(tmp_path_factory):
    """Reports drawn by the tests keep their model figures in a cache of the session's own, never the
    user's (``report.figure_cache``); the processes the tests start inherit it."""
    from sonargrid_cli.report.figure_cache import ENV_VAR

    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(ENV_VAR, str(tmp_path_factory.mktemp("figure-cache")))
        yield
