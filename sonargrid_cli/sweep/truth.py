"""The true map on a sweep's grid, from a world file or a truth raster, in the log's frame."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..geometry import Grid
from ..se2 import check_pose
from ..yamlfile import load_yaml


def truth_on_grid(path: Path, log_header: dict, grid: Grid) -> np.ndarray:
    """0/1 occupancy, shape ``grid.shape``; refused when no occupied cell falls on the grid.

    A world file (``.yaml``/``.yml``, any case) is in world coordinates: the log header's
    ``start_pose`` ([x_m, y_m, th_deg] of the robot's start in the world) puts it in the
    log's frame. A raster (``.npy`` with a ``.yaml`` beside it giving ``resolution`` and
    ``origin`` in the log frame) is resampled: a cell is occupied if any occupied raster
    cell is centred in it.
    """
    path = Path(path)
    truth = _world(path, log_header, grid) if path.suffix.lower() in (".yaml", ".yml") else _resample_raster(path, grid)
    if not truth.any():
        raise InputError(path, f"the truth has no occupied cell on the sweep's grid ({_extent(grid)}): "
                         "it lies outside the mapped area, so every score would be computed against nothing")
    return truth


def observable_truth(occupied: np.ndarray, log, grid: Grid, cone_deg: float) -> np.ndarray:
    """The three-state true map: ``OCCUPIED``, ``FREE`` where a sonar of ``log`` could have seen
    the cell, ``UNOBSERVABLE`` elsewhere (behind walls, inside objects, never in range or cone).

    The sensor positions are the log's true poses when it has them (a simulated log); a real
    log's odometry stands in for them, with a warning, since a floor plan gives no true path.
    """
    import warnings

    from ..geometry.poses import true_sensor_poses
    from ..geometry.visibility import observable_mask
    from ..metrics import FREE, OCCUPIED, UNOBSERVABLE

    x, y, heading, from_truth = true_sensor_poses(log)
    if not from_truth:
        warnings.warn(f"{log.path}: no true poses in the log: the observable cells of the truth come from its "
                      "odometry", UserWarning, stacklevel=2)
    seen = observable_mask(grid, occupied, x, y, heading, log.max_range_mm / 1000.0, min(float(cone_deg), 180.0))
    out = np.full(grid.shape, UNOBSERVABLE, dtype=np.int8)
    out[seen] = FREE
    out[seen & (occupied != 0)] = OCCUPIED
    return out


def _extent(grid: Grid) -> str:
    return (f"x {grid.x0:.6g}..{grid.x0 + grid.nx * grid.resolution:.6g} m, "
            f"y {grid.y0:.6g}..{grid.y0 + grid.ny * grid.resolution:.6g} m")


def _world(path: Path, log_header: dict, grid: Grid) -> np.ndarray:
    from ..formats.world import load_world, rasterize, transform_world

    world = load_world(path)
    if "start_pose" not in log_header:
        raise InputError(path, "a world file as truth needs the log header's 'start_pose' (where the robot "
                         "started in the world, [x_m, y_m, th_deg]; `record --start-pose` writes it), "
                         "or give a truth raster in the log's frame")
    try:
        pose = check_pose(log_header["start_pose"])
    except ValueError as exc:
        raise InputError(path, f"the log header's 'start_pose': {exc}") from None
    return rasterize(transform_world(world, pose), grid.resolution, (grid.x0, grid.y0), (grid.nx, grid.ny))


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
