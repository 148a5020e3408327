"""A sweep's run directory: atomic result chunks, resume, the manifest and the saved maps.

Layout of ``runs/<name>/``: ``config.yaml`` (the resolved config), ``manifest.json``
(hashes, versions, times, machine, status), ``chunks/*.parquet`` (results as they
finish, each written atomically), ``results.parquet`` (all chunks, one row per point),
``tables/`` (geometry tables for the workers), ``truth.npy`` and, with ``--save-maps``,
``maps.npy``. A chunk on disk is a finished batch: a rerun skips its points.

Crash safety: every file is written to a temporary name and renamed into place, and
``manifest.json`` (status ``preparing``) is written first, when the run is opened, so
a run stopped at any moment (even by SIGKILL) is resumed by the same command or
cleared by ``--new``. ``.lock`` is held (``flock``) while a sweep runs, so two sweeps
never share a directory (a sweep finding a held lock says so before anything else). A
chunk that is not whole and valid (see :mod:`.chunks`) is moved aside to
``chunks/corrupt-<name>`` with a warning, and its points are computed again. A write that
fails (a full disk) is a :class:`RunWriteError` naming the file.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import shutil
import uuid
import warnings
from concurrent.futures import ThreadPoolExecutor
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..errors import InputError, SonargridError
from . import chunks

try:
    import fcntl
except ImportError:  # not POSIX: no lock
    fcntl = None

RESULTS = "results.parquet"
MANIFEST = "manifest.json"
LOCK = ".lock"
FORMAT = 1  # the run directory's layout version, the manifest's "sonargrid" key
TABLES_TMP = ".tables-"  # prefix of tables being built (see RunStore.new_table_dir)


class RunBusyError(SonargridError):
    """Another sweep holds the run directory's lock."""


class CorruptChunkWarning(UserWarning):
    """A result chunk is damaged; it was moved aside and its points will be recomputed."""


class RunWriteError(SonargridError):
    """A file of the run could not be written (a full disk, a read-only file system...)."""

    def __init__(self, path: Path, exc: OSError, written: Path | None = None):
        from ..atomic import write_error_reason

        reason = write_error_reason(exc, written)
        super().__init__(f"{path}: cannot write ({reason}); the run is kept: "
                         "free some space and run the same command again to resume")


