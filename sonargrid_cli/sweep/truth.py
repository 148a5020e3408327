"""The true map on a sweep's grid, from a world file, a map_server map or a truth raster, in the log's frame."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geometry import Grid
from ..se2 import check_pose
from ..yamlfile import load_yaml

#: Cell states of :func:`truth_on_grid` (those of ``metrics.truth``: a run stores them, -1 unobservable).
OCCUPIED, FREE, UNKNOWN = 1, 0, -1


def truth_on_grid(path: Path, log_header: dict, grid: Grid, pose=None) -> np.ndarray:
    """The true map on ``grid``: int8, ``OCCUPIED`` (1), ``FREE`` (0) or ``UNKNOWN`` (-1, only
    from a map_server map); refused when no occupied cell falls on the grid.

    A world file (``.yaml``/``.yml``, any case) is in world coordinates, a map_server YAML
    (one with an ``image`` key) in its map's: ``pose`` (the config's ``truth_pose``), else
    the log header's ``start_pose`` ([x_m, y_m, th_deg] of the robot's start in that frame)
    puts it in the log's frame. A raster (``.npy`` with a ``.yaml`` beside it giving
    ``resolution`` and ``origin`` in the log frame) is resampled: a cell is occupied if any
    occupied raster cell is centred in it.
    """
    path = Path(path)
    if path.suffix.lower() in (".yaml", ".yml"):
        doc = load_yaml(path, "truth (world or map_server map)")
        truth = _rosmap(doc, _placing_pose(path, pose, log_header), grid) if _is_map(doc.data) \
            else _world(doc, _placing_pose(path, pose, log_header), grid)
    else:
        truth = _resample_raster(path, grid).astype(np.int8)
    if not (truth == OCCUPIED).any():
        raise InputError(path, f"the truth has no occupied cell on the sweep's grid ({_extent(grid)}): "
                         "it lies outside the mapped area, so every score would be computed against nothing")
    return truth


def truth_files(path: Path) -> list[Path]:
    """The files a truth is read from beyond ``path`` itself (a map_server map's image), for the
    run's fingerprint: editing any of them must make a new run."""
    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        return []
    doc = load_yaml(path, "truth (world or map_server map)")
    if _is_map(doc.data) and isinstance(doc.data["image"], str):
        return [path.parent / doc.data["image"]]
    return []


def observable_truth(truth: np.ndarray, log, grid: Grid, cone_deg: float) -> np.ndarray:
    """The three-state true map: ``OCCUPIED``, ``FREE`` where a sonar of ``log`` could have seen
    the cell, ``UNOBSERVABLE`` elsewhere (behind walls, inside objects, never in range or cone,
    and wherever the truth itself is ``UNKNOWN``: a map_server map's unknown cells).

    The sensor positions are the log's true poses when it has them (a simulated log); a real
    log's odometry stands in for them, with a warning, since a floor plan gives no true path.
    """
    import warnings

    from ..geometry.poses import true_sensor_poses
    from ..geometry.visibility import observable_mask
    from ..metrics import UNOBSERVABLE

    x, y, heading, from_truth = true_sensor_poses(log)
    if not from_truth:
        warnings.warn(f"{log.path}: no true poses in the log: the observable cells of the truth come from its "
                      "odometry", UserWarning, stacklevel=2)
    seen = observable_mask(grid, (truth == OCCUPIED).astype(np.uint8), x, y, heading, log.max_range_mm / 1000.0, min(float(cone_deg), 180.0))
    out = np.full(grid.shape, UNOBSERVABLE, dtype=np.int8)
    out[seen & (truth == FREE)] = FREE
    out[seen & (truth == OCCUPIED)] = OCCUPIED
    return out


def _extent(grid: Grid) -> str:
    return (f"x {grid.x0:.6g}..{grid.x0 + grid.nx * grid.resolution:.6g} m, "
            f"y {grid.y0:.6g}..{grid.y0 + grid.ny * grid.resolution:.6g} m")


def _is_map(data) -> bool:
    from ..formats.rosmap import is_map_yaml

    return is_map_yaml(data)


def _placing_pose(path: Path, pose, log_header: dict) -> tuple[float, float, float]:
    """Where the log's start is in the truth's frame: ``pose`` (the config's ``truth_pose``), else
    the log header's ``start_pose``."""
    if pose is not None:
        return check_pose(pose)
    if "start_pose" not in log_header:
        raise InputError(path, "a world file or map_server map as truth needs to know where the log starts on "
                         "it: give the config's 'truth_pose' ([x_m, y_m, th_deg] of the log's start in the "
                         "truth's frame) or the log header's 'start_pose' (`import ... --start-pose` writes "
                         "it), or give a truth raster in the log's frame")
    try:
        return check_pose(log_header["start_pose"])
    except ValueError as exc:
        raise InputError(path, f"the log header's 'start_pose': {exc}") from None


def _world(doc, pose: tuple[float, float, float], grid: Grid) -> np.ndarray:
    from ..formats.world import rasterize, transform_world, world_from_dict

    world = world_from_dict(doc)
    return rasterize(transform_world(world, pose), grid.resolution, (grid.x0, grid.y0),
                     (grid.nx, grid.ny)).astype(np.int8)


def _rosmap(doc, pose: tuple[float, float, float], grid: Grid) -> np.ndarray:
    """A map_server map on the grid: each cell takes the strongest state (occupied, then free, then
    unknown) of the map cell under its centre and of the map cells centred in it, so a grid finer
    or coarser than the map, or turned against it, loses no wall."""
    from ..formats.rosmap import load_rosmap
    from ..se2 import in_frame, out_of_frame

    ros = load_rosmap(doc)
    start = (pose[0], pose[1], math.radians(pose[2]))  # the log's frame in the map's
    gx = grid.x0 + (np.arange(grid.nx) + 0.5) * grid.resolution
    gy = grid.y0 + (np.arange(grid.ny)[:, None] + 0.5) * grid.resolution
    cx, cy = out_of_frame(start, gx, gy)  # every cell's centre, broadcast to (ny, nx)
    under = ros.state_at(cx, cy)
    out = np.full(grid.shape, UNKNOWN, dtype=np.int8)
    for state in (FREE, OCCUPIED):  # the stronger written last
        mx, my = ros.pixel_centres(ros.cells == state)
        lx, ly = in_frame(start, mx, my)
        with np.errstate(invalid="ignore", over="ignore"):
            ix = np.floor((lx - grid.x0) / grid.resolution)
            iy = np.floor((ly - grid.y0) / grid.resolution)
        inside = (ix >= 0) & (ix < grid.nx) & (iy >= 0) & (iy < grid.ny)
        out[iy[inside].astype(np.int64), ix[inside].astype(np.int64)] = state
        out[under == state] = state
    return out


def _placement(path: Path) -> tuple[float, float, float]:
    """``resolution`` and ``origin`` from the raster's ``.yaml``, checked (finite, resolution > 0)."""
    meta_path = path.with_suffix(".yaml")
    doc = load_yaml(meta_path, "truth raster placement")
    if not isinstance(doc.data, dict):
        raise doc.error((), "must be a mapping with 'resolution' (metres per cell) and 'origin' ([x0, y0] metres)")
    for key in ("resolution", "origin"):
        if key not in doc.data:
            raise doc.error((), f"'{key}' is missing (metres per cell, and [x0, y0] of the raster's corner)")
    res, origin = doc.data["resolution"], doc.data["origin"]
    if not _finite(res) or res <= 0:
        raise doc.error(("resolution",), f"must be a finite number > 0 (metres per cell), got {res!r}")
    if not isinstance(origin, list) or len(origin) != 2 or not all(_finite(v) for v in origin):
        raise doc.error(("origin",), f"must be [x0, y0], two finite numbers (metres), got {origin!r}")
    return float(res), float(origin[0]), float(origin[1])


def _finite(v) -> bool:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:  # an integer of hundreds of digits
        return False


def _load_raster(path: Path) -> np.ndarray:
    from ..npyfile import load_npy

    try:
        raster = load_npy(path, mmap=True)
    except InputError as exc:  # empty, truncated, a torn header, not a .npy, a pickled object
        raise InputError(path, f"not a truth raster (a 2-D .npy array): {exc.reason}") from None
    if not isinstance(raster, np.ndarray) or raster.ndim != 2 or 0 in raster.shape:
        raise InputError(path, f"a truth raster must be a non-empty 2-D array (got shape {np.shape(raster)})")
    if not (np.issubdtype(raster.dtype, np.number) or raster.dtype == bool):
        raise InputError(path, f"a truth raster must hold numbers (got dtype {raster.dtype})")
    if np.issubdtype(raster.dtype, np.floating) and not np.isfinite(raster).all():
        raise InputError(path, "a truth raster must hold finite values (found NaN or infinity)")
    return raster


def _resample_raster(path: Path, grid: Grid) -> np.ndarray:
    res, x0, y0 = _placement(path)
    raster = _load_raster(path)
    iy, ix = np.nonzero(raster)
    cx = x0 + (ix + 0.5) * res
    cy = y0 + (iy + 0.5) * res
    with np.errstate(invalid="ignore", over="ignore"):  # a far raster: inf, left out just below
        gx = np.floor((cx - grid.x0) / grid.resolution)
        gy = np.floor((cy - grid.y0) / grid.resolution)
    inside = (gx >= 0) & (gx < grid.nx) & (gy >= 0) & (gy < grid.ny)
    out = np.zeros(grid.shape, dtype=np.uint8)
    out[gy[inside].astype(np.int64), gx[inside].astype(np.int64)] = 1
    return out
