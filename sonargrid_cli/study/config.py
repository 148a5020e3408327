"""The study config: which worlds (each with its drive), which seeds, and the sweep to run in each."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, ClassVar

from pydantic import BeforeValidator, Field, ValidationInfo, model_validator
from pydantic_core import PydanticCustomError

from ..errors import InputError
from ..formats.world import Material
from ..validation import Schema, directory_name, fail, short, validate
from ..yamlfile import YamlDocument, load_yaml

MAX_CASES = 1000
MAX_SEED = 2**63 - 1  # 19 digits: the case's directory name (seed-<k>) stays short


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


def _file(value, info: ValidationInfo) -> Path:
    if not isinstance(value, str) or not value.strip():
        raise fail(f"must be a path, got {value!r}")
    p = Path(value).expanduser()
    p = Path(os.path.normpath(p if p.is_absolute() else info.context["base"] / p))
    if not p.is_file():
        raise fail(f"file not found: {p}")
    return p



def _seed(s):
    if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s <= MAX_SEED:
        raise fail(f"must be a whole number in 0..{MAX_SEED} (a seed names the case's directory), got {short(s)}")
    return s


File = Annotated[Path, BeforeValidator(_file)]
DirName = Annotated[str, BeforeValidator(directory_name)]


class WorldEntry(Schema):
    what: ClassVar[str] = "world entry"
    world: File
    drive: File
    name: DirName | None = None

    @model_validator(mode="after")
    def _named(self):
        if self.name is None:
            directory_name(self.world.stem)  # the world file's name names the case's directory
        return self

    @property
    def label(self) -> str:
        return self.name or self.world.stem


class StudySchema(Schema):
    what: ClassVar[str] = "study config"
    name: DirName | None = None
    worlds: Annotated[list[WorldEntry], Field(min_length=1)]
    seeds: Annotated[list[Annotated[int, BeforeValidator(_seed)]], Field(min_length=1)] = [1, 2, 3]
    sweep: File  # the sweep config to run in every world (e.g. paper.yaml)
    robot: Annotated[str, Field(min_length=1)] = "amigo-sh"
    jobs: Annotated[int, Field(ge=1, le=1024)] | None = None
    # material name -> keys, checked as a world file's are, so both refuse the same
    materials: Annotated[dict[str, Material], Field(min_length=1)] | None = None

    @model_validator(mode="after")
    def _distinct(self, info: ValidationInfo):
        if self.name is None:
            try:
                directory_name(info.context["stem"])  # the study file's name names the study's directory
            except PydanticCustomError as exc:
                raise fail(exc.message(), "name") from None
        labels = [w.label for w in self.worlds]
        for i, label in enumerate(labels):
            if label in labels[:i]:
                raise fail(f"world name {label!r} appears twice (give one a 'name')", "worlds", i)
        twice = [s for i, s in enumerate(self.seeds) if s in self.seeds[:i]]
        if twice:
            raise fail(f"must be a list of distinct whole numbers: {twice[0]} is given twice", "seeds")
        if len(labels) * len(self.seeds) > MAX_CASES:
            raise fail(f"{len(labels) * len(self.seeds)} cases: at most {MAX_CASES}", "seeds")
        return self


def parse_study(doc: YamlDocument) -> StudyConfig:
    """Check a study document; every error names the file, line and key."""
    base = Path(os.path.abspath(doc.path)).parent if doc.path is not None else Path.cwd()
    stem = Path(doc.path).stem if doc.path is not None else None
    study = validate(StudySchema, doc, base=base, stem=stem)
    return StudyConfig(study.name or stem, tuple((w.label, w.world, w.drive) for w in study.worlds), tuple(study.seeds),
                       study.sweep, study.robot, study.jobs, doc.path,
                       {str(k): dict(v) for k, v in (doc.data.get("materials") or {}).items()})


def load_study(path: str | Path) -> StudyConfig:
    """Read and check a study config file."""
    doc = load_yaml(path, "study config")
    if doc.data is None:
        raise InputError(path, "the study config is empty")
    return parse_study(doc)
