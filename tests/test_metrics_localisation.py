"""metrics.localisation: the compiled filter against a plain-Python one, hand-checkable cases, refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sonargrid_cli.errors import ParameterError
from sonargrid_cli.geometry.grid import Grid
from sonargrid_cli.metrics import MetricInputError
from sonargrid_cli.metrics.localisation import (
    LOCALISATION_COLUMNS,
    LocalisationOptions,
    degradation_normals,
    global_random_numbers,
    localisation_scores,
    low_variance_resample,
    tracking_random_numbers,
)

MAX_RANGE = 2500.0
MOUNTS = np.array([[70.0, 100.0, 90.0], [144.0, 30.0, 15.0], [144.0, -30.0, -15.0], [70.0, -100.0, -90.0]])


def room(cells: int = 30, resolution: float = 0.1) -> tuple[Grid, np.ndarray]:
    """A walled square of ``cells`` cells with a pillar, the robot's start (0, 0) near its south-west corner."""
    grid = Grid(resolution, cells, cells, -0.75, -1.25)
    occupied = np.zeros(grid.shape, dtype=bool)
    occupied[[0, -1], :] = True
    occupied[:, [0, -1]] = True
    occupied[18:21, 12:14] = True
    return grid, occupied


def ray_cast(occupied: np.ndarray, grid: Grid, x: float, y: float, th: float) -> float:
    """Range in mm along heading ``th`` (rad) from (x, y) mm to the first occupied cell, or the max range."""
    res_mm = grid.resolution * 1000.0
    for r in np.arange(0.0, MAX_RANGE, 5.0):
        ix = math.floor((x + r * math.cos(th) - grid.x0 * 1000.0) / res_mm)
        iy = math.floor((y + r * math.sin(th) - grid.y0 * 1000.0) / res_mm)
        if not (0 <= ix < grid.nx and 0 <= iy < grid.ny) or occupied[iy, ix]:
            return float(r)
    return MAX_RANGE


def drive(grid: Grid, occupied: np.ndarray, n_out: int = 60, n_turn: int = 20, step_mm: float = 20.0):
    """A run out east, a half turn on the spot, and back: true poses, readings and the odometry (= truth)."""
    poses = [(0.0, 0.0, 0.0)]
    for _ in range(n_out):
        x, y, th = poses[-1]
        poses.append((x + step_mm, y, th))
    for _ in range(n_turn):
        x, y, th = poses[-1]
        poses.append((x, y, th + 180.0 / n_turn))
    for _ in range(n_out):
        x, y, th = poses[-1]
        poses.append((x - step_mm, y + 2.0, th))
    truth = np.array(poses)
    sonar = np.arange(len(truth)) % len(MOUNTS)
    ranges = []
    for (x, y, th), s in zip(truth, sonar):
        t = math.radians(th)
        mx, my, mth = MOUNTS[s]
        sx, sy = x + math.cos(t) * mx - math.sin(t) * my, y + math.sin(t) * mx + math.cos(t) * my
        ranges.append(ray_cast(occupied, grid, sx, sy, t + math.radians(mth)))
    return truth, sonar, np.array(ranges)


# ------------------------------------------------------------------------------ the plain-Python filter

def wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def increment(p, q):
    """(rot1, trans, rot2) from pose p to pose q (mm, rad), as Table 5.6 with the module's two conventions."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    trans = math.hypot(dx, dy)
    rot1 = wrap(math.atan2(dy, dx) - p[2]) if trans > 1e-6 else 0.0
    if abs(rot1) > math.pi / 2:
        rot1, trans = wrap(rot1 - math.pi), -trans
    return rot1, trans, wrap(q[2] - p[2] - rot1)


def reference_scores(maps, grid, odometry, truth_poses, sonar, ranges, mounts, max_range, options, free_mask=None):
    n = len(odometry)
    updates = list(range(0, n, options.update_every))
    degradation = degradation_normals(options, n)
    odo = [(o[0], o[1], math.radians(o[2])) for o in odometry]
    truth = [(t[0], t[1], math.radians(t[2])) for t in truth_poses]
    # dead reckoning of the degraded odometry from the true start
    trans_var = (1000.0 * options.degrade_distance_fraction) ** 2 / 1000.0
    rot_var = math.radians(options.degrade_deg_per_turn) ** 2 / (2.0 * math.pi)
    dead = [truth[0]]
    for i in range(1, n):
        rot1, trans, rot2 = increment(odo[i - 1], odo[i])
        noisy_trans = trans + math.sqrt(trans_var * abs(trans)) * degradation[i - 1, 0]
        noisy_rot2 = rot2 + math.sqrt(rot_var * (abs(rot1) + abs(rot2))) * degradation[i - 1, 1]
        x, y, th = dead[-1]
        dead.append((x + noisy_trans * math.cos(th + rot1), y + noisy_trans * math.sin(th + rot1),
                     th + rot1 + noisy_rot2))
    # beams: each used reading's end point in the frame of its update's pose
    beams = [[] for _ in updates]
    for i in range(n):
        if i % options.reading_stride or ranges[i] >= max_range or i > updates[-1]:
            continue
        u = next(k for k, j in enumerate(updates) if j >= i)
        ex, ey, eth = dead[updates[u]]
        rx, ry, rth = dead[i]
        lx = math.cos(eth) * (rx - ex) + math.sin(eth) * (ry - ey)
        ly = -math.sin(eth) * (rx - ex) + math.cos(eth) * (ry - ey)
        lth = rth - eth
        mx, my, mth = mounts[sonar[i]]
        sx, sy = lx + math.cos(lth) * mx - math.sin(lth) * my, ly + math.sin(lth) * mx + math.cos(lth) * my
        a = lth + math.radians(mth)
        beams[u].append((sx + ranges[i] * math.cos(a), sy + ranges[i] * math.sin(a)))
    res_mm = grid.resolution * 1000.0
    floor = options.z_rand / max_range
    norm = options.z_hit / (math.sqrt(2.0 * math.pi) * options.sigma_hit_mm)

    def field_of(map_):
        occupied = [(iy, ix) for iy in range(grid.ny) for ix in range(grid.nx) if map_[iy][ix] > options.threshold]
        field = [[0.0] * grid.nx for _ in range(grid.ny)]
        for iy in range(grid.ny):
            for ix in range(grid.nx):
                d = min((math.hypot(iy - oy, ix - ox) * res_mm for oy, ox in occupied), default=math.inf)
                field[iy][ix] = math.log(norm * math.exp(-0.5 * (d / options.sigma_hit_mm) ** 2) + floor)
        return field

    def run_filter(field, particles, noise, offsets, horizon):
        m = len(particles)
        logw = [0.0] * m
        estimates = []
        a1, a2, a3, a4 = options.motion_alphas
        for u in range(horizon):
            if u > 0:
                rot1, trans, rot2 = increment(dead[updates[u - 1]], dead[updates[u]])
                tm = trans / 1000.0
                sd1 = math.sqrt(a1 * rot1 ** 2 + a2 * tm ** 2)
                sdt = 1000.0 * math.sqrt(a3 * tm ** 2 + a4 * (rot1 ** 2 + rot2 ** 2))
                sd2 = math.sqrt(a1 * rot2 ** 2 + a2 * tm ** 2)
                for j, (x, y, th) in enumerate(particles):
                    r1 = rot1 - sd1 * noise[u, j, 0]
                    t = trans - sdt * noise[u, j, 1]
                    r2 = rot2 - sd2 * noise[u, j, 2]
                    particles[j] = (x + t * math.cos(th + r1), y + t * math.sin(th + r1), th + r1 + r2)
            for j, (x, y, th) in enumerate(particles):
                for bx, by in beams[u]:
                    ix = math.floor((x + math.cos(th) * bx - math.sin(th) * by - grid.x0 * 1000.0) / res_mm)
                    iy = math.floor((y + math.sin(th) * bx + math.cos(th) * by - grid.y0 * 1000.0) / res_mm)
                    inside = 0 <= ix < grid.nx and 0 <= iy < grid.ny
                    logw[j] += field[iy][ix] if inside else math.log(floor)
            best = max(logw)
            w = [math.exp(v - best) for v in logw]
            total = sum(w)
            estimates.append((sum(wi * p[0] for wi, p in zip(w, particles)) / total,
                              sum(wi * p[1] for wi, p in zip(w, particles)) / total,
                              math.atan2(sum(wi * math.sin(p[2]) for wi, p in zip(w, particles)),
                                         sum(wi * math.cos(p[2]) for wi, p in zip(w, particles)))))
            if total ** 2 / sum(wi * wi for wi in w) < options.resample_neff_fraction * m:
                cumulative, i, kept = w[0] / total, 0, []
                for k in range(m):
                    target = (1.0 - offsets[u] + k) / m
                    while target > cumulative and i < m - 1:
                        i += 1
                        cumulative += w[i] / total
                    kept.append(particles[i])
                particles, logw = kept, [0.0] * m
            else:
                logw = [v - best for v in logw]
        return estimates

    def errors(estimates):
        position = [math.hypot(e[0] - truth[j][0], e[1] - truth[j][1]) for e, j in zip(estimates, updates)]
        heading = [abs(math.degrees(wrap(e[2] - truth[j][2]))) for e, j in zip(estimates, updates)]
        return position, heading

    odometry_position, _ = errors([dead[j] for j in updates])
    out = {c: [] for c in LOCALISATION_COLUMNS}
    for map_ in maps:
        field = field_of(map_.tolist())
        free = free_mask if free_mask is not None else map_ < options.threshold
        cells = [(iy, ix) for iy in range(grid.ny) for ix in range(grid.nx) if free[iy, ix]]
        cells = cells or [(iy, ix) for iy in range(grid.ny) for ix in range(grid.nx)]
        position, heading = [], []
        for run in range(options.runs):
            s = tracking_random_numbers(options, len(updates), run)
            start = [(truth[0][0] + options.start_spread_mm * s.start[j, 0],
                      truth[0][1] + options.start_spread_mm * s.start[j, 1],
                      truth[0][2] + math.radians(options.start_spread_deg) * s.start[j, 2])
                     for j in range(options.particles)]
            run_position, run_heading = errors(run_filter(field, start, s.motion, s.resample, len(updates)))
            position += run_position
            heading += run_heading
        converge = math.nan
        if options.global_particles:
            horizon = len(updates) if options.global_horizon_s is None else sum(
                j * options.reading_period_s <= options.global_horizon_s for j in updates)
            g = global_random_numbers(options, horizon)
            start = []
            for j in range(options.global_particles):
                iy, ix = cells[min(int(g.start[j, 0] * len(cells)), len(cells) - 1)]
                start.append((grid.x0 * 1000.0 + (ix + g.start[j, 1]) * res_mm,
                              grid.y0 * 1000.0 + (iy + g.start[j, 2]) * res_mm,
                              -math.pi + 2.0 * math.pi * g.start[j, 3]))
            lost = [e > options.lost_mm for e in errors(run_filter(field, start, g.motion, g.resample, horizon))[0]]
            if lost[-1]:
                converge = math.inf
            else:
                first = max((u + 1 for u, is_lost in enumerate(lost) if is_lost), default=0)
                converge = updates[first] * options.reading_period_s
        out["loc_rms_mm"].append(math.sqrt(sum(e * e for e in position) / len(position)))
        out["loc_p95_mm"].append(float(np.percentile(position, 95)))
        out["loc_heading_deg"].append(sum(heading) / len(heading))
        out["loc_lost"].append(sum(e > options.lost_mm for e in position) / len(position))
        out["loc_odometry_rms_mm"].append(math.sqrt(sum(e * e for e in odometry_position) / len(updates)))
        out["loc_global_converge_s"].append(converge)
    return {c: np.array(v) for c, v in out.items()}


def degraded_run():
    grid, occupied = room()
    truth, sonar, ranges = drive(grid, occupied)
    odometry = truth.copy()
    odometry[:, 0] *= 1.03  # the log's own odometry error, besides the added degradation
    return grid, occupied, truth, odometry, sonar, ranges


def test_compiled_filter_equals_the_plain_python_one():
    grid, occupied, truth, odometry, sonar, ranges = degraded_run()
    rng = np.random.default_rng(5)
    blurred = np.clip(np.where(occupied, 0.8, 0.3) + rng.normal(0, 0.15, occupied.shape), 0, 1)
    maps = np.stack([np.where(occupied, 0.9, 0.1), blurred])
    options = LocalisationOptions(particles=20, global_particles=30, runs=3, update_every=5, reading_stride=3,
                                  seed=3, resample_neff_fraction=0.8, global_horizon_s=4.0)
    args = (grid, odometry, truth, sonar, ranges, MOUNTS, MAX_RANGE, options)
    got = localisation_scores(maps, *args)
    expected = reference_scores(maps, *args)
    assert list(got) == list(LOCALISATION_COLUMNS)
    for column in LOCALISATION_COLUMNS:
        np.testing.assert_allclose(got[column], expected[column], rtol=1e-9, atol=1e-9, err_msg=column)
    free = ~occupied
    whole = (grid, odometry, truth, sonar, ranges, MOUNTS, MAX_RANGE, options.replace(global_horizon_s=None))
    np.testing.assert_allclose(localisation_scores(maps, *whole, free_mask=free)["loc_global_converge_s"],
                               reference_scores(maps, *whole, free_mask=free)["loc_global_converge_s"], rtol=1e-9)


def test_perfect_map_without_degradation_tracks_the_truth():
    grid, occupied = room()
    truth, sonar, ranges = drive(grid, occupied)
    perfect = np.where(occupied, 1.0, 0.0)[None]
    still = LocalisationOptions(degrade_distance_fraction=0.0, degrade_deg_per_turn=0.0, motion_alphas=(0.0,) * 4,
                                start_spread_mm=0.0, start_spread_deg=0.0, particles=10, global_particles=0,
                                update_every=4, reading_stride=1)
    args = (grid, truth, truth, sonar, ranges, MOUNTS, MAX_RANGE)
    exact = localisation_scores(perfect, *args, still)
    assert exact["loc_rms_mm"][0] < 1e-6 and exact["loc_heading_deg"][0] < 1e-6
    assert exact["loc_odometry_rms_mm"][0] < 1e-6 and np.isnan(exact["loc_global_converge_s"][0])
    noisy = localisation_scores(perfect, *args, still.replace(motion_alphas=(0.02, 0.02, 0.05, 0.01),
                                                               start_spread_mm=30.0, particles=100))
    assert noisy["loc_rms_mm"][0] < 60.0 and noisy["loc_lost"][0] == 0.0


def test_perfect_map_beats_degraded_odometry_and_an_unknown_map_does_not():
    grid, occupied, truth, odometry, sonar, ranges = degraded_run()
    maps = np.stack([np.where(occupied, 1.0, 0.0), np.full(grid.shape, 0.5)])
    options = LocalisationOptions(particles=200, global_particles=0, update_every=4, reading_stride=1,
                                  degrade_distance_fraction=0.2, degrade_deg_per_turn=20.0)
    scores = localisation_scores(maps, grid, odometry, truth, sonar, ranges, MOUNTS, MAX_RANGE, options)
    baseline = scores["loc_odometry_rms_mm"]
    assert baseline[0] == baseline[1] > 50.0
    assert scores["loc_rms_mm"][0] < 0.75 * baseline[0]
    # every weight alike: the particles follow the degraded odometry, their mean with it
    assert scores["loc_rms_mm"][1] == pytest.approx(baseline[1], rel=0.1)


def test_common_random_numbers_make_each_map_score_alone():
    grid, occupied, truth, odometry, sonar, ranges = degraded_run()
    maps = np.stack([np.where(occupied, 0.9, 0.2), np.full(grid.shape, 0.5), np.where(occupied, 0.7, 0.4)])
    options = LocalisationOptions(particles=30, global_particles=40, update_every=6)
    args = (grid, odometry, truth, sonar, ranges, MOUNTS, MAX_RANGE, options)
    together = localisation_scores(maps, *args)
    for k in range(3):
        alone = localisation_scores(maps[k:k + 1], *args)
        for column in LOCALISATION_COLUMNS:
            np.testing.assert_array_equal(alone[column], together[column][k:k + 1])
    assert not np.array_equal(localisation_scores(maps, *args[:-1], options.replace(seed=1))["loc_rms_mm"],
                              together["loc_rms_mm"])


def test_global_localisation_converges_in_a_good_map_and_never_in_an_unknown_one():
    grid, occupied = room()
    truth, sonar, ranges = drive(grid, occupied, n_out=70)
    maps = np.stack([np.where(occupied, 1.0, 0.0), np.full(grid.shape, 0.5)])
    options = LocalisationOptions(particles=10, global_particles=5000, update_every=4, reading_stride=1,
                                  degrade_distance_fraction=0.0, degrade_deg_per_turn=0.0)
    scores = localisation_scores(maps, grid, truth, truth, sonar, ranges, MOUNTS, MAX_RANGE, options)
    assert np.isfinite(scores["loc_global_converge_s"][0])
    assert scores["loc_global_converge_s"][1] == np.inf


def test_low_variance_resampling_keeps_particles_in_proportion_to_weights():
    for offset in (0.0, 0.3, 0.999):
        kept = low_variance_resample(np.array([0.5, 0.25, 0.125, 0.125, 0.0, 0.0, 0.0, 0.0]), offset)
        np.testing.assert_array_equal(np.bincount(kept, minlength=8), [4, 2, 1, 1, 0, 0, 0, 0])
    rng = np.random.default_rng(0)
    for _ in range(50):
        w = rng.random(40) ** 3
        w /= w.sum()
        counts = np.bincount(low_variance_resample(w, rng.random()), minlength=40)
        assert counts.sum() == 40
        assert np.all(counts >= np.floor(40 * w) - 1e-9) and np.all(counts <= np.ceil(40 * w) + 1e-9)


def test_refusals():
    grid, occupied, truth, odometry, sonar, ranges = degraded_run()
    maps = np.where(occupied, 0.9, 0.1)[None]
    options = LocalisationOptions(particles=5, global_particles=0)
    good = dict(maps=maps, grid=grid, odometry=odometry, truth_poses=truth, sonar=sonar, range_mm=ranges,
                mounts=MOUNTS, max_range_mm=MAX_RANGE, options=options)

    def call(**changes):
        return localisation_scores(**{**good, **changes})

    call()
    with pytest.raises(ParameterError, match="LocalisationOptions"):
        call(options={"particles": 5})
    with pytest.raises(ParameterError, match="Grid"):
        call(grid=(0.1, 30, 30))
    with pytest.raises(MetricInputError, match="grid's shape"):
        call(maps=maps[:, :20])
    with pytest.raises(MetricInputError, match=r"\[0, 1\]"):
        call(maps=maps + 1.0)
    with pytest.raises(MetricInputError, match="at least one map"):
        call(maps=maps[:0])
    with pytest.raises(MetricInputError, match="odometry"):
        call(odometry=odometry[:, :2])
    with pytest.raises(MetricInputError, match="truth_poses"):
        call(truth_poses=truth[:-1])
    with pytest.raises(MetricInputError, match="finite"):
        call(truth_poses=np.where(np.arange(len(truth))[:, None] == 3, np.nan, truth))
    with pytest.raises(MetricInputError, match="sonar indices"):
        call(sonar=sonar + 4)
    with pytest.raises(MetricInputError, match="integer"):
        call(sonar=sonar.astype(float))
    with pytest.raises(MetricInputError, match="range_mm"):
        call(range_mm=-ranges)
    with pytest.raises(MetricInputError, match="mounts"):
        call(mounts=MOUNTS[:, :2])
    with pytest.raises(ParameterError, match="max_range_mm"):
        call(max_range_mm=0.0)
    with pytest.raises(MetricInputError, match="free_mask"):
        localisation_scores(**good, free_mask=np.zeros(grid.shape, dtype=bool))
    for bad in (dict(particles=0), dict(global_particles=-1), dict(motion_alphas=(0.1, 0.1)),
                dict(motion_alphas=(0.1, -0.1, 0.1, 0.1)), dict(sigma_hit_mm=0.0), dict(z_rand=0.0),
                dict(threshold=2.0), dict(runs=0), dict(global_horizon_s=0.0), dict(update_every=0),
                dict(reading_stride=0), dict(resample_neff_fraction=1.5),
                dict(reading_period_s=float("inf")), dict(lost_mm=-1.0), dict(seed=1.5)):
        with pytest.raises(ParameterError):
            LocalisationOptions(**bad)
