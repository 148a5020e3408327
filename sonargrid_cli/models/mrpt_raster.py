"""MRPT's own raster of a sonar reading: which cells ``COccupancyGridMap2D`` updates, and how often.

Source: MRPT/mrpt, ``modules/mrpt_maps/src/maps/COccupancyGridMap2D_insert.cpp``,
``internal_insertObservation``, the ``CObservationRange`` branch (MRPT 2.x/3.x, the same
since 1.5.0; line numbers of the fetched HEAD). Per reading it

- aims the cone off the acoustic axis: ``A = phi - 0.5 * aperture`` (948) and then the
  cone's edges at ``A -+ aperture / 2`` (993, 996, 1228, 1231), so it covers [phi - aperture, phi]
  (MRPT's own simulator centres its cone; ``centred`` here is that correction);
- takes theR = the range (a no-echo reading: ``0.5 * last_valid_range`` when
  ``considerInvalidRangesAsFreeSpace``, 973; with one reading per observation that is
  half the insertion limit, here the log's maximum range), skips it if shorter than a
  cell (980), and takes one cell off (984);
- fills the triangle sensor - edge end - edge end by rows: its vertices as cells sorted by
  y (1000-1011), a single row at once (1040-1050), else two sub-triangles split at P1's row
  (1056) and walked by two edges in 9-bit fixed point (1058-1208); P1's row is filled by
  both (the second walk restarts ``last_insert_cy``, 1192), so a cell can be freed twice;
- for an echo, walks the chord between the two edge ends at the full range in
  ``max(|dx|, |dy|) + 1`` fixed-point steps, updating a cell at each of the
  ``nSteps + 1`` points (1226-1282, the loop at 1275): steps shorter than a cell land in the same cell
  again, so chord cells are marked twice or more.

Cells are ``x2idx(x) = int((x - x_min) / resolution)``; MRPT first grows its grid so that
every cell of the reading is inside it (897-936), so the index is the floor of the
position in cells, here counted from our grid's corner: the walks' integer arithmetic is
the same for any whole-cell shift, and cells outside our grid are dropped. MRPT computes
in ``float``; this in double (a difference only where a vertex lies within float rounding
of a cell edge). ``mrpt::round`` is ``lrint``: halves to even, as ``np.rint``.

The raster gives, per reading and cell, how many times the triangle freed it and the chord
marked it; the log-odds of each update (the model's business, ``models/mrpt.py``) sum.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..geometry.table import GeometryTable

FRBITS = 9  # insert.cpp:42: fixed point with 9 fractional bits
NO_ROW = -(1 << 40)  # "no row filled yet" (MRPT's -1 and -100: never a cell index of its grown grid)


@njit(cache=True, nogil=True)
def _idx(v):
    return int(math.floor(v))


@njit(cache=True, nogil=True)
def _hit(ix, iy, nx, ny, hits, other, touched, n_touched):
    """Count one update of cell (ix, iy) in ``hits`` (if in the grid); the number of cells touched so far.

    ``other`` is the other kind's counts: a cell is new to the reading if neither has it.
    """
    if 0 <= ix < nx and 0 <= iy < ny:
        c = iy * nx + ix
        if hits[c] == 0 and other[c] == 0:
            touched[n_touched] = c
            n_touched += 1
        hits[c] += 1
    return n_touched


@njit(cache=True, nogil=True)
def _fill_rows(r1cx, r1cy, r1frx, r1fry, r2frx, ax1, ay1, ax2, stop_cy, inclusive, r2cx, nx, ny,
               free_hits, occ_hits, touched, n):
    """One sub-triangle's walk (insert.cpp:1114-1136 and 1195-1206): fill R1..R2 on each new row of R1."""
    last = NO_ROW
    while True:
        if last != r1cy:
            last = r1cy
            for ccx in range(r1cx, r2cx + 1):
                n = _hit(ccx, r1cy, nx, ny, free_hits, occ_hits, touched, n)
        r1frx += ax1
        r1fry += ay1
        r2frx += ax2
        r1cx = r1frx >> FRBITS
        r1cy = r1fry >> FRBITS
        r2cx = r2frx >> FRBITS
        if not (r1cy <= stop_cy if inclusive else r1cy < stop_cy):
            return n


