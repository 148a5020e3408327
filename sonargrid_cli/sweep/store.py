"""A sweep's run directory: atomic result chunks, resume, the manifest and the saved maps.

Layout of ``runs/<name>/``: ``config.yaml`` (the resolved config), ``manifest.json``
(hashes, versions, times, machine, status), ``chunks/*.parquet`` (results as they
finish, each written atomically), ``results.parquet`` (all chunks, one row per point),
``tables/`` (geometry tables for the workers), ``truth.npy`` and, with ``--save-maps``,
``maps.npy``. A chunk on disk is a finished batch: a rerun skips its points.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import uuid
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..errors import InputError

RESULTS = "results.parquet"
MANIFEST = "manifest.json"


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
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        write(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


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


class RunStore:
    """Reads and writes one run directory."""

    def __init__(self, run_dir: str | Path):
        self.dir = Path(run_dir)
        self.chunks = self.dir / "chunks"
        self.tables = self.dir / "tables"
        self.truth_path = self.dir / "truth.npy"
        self.maps_path = self.dir / "maps.npy"
        self.manifest_path = self.dir / MANIFEST
        self.results_path = self.dir / RESULTS

    # -------------------------------------------------------------- opening
    def open(self, fingerprint: dict, new: bool, save_maps: bool) -> dict:
        """Start or resume: refuse a directory made from another config or other logs.

        Returns the manifest to continue.
        """
        if new and self.dir.exists():
            self._clear()
        if self.manifest_path.exists():
            manifest = self.read_manifest()
            old = manifest.get("fingerprint", {})
            if old != fingerprint:
                what = "config" if old.get("config") != fingerprint["config"] else "logs"
                raise InputError(self.dir, f"this run was made with a different {what}; "
                                 "use --new to start it over, or --out for another directory")
            if save_maps and not manifest.get("save_maps") and self.done_points():
                raise InputError(self.dir, "this run was started without --save-maps; use --new to start over")
            manifest["save_maps"] = manifest.get("save_maps") or save_maps
            manifest["resumed"] = manifest.get("resumed", 0) + 1
            return manifest
        if self.dir.exists() and any(self.dir.iterdir()):
            raise InputError(self.dir, "exists and is not a sonargrid run; choose another --out or empty it")
        self.chunks.mkdir(parents=True, exist_ok=True)
        return {"fingerprint": fingerprint, "save_maps": save_maps, "started": now(), "resumed": 0}

    def _clear(self) -> None:
        import shutil

        if not (self.manifest_path.exists() or not any(self.dir.iterdir())):
            raise InputError(self.dir, "--new would delete a directory that is not a sonargrid run")
        shutil.rmtree(self.dir)

    # -------------------------------------------------------------- metadata
    def read_manifest(self) -> dict:
        try:
            return json.loads(self.manifest_path.read_text())
        except (OSError, ValueError) as exc:
            raise InputError(self.manifest_path, f"unreadable manifest: {exc}") from None

    def write_manifest(self, manifest: dict) -> None:
        self.dir.mkdir(parents=True, exist_ok=True)
        _atomic_write(self.manifest_path, lambda p: p.write_text(json.dumps(manifest, indent=1, default=str)))

    def write_config(self, resolved: dict) -> None:
        _atomic_write(self.dir / "config.yaml", lambda p: p.write_text(yaml.safe_dump(resolved, sort_keys=False)))

    # -------------------------------------------------------------- results
    def done_points(self) -> set[int]:
        done: set[int] = set()
        for chunk in sorted(self.chunks.glob("chunk-*.parquet")):
            done.update(pd.read_parquet(chunk, columns=["point"])["point"].tolist())
        return done

    def write_chunk(self, rows: list[dict]) -> Path:
        frame = pd.DataFrame(rows)
        frame["error"] = frame["error"].astype("string")
        path = self.chunks / f"chunk-{int(frame['point'].min()):07d}-{uuid.uuid4().hex[:8]}.parquet"
        _atomic_write(path, lambda p: frame.to_parquet(p, index=False))
        return path

    def consolidate(self, points: pd.DataFrame) -> pd.DataFrame:
        """All chunks as one table, one row per point, in point order: ``results.parquet``."""
        parts = [pd.read_parquet(c) for c in sorted(self.chunks.glob("chunk-*.parquet"))]
        if parts:
            frame = pd.concat([p for p in parts if len(p)], ignore_index=True)
            frame = frame.drop_duplicates("point").sort_values("point").reset_index(drop=True)
        else:
            frame = pd.DataFrame({"point": pd.Series([], dtype=np.int64)})
        _atomic_write(self.results_path, lambda p: frame.to_parquet(p, index=False))
        return frame

    # -------------------------------------------------------------- maps
    def maps(self, n_points: int, shape: tuple[int, int]) -> np.memmap:
        """The memory-mapped stack of maps, shape (points, ny, nx), float32; NaN until built."""
        if self.maps_path.exists():
            maps = np.load(self.maps_path, mmap_mode="r+")
            if maps.shape != (n_points, *shape):
                raise InputError(self.maps_path, f"has shape {maps.shape}, expected {(n_points, *shape)}")
            return maps
        maps = np.lib.format.open_memmap(self.maps_path, mode="w+", dtype=np.float32, shape=(n_points, *shape))
        maps[:] = np.nan
        return maps