def file_hash(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def config_hash(resolved: dict) -> str:
    """Hash of what decides the results (not how they are computed: jobs, backend, scheduler)."""
    relevant = {k: v for k, v in resolved.items() if k not in ("jobs", "backend", "scheduler")}
    return hashlib.sha256(json.dumps(relevant, sort_keys=True, default=str).encode()).hexdigest()


def now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _atomic_write(path: Path, write) -> None:
    """Write ``path`` whole or not at all; a failure is a :class:`RunWriteError` naming ``path``."""
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        write(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:  # pyarrow's "Error writing bytes to file" names no file
        raise RunWriteError(path, exc, tmp) from None
    finally:
        if tmp.exists():
            tmp.unlink()


def _save_npy(path: Path, array: np.ndarray) -> None:
    with open(path, "wb") as f:  # a file object: np.save would add ".npy" to a temporary name
        np.save(f, array)


def machine() -> dict:
    return {"node": platform.node(), "machine": platform.machine(), "system": platform.system(),
            "python": platform.python_version(), "cpus": os.cpu_count()}


def versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in ("sonargrid", "numpy", "numba", "pandas", "pyarrow", "joblib", "dask", "distributed"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            pass
    return out


def is_run_manifest(manifest) -> bool:
    """A sonargrid manifest: has the ``sonargrid`` format key, or (older runs) a fingerprint."""
    return isinstance(manifest, dict) and ("sonargrid" in manifest or isinstance(manifest.get("fingerprint"), dict))


class RunStore:
    """Reads and writes one run directory.

    :meth:`open` takes the directory's lock; :meth:`close` (or leaving a ``with``
    block) releases it.
    """

    def __init__(self, run_dir: str | Path):
        self.dir = Path(run_dir)
        self.chunks = self.dir / "chunks"
        self.tables = self.dir / "tables"
        self.truth_path = self.dir / "truth.npy"
        self.maps_path = self.dir / "maps.npy"
        self.thumbs_path = self.dir / "thumbs.npy"
        self.manifest_path = self.dir / MANIFEST
        self.results_path = self.dir / RESULTS
        self.lock_path = self.dir / LOCK
        self._lock = None
        self.set_aside: list[Path] = []  # chunks moved aside by this store

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -------------------------------------------------------------- opening
    def open(self, fingerprint: dict, new: bool, save_maps: bool) -> dict:
        """Start or resume: refuse a directory made from another config or other logs.

        Takes the lock, clears what a killed run left half-written, and writes the
        manifest (status ``preparing``) before anything else. Returns the manifest to
        continue.
        """
        try:
            if self.lock_path.exists():  # a sweep's directory: if one is running here, say so first
                self._acquire()
            self._refuse_foreign(new)  # before creating .lock in someone else's directory
            self.dir.mkdir(parents=True, exist_ok=True)
            self._acquire()
            return self._open_locked(fingerprint, new, save_maps)
        except BaseException:
            self.close()
            raise

    def _open_locked(self, fingerprint: dict, new: bool, save_maps: bool) -> dict:
        self._refuse_foreign(new)  # again, now that no other sweep can change the directory
        if new:
            self._clear()
        self._remove_temporaries()
        if self.manifest_path.exists():
            manifest = self.read_manifest()
            old = manifest.get("fingerprint", {})
            if old != fingerprint:
                raise InputError(self.dir, _difference(old, fingerprint))
            if save_maps and not manifest.get("save_maps") and self.has_chunks():
                raise InputError(self.dir, "this run was started without --save-maps; use --new to start over")
            manifest["sonargrid"] = FORMAT
            manifest["save_maps"] = manifest.get("save_maps") or save_maps
            manifest["resumed"] = manifest.get("resumed", 0) + 1
        else:
            manifest = {"sonargrid": FORMAT, "fingerprint": fingerprint, "save_maps": save_maps,
                        "started": now(), "resumed": 0}
        manifest["status"] = "preparing"
        manifest.pop("error", None)  # why an earlier attempt failed
        self.write_manifest(manifest)
        self.chunks.mkdir(exist_ok=True)
        return manifest

    def close(self) -> None:
        """Release the lock (idempotent)."""
        if self._lock is not None:
            self._lock.close()  # closing the file releases the flock
            self._lock = None

    def _acquire(self) -> None:
        if self._lock is not None:
            return
        handle = open(self.lock_path, "a+")
        if fcntl is not None:
            try:
                fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:  # BlockingIOError: held by another process (or another RunStore)
                handle.close()
                raise RunBusyError(f"another sweep is running in {self.dir}") from None
        self._lock = handle

    def _contents(self) -> list[Path]:
        """What the directory holds, besides the lock file."""
        if not self.dir.is_dir():
            return []
        return [p for p in self.dir.iterdir() if p.name != LOCK]

    def _refuse_foreign(self, new: bool) -> None:
        """Refuse (one line) a non-empty directory that is not a sonargrid run."""
        if not self._contents():
            return
        if not self.manifest_path.exists():
            reason = "no manifest.json"
        else:
            try:
                manifest = json.loads(self.manifest_path.read_text())
            except (OSError, ValueError) as exc:
                reason = f"unreadable manifest.json: {exc}"
            else:
                if is_run_manifest(manifest):
                    return
                reason = "its manifest.json is not a sonargrid manifest"
        if new:
            raise InputError(self.dir, f"--new would delete a directory that is not a sonargrid run ({reason})")
        raise InputError(self.dir, f"exists and is not a sonargrid run ({reason}); "
                         "choose another --out or empty it")

    def _clear(self) -> None:
        """Delete the run's files (the caller checked it is a run), keeping the held lock file."""
        for path in self._contents():
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            else:
                path.unlink()

    def _remove_temporaries(self) -> None:
        """What a killed sweep left half-written: ``.*.tmp`` files and tables being built."""
        for folder in (self.dir, self.chunks):
            if not folder.is_dir():
                continue
            for path in folder.iterdir():
                if path.name.startswith(TABLES_TMP) and path.is_dir():
                    shutil.rmtree(path, ignore_errors=True)
                elif path.name.startswith(".") and path.name.endswith(".tmp") and path.is_file():
                    path.unlink()

    # -------------------------------------------------------------- metadata
    def read_manifest(self) -> dict:
        try:
            return json.loads(self.manifest_path.read_text())
        except (OSError, ValueError) as exc:
            raise InputError(self.manifest_path, f"unreadable manifest: {exc}") from None

    def write_manifest(self, manifest: dict) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        text = json.dumps(manifest, indent=1, default=str)
        try:
            _atomic_write(self.manifest_path, lambda p: p.write_text(text))
        except RunWriteError:  # a full disk has no room for a temporary copy: rewrite it in place
            if not self.manifest_path.exists():
                raise
            try:
                with open(self.manifest_path, "r+") as f:
                    f.write(text)
                    f.truncate()
            except OSError as exc:
                raise RunWriteError(self.manifest_path, exc) from None

    def write_config(self, resolved: dict) -> None:
        _atomic_write(self.dir / "config.yaml", lambda p: p.write_text(yaml.safe_dump(resolved, sort_keys=False)))

    def write_truth(self, truth: np.ndarray) -> None:
        _atomic_write(self.truth_path, lambda p: _save_npy(p, truth))

    # -------------------------------------------------------------- tables
    def new_table_dir(self) -> Path:
        """A fresh directory to build the tables in; :meth:`install_tables` moves it to ``tables/``."""
        path = self.dir / f"{TABLES_TMP}{uuid.uuid4().hex}.tmp"
        path.mkdir()
        return path

    def install_tables(self, built: Path) -> None:
        """Put freshly built tables in place of the old ones, never writing into files in use."""
        old = None
        if self.tables.exists():
            old = self.dir / f"{TABLES_TMP}old-{uuid.uuid4().hex}.tmp"
            os.replace(self.tables, old)
        os.replace(built, self.tables)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)

    # -------------------------------------------------------------- results
    def _chunk_paths(self) -> list[Path]:
        return sorted(self.chunks.glob("chunk-*.parquet"))

    def _valid_chunks(self, points: pd.DataFrame, measures: dict | None) -> list[pd.DataFrame]:
        """The rows of every chunk that passes :func:`chunks.check`; the others are set aside.

        Chunks of one schema are checked as one table (one check instead of one per chunk:
        most of a consolidation's time); if that table fails, or the schemas differ, or a
        chunk is empty, or a point is in two chunks, each chunk is checked alone to find the
        bad ones. The chunks are read by a few threads.
        """
        def read(path):  # what is on disk, even for this run's chunks
            try:
                return chunks.read(path)
            except chunks.BadChunk as exc:
                return exc

        paths = self._chunk_paths()
        with ThreadPoolExecutor(max_workers=min(4, os.cpu_count() or 1)) as pool:  # Parquet decodes without the GIL
            results = list(pool.map(read, paths))
        readable = []
        for path, result in zip(paths, results):
            if isinstance(result, chunks.BadChunk):
                self._set_aside(path, str(result))
            else:
                readable.append((path, result))
        frames = [frame for _, frame in readable]
        schemas = {(tuple(map(str, f.columns)), tuple(map(str, f.dtypes))) for f in frames}
        if len(frames) > 1 and len(schemas) == 1 and all(len(f) for f in frames):  # an empty chunk: set aside below
            whole = pd.concat(frames, ignore_index=True)
            try:
                chunks.check(whole, points, measures)  # refuses a point in two chunks too
                return frames
            except chunks.BadChunk:
                pass  # one chunk or more is bad: find which
        valid = []
        for path, frame in readable:
            try:
                chunks.check(frame, points, measures)
            except chunks.BadChunk as exc:
                self._set_aside(path, str(exc))
            else:
                valid.append(frame)
        return valid

    def _set_aside(self, path: Path, reason: str) -> None:
        """Move a bad chunk to ``corrupt-<name>`` (kept for a post-mortem), with a warning."""
        aside = path.with_name(f"corrupt-{path.name}")
        try:
            os.replace(path, aside)
        except OSError:
            raise InputError(path, f"damaged result chunk ({reason}); delete it to recompute its points") from None
        self.set_aside.append(aside)
        warnings.warn(f"{path}: damaged result chunk ({reason}); moved it to {aside.name}, "
                      "its points will be computed again", CorruptChunkWarning, stacklevel=3)

    def has_chunks(self) -> bool:
        return bool(self._chunk_paths())

    def done_points(self, points: pd.DataFrame, measures: dict | None) -> set[int]:
        """The points of the valid chunks (see :mod:`.chunks`): these are not computed again."""
        return {int(p) for frame in self._valid_chunks(points, measures) for p in frame["point"]}

    def write_chunk(self, frame: pd.DataFrame) -> Path:
        """Write one chunk (``chunks.to_frame`` of a task's rows) atomically."""
        path = self.chunks / f"chunk-{int(frame['point'].min()):07d}-{uuid.uuid4().hex[:8]}.parquet"
        _atomic_write(path, lambda p: chunks.write(p, frame))
        return path

    def consolidate(self, points: pd.DataFrame, measures: dict | None) -> pd.DataFrame:
        """All valid chunks as one table, one row per point, in point order: ``results.parquet``."""
        parts = self._valid_chunks(points, measures)
        if parts:
            frame = pd.concat(parts, ignore_index=True)
            frame = frame.drop_duplicates("point").sort_values("point").reset_index(drop=True)
        else:
            frame = pd.DataFrame({"point": pd.Series([], dtype=np.int64)})
        _atomic_write(self.results_path, lambda p: frame.to_parquet(p, index=False))
        return frame

    # -------------------------------------------------------------- maps
    def maps(self, n_points: int, shape: tuple[int, int]) -> np.memmap:
        """The memory-mapped stack of maps, shape (points, ny, nx), float32; NaN until built."""
        return _stack(self.maps_path, (n_points, *shape), np.float32, np.nan)

    def thumbs(self, n_points: int, shape: tuple[int, int]) -> np.memmap:
        """The memory-mapped stack of the maps' thumbnails (``render.thumbnails``), shape
        (points, ty, tx), uint8; ``NOT_BUILT`` until built."""
        from ..render.thumbnails import NOT_BUILT

        return _stack(self.thumbs_path, (n_points, *shape), np.uint8, NOT_BUILT)


def _difference(old: dict, new: dict) -> str:
    """Why a run directory's fingerprint refuses this sweep, with what to do."""
    advice = "use --new to start it over, or --out for another directory"
    if old.get("version") != new.get("version"):
        made = f"sonargrid {old['version']}" if old.get("version") else "an older sonargrid"
        return f"this run was made with {made}, this is {new.get('version')}: the version changed; {advice}"
    if old.get("code") != new.get("code"):
        return (f"this run was made with other compiled code (a sensor model or kernel was edited since): "
                f"its results are stale; {advice}")
    if old.get("config") != new.get("config"):
        what = "config"
    elif old.get("logs") == new.get("logs"):
        what = "truth raster .yaml"
    else:
        what = "logs"
    return f"this run was made with a different {what}; {advice}"


def _stack(path: Path, shape: tuple, dtype, fill) -> np.memmap:
    """A memory-mapped .npy stack at ``path``: created full of ``fill`` under a temporary name,
    then renamed; an existing one of another shape is refused."""
    if not path.exists():
        def create(tmp):
            fresh = np.lib.format.open_memmap(tmp, mode="w+", dtype=dtype, shape=shape)
            fresh[:] = fill
            fresh.flush()
            del fresh

        _atomic_write(path, create)
    stack = np.load(path, mmap_mode="r+")
    if stack.shape != shape:
        raise InputError(path, f"has shape {stack.shape}, expected {shape}")
    return stack