@njit(cache=True, nogil=True)
def _triangle(px, py, p1x, p1y, p2x, p2y, nx, ny, free_hits, occ_hits, touched, n):
    """MRPT's scan fill of the triangle (px, py), (p1x, p1y), (p2x, p2y) (insert.cpp:990-1208)."""
    x0, y0, x1, y1, x2, y2 = px, py, p1x, p1y, p2x, p2y
    if y2 < y1:  # order by y: P0 bottom, P2 top (1000-1011)
        x1, y1, x2, y2 = x2, y2, x1, y1
    if y2 < y0:
        x0, y0, x2, y2 = x2, y2, x0, y0
    if y1 < y0:
        x0, y0, x1, y1 = x1, y1, x0, y0
    c0x, c0y, c1x, c1y, c2x, c2y = _idx(x0), _idx(y0), _idx(x1), _idx(y1), _idx(x2), _idx(y2)
    if c0y == c2y and c0y == c1y:  # one row (1040-1050)
        for ccx in range(min(c0x, c1x, c2x), max(c0x, c1x, c2x) + 1):
            n = _hit(ccx, c0y, nx, ny, free_hits, occ_hits, touched, n)
        return n
    x1b = x0 + (y1 - y0) * (x2 - x0) / (y2 - y0)  # P1b: on P0-P2 at P1's y (1056)
    c1bx = _idx(x1b)
    # first sub-triangle P0-P1-P1b (1062-1136)
    a_x01, a_y01, a_x01b = c1x - c0x, c1y - c0y, c1bx - c0x
    inv = 1.0 / (max(abs(a_x01), abs(a_y01), abs(a_x01b)) + 1)
    fr_x01 = int(np.rint((a_x01 << FRBITS) * inv))
    fr_y01 = int(np.rint((a_y01 << FRBITS) * inv))
    fr_x01b = int(np.rint((a_x01b << FRBITS) * inv))
    ax1, ax2, ay1 = 0, 0, fr_y01
    if c0y != c1y:  # R1 and R2 start at P0 and follow P0-P1 and P0-P1b, R1 the left one
        r2cx, r2frx = c0x, c0x << FRBITS
        if x1 < x1b:
            ax1, ax2 = fr_x01, fr_x01b
        else:
            ax1, ax2 = fr_x01b, fr_x01
    else:  # P0 and P1 share a row: R2 at P1, neither moves, one row is filled (1108-1114)
        r2cx, r2frx = c1x, c1x << FRBITS
    n = _fill_rows(c0x, c0y, c0x << FRBITS, c0y << FRBITS, r2frx, ax1, ay1, ax2, c1y, False, r2cx,
                   nx, ny, free_hits, occ_hits, touched, n)
    # second sub-triangle P1-P1b-P2 (1138-1208)
    a_x12, a_y12, a_x1b2 = c2x - c1x, c2y - c1y, c2x - c1bx
    inv = 1.0 / (max(abs(a_x12), abs(a_y12), abs(a_x1b2)) + 1)
    fr_x12 = int(np.rint((a_x12 << FRBITS) * inv))
    fr_y12 = int(np.rint((a_y12 << FRBITS) * inv))
    fr_x1b2 = int(np.rint((a_x1b2 << FRBITS) * inv))
    ay1 = fr_y12 if fr_y12 != 0 else 2 << FRBITS  # 1161-1164: one step ends the walk
    if x1 < x1b:
        r1cx, r2cx, ax1, ax2 = c1x, c1bx, fr_x12, fr_x1b2
    else:
        r1cx, r2cx, ax1, ax2 = c1bx, c1x, fr_x1b2, fr_x12
    r1cy = c1y  # P1b's row is P1's
    return _fill_rows(r1cx, r1cy, r1cx << FRBITS, r1cy << FRBITS, r2cx << FRBITS, ax1, ay1, ax2, c2y, True, r2cx,
                      nx, ny, free_hits, occ_hits, touched, n)


@njit(cache=True, nogil=True)
def _chord(p1x, p1y, p2x, p2y, nx, ny, occ_hits, free_hits, touched, n):
    """MRPT's walk of the chord P1-P2 (insert.cpp:1242-1282): nSteps + 1 points, a cell at each."""
    c1x, c1y, c2x, c2y = _idx(p1x), _idx(p1y), _idx(p2x), _idx(p2y)
    if c1x == c2x and c1y == c2y:
        return _hit(c1x, c1y, nx, ny, occ_hits, free_hits, touched, n)
    a_x, a_y = c2x - c1x, c2y - c1y
    steps = max(abs(a_x), abs(a_y)) + 1
    inv = 1.0 / steps
    fr_ax = int(np.rint((a_x << FRBITS) * inv))
    fr_ay = int(np.rint((a_y << FRBITS) * inv))
    cx, cy = c1x, c1y
    frx, fry = cx << FRBITS, cy << FRBITS
    for _ in range(steps + 1):
        n = _hit(cx, cy, nx, ny, occ_hits, free_hits, touched, n)
        frx += fr_ax
        fry += fr_ay
        cx = frx >> FRBITS
        cy = fry >> FRBITS
    return n


