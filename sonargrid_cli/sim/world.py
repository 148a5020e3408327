"""Simulated worlds: walls as line segments (metres) with acoustic materials.

A world file is YAML::

    name: paper-room
    materials:                      # optional named materials
      brick: {roughness_mm: 3.0, diffuse_db: -20}
    walls:
      - {from: [0, 0], to: [6, 0], material: brick}
      - {points: [[0, 0], [0, 4.5], [1.5, 4.5]]}      # a polyline, default material
    sonar: {m0_db: 40}              # optional overrides of sim.sonar.SonarParams

Material keys and defaults (sonar-physics.md section 4): ``reflectivity`` R (1.0 hard),
``roughness_mm`` h rms (0.2 painted), ``diffuse_db`` S_d (null: no diffuse scattering),
``edge_db`` E of the wall's ends (-25), ``sonar_visible`` (true).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..yamlfile import read_yaml_file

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


@dataclass(frozen=True)
class Wall:
    start: tuple[float, float]
    end: tuple[float, float]
    material: Material = Material()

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


def _number(value, where: str, path) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(path, f"{where}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise InputError(path, f"{where}: must be finite")
    return float(value)


def _point(value, where: str, path) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise InputError(path, f"{where}: expected [x, y] in metres, got {value!r}")
    return (_number(value[0], f"{where}[0]", path), _number(value[1], f"{where}[1]", path))


def _material(doc, where: str, path, base: Material = Material()) -> Material:
    if not isinstance(doc, dict):
        raise InputError(path, f"{where}: expected a mapping of material keys")
    unknown = set(doc) - _MATERIAL_KEYS
    if unknown:
        raise InputError(
            path, f"{where}.{sorted(unknown)[0]}: unknown material key "
            f"(known: {', '.join(sorted(_MATERIAL_KEYS))})"
        )
    values = {}
    for key, value in doc.items():
        at = f"{where}.{key}"
        if key == "sonar_visible":
            if not isinstance(value, bool):
                raise InputError(path, f"{at}: expected true or false")
            values[key] = value
        elif key == "diffuse_db" and value is None:
            values[key] = None
        else:
            values[key] = _number(value, at, path)
    if values.get("reflectivity", base.reflectivity) <= 0:
        raise InputError(path, f"{where}.reflectivity: must be > 0")
    if values.get("roughness_mm", base.roughness_mm) < 0:
        raise InputError(path, f"{where}.roughness_mm: must be >= 0")
    return replace(base, **values)


def world_from_dict(doc, path: str | Path | None = None) -> World:
    """Validate a parsed world document; errors name ``path`` and the key path."""
    if not isinstance(doc, dict):
        raise InputError(path, "a world file must be a YAML mapping")
    named = {}
    mats = doc.get("materials", {}) or {}
    if not isinstance(mats, dict):
        raise InputError(path, "materials: expected a mapping of name -> material")
    for name, mdoc in mats.items():
        named[str(name)] = _material(mdoc, f"materials.{name}", path)
    raw_walls = doc.get("walls")
    if not isinstance(raw_walls, list) or not raw_walls:
        raise InputError(path, "walls: expected a non-empty list of walls")
    walls: list[Wall] = []
    for i, wdoc in enumerate(raw_walls):
        where = f"walls[{i}]"
        if not isinstance(wdoc, dict):
            raise InputError(path, f"{where}: expected a mapping with from/to or points")
        mdoc = wdoc.get("material", {})
        if isinstance(mdoc, str):
            if mdoc not in named:
                raise InputError(path, f"{where}.material: unknown material {mdoc!r}")
            material = named[mdoc]
        else:
            material = _material(mdoc, f"{where}.material", path)
        unknown = set(wdoc) - {"from", "to", "points", "material", "name"}
        if unknown:
            raise InputError(path, f"{where}.{sorted(unknown)[0]}: unknown wall key")
        if "points" in wdoc:
            if "from" in wdoc or "to" in wdoc:
                raise InputError(path, f"{where}: give either points or from/to, not both")
            pts = wdoc["points"]
            if not isinstance(pts, list) or len(pts) < 2:
                raise InputError(path, f"{where}.points: expected a list of two or more [x, y]")
            pts = [_point(p, f"{where}.points[{j}]", path) for j, p in enumerate(pts)]
        elif "from" in wdoc and "to" in wdoc:
            pts = [_point(wdoc["from"], f"{where}.from", path),
                   _point(wdoc["to"], f"{where}.to", path)]
        else:
            raise InputError(path, f"{where}: needs from and to, or points")
        for j, (a, b) in enumerate(zip(pts, pts[1:])):
            if math.dist(a, b) < MERGE_TOLERANCE_M:
                raise InputError(path, f"{where}: segment {j} has zero length")
            walls.append(Wall(a, b, material))
    overrides = doc.get("sonar", {}) or {}
    if not isinstance(overrides, dict):
        raise InputError(path, "sonar: expected a mapping of sonar parameters")
    return World(
        walls=tuple(walls),
        name=str(doc.get("name", Path(path).stem if path else "world")),
        path=None if path is None else str(path),
        sonar_overrides=dict(overrides),
    )


def load_world(path: str | Path) -> World:
    """Read and validate a world YAML file."""
    return world_from_dict(read_yaml_file(path, "world"), path)


def transform_world(world: World, pose: tuple[float, float, float]) -> World:
    """Express the world in the frame of ``pose = (x_m, y_m, th_deg)`` (given in world)."""
    x0, y0, th = pose[0], pose[1], math.radians(pose[2])
    c, s = math.cos(th), math.sin(th)

    def to_frame(p):
        dx, dy = p[0] - x0, p[1] - y0
        return (c * dx + s * dy, -s * dx + c * dy)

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
