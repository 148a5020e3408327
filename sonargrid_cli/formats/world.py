"""Simulated worlds: walls as line segments (metres) with acoustic materials.

A world file is YAML::

    name: paper-room
    drive: ../drives/uturn.yaml     # optional: its default drive, relative to this file
    materials:                      # optional: more named materials (or redefinitions)
      tile: {roughness_mm: 0.5}
    walls:
      - {from: [0, 0], to: [6, 0], material: brick}
      - {points: [[0, 0], [0, 4.5], [1.5, 4.5]]}      # a polyline, default material (paint)
    sonar: {m0_db: 40}              # optional overrides of formats.sonar_params.SonarParams

Material keys and defaults (sonar-physics.md section 4): ``reflectivity`` R (1.0 hard),
``roughness_mm`` h rms (0.2 painted), ``diffuse_db`` S_d (null: no diffuse scattering),
``edge_db`` E of the wall's ends (-25), ``sonar_visible`` (true). The materials of
:data:`MATERIALS` are defined in every world; a wall gives one by name or inline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import AfterValidator, BeforeValidator, Field, model_validator

from ..geometry.grid import MAX_COORDINATE_M
from ..se2 import in_frame
from ..validation import Schema, fail, numbers, validate
from ..yamlfile import YamlDocument, load_yaml
from .sonar_params import SonarParams

CORNER_TOLERANCE_DEG = 10.0  # a wedge of 90 +- this is a retro-reflecting corner
STRAIGHT_TOLERANCE_DEG = 10.0  # a wedge of 180 +- this is a straight joint: no vertex
MERGE_TOLERANCE_M = 1e-3  # wall ends closer than this are one vertex


def _reflectivity(r: float) -> float:
    if not 0 < r <= 1:  # a reflection coefficient: a wall returns at most what it receives
        raise fail(f"must lie in (0, 1] (1.0 hard, 0.3 curtain; got {r:g})")
    return r


class Material(Schema):
    """Acoustic properties of one wall (and the schema of a world file's material)."""

    what: ClassVar[str] = "material"
    reflectivity: Annotated[float, AfterValidator(_reflectivity)] = 1.0
    roughness_mm: Annotated[float, Field(ge=0)] = 0.2
    diffuse_db: float | None = None
    edge_db: float = -25.0
    sonar_visible: bool = True


# The materials every world may name (sonar-physics.md section 4; EJ where it says so).
MATERIALS: dict[str, Material] = {
    "paint": Material(roughness_mm=0.2),  # smooth painted plaster or drywall
    "brick": Material(roughness_mm=3.0, diffuse_db=-20.0),  # bare brick: rough
    "block": Material(roughness_mm=1.5, diffuse_db=-15.0),  # painted concrete block
    "metal": Material(roughness_mm=0.05),  # steel cabinets, doors, table legs
    "glass": Material(roughness_mm=0.01),  # windows, glazed partitions
    "wood": Material(roughness_mm=0.5),  # varnished desks, doors, shelves (EJ)
    "curtain": Material(reflectivity=0.3, roughness_mm=3.0),  # soft: absorbs (R 0.3)
}


@dataclass(frozen=True)
class Wall:
    start: tuple[float, float]
    end: tuple[float, float]
    material: Material = Material()
    source: str = field(default="", compare=False)  # key path in the world file: walls[3]

    @property
    def length(self) -> float:
        return math.dist(self.start, self.end)


@dataclass(frozen=True)
class World:
    """Walls plus the sonar-parameter overrides the world file asked for."""

    walls: tuple[Wall, ...]
    name: str = "world"
    path: str | None = None
    sonar_overrides: dict = field(default_factory=dict)
    default_drive: Path | None = None  # the file's ``drive:``, resolved against its folder


@dataclass(frozen=True)
class Wedge:
    """The angular sector ``[start, start + width)`` around a vertex, seen from inside it.

    ``kind`` is ``"corner"`` (concave 90 +- 10 deg: retro-reflector) or ``"edge"``
    (convex side of a joint, or all round a free wall end: point diffractor).
    ``walls`` are the indices of the walls that bound the sector.
    """

    x: float
    y: float
    start_rad: float
    width_rad: float
    kind: str
    walls: tuple[int, ...]
    edge_db: float


def _within(v: float) -> float:
    if abs(v) > MAX_COORDINATE_M:
        raise fail(f"{v:g} m is beyond {MAX_COORDINATE_M:g} m of the origin, the largest world")
    return v


Point = numbers(2, "[x, y] in metres", Annotated[float, AfterValidator(_within)])


def _material(value):
    if not isinstance(value, (str, dict)):
        raise fail(f"expected a material's name or a mapping of its keys (got {value!r})")
    return value


class WallSchema(Schema):
    what: ClassVar[str] = "wall"
    from_: Point | None = Field(None, alias="from")
    to: Point | None = None
    points: Annotated[list[Point], Field(min_length=2)] | None = None
    material: Annotated[str | Material, BeforeValidator(_material)] = "paint"
    name: Any = None

    @model_validator(mode="after")
    def _corners(self):
        if self.points is not None and (self.from_ or self.to):
            raise fail("give either points or from/to, not both")
        if self.points is None and not (self.from_ and self.to):
            raise fail("needs from and to, or points")
        for j, (a, b) in enumerate(zip(self.corners, self.corners[1:])):
            if math.dist(a, b) < MERGE_TOLERANCE_M:
                raise fail(f"segment {j} has zero length")
        return self

    @property
    def corners(self) -> list[tuple[float, float]]:
        return self.points or [self.from_, self.to]


def _drive_path(drive) -> str:
    if not isinstance(drive, str) or not drive.strip():
        raise fail(f"expected the path of a drive file, got {drive!r}")
    return drive


class WorldSchema(Schema):
    what: ClassVar[str] = "world"
    name: Any = None
    drive: Annotated[str, BeforeValidator(_drive_path)] | None = None
    materials: dict[str, Material] | None = None
    walls: Annotated[list[WallSchema], Field(min_length=1)]
    sonar: SonarParams | None = None  # overrides of the defaults: the World keeps the file's keys

    @model_validator(mode="after")
    def _named_materials(self):
        named = self.named()
        for i, wall in enumerate(self.walls):
            if isinstance(wall.material, str) and wall.material not in named:
                raise fail(f"unknown material {wall.material!r} (defined: {', '.join(sorted(named))})",
                           "walls", i, "material")
        return self

    def named(self) -> dict[str, Material]:
        return MATERIALS | (self.materials or {})


def world_from_dict(doc, path: str | Path | None = None) -> World:
    """Validate a parsed world (a :class:`YamlDocument` or plain data).

    Errors are ``FILE:LINE: key.path: reason`` (the line when ``doc`` is a YamlDocument).
    """
    if not isinstance(doc, YamlDocument):
        doc = YamlDocument(path, doc)
    path, world = doc.path, validate(WorldSchema, doc)
    named, walls = world.named(), []
    for i, w in enumerate(world.walls):
        material = named[w.material] if isinstance(w.material, str) else w.material
        walls += [Wall(a, b, material, f"walls[{i}]") for a, b in zip(w.corners, w.corners[1:])]
    base = Path(path).parent if path is not None else Path(".")
    return World(
        walls=tuple(walls),
        name=str(world.name if world.name is not None else Path(path).stem if path else "world"),
        path=None if path is None else str(path),
        sonar_overrides=dict(doc.data.get("sonar") or {}),
        default_drive=None if world.drive is None else base / world.drive,
    )


def load_world(path: str | Path) -> World:
    """Read and validate a world YAML file."""
    return world_from_dict(load_yaml(path, "world"))


def transform_world(world: World, pose: tuple[float, float, float]) -> World:
    """Express the world in the frame of ``pose = (x_m, y_m, th_deg)`` (given in world)."""
    origin = (pose[0], pose[1], math.radians(pose[2]))

    def to_frame(p):
        x, y = in_frame(origin, p[0], p[1])
        return (float(x), float(y))

    walls = tuple(replace(w, start=to_frame(w.start), end=to_frame(w.end)) for w in world.walls)
    return replace(world, walls=walls)


def wedges(world: World) -> list[Wedge]:
    """Corners and edges at the ends of the sonar-visible walls, for the echo model.

    Around each vertex the walls meeting there split the circle into sectors. A
    sector of 90 +- 10 deg is a concave corner, one wider than 190 deg is the convex
    side of an edge (a free wall end is one 360 deg edge sector); straight joints and
    other concave sectors give no vertex echo (the image method covers them).
    """
    ends: list[tuple[tuple[float, float], int, tuple[float, float]]] = []
    for k, w in enumerate(world.walls):
        if not w.material.sonar_visible:
            continue
        ends.append((w.start, k, w.end))
        ends.append((w.end, k, w.start))
    groups: list[list] = []
    for end in ends:
        for g in groups:
            if math.dist(g[0][0], end[0]) < MERGE_TOLERANCE_M:
                g.append(end)
                break
        else:
            groups.append([end])
    out: list[Wedge] = []
    for g in groups:
        vx, vy = g[0][0]
        arms = sorted(
            (math.atan2(o[1] - vy, o[0] - vx) % (2 * math.pi), k) for _, k, o in g
        )
        e_db = max(world.walls[k].material.edge_db for _, k in arms)
        if len(arms) == 1:
            out.append(Wedge(vx, vy, arms[0][0], 2 * math.pi, "edge", (arms[0][1],), e_db))
            continue
        for j, (a, k) in enumerate(arms):
            a_next, k_next = arms[(j + 1) % len(arms)]
            width = (a_next - a) % (2 * math.pi)
            deg = math.degrees(width)
            if abs(deg - 90) <= CORNER_TOLERANCE_DEG:
                kind = "corner"
            elif deg > 180 + STRAIGHT_TOLERANCE_DEG:
                kind = "edge"
            else:
                continue
            out.append(Wedge(vx, vy, a, width, kind, (k, k_next), e_db))
    return out


def rasterize(
    world: World,
    resolution: float,
    origin: tuple[float, float],
    size: tuple[int, int],
) -> np.ndarray:
    """The true map: ``grid[iy, ix] = 1`` where a wall passes through the cell, else 0.

    Cell ``(ix, iy)`` has its centre at ``(x0 + (ix + .5) res, y0 + (iy + .5) res)``;
    ``size`` is ``(nx, ny)``. Every wall is drawn, sonar-visible or not.
    """
    if resolution <= 0:
        raise ValueError(f"resolution must be positive, got {resolution}")
    nx, ny = int(size[0]), int(size[1])
    grid = np.zeros((ny, nx), dtype=np.uint8)
    for w in world.walls:
        n = max(2, int(math.ceil(w.length / (resolution / 8))) + 1)
        t = np.linspace(0.0, 1.0, n)
        x = w.start[0] + t * (w.end[0] - w.start[0])
        y = w.start[1] + t * (w.end[1] - w.start[1])
        ix = np.floor((x - origin[0]) / resolution).astype(np.int64)
        iy = np.floor((y - origin[1]) / resolution).astype(np.int64)
        inside = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        grid[iy[inside], ix[inside]] = 1
    return grid
