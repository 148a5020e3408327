"""What the subcommands share: turning library and OS errors into one clear line."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import click

from ..atomic import naming_output, write_error_reason  # noqa: F401 (naming_output: for the commands)
from ..errors import SonargridError
from ..se2 import check_pose

#: The exit status of a command stopped by Ctrl-C or SIGTERM (128 + SIGINT, as a shell reports it).
EXIT_INTERRUPTED = 130


def one_line(message: str) -> str:
    """``message`` on one line: a safety net for messages that carry a multi-line text."""
    lines = [line.strip() for line in str(message).splitlines() if line.strip()]
    return " ".join(lines)


def os_error_message(exc: OSError) -> str:
    """``FILE: reason`` (``FILE -> FILE2: reason`` for a rename or copy) for an OS error."""
    reason = write_error_reason(exc)
    if exc.filename is None:
        return reason
    where = str(exc.filename)
    if getattr(exc, "filename2", None) is not None:
        where = f"{where} -> {exc.filename2}"
    return f"{where}: {reason}"


def one_line_errors(func):
    """Run a command body, turning a ``SonargridError`` or an ``OSError`` (an unwritable or
    impossible path, a full disk...) into a click error: one line, exit 1."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except SonargridError as exc:
            raise click.ClickException(one_line(str(exc))) from None
        except OSError as exc:
            raise click.ClickException(one_line(os_error_message(exc))) from None

    return wrapper


def make_dir(path: Path) -> None:
    """Create ``path`` and its parents, or raise a one-line error saying which part is not a directory."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        for part in (path, *path.parents):
            if part.exists() and not part.is_dir():
                raise click.ClickException(f"{part}: exists and is not a directory") from None
        raise


def parse_pair(value: str | None, sep: str, kind, option: str):
    """Parse ``AxB`` or ``A,B`` into a pair, or raise a BadParameter naming the option."""
    if value is None:
        return None
    parts = value.split(sep)
    try:
        if len(parts) != 2:
            raise ValueError
        return kind(parts[0]), kind(parts[1])
    except ValueError:
        raise click.BadParameter(f"expected two values separated by {sep!r} (got {value!r})",
                                 param_hint=option) from None


def parse_start_pose(ctx, param, value: str | None):
    """A click callback: ``X,Y,TH`` (metres, metres, degrees) as three finite floats, or None."""
    if value is None:
        return None
    try:
        return check_pose([float(p) for p in value.split(",")])
    except ValueError:
        raise click.BadParameter(f"expected X,Y,TH: three finite numbers, metres, metres, degrees "
                                 f"(got {value!r})", ctx=ctx, param=param) from None


def check_output(path: Path | None, option: str, force: bool) -> None:
    """Refuse, before any work, an output file ``option`` names that is a directory, lies in no
    directory, or exists without ``--force``."""
    if path is None:
        return
    if path.is_dir():
        raise click.BadParameter(f"{path} is a directory; give a file name", param_hint=option)
    if not path.absolute().parent.is_dir():
        raise click.BadParameter(f"{path.parent}: no such directory", param_hint=option)
    if path.exists() and not force:
        raise click.ClickException(f"{path} exists (use --force to overwrite)")


def check_can_create(path: Path) -> None:
    """Fail early, in one line, when the file ``path`` could not be created.

    An existing ``path`` is left to the command's own overwrite checks; a missing folder
    to the command (it may create it). A folder that is a file, or one that refuses new
    files (``/proc``, read-only, no permission), is an error before any work is done.
    """
    path = Path(path)
    if path.exists():
        return
    parent = path.parent
    for part in (parent, *parent.parents):
        if part.exists():
            if not part.is_dir():
                raise click.ClickException(f"{part}: exists and is not a directory")
            break
    if not parent.is_dir():
        return
    with open(path, "x"):  # an OSError here is turned into one line by one_line_errors
        pass
    path.unlink()


class FiniteFloat(click.FloatRange):
    """A float option that refuses NaN and infinity (click's FloatRange lets NaN through:
    every comparison with NaN is false), with an optional range as ``click.FloatRange``."""

    name = "finite float"

    def convert(self, value, param, ctx):
        number = super().convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return number


def scheduler_option(ctx, param, value):
    """``--scheduler``'s check (``sweep`` and ``study``): a dask address, ``tcp://HOST:PORT``."""
    from ..sweep.config import check_scheduler

    try:
        return None if value is None else check_scheduler(value)
    except ValueError as exc:
        raise click.BadParameter(str(exc), ctx=ctx, param=param) from None
