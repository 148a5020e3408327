"""Reading a ``.npy`` file a user (or a torn write) may have spoiled: one error type, one line.

``np.load`` fails in many ways on a bad file: ``ValueError`` or ``EOFError`` (short, not a
``.npy``, pickled), ``tokenize.TokenError`` or ``SyntaxError`` (a torn header dict),
``MemoryError`` (a header claiming a shape far larger than the data). :func:`load_npy`
memory-maps the file first, so a shape the data does not hold is refused before anything
is allocated, and turns every one of these into an :class:`InputError` naming the file.
"""

from __future__ import annotations

import tokenize
from pathlib import Path

import numpy as np

from .errors import InputError

#: What ``np.load`` raises on a spoiled file (not on a bug of ours).
LOAD_ERRORS = (OSError, ValueError, EOFError, SyntaxError, tokenize.TokenError, MemoryError)


def load_npy(path: str | Path, mmap: bool = False) -> np.ndarray:
    """The array in ``path``: memory-mapped read-only with ``mmap``, else read into memory.

    Raises
    ------
    InputError
        Naming ``path`` and why, in one line, when the file is not a readable ``.npy`` array.
    """
    try:
        array = np.load(path, mmap_mode="r", allow_pickle=False)
        if not isinstance(array, np.ndarray):
            raise ValueError("not a single .npy array")
        return array if mmap else np.array(array)
    except LOAD_ERRORS as exc:
        raise InputError(path, _reason(exc)) from None


def _reason(exc: BaseException) -> str:
    if isinstance(exc, tokenize.TokenError | SyntaxError):
        return f"torn .npy header ({type(exc).__name__})"
    if isinstance(exc, MemoryError):
        return "its header claims an array too large to read"
    text = (str(exc).splitlines() or [""])[0].strip()
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
