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
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from ..geometry.grid import MAX_COORDINATE_M
from ..se2 import in_frame
from ..yamlfile import YamlDocument, load_yaml
from .sonar_params import params_with

CORNER_TOLERANCE_DEG = 10.0  # a wedge of 90 +- this is a retro-reflecting corner
STRAIGHT_TOLERANCE_DEG = 10.0  # a wedge of 180 +- this is a straight joint: no vertex
MERGE_TOLERANCE_M = 1e-3  # wall ends closer than this are one vertex


@dataclass(frozen=True)
class Material:
    """Acoustic properties of one wall."""

    reflectivity: float = 1.0
    roughness_mm: float = 0.2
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


_MATERIAL_KEYS = {f.name for f in fields(Material)}
_WORLD_KEYS = {"name", "drive", "materials", "walls", "sonar"}
_WALL_KEYS = {"from", "to", "points", "material", "name"}


def _number(value, key, doc: YamlDocument) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise doc.error(key, f"expected a number, got {value!r}")
    if not math.isfinite(value):
        raise doc.error(key, "must be finite")
    return float(value)


def _point(value, key, doc: YamlDocument) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise doc.error(key, f"expected [x, y] in metres, got {value!r}")
    point = (_number(value[0], key + (0,), doc), _number(value[1], key + (1,), doc))
    for j, v in enumerate(point):
        if abs(v) > MAX_COORDINATE_M:
            raise doc.error(key + (j,), f"{v:g} m is beyond {MAX_COORDINATE_M:g} m of the origin, "
                            "the largest world")
    return point


def _material(mdoc, key, doc: YamlDocument, base: Material = Material()) -> Material:
    if not isinstance(mdoc, dict):
        raise doc.error(key, "expected a mapping of material keys")
    unknown = set(mdoc) - _MATERIAL_KEYS
    if unknown:
        raise doc.error(key + (sorted(unknown)[0],),
                        f"unknown material key (known: {', '.join(sorted(_MATERIAL_KEYS))})")
    values = {}
    for name, value in mdoc.items():
        at = key + (name,)
        if name == "sonar_visible":
            if not isinstance(value, bool):
                raise doc.error(at, "expected true or false")
            values[name] = value
        elif name == "diffuse_db" and value is None:
            values[name] = None
        else:
            values[name] = _number(value, at, doc)
    reflectivity = values.get("reflectivity", base.reflectivity)
    if not 0 < reflectivity <= 1:  # a reflection coefficient: a wall returns at most what it receives
        raise doc.error(key + ("reflectivity",), f"must lie in (0, 1] (1.0 hard, 0.3 curtain; got {reflectivity:g})")
    if values.get("roughness_mm", base.roughness_mm) < 0:
        raise doc.error(key + ("roughness_mm",), "must be >= 0")
    return replace(base, **values)


def _unknown_key(mapping: dict, allowed: set, key, doc: YamlDocument, what: str) -> None:
    unknown = sorted(set(mapping) - allowed, key=str)
    if unknown:
        raise doc.error(key + (unknown[0],), f"unknown {what} key (known: {', '.join(sorted(allowed))})")


def _wall_points(wdoc, key, doc: YamlDocument) -> list[tuple[float, float]]:
    if "points" in wdoc:
        if "from" in wdoc or "to" in wdoc:
            raise doc.error(key, "give either points or from/to, not both")
        pts = wdoc["points"]
        if not isinstance(pts, list) or len(pts) < 2:
            raise doc.error(key + ("points",), "expected a list of two or more [x, y]")
        return [_point(p, key + ("points", j), doc) for j, p in enumerate(pts)]
    if "from" in wdoc and "to" in wdoc:
        return [_point(wdoc["from"], key + ("from",), doc), _point(wdoc["to"], key + ("to",), doc)]
    raise doc.error(key, "needs from and to, or points")


def world_from_dict(doc, path: str | Path | None = None) -> World:
    """Validate a parsed world (a :class:`YamlDocument` or plain data).

    Errors are ``FILE:LINE: key.path: reason`` (the line when ``doc`` is a YamlDocument).
    """
    if not isinstance(doc, YamlDocument):
        doc = YamlDocument(path, doc)
    path, data = doc.path, doc.data
    if not isinstance(data, dict):
        raise doc.error((), "a world file must be a YAML mapping")
    _unknown_key(data, _WORLD_KEYS, (), doc, "world")
    named = dict(MATERIALS)
    mats = data.get("materials", {}) or {}
    if not isinstance(mats, dict):
        raise doc.error(("materials",), "expected a mapping of name -> material")
    for name, mdoc in mats.items():
        named[str(name)] = _material(mdoc, ("materials", name), doc)
    raw_walls = data.get("walls")
    if not isinstance(raw_walls, list) or not raw_walls:
        raise doc.error(("walls",), "expected a non-empty list of walls")
    walls: list[Wall] = []
    for i, wdoc in enumerate(raw_walls):
        key = ("walls", i)
        if not isinstance(wdoc, dict):
            raise doc.error(key, "expected a mapping with from/to or points")
        _unknown_key(wdoc, _WALL_KEYS, key, doc, "wall")
        mdoc = wdoc.get("material", "paint")
        if isinstance(mdoc, str):
            if mdoc not in named:
                raise doc.error(key + ("material",),
                                f"unknown material {mdoc!r} (defined: {', '.join(sorted(named))})")
            material = named[mdoc]
        else:
            material = _material(mdoc, key + ("material",), doc)
        pts = _wall_points(wdoc, key, doc)
        for j, (a, b) in enumerate(zip(pts, pts[1:])):
            if math.dist(a, b) < MERGE_TOLERANCE_M:
                raise doc.error(key, f"segment {j} has zero length")
            walls.append(Wall(a, b, material, f"walls[{i}]"))
    overrides = data.get("sonar", {}) or {}
    if not isinstance(overrides, dict):
        raise doc.error(("sonar",), "expected a mapping of sonar parameters")
    params_with(overrides, error=lambda k, reason: doc.error(("sonar",) + ((k,) if k else ()), reason))
    drive = data.get("drive")
    if drive is not None and (not isinstance(drive, str) or not drive.strip()):
        raise doc.error(("drive",), f"expected the path of a drive file, got {drive!r}")
    base = Path(path).parent if path is not None else Path(".")
    return World(
        walls=tuple(walls),
        name=str(data.get("name", Path(path).stem if path else "world")),
        path=None if path is None else str(path),
        sonar_overrides=dict(overrides),
        default_drive=None if drive is None else base / drive,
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
