"""The study config: which worlds (each with its drive), which seeds, and the sweep to run in each."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError
from ..yamlfile import YamlDocument, load_yaml

TOP_KEYS = ("name", "worlds", "seeds", "sweep", "robot", "jobs", "materials")
_NAME_RE = re.compile(r"^[A-Za-z0-9._-]+$")
MAX_CASES = 1000
MAX_SEED = 2**63 - 1  # 19 digits: the case's directory name (seed-<k>) stays short


def _short(v, limit: int = 40) -> str:
    """``repr(v)`` cut to ``limit`` characters for a message (a 400-digit seed, a long list)."""
    text = repr(v)
    return text if len(text) <= limit else f"{text[:limit - 3]}... ({len(text)} characters)"


@dataclass(frozen=True)
class StudyCase:
    """One world, its drive and one seed: two simulated runs and their sweep."""

    world_name: str
    world: Path
    drive: Path
    seed: int

    @property
    def label(self) -> str:
        return f"{self.world_name}/seed-{self.seed}"


@dataclass(frozen=True)
class StudyConfig:
    name: str
    worlds: tuple[tuple[str, Path, Path], ...]  # (name, world file, drive file)
    seeds: tuple[int, ...]
    sweep: Path  # the sweep config template: model, parameters, metrics, grid resolution
    robot: str
    jobs: int | None
    source: Path | None = None
    # material name -> keys, replacing (or adding) that material in every world of the study
    materials: dict = field(default_factory=dict)

    def cases(self) -> list[StudyCase]:
        """Every (world, seed), world by world."""
        return [StudyCase(name, world, drive, seed) for name, world, drive in self.worlds for seed in self.seeds]


def _path(doc: YamlDocument, key, value, base: Path) -> Path:
    if not isinstance(value, str) or not value.strip():
        raise doc.error(key, f"must be a path, got {value!r}")
    p = Path(value).expanduser()
    p = p if p.is_absolute() else base / p
    p = Path(os.path.normpath(p))
    if not p.is_file():
        raise doc.error(key, f"file not found: {p}")
    return p


def parse_study(doc: YamlDocument) -> StudyConfig:
    """Check a study document; every error names the file, line and key."""
    data = doc.data
    if not isinstance(data, dict):
        raise doc.error((), "a study config must be a YAML mapping")
    for k in data:
        if k not in TOP_KEYS:
            raise doc.error((k,), f"unknown key; allowed: {', '.join(TOP_KEYS)}")
    base = Path(os.path.abspath(doc.path)).parent if doc.path is not None else Path.cwd()
    name = data.get("name", Path(doc.path).stem if doc.path is not None else None)
    if not isinstance(name, str) or not _NAME_RE.match(name) or name in (".", ".."):
        raise doc.error(("name",), f"must be a directory name of letters, digits, '.', '_', '-'; got {name!r}")
    worlds = data.get("worlds")
    if not isinstance(worlds, list) or not worlds:
        raise doc.error(("worlds",), "must be a non-empty list of {world: FILE, drive: FILE}")
    entries, names = [], set()
    for i, entry in enumerate(worlds):
        key = ("worlds", i)
        if not isinstance(entry, dict) or set(entry) - {"world", "drive", "name"} or "world" not in entry \
                or "drive" not in entry:
            raise doc.error(key, "must be a mapping with 'world' and 'drive' (and an optional 'name')")
        world = _path(doc, key + ("world",), entry["world"], base)
        drive = _path(doc, key + ("drive",), entry["drive"], base)
        wname = entry.get("name", world.stem)
        if not isinstance(wname, str) or not _NAME_RE.match(wname):
            raise doc.error(key + ("name",), f"must be a directory name, got {wname!r}")
        if wname in names:
            raise doc.error(key, f"world name {wname!r} appears twice (give one a 'name')")
        names.add(wname)
        entries.append((wname, world, drive))
    seeds = data.get("seeds", [1, 2, 3])
    if not isinstance(seeds, list) or not seeds:
        raise doc.error(("seeds",), f"must be a list of distinct whole numbers in 0..{MAX_SEED}, got {_short(seeds)}")
    for i, s in enumerate(seeds):
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s <= MAX_SEED:
            raise doc.error(("seeds", i), f"must be a whole number in 0..{MAX_SEED} (a seed names the case's "
                            f"directory), got {_short(s)}")
    if len(set(seeds)) != len(seeds):
        twice = next(s for i, s in enumerate(seeds) if s in seeds[:i])
        raise doc.error(("seeds",), f"must be a list of distinct whole numbers: {twice} is given twice")
    if len(entries) * len(seeds) > MAX_CASES:
        raise doc.error(("seeds",), f"{len(entries) * len(seeds)} cases: at most {MAX_CASES}")
    if "sweep" not in data:
        raise doc.error(("sweep",), "missing: the sweep config to run in every world (e.g. paper.yaml)")
    sweep = _path(doc, ("sweep",), data["sweep"], base)
    robot = data.get("robot", "amigo-sh")
    if not isinstance(robot, str) or not robot:
        raise doc.error(("robot",), f"must be a robot profile name or file, got {robot!r}")
    jobs = data.get("jobs")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or not 1 <= jobs <= 1024):
        raise doc.error(("jobs",), f"must be a whole number in 1..1024, got {jobs!r}")
    materials = _materials(doc, data.get("materials"))
    return StudyConfig(name, tuple(entries), tuple(seeds), sweep, robot, jobs, doc.path, materials)


def _materials(doc: YamlDocument, value) -> dict:
    """The study's ``materials:``: name -> material keys, checked as a world file's are."""
    if value is None:
        return {}
    if not isinstance(value, dict) or not value:
        raise doc.error(("materials",), "must be a mapping of material name -> material keys "
                        "(reflectivity, roughness_mm, diffuse_db, edge_db, sonar_visible)")
    from ..formats.world import MaterialSchema  # the world file's own check, so both refuse the same
    from ..validation import Schema, validate

    class Materials(Schema):
        materials: dict[str, MaterialSchema]

    validate(Materials, YamlDocument(doc.path, {"materials": value}, doc.lines))
    return {str(name): dict(mdoc) for name, mdoc in value.items()}


def load_study(path: str | Path) -> StudyConfig:
    """Read and check a study config file."""
    doc = load_yaml(path, "study config")
    if doc.data is None:
        raise InputError(path, "the study config is empty")
    return parse_study(doc)