@njit(cache=True, nogil=True)
def _reading(px, py, phi, s, free, aperture, centred, nx, ny, free_hits, occ_hits, touched):
    """The cells one reading updates (into ``touched``, their counts into the two hit arrays); how many."""
    the_r = 0.5 * s if free else s  # a no-echo reading: half the insertion limit (973)
    if the_r < 1.0:  # 980: shorter than a cell
        return 0
    the_r -= 1.0
    a = phi if centred else phi - 0.5 * aperture  # 948
    half = 0.5 * aperture
    n = _triangle(px, py, px + math.cos(a - half) * the_r, py + math.sin(a - half) * the_r,
                  px + math.cos(a + half) * the_r, py + math.sin(a + half) * the_r, nx, ny,
                  free_hits, occ_hits, touched, 0)
    if not free:
        the_r += 1.0
        n = _chord(px + math.cos(a - half) * the_r, py + math.sin(a - half) * the_r,
                   px + math.cos(a + half) * the_r, py + math.sin(a + half) * the_r, nx, ny,
                   occ_hits, free_hits, touched, n)
    return n


@njit(cache=True, nogil=True)
def _raster(x, y, heading, s, free, aperture, centred, nx, ny, offsets, cell, occ, fre, write):
    """Every reading's cells; with ``write`` False only ``offsets`` (the row counts' running sum)."""
    free_hits = np.zeros(nx * ny, dtype=np.int64)
    occ_hits = np.zeros(nx * ny, dtype=np.int64)
    touched = np.empty(nx * ny, dtype=np.int64)
    row = 0
    offsets[0] = 0
    for k in range(s.size):
        n = _reading(x[k], y[k], heading[k], s[k], free[k], aperture, centred, nx, ny, free_hits, occ_hits, touched)
        for i in range(n):
            c = touched[i]
            if write:
                cell[row + i] = c
                occ[row + i] = occ_hits[c]
                fre[row + i] = free_hits[c]
            free_hits[c] = 0
            occ_hits[c] = 0
        row += n
        offsets[k + 1] = row


def raster_rows(table, aperture_deg: float, centred: bool):
    """MRPT's updates of every reading of ``table``: (offsets, cell, chord hits, triangle hits).

    ``table`` gives the readings' poses, ranges and no-echo flags (``geometry.table``);
    ``aperture_deg`` is the whole cone (``sensorConeAperture``). Reading k's rows are
    ``offsets[k]:offsets[k + 1]``, one per cell it updates, in the order MRPT first reaches them.
    """
    grid = table.grid
    aperture = math.radians(aperture_deg)
    offsets = np.empty(table.n_readings + 1, dtype=np.int64)
    args = (np.asarray(table.x, np.float64), np.asarray(table.y, np.float64), np.asarray(table.heading, np.float64),
            np.asarray(table.s, np.float64), np.asarray(table.free, np.bool_), aperture, bool(centred),
            grid.nx, grid.ny, offsets)
    none_i = np.empty(0, np.int64)
    _raster(*args, none_i, none_i, none_i, False)
    n = int(offsets[-1])
    cell, occ, fre = np.empty(n, np.int32), np.empty(n, np.int64), np.empty(n, np.int64)
    _raster(*args, cell, occ, fre, True)
    return offsets, cell, occ, fre


def raster(table, model) -> GeometryTable:
    """The table the map kernels walk for an MRPT ``model``: a row per reading and cell MRPT
    updates, with (r, alpha) holding the chord's and the triangle's hits of the cell (what
    ``mrpt.mrpt_cell`` reads). It bounds no cone or reach: the raster chose the cells."""
    offsets, cell, chord, triangle = raster_rows(table, 2.0 * model.half_aperture, bool(model.centred_cone))
    return GeometryTable(table.grid, math.inf, math.inf, offsets, cell, chord.astype(np.float64),
                         triangle.astype(np.float64), table.s, table.free, table.cycle, table.x, table.y,
                         table.heading)
