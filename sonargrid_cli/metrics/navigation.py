"""Task truth, part 2: can a robot plan collision-free paths on a map (spec/metrics.md, "Task truth").

Start-goal pairs are drawn once from the truth; every map plans a path for each pair, and
the path is judged in the truth. A map that hides a wall sends the robot into it; a map
that paints a wall across a corridor leaves the robot without a path.

Definitions (all cells of the sweep's grid, 8-connected moves of 1 and sqrt(2) cells):

- robot footprint: the robot is a disc of ``robot_radius_mm`` centred on a cell centre.
  A cell is *blocked* by an obstacle cell when that disc overlaps the obstacle cell's
  square (nearest point of the square closer than the radius): obstacles are inflated by
  the stencil of such offsets (:func:`footprint_offsets`; 180 mm on 0.1 m cells: two cells
  straight, one diagonal less).
- truth: its obstacles are the occupied cells and the unobservable ones (a path the truth
  cannot vouch for is no success; inside walls and beyond the sonar's reach). Its free
  space is what they do not block.
- pairs: ``pairs`` start-goal pairs, ``goals_per_start`` goals per start (so one search
  from each start serves all its goals), drawn with ``np.random.default_rng(seed)`` from
  the truth's free space (observable, free, with the robot's clearance), goal and start
  in one 8-connected component of it (so a true path exists) and at least
  ``min_distance_mm`` apart. The same pairs for every map.
- planning on a map: its cells above ``threshold`` are obstacles, inflated as above; every
  other cell is traversable, unknown (0.5) ones included. In the ``_unknown_blocked``
  variant unknown cells (exactly 0.5) are not traversable either (the robot's centre stays
  on known cells; they are not inflated).
- a map's path *collides* when one of its cells is blocked in the truth (the robot's disc
  would overlap a true obstacle or leave the observable world); it *succeeds* when it
  exists and does not collide.

Scores per map: ``nav_success`` (share of pairs that succeed), ``nav_collisions`` (share
of pairs whose path collides; the rest found no path), ``nav_length_ratio`` (the **mean**,
over the successful pairs, of the planned path's length over the true shortest path's;
>= 1, since a successful path is a path of the truth's free space; NaN without a
success), and the three again with the suffix ``_unknown_blocked``.

Planner: Dijkstra's algorithm with a binary heap, compiled with numba
(``njit(cache=True, nogil=True)``), from each start until all its goals are settled,
predecessors kept for the paths. Why not a library: scikit-image (``graph.MCP_Geometric``)
is not installed (a heavy dependency for one search), and ``scipy.sparse.csgraph.dijkstra``
needs a sparse graph per map and variant and searches the whole graph from each start: on
the bundled room (10^4 cells, 10 starts) that costs about 21 ms per map and variant,
against about 7 ms per map for both variants here (``benchmarks/bench_task_truth.py``;
1440 maps in about 5 s on 2 cores). The compiled search stops at its last goal and needs
no graph.

References
----------
E. W. Dijkstra, "A note on two problems in connexion with graphs", Numerische Mathematik
1, 1959.
S. Thrun, W. Burgard and D. Fox, *Probabilistic Robotics*, MIT Press, 2005, section 6.6
(configuration space: obstacles grown by the robot's radius).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import ParameterError
from ._validate import MetricInputError, as_posterior_stack, as_truth, check_int, check_number, check_threshold

__all__ = [
    "NAVIGATION_COLUMNS",
    "NavigationOptions",
    "draw_pairs",
    "footprint_offsets",
    "inflate",
    "navigation_scores",
    "shortest_path",
]

#: The results columns of :func:`navigation_scores`, in order.
NAVIGATION_COLUMNS = ("nav_success", "nav_collisions", "nav_length_ratio", "nav_success_unknown_blocked",
                      "nav_collisions_unknown_blocked", "nav_length_ratio_unknown_blocked")

UNKNOWN = 0.5
DIAGONAL = math.sqrt(2.0)


@dataclass(frozen=True)
class NavigationOptions:
    """Settings of :func:`navigation_scores`; checked on construction.

    Attributes
    ----------
    pairs : int
        Start-goal pairs (>= 1).
    goals_per_start : int
        Goals drawn per start (>= 1); ``ceil(pairs / goals_per_start)`` searches per map.
    seed : int
        Seed of the pairs.
    robot_radius_mm : float
        The robot's radius (>= 0): 180 mm is the AmigoBot's (``configs/robots/amigo-sh.yaml``,
        ``radius_mm``; its half width is 140 mm, its half length 165 mm).
    threshold : float
        Map cells above it are obstacles.
    min_distance_mm : float
        Least straight-line distance between a start and its goal (>= 0).
    """

    pairs: int = 50
    goals_per_start: int = 5
    seed: int = 0
    robot_radius_mm: float = 180.0
    threshold: float = 0.5
    min_distance_mm: float = 1000.0

    def __post_init__(self) -> None:
        check_int(self.pairs, "pairs", 1)
        check_int(self.goals_per_start, "goals_per_start", 1)
        check_int(self.seed, "seed", 0)
        check_threshold(self.threshold)
        check_number(self.robot_radius_mm, "robot_radius_mm")
        check_number(self.min_distance_mm, "min_distance_mm")

    def replace(self, **changes) -> "NavigationOptions":
        return dataclasses.replace(self, **changes)


# ------------------------------------------------------------------------------ footprint

def footprint_offsets(robot_radius_mm: float, resolution_m: float) -> np.ndarray:
    """The (2r + 1, 2r + 1) boolean stencil of cell offsets whose square a robot disc centred on
    the middle cell overlaps (the middle cell itself always)."""
    res_mm = resolution_m * 1000.0
    reach = max(int(math.ceil(robot_radius_mm / res_mm + 0.5)) - 1, 0)  # the farthest offset that can be hit
    d = np.arange(-reach, reach + 1)
    gap = np.maximum(np.abs(d) - 0.5, 0.0) * res_mm  # from a cell centre to the nearest edge of a cell d away
    stencil = np.hypot(gap[:, None], gap[None, :]) < robot_radius_mm
    stencil[reach, reach] = True
    return stencil


def inflate(obstacles: np.ndarray, stencil: np.ndarray) -> np.ndarray:
    """The cells blocked by ``obstacles`` ((H, W) or (K, H, W) bool) for the robot of ``stencil``."""
    from scipy.ndimage import binary_dilation  # here: the sweep's config needs only the options

    if obstacles.ndim == 3:
        stencil = stencil[None]
    return binary_dilation(obstacles, structure=stencil)


# ------------------------------------------------------------------------------ compiled planner

@njit(cache=True, nogil=True)
def _heap_push(keys, nodes, size, key, node):
    i = size
    keys[i], nodes[i] = key, node
    while i > 0:
        parent = (i - 1) // 2
        if keys[parent] <= keys[i]:
            break
        keys[parent], keys[i] = keys[i], keys[parent]
        nodes[parent], nodes[i] = nodes[i], nodes[parent]
        i = parent
    return size + 1


@njit(cache=True, nogil=True)
def _heap_pop(keys, nodes, size):
    key, node = keys[0], nodes[0]
    size -= 1
    keys[0], nodes[0] = keys[size], nodes[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        child = left
        if left + 1 < size and keys[left + 1] < keys[left]:
            child = left + 1
        if keys[i] <= keys[child]:
            break
        keys[child], keys[i] = keys[i], keys[child]
        nodes[child], nodes[i] = nodes[i], nodes[child]
        i = child
    return key, node, size


@njit(cache=True, nogil=True)
def dijkstra(free, start, goals, dist, pred, heap_keys, heap_nodes):
    """8-connected shortest paths on the (H, W) ``free`` grid from the flat cell ``start``, until
    every flat cell of ``goals`` is settled or none is left to settle.

    ``dist`` (H * W) gets path lengths in cells (inf: not reached), ``pred`` the previous cell
    (-1 at the start and where not reached); ``heap_keys``, ``heap_nodes`` are scratch of
    8 H W + 1 entries. ``start`` must be free.
    """
    ny, nx = free.shape
    dist[:] = np.inf
    pred[:] = -1
    remaining = 0
    for g in goals:
        remaining += free.flat[g]
    dist[start] = 0.0
    size = _heap_push(heap_keys, heap_nodes, 0, 0.0, start)
    settled = np.zeros(ny * nx, dtype=np.bool_)
    while size > 0 and remaining > 0:
        d, node, size = _heap_pop(heap_keys, heap_nodes, size)
        if settled[node]:
            continue
        settled[node] = True
        for g in goals:
            remaining -= g == node
        iy, ix = node // nx, node % nx
        for dy in range(-1, 2):
            y = iy + dy
            if y < 0 or y >= ny:
                continue
            for dx in range(-1, 2):
                x = ix + dx
                if (dx == 0 and dy == 0) or x < 0 or x >= nx or not free[y, x]:
                    continue
                nb = y * nx + x
                nd = d + (DIAGONAL if dx != 0 and dy != 0 else 1.0)
                if nd < dist[nb]:
                    dist[nb] = nd
                    pred[nb] = node
                    size = _heap_push(heap_keys, heap_nodes, size, nd, nb)
    return dist, pred


@njit(cache=True, nogil=True)
def plan_pairs(free_maps, starts, goals, truth_blocked):
    """For every map of ``free_maps`` (K, H, W) bool and pair (start s, goal column g of the (S, G)
    ``goals``, -1 = none): the planned path's length in cells (inf: no path) and whether one of
    its cells is ``truth_blocked`` (H, W). Shapes (K, S, G)."""
    n_maps, ny, nx = free_maps.shape
    n_starts, n_goals = goals.shape
    lengths = np.full((n_maps, n_starts, n_goals), np.inf)
    collides = np.zeros((n_maps, n_starts, n_goals), dtype=np.bool_)
    dist = np.empty(ny * nx)
    pred = np.empty(ny * nx, dtype=np.int64)
    heap_keys = np.empty(8 * ny * nx + 1)
    heap_nodes = np.empty(8 * ny * nx + 1, dtype=np.int64)
    blocked = truth_blocked.reshape(-1)
    for k in range(n_maps):
        free = free_maps[k]
        for s in range(n_starts):
            if not free.flat[starts[s]]:
                continue
            valid = goals[s][goals[s] >= 0]
            dijkstra(free, starts[s], valid, dist, pred, heap_keys, heap_nodes)
            for g in range(n_goals):
                goal = goals[s, g]
                if goal < 0 or dist[goal] == np.inf:
                    continue
                lengths[k, s, g] = dist[goal]
                node = goal
                hit = blocked[node]
                while node != starts[s] and not hit:
                    node = pred[node]
                    hit = blocked[node]
                collides[k, s, g] = hit
    return lengths, collides


def shortest_path(free, start, goal) -> tuple[float, list[tuple[int, int]]]:
    """The planner's shortest 8-connected path on a (H, W) boolean ``free`` grid between two free
    cells ``(iy, ix)``: its length in cells (inf without a path) and its cells from start to goal."""
    grid = as_truth(free, "free")
    ny, nx = grid.shape
    s, g = start[0] * nx + start[1], goal[0] * nx + goal[1]
    if not (grid[start] and grid[goal]):
        raise MetricInputError(f"start {tuple(start)} and goal {tuple(goal)} must be free cells")
    dist, pred = dijkstra(grid, s, np.array([g], dtype=np.int64), np.empty(ny * nx),
                          np.empty(ny * nx, dtype=np.int64), np.empty(8 * ny * nx + 1),
                          np.empty(8 * ny * nx + 1, dtype=np.int64))
    if dist[g] == np.inf:
        return math.inf, []
    path = [g]
    while path[-1] != s:
        path.append(int(pred[path[-1]]))
    return float(dist[g]), [divmod(int(c), nx) for c in reversed(path)]


# ------------------------------------------------------------------------------ pairs

def draw_pairs(truth_free: np.ndarray, resolution_m: float, options: NavigationOptions):
    """Starts (S,) and goals (S, G) as flat cell indices (-1: none) in the truth's free space.

    Starts are drawn uniformly over the free cells that have a cell of their component at
    least ``min_distance_mm`` away; goals uniformly, without replacement where there are
    enough, over those cells. A free space with fewer such starts than wanted gives fewer
    pairs (the scores are shares of the pairs drawn).

    Raises
    ------
    MetricInputError
        When the truth's free space holds no such pair.
    """
    from scipy.ndimage import label

    rng = np.random.default_rng(options.seed)
    ny, nx = truth_free.shape
    components, _ = label(truth_free, structure=np.ones((3, 3), dtype=bool))
    cells = np.flatnonzero(truth_free)
    if cells.size == 0:
        raise MetricInputError("the truth has no free cell with the robot's clearance: no start-goal pairs")
    iy, ix = np.divmod(cells, nx)
    min_cells = options.min_distance_mm / (resolution_m * 1000.0)
    n_starts = -(-options.pairs // options.goals_per_start)
    starts = np.empty(n_starts, dtype=np.int64)
    goals = np.full((n_starts, options.goals_per_start), -1, dtype=np.int64)
    candidates = rng.permutation(cells.size)
    taken = 0
    for c in candidates:
        if taken == n_starts:
            break
        reach = (components.flat[cells] == components.flat[cells[c]]) & (
            np.hypot(iy - iy[c], ix - ix[c]) >= min_cells)
        reach[c] = False
        eligible = cells[reach]
        if eligible.size == 0:
            continue
        wanted = min(options.goals_per_start, options.pairs - taken * options.goals_per_start)
        starts[taken] = cells[c]
        goals[taken, :wanted] = rng.choice(eligible, size=wanted, replace=eligible.size < wanted)
        taken += 1
    if taken == 0:
        raise MetricInputError(f"the truth's free space holds no start-goal pair {options.min_distance_mm:g} mm "
                               "apart: lower min_distance_mm")
    return starts[:taken], goals[:taken]


# ------------------------------------------------------------------------------ the measure

def _pair_scores(lengths, collides, true_lengths, has_goal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n_pairs = int(has_goal.sum())
    found = np.isfinite(lengths) & has_goal
    success = found & ~collides
    ratio = np.where(success, lengths / np.where(has_goal, true_lengths, 1.0), 0.0)
    n_success = success.reshape(len(lengths), -1).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_ratio = ratio.reshape(len(lengths), -1).sum(axis=1) / n_success
    return (n_success / n_pairs, (found & collides).reshape(len(lengths), -1).sum(axis=1) / n_pairs,
            np.where(n_success > 0, mean_ratio, np.nan))


@functools.lru_cache(maxsize=4)
def _truth_plan(occupied: bytes, observable: bytes, shape: tuple[int, int], resolution_m: float,
                options: NavigationOptions):
    """What :func:`navigation_scores` plans in the truth alone: the footprint stencil, the inflated
    truth, the start-goal pairs and their true lengths (shared: not to be written to; left
    writeable so that the planner keeps the argument types it is compiled for).

    The same for every batch of a sweep, so kept per process (keyed on the truth's bytes):
    the truth's planning and pair drawing were about a tenth of the navigation's time on the
    largest bundled grid, repeated for every batch."""
    true_occupied = np.frombuffer(occupied, dtype=bool).reshape(shape)
    seen = np.frombuffer(observable, dtype=bool).reshape(shape)
    stencil = footprint_offsets(options.robot_radius_mm, resolution_m)
    truth_blocked = inflate(true_occupied | ~seen, stencil)
    starts, goals = draw_pairs(~truth_blocked, resolution_m, options)
    true_lengths, _ = plan_pairs((~truth_blocked)[None], starts, goals, truth_blocked)
    return stencil, truth_blocked, starts, goals, true_lengths


def navigation_scores(maps, occupied, observable, resolution_m, options) -> dict[str, np.ndarray]:
    """Plan the truth's start-goal pairs on every map and judge the paths in the truth.

    Parameters
    ----------
    maps : (K, H, W) array_like of float
        Posteriors (occupancy probability, 0.5 unknown).
    occupied, observable : (H, W) array_like of bool
        The true map on the maps' grid (``metrics.split_truth`` of a sweep's truth).
    resolution_m : float
        Cell size.
    options : NavigationOptions

    Returns
    -------
    dict of str to (K,) ndarray of float64
        ``nav_success``, ``nav_collisions``, ``nav_length_ratio`` and the same with
        ``_unknown_blocked``; see the module notes.

    Raises
    ------
    MetricInputError
        Arrays of the wrong shape or values; a truth without a start-goal pair.
    ParameterError
        Options that are not NavigationOptions, a resolution that is not > 0.

    References
    ----------
    Dijkstra 1959; Thrun, Burgard and Fox, *Probabilistic Robotics*, 2005, section 6.6.
    """
    if not isinstance(options, NavigationOptions):
        raise ParameterError(f"options must be a NavigationOptions, got {type(options).__name__}")
    check_number(resolution_m, "resolution_m", positive=True)
    stack = as_posterior_stack(maps)
    true_occupied = as_truth(occupied, "occupied")
    seen = as_truth(observable, "observable")
    if true_occupied.shape != stack.shape[1:] or seen.shape != stack.shape[1:]:
        raise MetricInputError(f"occupied and observable must have the maps' shape {stack.shape[1:]}, got "
                               f"{true_occupied.shape} and {seen.shape}")
    stencil, truth_blocked, starts, goals, true_lengths = _truth_plan(
        true_occupied.tobytes(), seen.tobytes(), seen.shape, float(resolution_m), options)
    has_goal = goals >= 0
    map_blocked = inflate(stack > options.threshold, stencil)
    scores = {}
    for suffix, blocked in (("", map_blocked), ("_unknown_blocked", map_blocked | (stack == UNKNOWN))):
        lengths, collides = plan_pairs(~blocked, starts, goals, truth_blocked)
        success, collisions, ratio = _pair_scores(lengths, collides, true_lengths[0], has_goal)
        scores[f"nav_success{suffix}"] = success
        scores[f"nav_collisions{suffix}"] = collisions
        scores[f"nav_length_ratio{suffix}"] = ratio
    return {name: scores[name] for name in NAVIGATION_COLUMNS}
