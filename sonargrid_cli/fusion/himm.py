"""HIMM, histogramic in-motion mapping (Borenstein and Koren 1991): certainty values 0..15 per cell.

Borenstein, J. and Koren, Y., "Histogramic in-motion mapping for mobile robot obstacle
avoidance", IEEE Trans. Robotics and Automation 7(4), 535-539, 1991; the growth-rate
operator as given by Murphy, "Introduction to AI Robotics" (MIT Press, 2000), sect. 11.5,
Fig. 11.12. Each reading touches only cells on its acoustic axis: the cell at the echo
gets I+ = +3, the cells on the axis before it I- = -1, clamped to [0, 15]. With the
growth-rate operator (GRO) the echo cell's value, after adding I+, becomes the sum over
its 3x3 neighbourhood weighted 1.0 (itself) and 0.5 (each neighbour; none beyond the
grid's edge), clamped to 15. The rule is order-dependent: readings go in log order.
I+, I- and the ceiling 15 are the paper's values and the defaults of the options
``increment``, ``decrement`` and ``ceiling`` (``fusion/options.py``), which the kernels take
as arguments.

The choices made here, from the table's rows (r, alpha in cells and degrees):
- HIMM looks only at rows with alpha <= 15 degrees (so its map does not depend on how
  wide a cone the table was built for; the table must serve 15 degrees);
- on the acoustic axis: within half a cell of the axis, r sin(alpha) <= 0.5 (so cells
  within ~2 cells of the sensor but more than 15 degrees off the axis are left out);
- the cell at the echo: the row nearest the echo point (the point at range s on the
  axis), if within half a cell's diagonal of it; inside the grid that is the cell the
  echo point lies in (cells are the nearest-centre regions of their centres), so one
  cell at most per reading (none for an echo off the grid, or one so near the sensor
  that its cell lies beyond 15 degrees); it need not lie within half a cell of the axis;
- before the echo: the axis cells with r < s - 0.5, the echo cell excepted; they are
  decremented first, then the echo cell is incremented (and the GRO reads them);
- a no-echo reading (kept as ``free``) decrements the axis cells with r <= s (its max
  range) and increments nothing.
CVs are floats: the GRO's 0.5 weights make halves. The map shown and scored is CV / ceiling
where a reading touched the cell (decremented, even if clamped at 0, or incremented), and
0.5, unknown, where none did. HIMM itself has no "unknown" (an unseen cell holds CV 0, as
certain free as a cell swept empty a hundred times); scored so, cells no sonar ever
sensed counted as correct free space and made most of HIMM's map score on the bundled
room (issue 17), which is credit for the cells it never saw, not for its map.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..geometry import GeometryTable, Grid
from .options import HimmOptions

AXIS_HALFWIDTH = 0.5  # cells
AXIS_CONE_DEG = 15.0
ECHO_REACH = math.sqrt(0.5)  # half a cell's diagonal
GRO_NEIGHBOUR_WEIGHT = 0.5


@njit(cache=True, nogil=True)
def _gro(cv, m, c, nx, ny):
    """The growth-rate operator on cell c of map row m (its CV already has I+ added)."""
    ix = c % nx
    iy = c // nx
    total = 0.0
    for dy in range(-1, 2):
        y = iy + dy
        if y < 0 or y >= ny:
            continue
        for dx in range(-1, 2):
            x = ix + dx
            if x < 0 or x >= nx:
                continue
            w = 1.0 if dx == 0 and dy == 0 else GRO_NEIGHBOUR_WEIGHT
            total += w * cv[m, y * nx + x]
    return total


@njit(cache=True, nogil=True)
def _decrement(cv, seen, m, c, decrement):
    cv[m, c] = max(cv[m, c] - decrement, 0.0)
    seen[m, c] = True


@njit(cache=True, nogil=True)
def _increment(cv, seen, m, c, gro, increment, ceiling, nx, ny):
    cv[m, c] = min(cv[m, c] + increment, ceiling)
    seen[m, c] = True
    if gro:
        cv[m, c] = min(_gro(cv, m, c, nx, ny), ceiling)


@njit(cache=True, nogil=True)
def _echo_row(r, alpha, lo, hi, s_k):
    """The row nearest the echo point, within half a cell's diagonal (first of equals), or -1."""
    echo = -1
    best = ECHO_REACH * ECHO_REACH
    for j in range(lo, hi):
        if alpha[j] > AXIS_CONE_DEG:
            break
        r_j = r[j]
        if abs(r_j - s_k) > ECHO_REACH:
            continue
        d2 = r_j * r_j + s_k * s_k - 2.0 * r_j * s_k * math.cos(math.radians(alpha[j]))
        if d2 < best or (echo < 0 and d2 <= best):
            echo = j
            best = d2
    return echo


