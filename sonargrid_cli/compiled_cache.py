"""Where numba keeps the compiled kernels: a directory keyed on the sources of all compiled code.

numba's own cache notices a change to a function's file, but not to the functions it
calls from other files (a kernel would keep an old sensor-model formula). Keying the
directory on every compiled source makes any edit or upgrade recompile. The compiled
sources are found by scanning the package for modules that import numba, so a new
model or fusion rule is covered without being listed here. A user's own
``NUMBA_CACHE_DIR`` is respected; an uncompiled run (``NUMBA_DISABLE_JIT=1``) leaves it alone.
The package sets this up as numba is first imported (:func:`configure_when_imported`), not
when the package itself is.

It also lets LLVM use 512-bit vectors on a CPU with AVX-512 (:func:`vector_features`), and
never lets numba compile for features the CPU lacks (:func:`unsupported_features`).
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.util
import os
import re
import sys
from pathlib import Path

from .user_cache import user_cache_dir

PACKAGE_DIR = Path(__file__).resolve().parent
_USES_NUMBA = re.compile(rb"^\s*(?:from numba\b|import numba\b)", re.MULTILINE)


def compiled_sources(package_dir: Path | None = None) -> tuple[Path, ...]:
    """Every module of the package that imports numba, relative to it, sorted."""
    base = PACKAGE_DIR if package_dir is None else package_dir
    return tuple(sorted(p.relative_to(base) for p in base.rglob("*.py")
                        if _USES_NUMBA.search(p.read_bytes())))


def sources_digest(extra: tuple[Path, ...] = ()) -> str:
    """SHA-256 (16 hex digits) of the package's compiled sources, plus ``extra`` files
    (compiled modules registered from outside the package)."""
    digest = hashlib.sha256()
    for name in compiled_sources():
        digest.update(str(name).encode() + b"\0")
        digest.update((PACKAGE_DIR / name).read_bytes())
    for path in sorted(set(extra)):
        digest.update(str(path).encode() + b"\0")
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()[:16]


def cache_dir() -> Path:
    return user_cache_dir() / f"numba-{sources_digest()}"


def vector_features(host_features: str) -> str | None:
    """The CPU features to compile for, given the host's (``+avx2,-avx512f,...``): the host's
    with LLVM's preference for 256-bit vectors lifted where the CPU has AVX-512 (None: the
    host's as they are).

    LLVM tunes recent Intel CPUs to prefer 256-bit vectors, so numba's loops use half
    the AVX-512 registers' width. The batched map kernel evaluates its K = 16 sets per
    row as two 512-bit vectors instead of four 256-bit ones: about 10% faster
    (``benchmarks/bench_sweep.py``); the same IEEE operations per lane, so the same maps.
    """
    features = host_features.split(",")
    if "+avx512f" not in features:
        return None
    return ",".join([f for f in features if f.lstrip("+-") != "prefer-256-bit"] + ["-prefer-256-bit"])


def unsupported_features(requested: str, host_features: str) -> tuple[str, ...]:
    """The features ``requested`` turns on (``+x``) that the host turns off (``-x``): code
    compiled with them dies of an illegal instruction (SIGILL) on this CPU.

    LLVM lists every feature it knows for the host, each as ``+`` or ``-``, so a feature the
    host's list does not name is left to LLVM (it may be a name of another LLVM version).
    """
    lacking = {f[1:] for f in host_features.split(",") if f.startswith("-")}
    return tuple(f for f in requested.split(",") if f.startswith("+") and f[1:] in lacking)


class _ConfigureAfterNumba(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Finds numba as the import system would, and runs :func:`configure` once numba's own
    ``__init__`` has run, before any module that imported it defines a compiled function."""

    def find_spec(self, name, path=None, target=None):
        if name != "numba":
            return None
        sys.meta_path.remove(self)  # once; and the search below must not find this finder again
        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:
            return spec
        self._loader, spec.loader = spec.loader, self
        return spec

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module) -> None:
        module.__loader__ = module.__spec__.loader = self._loader  # numba sees its own loader
        self._loader.exec_module(module)
        configure()


def configure_when_imported() -> None:
    """Run :func:`configure` right after numba's import (now, when it is imported already), so
    that importing the package does not import numba (half a second or more): ``sonargrid --help``
    and the other commands that compile nothing never pay for it."""
    if "numba" in sys.modules:
        configure()
    elif not any(isinstance(f, _ConfigureAfterNumba) for f in sys.meta_path):
        sys.meta_path.insert(0, _ConfigureAfterNumba())


def configure() -> None:
    """Point numba's cache at :func:`cache_dir` unless the user chose a directory, and compile
    for the host's full vector width (:func:`vector_features`) unless the user chose the CPU.

    Features asked for in ``NUMBA_CPU_FEATURES`` that the host lacks (a variable carried over
    from another machine or process) are replaced by the host's own, with a warning: numba
    would otherwise compile code this CPU cannot run. With ``NUMBA_DISABLE_JIT=1`` nothing is
    compiled, so no directory is made.
    """
    import numba

    if numba.config.DISABLE_JIT:
        return
    _choose_features(numba)
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    directory = cache_dir()
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:  # no writable home: numba falls back to __pycache__
        return
    numba.config.CACHE_DIR = str(directory)
    os.environ["NUMBA_CACHE_DIR"] = str(directory)  # worker processes inherit it


def _choose_features(numba) -> None:
    """Set numba's CPU features for this host (see :func:`configure`); worker processes inherit them."""
    if os.environ.get("NUMBA_CPU_NAME"):
        return  # the user chose a CPU by name: numba compiles for it (a cross-compilation)
    from numba.core.codegen import get_host_cpu_features

    host = get_host_cpu_features()
    chosen = os.environ.get("NUMBA_CPU_FEATURES")
    if chosen:
        lacking = unsupported_features(chosen, host)
        if not lacking:
            return
        import warnings

        warnings.warn(f"NUMBA_CPU_FEATURES asks for {', '.join(lacking)}, which this CPU lacks: compiling "
                      "for this CPU's own features instead", RuntimeWarning, stacklevel=3)
    features = vector_features(host)
    numba.config.CPU_FEATURES = features  # None: numba asks the host itself
    if features is None:
        os.environ.pop("NUMBA_CPU_FEATURES", None)
    else:
        os.environ["NUMBA_CPU_FEATURES"] = features


def _marker(name: str) -> Path | None:
    """``name``'s mark in the cache directory, for this numba and this CPU target (numba keeps
    code compiled for another apart, and would compile again)."""
    import numba

    directory = numba.config.CACHE_DIR
    if not directory:
        return None
    target = f"{numba.__version__} {numba.config.CPU_NAME} {numba.config.CPU_FEATURES}"
    return Path(directory) / f"warm-{name}-{hashlib.sha256(target.encode()).hexdigest()[:12]}"


def is_warm(names) -> bool:
    """Whether numba's cache directory holds the compiled code of each of ``names`` (as
    :func:`mark_warm` marked it): a run in threads then loads it instead of compiling it
    under numba's one compiler lock. False without a cache directory."""
    markers = [_marker(name) for name in names]
    return all(m is not None and m.exists() for m in markers)


def mark_warm(names) -> None:
    """Mark the code of ``names`` compiled into the cache directory (no directory, or one that
    cannot be written: nothing marked, the next run compiles again)."""
    for name in names:
        marker = _marker(name)
        if marker is not None:
            try:
                marker.touch()
            except OSError:
                pass
