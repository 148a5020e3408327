"""Write a file whole or not at all: into a temporary file beside it, then renamed into place.

A crash, Ctrl-C or power loss mid-write leaves the old file (or none), never a torn one.
A write that fails is an ``OSError`` naming the file it was writing (:func:`naming_output`:
numpy's and pyarrow's short writes name none).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import resource
import uuid
from pathlib import Path

_NUMPY_SHORT_WRITE = re.compile(r"\d+ requested and \d+ written")


def short_write_reason(path) -> str:
    """Why a write stopped short: the file reached ``ulimit -f``, or else (most likely) a full disk."""
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    try:
        at_limit = limit != resource.RLIM_INFINITY and path is not None and os.path.getsize(path) >= limit
    except OSError:
        at_limit = False
    return "file size limit exceeded" if at_limit else "write cut short (is the disk full?)"


def write_error_reason(exc: OSError, written=None) -> str:
    """The reason of a failed write, said plainly; ``written`` is the file the bytes went to
    (e.g. a temporary one), to tell ``ulimit -f`` from a full disk."""
    reason = exc.strerror or (str(exc).splitlines() or [""])[0] or type(exc).__name__
    if exc.errno == errno.EFBIG:
        return "file size limit exceeded"
    if _NUMPY_SHORT_WRITE.fullmatch(reason):  # numpy's fwrite check keeps no errno
        return short_write_reason(written if written is not None else exc.filename)
    return reason


@contextlib.contextmanager
def naming_output(path, written=None):
    """Put ``path`` in an OS error raised while writing it (``written``: the file actually
    written, when another, e.g. a temporary one): Python's and numpy's write errors (a file
    size limit, a full disk) name no file."""
    try:
        yield
    except OSError as exc:
        if exc.filename is not None:
            raise
        raise OSError(exc.errno, write_error_reason(exc, written if written is not None else path),
                      str(path)) from None


def write_atomically(path: str | Path, write) -> Path:
    """Call ``write(binary_file)`` on a temporary file beside ``path``, then rename it to ``path``.

    A symbolic link at ``path`` is written through (its target is replaced), as ``open``
    would; the temporary name is unique per call, so threads may write side by side.
    """
    path = Path(path)
    target = Path(os.path.realpath(path))
    tmp = target.with_name(f".{target.name}.tmp-{uuid.uuid4().hex[:12]}")
    try:
        with open(tmp, "wb") as out, naming_output(path, tmp):
            write(out)
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