@njit(cache=True, nogil=True)
def accumulate_himm(offsets, cell, r, alpha, s, free, cycle, parts, gro, increment, decrement, ceiling, nx, ny, cv,
                    seen):
    """Apply every reading, in log order, to the certainty values ``cv`` (maps, cells).

    Row 0 is the whole log; with ``parts > 1`` row ``1 + cycle[k] % parts`` also takes
    reading k (each part in its own log order). Rows start at 0. ``seen`` (as ``cv``,
    False at the start) becomes True in every cell a reading decrements or increments.
    The GRO reads its neighbours' CVs, seen or not: HIMM's 0 is what it adds.
    """
    for k in range(offsets.size - 1):
        s_k = s[k]
        free_k = free[k]
        part = 1 + cycle[k] % parts
        lo, hi = offsets[k], offsets[k + 1]
        echo = -1 if free_k else _echo_row(r, alpha, lo, hi, s_k)
        last = s_k if free_k else s_k - 0.5  # free: r <= s; echo: r < s - 0.5
        for j in range(lo, hi):
            a = alpha[j]
            if a > AXIS_CONE_DEG:
                break
            r_j = r[j]
            if r_j > last or (r_j == last and not free_k) or j == echo:
                continue
            if r_j * math.sin(math.radians(a)) > AXIS_HALFWIDTH:
                continue
            _decrement(cv, seen, 0, cell[j], decrement)
            if parts > 1:
                _decrement(cv, seen, part, cell[j], decrement)
        if echo >= 0:
            _increment(cv, seen, 0, cell[echo], gro, increment, ceiling, nx, ny)
            if parts > 1:
                _increment(cv, seen, part, cell[echo], gro, increment, ceiling, nx, ny)


@dataclass(frozen=True)
class HimmMap:
    """Certainty values (maps, cells): row 0 the whole log, rows 1.. the parts (when parts > 1);
    ``seen`` marks, per row, the cells a reading touched; ``ceiling`` is the largest CV."""

    grid: Grid
    parts: int
    cv: np.ndarray
    seen: np.ndarray
    ceiling: float

    def _map(self, row: int) -> np.ndarray:
        """CV / ceiling where seen, 0.5 (unknown) elsewhere, shape (ny, nx)."""
        return np.where(self.seen[row], self.cv[row] / self.ceiling, 0.5).reshape(self.grid.shape)

    def posterior(self) -> np.ndarray:
        """CV / ceiling of the cells a reading touched, 0.5 elsewhere, shape (ny, nx)."""
        return self._map(0)

    def part_posterior(self, part: int) -> np.ndarray:
        """The map of the readings of firing cycles ``part, part + parts, ...`` alone."""
        if not 0 <= part < self.parts:
            raise ValueError(f"part must lie in [0, {self.parts}) (got {part})")
        return self._map(0 if self.parts == 1 else 1 + part)

    moments = None  # HIMM has no P(s|O): no VSDNS

    @property
    def sampled_cells(self) -> int:
        """Cells of the whole-log map with a certainty value above 0."""
        return int(np.count_nonzero(self.cv[0]))

    def measures(self) -> dict:
        return {}


def build_himm_map(table: GeometryTable, parts: int = 1, **options) -> HimmMap:
    """Apply every reading of the table by HIMM, in log order, with :class:`HimmOptions` ``options``
    (``gro``: with the growth-rate operator).

    The table must serve a 15 degree cone and reach half a cell's diagonal beyond each echo.
    """
    o = HimmOptions(**options)
    if parts < 1:
        raise ValueError(f"parts must be >= 1 (got {parts})")
    table.check_serves(AXIS_CONE_DEG, ECHO_REACH)
    grid = table.grid
    cv = np.zeros((1 if parts == 1 else parts + 1, grid.n_cells))
    seen = np.zeros(cv.shape, dtype=np.bool_)
    accumulate_himm(table.offsets, table.cell, table.r, table.alpha, table.s, table.free, table.cycle,
                    parts, o.gro, o.increment, o.decrement, o.ceiling, grid.nx, grid.ny, cv, seen)
    return HimmMap(grid, parts, cv, seen, o.ceiling)
