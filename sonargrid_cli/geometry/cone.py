"""The compiled cone-table kernel: every reading's cells within reach and cone, as (cell, r, alpha) rows.

Pure geometry (no sensor model): ``geometry.table.build_table`` is its documented wrapper.
``cache=True`` so joblib workers load the compiled code instead of recompiling it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


#: Degrees beyond the cone within which a cell is left to the atan2 (rounding of the cheap test).
CONE_MARGIN_DEG = 0.5


@njit(cache=True, nogil=True)
def _cell_window(c, reach, n):
    """First and one-past-last cell index whose centre lies within ``reach`` of ``c`` (cell units)."""
    lo = int(math.ceil(c - reach - 0.5))
    hi = int(math.floor(c + reach - 0.5)) + 1
    return max(lo, 0), min(hi, n)


@njit(cache=True, nogil=True)
def _cone_cells(cx, cy, heading, reach, cone_deg, nx, ny, cell, r, alpha, start):
    """Write the cells whose centres lie within ``reach`` and ``cone_deg`` of a sensor from ``start`` on; their number.
    A cell clearly outside a cone narrower than 89 degrees (behind the sensor, or off
    the axis by more than the cone plus :data:`CONE_MARGIN_DEG`) is rejected before the
    atan2, which most of the reach's bounding box is; every other cell is decided by the
    atan2 as before, so the rows are the same to the bit.
    """
    ux, uy = math.cos(heading), math.sin(heading)
    x_lo, x_hi = _cell_window(cx, reach, nx)
    y_lo, y_hi = _cell_window(cy, reach, ny)
    narrow = cone_deg < 89.0
    slope = math.tan(math.radians(min(cone_deg + CONE_MARGIN_DEG, 89.5)))
    n = 0
    for iy in range(y_lo, y_hi):
        dy = iy + 0.5 - cy
        for ix in range(x_lo, x_hi):
            dx = ix + 0.5 - cx
            dist = math.sqrt(dx * dx + dy * dy)
            if dist > reach:
                continue
            if dist == 0.0:
                angle = 0.0
            else:
                along = ux * dx + uy * dy
                across = ux * dy - uy * dx
                if narrow and (along <= 0.0 or abs(across) > slope * along):
                    continue  # angle >= 90, or above the cone by about the margin: outside
                angle = abs(math.degrees(math.atan2(across, along)))
            if angle > cone_deg:
                continue
            cell[start + n] = iy * nx + ix
            r[start + n] = dist
            alpha[start + n] = angle
            n += 1
    return n


@njit(cache=True, nogil=True)
def build_cone_table(cx, cy, heading, reach, cone_deg, nx, ny, capacity=0):
    """Rows (cell, r, alpha) of every reading's cone, rows of each reading sorted by alpha.

    Sorting by alpha makes the cone of any narrower half-width a prefix of each reading's rows.
    One pass over the readings: the rows go into buffers of ``capacity`` rows (0: sized
    from the cones' areas, at most their boxes on the grid), grown when a reading's bounding box might not fit, and
    trimmed at the end.
    """
    n_readings = cx.size
    offsets = np.zeros(n_readings + 1, dtype=np.int64)
    expected = 1024
    widest = 0
    for k in range(n_readings):
        box = _box_cells(cx[k], cy[k], reach[k], nx, ny)  # a reach beyond the grid adds no rows
        expected += min(int(math.pi * reach[k] * reach[k] * min(cone_deg, 180.0) / 180.0 + 4.0 * reach[k]), box) + 8
        widest = max(widest, box)
    if capacity > 0:
        expected = capacity
    cell = np.empty(expected, dtype=np.int32)
    r = np.empty(expected, dtype=np.float64)
    alpha = np.empty(expected, dtype=np.float64)
    order = np.empty(widest, dtype=np.int64)
    spare = np.empty(widest, dtype=np.int64)
    cell_tmp = np.empty(widest, dtype=np.int32)
    r_tmp = np.empty(widest, dtype=np.float64)
    alpha_tmp = np.empty(widest, dtype=np.float64)
    for k in range(n_readings):
        a = offsets[k]
        need = a + _box_cells(cx[k], cy[k], reach[k], nx, ny)  # at most this reading's whole box
        if need > cell.size:
            size = max(need, cell.size + cell.size // 2)
            cell, r, alpha = _grown(cell, a, size), _grown(r, a, size), _grown(alpha, a, size)
        n = _cone_cells(cx[k], cy[k], heading[k], reach[k], cone_deg, nx, ny, cell, r, alpha, a)
        offsets[k + 1] = a + n
        _stable_order(alpha, a, n, order, spare)
        for i in range(n):
            j = a + order[i]
            cell_tmp[i] = cell[j]
            r_tmp[i] = r[j]
            alpha_tmp[i] = alpha[j]
        for i in range(n):
            cell[a + i] = cell_tmp[i]
            r[a + i] = r_tmp[i]
            alpha[a + i] = alpha_tmp[i]
    total = offsets[n_readings]
    return offsets, cell[:total].copy(), r[:total].copy(), alpha[:total].copy()


@njit(cache=True, nogil=True)
def _box_cells(c_x, c_y, reach, nx, ny):
    """Cells of the grid in the bounding box of a reading's reach: a bound on its rows."""
    x_lo, x_hi = _cell_window(c_x, reach, nx)
    y_lo, y_hi = _cell_window(c_y, reach, ny)
    return max(x_hi - x_lo, 0) * max(y_hi - y_lo, 0)


@njit(cache=True, nogil=True)
def _grown(values, used, size):
    """A copy of ``values[:used]`` in a buffer of ``size``."""
    out = np.empty(size, dtype=values.dtype)
    for i in range(used):
        out[i] = values[i]
    return out


@njit(cache=True, nogil=True)
def _stable_order(key, start, n, order, spare):
    """``order[:n]`` = the stable ascending order of ``key[start:start + n]`` (as a mergesort argsort).

    A bottom-up merge sort over indices in explicit loops (``spare`` is scratch of the
    same size): np.argsort and slice assignments cost seconds of numba compile time on a
    cold start, and an insertion sort is quadratic in a cone's rows (1,800 in the paper's).
    """
    for i in range(n):
        order[i] = i
    src, dst = order, spare
    width, passes = 1, 0
    while width < n:
        for lo in range(0, n, 2 * width):
            mid, hi = min(lo + width, n), min(lo + 2 * width, n)
            i, j, o = lo, mid, lo
            while i < mid and j < hi:
                if key[start + src[j]] < key[start + src[i]]:  # ties keep the left run first: stable
                    dst[o] = src[j]
                    j += 1
                else:
                    dst[o] = src[i]
                    i += 1
                o += 1
            while i < mid:
                dst[o] = src[i]
                i += 1
                o += 1
            while j < hi:
                dst[o] = src[j]
                j += 1
                o += 1
        src, dst = dst, src
        width *= 2
        passes += 1
    if passes % 2 == 1:  # the result is in ``spare``
        for i in range(n):
            order[i] = spare[i]
