"""Errors raised by the ARCOS codecs, so callers can tell bad bytes from bad arguments."""

from __future__ import annotations

from ..errors import ParameterError, SonargridError

__all__ = ["ArcosError", "FrameError", "DecodeError", "ParameterError"]


class ArcosError(SonargridError):
    """Base of every error raised by :mod:`sonargrid_cli.arcos`."""


class FrameError(ArcosError, ValueError):
    """Bytes that are not one well-formed ``FA FB COUNT ID data CK_HI CK_LO`` frame."""


class DecodeError(ArcosError, ValueError):
    """A well-framed packet whose content does not fit the expected layout."""
