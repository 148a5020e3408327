"""metrics.navigation: the compiled planner against an exhaustive search, hand-made worlds, refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.metrics import MetricInputError
from sonargrid_cli.metrics.navigation import (
    NAVIGATION_COLUMNS,
    NavigationOptions,
    draw_pairs,
    footprint_offsets,
    inflate,
    navigation_scores,
    shortest_path,
)

RES = 0.1
NEIGHBOURS = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]


def exhaustive_distances(free: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Every cell's shortest 8-connected distance from ``start``: relax every edge until nothing changes."""
    ny, nx = free.shape
    dist = np.full(free.shape, math.inf)
    dist[start] = 0.0
    changed = True
    while changed:
        changed = False
        for y in range(ny):
            for x in range(nx):
                if not free[y, x] or dist[y, x] == math.inf:
                    continue
                for dy, dx in NEIGHBOURS:
                    v, u = y + dy, x + dx
                    if 0 <= v < ny and 0 <= u < nx and free[v, u]:
                        step = math.sqrt(2.0) if dy and dx else 1.0
                        if dist[y, x] + step < dist[v, u] - 1e-12:
                            dist[v, u] = dist[y, x] + step
                            changed = True
    return dist


@settings(max_examples=150, deadline=None)
@given(free=arrays(bool, st.tuples(st.integers(1, 7), st.integers(1, 7)), elements=st.booleans()),
       data=st.data())
def test_planner_matches_exhaustive_search(free, data):
    cells = np.argwhere(free)
    if len(cells) == 0:
        return
    start = tuple(int(v) for v in cells[data.draw(st.integers(0, len(cells) - 1))])
    goal = tuple(int(v) for v in cells[data.draw(st.integers(0, len(cells) - 1))])
    expected = exhaustive_distances(free, start)[goal]
    length, path = shortest_path(free, start, goal)
    if expected == math.inf:
        assert length == math.inf and path == []
        return
    assert length == pytest.approx(expected, abs=1e-9)
    assert path[0] == start and path[-1] == goal
    walked = 0.0
    for (y0, x0), (y1, x1) in zip(path, path[1:]):
        assert free[y1, x1] and max(abs(y1 - y0), abs(x1 - x0)) == 1
        walked += math.sqrt(2.0) if y1 != y0 and x1 != x0 else 1.0
    assert walked == pytest.approx(length, abs=1e-9)


def test_footprint_of_the_amigobot_on_tenth_metre_cells():
    stencil = footprint_offsets(180.0, RES)
    assert stencil.shape == (5, 5)
    blocked = {(int(dy) - 2, int(dx) - 2) for dy, dx in np.argwhere(stencil)}
    # disc of 180 mm overlaps a square whose nearest point is < 180 mm away: 2 cells straight (150 mm),
    # (2, 1) at hypot(150, 50) = 158 mm; (2, 2) at 212 mm and (3, 0) at 250 mm do not
    assert (2, 0) in blocked and (2, 1) in blocked and (1, 1) in blocked
    assert (2, 2) not in blocked and len(blocked) == 21
    assert footprint_offsets(0.0, RES).sum() == 1


