"""What the subcommands share: turning library errors into one clear line."""

from __future__ import annotations

import functools

import click

from ..errors import SonargridError


def one_line_errors(func):
    """Run a command body, turning a ``SonargridError`` into a click error (one line, exit 1)."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except SonargridError as exc:
            raise click.ClickException(str(exc)) from None

    return wrapper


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
