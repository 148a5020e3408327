"""Figures that are the same for every run (the model figures), drawn once per installation.

Figures 2, 3, 5 and the model's profiles depend on no run: on their inputs (the models
and readings they show), the package's code, numpy, matplotlib (its version, FreeType,
its settings) and Pillow. Drawing them costs about 2 s of CPU per report; a cached one is
a file copy. An entry is keyed on all of those (:func:`entry_key`; the code by each
source file's size and modification time, as Python's own bytecode cache does), written
whole or not at all, and begins with the SHA-256 of the PNG it holds, so a torn or
altered entry is found and the figure drawn again. A cache that cannot be read or written
is never an error: the figure is drawn as without one.

``SONARGRID_FIGURE_CACHE`` names another directory, or ``off`` for no cache. The default
is ``figures/`` in the user's sonargrid cache (:func:`~sonargrid_cli.user_cache.user_cache_dir`).
"""

from __future__ import annotations

import functools
import hashlib
import os
import platform
from pathlib import Path

from ..atomic import write_atomically
from ..user_cache import user_cache_dir

ENV_VAR = "SONARGRID_FIGURE_CACHE"
OFF = "off"
#: Entries kept per figure (the newest): a few installations or versions side by side, bounded.
KEEP = 3
_MAGIC = b"sonargrid figure 1\n"
_PACKAGE_DIR = Path(__file__).resolve().parents[1]


def cache_directory() -> Path | None:
    """The cache's directory, or None when ``SONARGRID_FIGURE_CACHE=off`` or there is no home."""
    chosen = os.environ.get(ENV_VAR, "")
    if chosen.strip().lower() == OFF:
        return None
    if chosen:
        return Path(chosen)
    try:
        return user_cache_dir() / "figures"
    except RuntimeError:  # no home directory to be found
        return None


def sources_stamp(package_dir: Path = _PACKAGE_DIR) -> str:
    """SHA-256 of each of the package's source files' name, size and modification time: any edit,
    upgrade or reinstall changes it."""
    digest = hashlib.sha256()
    for path in sorted(package_dir.rglob("*.py")):
        stat = path.stat()
        digest.update(f"{path.relative_to(package_dir)}\0{stat.st_size}\0{stat.st_mtime_ns}\n".encode())
    return digest.hexdigest()


@functools.cache
def drawing_environment() -> str:
    """What decides a figure's pixels besides its inputs: the package's sources, Python, numpy,
    matplotlib (version, FreeType, every setting but the backend: Agg draws regardless) and Pillow."""
    import matplotlib
    import numpy
    import PIL
    from matplotlib import ft2font

    settings = sorted((k, v) for k, v in dict.items(matplotlib.rcParams) if k != "backend")
    return repr((sources_stamp(), platform.python_version(), numpy.__version__, matplotlib.__version__,
                 ft2font.__freetype_version__, PIL.__version__, settings))


def entry_key(name: str, inputs, environment: str) -> str:
    """The key of figure ``name`` drawn from ``inputs`` (their ``repr``) in ``environment``."""
    return hashlib.sha256(repr((name, inputs, environment)).encode()).hexdigest()[:32]


def pack(png: bytes) -> bytes:
    """An entry's bytes: a marker, the PNG's SHA-256, the PNG."""
    return _MAGIC + hashlib.sha256(png).digest() + png


def unpack(data: bytes) -> bytes | None:
    """The PNG of an entry's bytes, or None when they are not a whole entry."""
    head = len(_MAGIC) + 32
    if len(data) <= head or not data.startswith(_MAGIC):
        return None
    png = data[head:]
    return png if hashlib.sha256(png).digest() == data[len(_MAGIC):head] else None


def entry_path(directory: Path, name: str, inputs) -> Path:
    """Where figure ``name`` drawn from ``inputs`` is kept in ``directory``."""
    return directory / f"{name}-{entry_key(name, inputs, drawing_environment())}.entry"


def copy_cached(entry: Path, path: Path) -> bool:
    """Write the PNG kept at ``entry`` to ``path``; False (nothing written) when there is no
    whole entry to read."""
    try:
        png = unpack(entry.read_bytes())
    except OSError:
        return False
    if png is None:
        return False
    write_atomically(path, lambda out: out.write(png))
    return True


def keep(path: Path, entry: Path) -> None:
    """Keep the PNG at ``path`` as ``entry`` and drop the figure's older entries beyond
    :data:`KEEP`; a cache that cannot be written is left as it is."""
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        data = pack(Path(path).read_bytes())
        write_atomically(entry, lambda out: out.write(data))
        name = entry.name.rsplit("-", 1)[0]
        entries = sorted(entry.parent.glob(f"{name}-*.entry"), key=_modified, reverse=True)
        for old in entries[KEEP:]:
            old.unlink(missing_ok=True)
    except OSError:
        pass


def _modified(path: Path) -> int:
    try:
        return path.stat().st_mtime_ns
    except OSError:  # removed meanwhile (another report pruning)
        return 0


def copy_or_draw(figure, path: Path, draw) -> bool:
    """Write ``figure`` (a :class:`~.figures_models.ModelFigure`) to ``path``: copied from the cache
    (True), or else drawn by ``draw(fn, *args, path=)`` (a :class:`~.drawing.Drawer`'s) and kept
    there (False)."""
    directory = cache_directory()
    try:
        entry = None if directory is None else entry_path(directory, figure.name, figure.inputs)
    except OSError:  # a source file gone while the sources were stamped: no key, no cache
        entry = None
    if entry is not None and copy_cached(entry, path):
        return True
    draw(draw_and_keep, figure.draw, *figure.args(), path=path, entry=entry)
    return False


def draw_and_keep(draw, *args, path: Path, entry: Path | None) -> None:
    """``draw(*args, path=path)``, then keep the figure as ``entry`` (None: no cache). Runs where
    the figure is drawn (a worker process)."""
    draw(*args, path=path)
    if entry is not None:
        keep(path, entry)