def two_rooms(door: bool = True, size: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """A walled square split by a vertical wall at column size // 2, with a door of 10 cells when ``door``."""
    occupied = np.zeros((size, size), dtype=bool)
    occupied[[0, -1], :] = True
    occupied[:, [0, -1]] = True
    occupied[:, size // 2] = True
    if door:
        occupied[5:15, size // 2] = False
    return occupied, np.ones_like(occupied)


def as_map(occupied: np.ndarray) -> np.ndarray:
    return np.where(occupied, 0.95, 0.05)


def side(cells: np.ndarray, size: int) -> np.ndarray:
    return (cells % size) > size // 2


def test_map_equal_to_the_truth_succeeds_everywhere():
    occupied, observable = two_rooms()
    scores = navigation_scores(as_map(occupied)[None], occupied, observable, RES, NavigationOptions())
    assert set(scores) == set(NAVIGATION_COLUMNS)
    for suffix in ("", "_unknown_blocked"):
        assert scores["nav_success" + suffix][0] == 1.0
        assert scores["nav_collisions" + suffix][0] == 0.0
        assert scores["nav_length_ratio" + suffix][0] == pytest.approx(1.0, abs=1e-12)


def test_map_missing_a_wall_leads_into_it():
    occupied, observable = two_rooms()
    without_wall = occupied.copy()
    without_wall[1:-1, 20] = False
    scores = navigation_scores(as_map(without_wall)[None], occupied, observable, RES, NavigationOptions())
    assert scores["nav_collisions"][0] > 0.0
    assert scores["nav_success"][0] + scores["nav_collisions"][0] == 1.0  # a path for every pair


def test_map_blocking_the_door_fails_the_pairs_across():
    occupied, observable = two_rooms()
    options = NavigationOptions()
    closed, _ = two_rooms(door=False)
    starts, goals = draw_pairs(~inflate(occupied, footprint_offsets(180.0, RES)), RES, options)
    in_door = inflate(closed, footprint_offsets(180.0, RES))  # cells of the doorway are blocked in the map
    across = (side(starts[:, None], 40) != side(goals, 40)) | in_door.flat[starts][:, None] | in_door.flat[goals]
    assert 0 < across.sum() < across.size
    scores = navigation_scores(as_map(closed)[None], occupied, observable, RES, options)
    assert scores["nav_success"][0] == pytest.approx(1.0 - across.mean())
    assert scores["nav_collisions"][0] == 0.0
    assert scores["nav_length_ratio"][0] == pytest.approx(1.0)  # the same-side pairs: true shortest paths


def test_unknown_cells_block_only_in_the_second_variant():
    occupied, observable = two_rooms(door=False)
    occupied[:, 20] = False
    occupied[[0, -1], 20] = True  # one open room
    band = np.zeros_like(occupied)
    band[1:-1, 18:23] = True
    map_ = np.where(band, 0.5, as_map(occupied))
    options = NavigationOptions()
    starts, goals = draw_pairs(~inflate(occupied, footprint_offsets(180.0, RES)), RES, options)
    in_band = band.flat[starts][:, None] | band.flat[goals]
    separated = (side(starts[:, None], 40) != side(goals, 40)) | in_band
    assert 0 < separated.sum() < separated.size
    scores = navigation_scores(map_[None], occupied, observable, RES, options)
    assert scores["nav_success"][0] == 1.0
    assert scores["nav_success_unknown_blocked"][0] == pytest.approx(1.0 - separated.mean())
    assert scores["nav_collisions_unknown_blocked"][0] == 0.0


def test_pairs_are_free_apart_connected_and_fixed_by_the_seed():
    occupied, _ = two_rooms()
    free = ~inflate(occupied, footprint_offsets(180.0, RES))
    options = NavigationOptions(pairs=23, goals_per_start=4, min_distance_mm=1500.0)
    starts, goals = draw_pairs(free, RES, options)
    assert starts.shape == (6,) and goals.shape == (6, 4) and (goals >= 0).sum() == 23
    for s, row in zip(starts, goals):
        for g in row[row >= 0]:
            assert free.flat[s] and free.flat[g]
            (sy, sx), (gy, gx) = divmod(int(s), 40), divmod(int(g), 40)
            assert math.hypot(sy - gy, sx - gx) * 100.0 >= 1500.0
            assert shortest_path(free, (sy, sx), (gy, gx))[0] < math.inf
    again = draw_pairs(free, RES, options)
    other = draw_pairs(free, RES, options.replace(seed=1))
    assert np.array_equal(again[0], starts) and np.array_equal(again[1], goals)
    assert not np.array_equal(other[1], goals)


@settings(max_examples=20, deadline=None)
@given(noise=arrays(np.float64, (40, 40), elements=st.floats(0.0, 1.0)), weight=st.floats(0.0, 1.0))
def test_successful_paths_are_never_shorter_than_the_truth(noise, weight):
    occupied, observable = two_rooms()
    map_ = (1 - weight) * as_map(occupied) + weight * noise
    scores = navigation_scores(np.stack([map_, as_map(occupied)]), occupied, observable, RES, NavigationOptions())
    for suffix in ("", "_unknown_blocked"):
        ratio = scores["nav_length_ratio" + suffix]
        assert np.isnan(ratio[0]) or ratio[0] >= 1.0 - 1e-12
        total = scores["nav_success" + suffix] + scores["nav_collisions" + suffix]
        assert np.all(total <= 1.0 + 1e-12)
    single = navigation_scores(map_[None], occupied, observable, RES, NavigationOptions())
    for name in NAVIGATION_COLUMNS:  # a map's scores do not depend on the other maps of the stack
        np.testing.assert_array_equal(single[name], scores[name][:1])


def test_refusals():
    occupied, observable = two_rooms()
    maps = as_map(occupied)[None]
    with pytest.raises(ParameterError, match="NavigationOptions"):
        navigation_scores(maps, occupied, observable, RES, {"pairs": 5})
    with pytest.raises(ParameterError, match="resolution_m"):
        navigation_scores(maps, occupied, observable, 0.0, NavigationOptions())
    with pytest.raises(MetricInputError, match="3-D"):
        navigation_scores(maps[0], occupied, observable, RES, NavigationOptions())
    with pytest.raises(MetricInputError, match="shape"):
        navigation_scores(maps[:, :30], occupied, observable, RES, NavigationOptions())
    with pytest.raises(MetricInputError, match=r"\[0, 1\]"):
        navigation_scores(maps * 2, occupied, observable, RES, NavigationOptions())
    with pytest.raises(MetricInputError, match="at least one map"):
        navigation_scores(maps[:0], occupied, observable, RES, NavigationOptions())
    with pytest.raises(MetricInputError, match="no free cell"):
        navigation_scores(maps, occupied, np.zeros_like(observable), RES, NavigationOptions())
    with pytest.raises(MetricInputError, match="min_distance_mm"):
        navigation_scores(maps, occupied, observable, RES, NavigationOptions(min_distance_mm=1e5))
    for bad in (dict(pairs=0), dict(goals_per_start=0), dict(robot_radius_mm=-1.0), dict(threshold=1.5),
                dict(min_distance_mm=float("nan")), dict(seed=-1), dict(pairs=2.5)):
        with pytest.raises(ParameterError):
            NavigationOptions(**bad)


def test_the_truth_is_planned_once_for_every_batch_of_one_truth(monkeypatch):
    """The truth's pairs and true paths are kept per process: a second batch of maps on the same
    truth plans only its maps, and gets the scores it gets alone; another truth is planned anew."""
    from sonargrid_cli.metrics import navigation

    occupied, observable = two_rooms()
    closed, _ = two_rooms(door=False)
    maps = np.stack([as_map(occupied), as_map(closed)])
    navigation._truth_plan.cache_clear()
    alone = [navigation_scores(m[None], occupied, observable, RES, NavigationOptions()) for m in maps]
    planned = []
    original = navigation.plan_pairs
    monkeypatch.setattr(navigation, "plan_pairs", lambda free, *rest: planned.append(len(free)) or original(free, *rest))
    together = navigation_scores(maps, occupied, observable, RES, NavigationOptions())
    assert planned == [2, 2]  # the two variants of the two maps; the truth's plan was kept
    for k, scores in enumerate(alone):
        for name in NAVIGATION_COLUMNS:
            assert together[name][k] == scores[name][0]
    navigation_scores(maps, closed, observable, RES, NavigationOptions())
    assert planned == [2, 2, 1, 2, 2]  # a new truth: planned first
