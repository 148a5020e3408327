"""Task truth, part 1: how well a robot localises itself in a map (spec/metrics.md, "Task truth").

Monte Carlo localisation (MCL; Dellaert, Fox, Burgard and Thrun 1999) runs log b's
readings through each map of log a, with b's odometry degraded by added noise, and the
position estimate is compared with b's true poses. A map that lets the filter follow the
truth is a useful map, whatever its cells look like.

The filter, per update (every ``update_every`` readings):

1. motion: every particle moves by the degraded odometry increment since the last update,
   with the noise of ``sample_motion_model_odometry`` (Thrun, Burgard and Fox,
   *Probabilistic Robotics*, 2005, section 5.4, Table 5.6);
2. measurement: the particle's log-weight gains, for every echo reading of the block, the
   log of the likelihood field of section 6.4 (Table 6.3) at the end point of the
   reading's acoustic axis;
3. estimate: the weighted mean position and the weighted circular mean heading;
4. resampling: low-variance resampling (Table 4.4) when the effective number of particles
   ``1 / sum w^2`` falls below ``resample_neff_fraction`` x the number of particles.

Likelihood field. The occupied cells are those above ``threshold``; d is the distance
from a cell centre to the nearest occupied cell centre (``scipy.ndimage.
distance_transform_edt``), and the field is ``z_hit N(d; 0, sigma_hit) + z_rand / z_max``
with z_max = the sensor's maximum range, per millimetre. An end point off the grid, or a
map without occupied cells, gives ``z_rand / z_max`` (d infinite). **No-echo readings**
(range >= max range) are skipped, as Table 6.3 does: the field has no term for them, and
a sonar's specular reflections give no echo in front of smooth walls at glancing angles (39 %
of the bundled room's log b), so a ``z_max`` term would reward maps that are empty in
front of walls. Because of that skip the mixture's ``z_max`` term (a point mass at the
maximum range) is zero for every reading used, so it is no option; ``z_hit`` and ``z_rand``
need not sum to 1 (a common factor cancels in the weights). Like the book's model this
looks along the acoustic axis only, not across the sonar's cone.

Degraded odometry. b's odometry increments (rotation, translation, rotation) get added
noise drawn once from the seed, the same for every map: a random walk whose standard
deviation is ``degrade_distance_fraction`` of the distance after one metre travelled
(variance growing linearly with distance) and ``degrade_deg_per_turn`` degrees after one
full 360-degree turn (variance growing linearly with the angle turned), so it does not
depend on the reading rate. On the bundled log b (48 m, twelve half turns) the added error
alone is of the order of 0.35 m along the path and 12 degrees of heading (standard
deviations at the end); its RMS position error over the run is 0.68 m for seed 0.

Common random numbers. Every random number is drawn up front and handed to the compiled
kernel, so every map of a sweep sees the same noise and the differences between maps'
scores are the maps': the degradation from ``np.random.default_rng(seed)``
(:func:`degradation_normals`), each tracking run's initial particles, motion noise and
resampling offsets from ``np.random.default_rng((seed, 1, run))``
(:func:`tracking_random_numbers`), the global filter's from ``default_rng((seed, 2))``
(:func:`global_random_numbers`). After a resampling particle j takes the noise of slot j.

Cost. The kernel (``numba.njit(cache=True, nogil=True)``) loops over the maps inside; per
map it costs particles x (updates + echo readings) simple steps (the end points, one field
look-up each), particles x updates motion steps (four sines and cosines, one exponential)
and one distance transform. The defaults (150 tracking particles, 1000 global ones over the
first 30 s, all readings) are checked against :meth:`LocalisationOptions.full` (8 runs of 250
tracking particles, 2000 global ones over the whole log): on the bundled room their
tracking scores rank 240 maps alike (Spearman 0.986 for ``loc_rms_mm``, 0.958 for
``loc_p95_mm``, 0.995 for ``loc_heading_deg``); leaving readings out or changing the update
schedule does not (on 120 maps: 0.81 for a reading stride of 2, 0.93 for an update per
firing cycle). The global
filter's convergence time is mostly chance in that symmetric room: the full filter under
another seed ranks the maps with Spearman 0.13 against itself, so read
``loc_global_converge_s`` as found or not (finite or inf) rather than as a ranking.
``benchmarks/bench_task_truth.py`` measures the costs and the agreement.

References
----------
F. Dellaert, D. Fox, W. Burgard and S. Thrun, "Monte Carlo localization for mobile
robots", Proc. IEEE ICRA, 1999.
S. Thrun, W. Burgard and D. Fox, *Probabilistic Robotics*, MIT Press, 2005: sections 4.3
(Table 4.4, low-variance sampler), 5.4 (Table 5.6), 6.4 (Table 6.3), 8.3 (MCL).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ..errors import ParameterError
from ..geometry.grid import Grid
from ._validate import MetricInputError, as_float_array, as_posterior_stack, check_int, check_number, check_threshold

__all__ = [
    "LOCALISATION_COLUMNS",
    "FilterRandomNumbers",
    "LocalisationOptions",
    "degradation_normals",
    "degraded_odometry",
    "likelihood_fields",
    "localisation_scores",
    "low_variance_resample",
    "global_random_numbers",
    "mcl_estimates",
    "tracking_random_numbers",
]

#: The results columns of :func:`localisation_scores`, in order.
LOCALISATION_COLUMNS = ("loc_rms_mm", "loc_p95_mm", "loc_heading_deg", "loc_lost", "loc_odometry_rms_mm",
                        "loc_global_converge_s")


@dataclass(frozen=True)
class LocalisationOptions:
    """Settings of :func:`localisation_scores`; checked on construction.

    Attributes
    ----------
    particles : int
        Tracking particles (>= 1).
    global_particles : int
        Particles of the global variant; 0 skips it (``loc_global_converge_s`` NaN).
    runs : int
        Independent runs of the tracking filter per map (their own particle noise, the same
        degraded odometry), pooled in the scores: a filter's error is a random variable, and
        one run ranks maps of nearly equal quality by luck (see the benchmark). The global
        filter runs once.
    global_horizon_s : float or None
        The global filter sees the readings of the first ``global_horizon_s`` seconds
        (reading index x ``reading_period_s``); None: the whole log. It either finds the
        robot early or not at all, and its particles are the cost.
    seed : int
        Seed of every random number (:func:`degradation_normals`, :func:`tracking_random_numbers`,
        :func:`global_random_numbers`).
    motion_alphas : tuple of 4 floats
        alpha1..alpha4 of ``sample_motion_model_odometry`` (Table 5.6), variances in
        radians and metres: rotation noise variance ``alpha1 rot^2 + alpha2 trans^2``,
        translation noise variance ``alpha3 trans^2 + alpha4 (rot1^2 + rot2^2)``.
    degrade_distance_fraction : float
        Added odometry error: standard deviation after 1 m, as a fraction of it (0.05: 5 cm).
    degrade_deg_per_turn : float
        Added heading error: standard deviation in degrees after a 360-degree turn.
    start_spread_mm, start_spread_deg : float
        Standard deviations of the tracking particles around the true start pose.
    sigma_hit_mm, z_hit, z_rand : float
        Likelihood field (Table 6.3): the hit Gaussian's standard deviation, the weights
        of the hit and random terms.
    threshold : float
        Cells above it are occupied (the field's obstacles); cells below it are the free
        space the global particles start in.
    update_every : int
        Readings per filter update: 30 = five firing cycles of the six front sonars, 1.2 s,
        0.24 m of the bundled run (AMCL's default is an update per 0.2 m). Every update
        weighs the particles with all the readings since the last one, each from its own
        pose (the odometry between them), so a longer block loses no reading; but the
        schedule shapes the filter (the motion noise is drawn per update): on the bundled
        room an update per firing cycle ranks the maps differently (Spearman 0.93).
    reading_stride : int
        Every ``reading_stride``-th reading (by index) is used for the measurement; make it
        coprime with the number of sonars so that every sonar takes its turn. Leaving
        readings out changes the ranking (on the bundled room a stride of 2 gives Spearman
        0.81 against all readings), so the default uses all of them.
    resample_neff_fraction : float
        Resample when the effective number of particles is below this fraction of them
        (in (0, 1]; 1 resamples at every update).
    reading_period_s : float
        Time between readings (the log's 40 ms firing interval): converts reading indices
        to ``loc_global_converge_s``.
    lost_mm : float
        Position error beyond which the robot counts as lost.
    """

    particles: int = 150
    global_particles: int = 1000
    runs: int = 1
    global_horizon_s: float | None = 30.0
    seed: int = 0
    motion_alphas: tuple = (0.02, 0.02, 0.05, 0.01)
    degrade_distance_fraction: float = 0.05
    degrade_deg_per_turn: float = 5.0
    start_spread_mm: float = 50.0
    start_spread_deg: float = 2.0
    sigma_hit_mm: float = 150.0
    z_hit: float = 0.8
    z_rand: float = 0.2
    threshold: float = 0.5
    update_every: int = 30
    reading_stride: int = 1
    resample_neff_fraction: float = 0.5
    reading_period_s: float = 0.04
    lost_mm: float = 500.0

    def __post_init__(self) -> None:
        check_int(self.particles, "particles", 1)
        check_int(self.global_particles, "global_particles", 0)
        check_int(self.runs, "runs", 1)
        if self.global_horizon_s is not None:
            check_number(self.global_horizon_s, "global_horizon_s", positive=True)
        check_int(self.seed, "seed", 0)
        check_int(self.update_every, "update_every", 1)
        check_int(self.reading_stride, "reading_stride", 1)
        alphas = self.motion_alphas
        if not isinstance(alphas, tuple) or len(alphas) != 4:
            raise ParameterError(f"motion_alphas must be a tuple of 4 numbers, got {alphas!r}")
        for i, a in enumerate(alphas, 1):
            check_number(a, f"motion_alphas alpha{i}")
        check_number(self.degrade_distance_fraction, "degrade_distance_fraction")
        check_number(self.degrade_deg_per_turn, "degrade_deg_per_turn")
        check_number(self.start_spread_mm, "start_spread_mm")
        check_number(self.start_spread_deg, "start_spread_deg")
        check_number(self.sigma_hit_mm, "sigma_hit_mm", positive=True)
        check_number(self.z_hit, "z_hit")
        check_number(self.z_rand, "z_rand", positive=True)  # > 0: no end point may have likelihood 0
        check_threshold(self.threshold)
        fraction = self.resample_neff_fraction
        if check_number(fraction, "resample_neff_fraction", positive=True) > 1.0:
            raise ParameterError(f"resample_neff_fraction must lie in (0, 1], got {fraction!r}")
        check_number(self.reading_period_s, "reading_period_s", positive=True)
        check_number(self.lost_mm, "lost_mm", positive=True)

    @classmethod
    def full(cls, **changes) -> "LocalisationOptions":
        """The reference the defaults are checked against: every reading, 8 runs of 250 tracking particles,
        2000 global particles over the whole log; the same update schedule (it defines the filter)."""
        settings = dict(particles=250, runs=8, global_particles=2000, global_horizon_s=None, reading_stride=1)
        settings.update(changes)
        return cls(**settings)

    def replace(self, **changes) -> "LocalisationOptions":
        return dataclasses.replace(self, **changes)


# ------------------------------------------------------------------------------ odometry

def _wrap(angle):
    """Angles in radians brought into [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def odometry_increments(poses_mm_rad: np.ndarray) -> np.ndarray:
    """(rot1, trans, rot2) between consecutive poses (Table 5.6), shape (N - 1, 3), radians and mm.

    A move shorter than 1e-6 mm has rot1 = 0 (a turn on the spot); a move backwards (|rot1| >
    pi / 2) is a negative translation, so reversing costs no half-turn of rotation noise.
    """
    d = np.diff(poses_mm_rad, axis=0)
    trans = np.hypot(d[:, 0], d[:, 1])
    moved = trans > 1e-6
    rot1 = np.where(moved, _wrap(np.arctan2(d[:, 1], d[:, 0]) - poses_mm_rad[:-1, 2]), 0.0)
    backwards = np.abs(rot1) > np.pi / 2
    rot1 = np.where(backwards, _wrap(rot1 - np.pi), rot1)
    trans = np.where(backwards, -trans, trans)
    rot2 = _wrap(d[:, 2] - rot1)
    return np.stack([rot1, trans, rot2], axis=1)


def compose_increments(start: np.ndarray, increments: np.ndarray) -> np.ndarray:
    """The poses reached from ``start`` (x_mm, y_mm, th_rad) by (rot1, trans, rot2) increments, (N, 3)."""
    rot1, trans, rot2 = increments.T
    turned = np.concatenate([[0.0], np.cumsum(rot1 + rot2)])
    th = start[2] + turned
    heading_of_move = th[:-1] + rot1
    x = start[0] + np.concatenate([[0.0], np.cumsum(trans * np.cos(heading_of_move))])
    y = start[1] + np.concatenate([[0.0], np.cumsum(trans * np.sin(heading_of_move))])
    return np.stack([x, y, th], axis=1)


def degraded_odometry(odometry_mm_rad, start, distance_fraction, deg_per_turn, normals) -> np.ndarray:
    """The dead-reckoned poses of degraded odometry, from ``start``, shape (N, 3) mm and radians.

    Each increment's translation gets noise of variance ``(1000 distance_fraction)^2 / 1000``
    mm^2 per mm travelled, its rotation noise of variance ``radians(deg_per_turn)^2 / (2 pi)``
    per radian turned (``|rot1| + |rot2|``; added to rot2); ``normals`` (N - 1, 2) are the
    standard normal draws.
    """
    inc = odometry_increments(odometry_mm_rad)
    trans_var_per_mm = (1000.0 * distance_fraction) ** 2 / 1000.0
    rot_var_per_rad = math.radians(deg_per_turn) ** 2 / (2.0 * np.pi)
    noisy = inc.copy()
    noisy[:, 1] += np.sqrt(trans_var_per_mm * np.abs(inc[:, 1])) * normals[:, 0]
    noisy[:, 2] += np.sqrt(rot_var_per_rad * (np.abs(inc[:, 0]) + np.abs(inc[:, 2]))) * normals[:, 1]
    return compose_increments(np.asarray(start, dtype=np.float64), noisy)


# ------------------------------------------------------------------------------ random numbers

def degradation_normals(options: LocalisationOptions, n_readings: int) -> np.ndarray:
    """The (N - 1, 2) standard normals of the odometry degradation: ``default_rng(seed)``'s first draws."""
    return np.random.default_rng(options.seed).standard_normal((n_readings - 1, 2))


class FilterRandomNumbers(NamedTuple):
    """Every random number of one filter run, shared by all maps.

    Attributes
    ----------
    start : (M, 3) standard normals (tracking: around the start pose) or (M, 4) uniforms
        (global: free cell, x and y within it, heading).
    motion : (U, M, 3) standard normals of the motion model, per update and particle.
    resample : (U,) uniforms in [0, 1) of the low-variance sampler.
    """

    start: np.ndarray
    motion: np.ndarray
    resample: np.ndarray


def tracking_random_numbers(options: LocalisationOptions, n_updates: int, run: int) -> FilterRandomNumbers:
    """Tracking run ``run``'s numbers, from ``np.random.default_rng((seed, 1, run))``."""
    rng = np.random.default_rng((options.seed, 1, run))
    m = options.particles
    return FilterRandomNumbers(rng.standard_normal((m, 3)), rng.standard_normal((n_updates, m, 3)),
                               rng.random(n_updates))


def global_random_numbers(options: LocalisationOptions, n_updates: int) -> FilterRandomNumbers:
    """The global filter's numbers, from ``np.random.default_rng((seed, 2))``."""
    rng = np.random.default_rng((options.seed, 2))
    g = options.global_particles
    return FilterRandomNumbers(rng.random((g, 4)), rng.standard_normal((n_updates, g, 3)), rng.random(n_updates))


# ------------------------------------------------------------------------------ likelihood field

def likelihood_fields(maps: np.ndarray, resolution_mm: float, options: LocalisationOptions,
                      max_range_mm: float) -> np.ndarray:
    """Per map, the log of the likelihood field at every cell, with a border of one cell all round
    holding its value off the grid: (K, H + 2, W + 2).

    ``log(z_hit N(d; 0, sigma_hit) + z_rand / max_range_mm)``, d the distance in mm from the cell
    centre to the nearest occupied (above-threshold) cell centre, infinite without one and off the grid.
    """
    from scipy.ndimage import distance_transform_edt  # here: the sweep's config needs only the options

    floor = options.z_rand / max_range_mm
    norm = options.z_hit / (math.sqrt(2.0 * math.pi) * options.sigma_hit_mm)
    k_maps, ny, nx = maps.shape
    fields = np.full((k_maps, ny + 2, nx + 2), math.log(floor))
    for k in range(k_maps):
        occupied = maps[k] > options.threshold
        if occupied.any():
            d = distance_transform_edt(~occupied) * resolution_mm
            fields[k, 1:-1, 1:-1] = np.log(norm * np.exp(-0.5 * (d / options.sigma_hit_mm) ** 2) + floor)
    return fields


# ------------------------------------------------------------------------------ compiled filter

@njit(cache=True, nogil=True)
def low_variance_resample(weights, offset):
    """Table 4.4: indices of the particles kept, for normalised ``weights`` and ``offset`` in [0, 1).

    One pointer walks the cumulative weights at ``(r + m) / M``, m = 0..M-1, r = 1 - offset in
    (0, 1] (the book's r in (0, 1/M], scaled), so particle i is kept floor or ceil of ``M w_i`` times.
    """
    n = weights.size
    kept = np.empty(n, dtype=np.int64)
    step = 1.0 / n
    position = (1.0 - offset) * step
    cumulative = weights[0]
    i = 0
    for m in range(n):
        target = position + m * step
        while target > cumulative and i < n - 1:
            i += 1
            cumulative += weights[i]
        kept[m] = i
    return kept


@njit(cache=True, nogil=True)
def mcl_estimates(fields, x0_mm, y0_mm, resolution_mm, initial, motion, noise, resample_offsets, alphas,
                  beam_start, beam_x, beam_y, neff_min):
    """Monte Carlo localisation in each map; the weighted mean pose after every update, (K, U, 3).

    Parameters
    ----------
    fields : (K, H + 2, W + 2) float64
        Log-likelihood fields with a border of one cell holding the value off the grid
        (:func:`likelihood_fields`).
    x0_mm, y0_mm, resolution_mm : float
        The grid's lower-left corner and cell size.
    initial : (K, M, 3) float64
        Each map's initial particles (x_mm, y_mm, th_rad).
    motion : (U, 3) float64
        Odometry increment (rot1, trans_mm, rot2) into each update; row 0 is not used.
    noise : (U, M, 3) float64
        Standard normals of the motion model.
    resample_offsets : (U,) float64
        Uniforms of the low-variance sampler.
    alphas : (4,) float64
        Motion-model alphas (radians and metres).
    beam_start : (U + 1,) int64
        Update u uses beams ``beam_start[u]:beam_start[u + 1]``.
    beam_x, beam_y : (B,) float64
        Each beam's end point in the robot frame of its update's pose, mm.
    neff_min : float
        Resample when the effective number of particles falls below it.
    """
    n_maps = fields.shape[0]
    ny, nx = fields.shape[1] - 2, fields.shape[2] - 2
    n_updates = motion.shape[0]
    m = initial.shape[1]
    out = np.empty((n_maps, n_updates, 3))
    x, y, th = np.empty(m), np.empty(m), np.empty(m)
    cos_th, sin_th = np.empty(m), np.empty(m)
    logw, w = np.empty(m), np.empty(m)
    kept_x, kept_y, kept_th = np.empty(m), np.empty(m), np.empty(m)
    a1, a2, a3, a4 = alphas[0], alphas[1], alphas[2], alphas[3]
    gx, gy, gc, gs, total = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    per_mm = 1.0 / resolution_mm
    for k in range(n_maps):
        field = fields[k].reshape(-1)
        for j in range(m):
            x[j], y[j], th[j] = initial[k, j, 0], initial[k, j, 1], initial[k, j, 2]
            cos_th[j], sin_th[j] = math.cos(th[j]), math.sin(th[j])
            logw[j] = 0.0
        for u in range(n_updates):
            if u > 0:
                rot1, trans, rot2 = motion[u, 0], motion[u, 1], motion[u, 2]
                trans_m = trans / 1000.0
                sd_rot1 = math.sqrt(a1 * rot1 * rot1 + a2 * trans_m * trans_m)
                sd_trans = 1000.0 * math.sqrt(a3 * trans_m * trans_m + a4 * (rot1 * rot1 + rot2 * rot2))
                sd_rot2 = math.sqrt(a1 * rot2 * rot2 + a2 * trans_m * trans_m)
                for j in range(m):
                    r1 = rot1 - sd_rot1 * noise[u, j, 0]
                    t = trans - sd_trans * noise[u, j, 1]
                    r2 = rot2 - sd_rot2 * noise[u, j, 2]
                    x[j] += t * math.cos(th[j] + r1)
                    y[j] += t * math.sin(th[j] + r1)
                    th[j] += r1 + r2
                    cos_th[j], sin_th[j] = math.cos(th[j]), math.sin(th[j])
            # the end points in cells of the padded field, beam by beam over all particles (one
            # vector loop per beam, no branch): a point off the grid is clamped onto the border
            for j in range(m):
                gx[j], gy[j] = (x[j] - x0_mm) * per_mm + 1.0, (y[j] - y0_mm) * per_mm + 1.0
                gc[j], gs[j] = cos_th[j] * per_mm, sin_th[j] * per_mm
                total[j] = 0.0
            for b in range(beam_start[u], beam_start[u + 1]):
                bx, by = beam_x[b], beam_y[b]
                for j in range(m):
                    fx = min(max(gx[j] + gc[j] * bx - gs[j] * by, 0.0), nx + 1.0)
                    fy = min(max(gy[j] + gs[j] * bx + gc[j] * by, 0.0), ny + 1.0)
                    total[j] += field[int(fy) * (nx + 2) + int(fx)]
            best = -np.inf
            for j in range(m):
                logw[j] += total[j]
                best = max(best, logw[j])
            w_sum, w_sq, mx, my, mc, ms = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
            for j in range(m):
                w[j] = math.exp(logw[j] - best)
                w_sum += w[j]
                w_sq += w[j] * w[j]
                mx += w[j] * x[j]
                my += w[j] * y[j]
                mc += w[j] * cos_th[j]
                ms += w[j] * sin_th[j]
            out[k, u, 0], out[k, u, 1], out[k, u, 2] = mx / w_sum, my / w_sum, math.atan2(ms, mc)
            if w_sum * w_sum / w_sq < neff_min:
                for j in range(m):
                    w[j] /= w_sum
                kept = low_variance_resample(w, resample_offsets[u])
                for j in range(m):
                    kept_x[j], kept_y[j], kept_th[j] = x[kept[j]], y[kept[j]], th[kept[j]]
                for j in range(m):
                    x[j], y[j], th[j] = kept_x[j], kept_y[j], kept_th[j]
                    cos_th[j], sin_th[j] = math.cos(th[j]), math.sin(th[j])
                    logw[j] = 0.0
            else:
                for j in range(m):
                    logw[j] -= best  # keep the log-weights near 0
    return out


# ------------------------------------------------------------------------------ the measure

def _check_inputs(maps, grid, odometry, truth_poses, sonar, range_mm, mounts, max_range_mm, options, free_mask):
    if not isinstance(options, LocalisationOptions):
        raise ParameterError(f"options must be a LocalisationOptions, got {type(options).__name__}")
    if not isinstance(grid, Grid):
        raise ParameterError(f"grid must be a Grid, got {type(grid).__name__}")
    stack = as_posterior_stack(maps)
    if stack.shape[1:] != grid.shape:
        raise MetricInputError(f"maps must have the grid's shape (K, {grid.ny}, {grid.nx}), got {stack.shape}")
    odo = as_float_array(odometry, "odometry", ndim=2)
    truth = as_float_array(truth_poses, "truth_poses", ndim=2)
    if odo.shape[1:] != (3,) or odo.shape[0] < 2:
        raise MetricInputError(f"odometry must be (N, 3) x_mm, y_mm, th_deg with N >= 2, got shape {odo.shape}")
    if truth.shape != odo.shape:
        raise MetricInputError(f"truth_poses must have odometry's shape {odo.shape}, got {truth.shape}")
    if not (np.isfinite(odo).all() and np.isfinite(truth).all()):
        raise MetricInputError("odometry and truth_poses must be finite")
    n = odo.shape[0]
    mount = as_float_array(mounts, "mounts", ndim=2)
    if mount.shape[1:] != (3,) or mount.shape[0] < 1 or not np.isfinite(mount).all():
        raise MetricInputError(f"mounts must be (S, 3) finite x_mm, y_mm, heading_deg, got shape {mount.shape}")
    index = np.asarray(sonar)
    if index.shape != (n,) or not (np.issubdtype(index.dtype, np.integer) and not index.dtype == bool):
        raise MetricInputError(f"sonar must be ({n},) integer mount indices, got shape {index.shape} "
                               f"dtype {index.dtype}")
    if index.min() < 0 or index.max() >= mount.shape[0]:
        raise MetricInputError(f"sonar indices must lie in 0..{mount.shape[0] - 1}, got {index.min()}..{index.max()}")
    ranges = as_float_array(range_mm, "range_mm", ndim=1)
    if ranges.shape != (n,) or not np.isfinite(ranges).all() or ranges.min() < 0:
        raise MetricInputError(f"range_mm must be ({n},) finite ranges >= 0, got shape {ranges.shape}")
    max_range = check_number(max_range_mm, "max_range_mm", positive=True)
    free = None
    if free_mask is not None:
        free = np.asarray(free_mask)
        if free.shape != grid.shape or free.dtype != bool:
            raise MetricInputError(f"free_mask must be a boolean grid of shape {grid.shape}, got "
                                   f"{free.shape} {free.dtype}")
        if not free.any():
            raise MetricInputError("free_mask has no free cell for the global particles")
    return stack, odo, truth, index.astype(np.int64), ranges, mount, max_range, free


def _update_plan(n_readings: int, options: LocalisationOptions, poses: np.ndarray, sonar, ranges, mounts,
                 max_range_mm):
    """Update indices (U,), per update the motion increment (U, 3), and the beams
    (beam_start (U + 1,), end points (B,) x and y in the update pose's frame)."""
    updates = np.arange(0, n_readings, options.update_every)
    motion = np.zeros((updates.size, 3))
    motion[1:] = odometry_increments(poses[updates])
    used = (np.arange(n_readings) % options.reading_stride == 0) & (ranges < max_range_mm)
    # reading i belongs to the first update at or after it; readings after the last update are not used
    owner = np.searchsorted(updates, np.arange(n_readings), side="left")
    used &= owner < updates.size
    readings = np.flatnonzero(used)
    owner = owner[readings]
    beam_start = np.searchsorted(owner, np.arange(updates.size + 1), side="left").astype(np.int64)
    ref = poses[updates[owner]]
    at = poses[readings]
    dx, dy = at[:, 0] - ref[:, 0], at[:, 1] - ref[:, 1]
    c, s = np.cos(ref[:, 2]), np.sin(ref[:, 2])
    lx, ly, lth = c * dx + s * dy, -s * dx + c * dy, at[:, 2] - ref[:, 2]
    mount = mounts[sonar[readings]]
    mount_th = np.radians(mount[:, 2])
    sx = lx + np.cos(lth) * mount[:, 0] - np.sin(lth) * mount[:, 1]
    sy = ly + np.sin(lth) * mount[:, 0] + np.cos(lth) * mount[:, 1]
    r = ranges[readings]
    beam_x = sx + r * np.cos(lth + mount_th)
    beam_y = sy + r * np.sin(lth + mount_th)
    return updates, motion, beam_start, beam_x, beam_y


def _global_initial(maps, grid: Grid, options: LocalisationOptions, uniforms, free_mask) -> np.ndarray:
    """(K, G, 3) particles uniform over each map's free cells (below threshold) or ``free_mask``;
    a map without a free cell spreads them over the whole grid."""
    res_mm = grid.resolution * 1000.0
    out = np.empty((maps.shape[0], uniforms.shape[0], 3))
    for k in range(maps.shape[0]):
        free = free_mask if free_mask is not None else maps[k] < options.threshold
        cells = np.flatnonzero(free) if free.any() else np.arange(free.size)
        pick = cells[np.minimum((uniforms[:, 0] * cells.size).astype(np.int64), cells.size - 1)]
        iy, ix = np.divmod(pick, grid.nx)
        out[k, :, 0] = grid.x0 * 1000.0 + (ix + uniforms[:, 1]) * res_mm
        out[k, :, 1] = grid.y0 * 1000.0 + (iy + uniforms[:, 2]) * res_mm
        out[k, :, 2] = -np.pi + 2.0 * np.pi * uniforms[:, 3]
    return out


def _errors(estimates: np.ndarray, truth: np.ndarray):
    """Position errors (mm) and absolute heading errors (deg) of (..., U, 3) estimates against (U, 3) truth."""
    position = np.hypot(estimates[..., 0] - truth[:, 0], estimates[..., 1] - truth[:, 1])
    heading = np.degrees(np.abs(_wrap(estimates[..., 2] - truth[:, 2])))
    return position, heading


def localisation_scores(maps, grid, odometry, truth_poses, sonar, range_mm, mounts, max_range_mm, options,
                        free_mask=None) -> dict[str, np.ndarray]:
    """Monte Carlo localisation of a run in every map: tracking and global scores per map.

    Parameters
    ----------
    maps : (K, H, W) array_like of float
        Posteriors (occupancy probability, 0.5 unknown) on ``grid``.
    grid : Grid
        The maps' grid; poses are in its frame (metres there, mm here).
    odometry, truth_poses : (N, 3) array_like of float
        Per reading, in time order: the odometry pose and the true pose, x_mm, y_mm, th_deg.
    sonar : (N,) array_like of int
        Mount index of each reading.
    range_mm : (N,) array_like of float
        Ranges; ``>= max_range_mm`` is no echo (skipped, see the module notes).
    mounts : (S, 3) array_like of float
        Sonar mounts on the robot, x_mm, y_mm (x forward, y left), heading_deg.
    max_range_mm : float
        The sensor's maximum range (z_max of the likelihood field).
    options : LocalisationOptions
    free_mask : (H, W) array_like of bool, optional
        Where the global particles start (e.g. the truth's observable free space, the
        same for every map); default: each map's cells below the threshold.

    Returns
    -------
    dict of str to (K,) ndarray of float64
        ``loc_rms_mm``, ``loc_p95_mm``: RMS and 95th percentile of the tracking estimate's
        position error over the updates of all runs; ``loc_heading_deg``: its mean absolute
        heading error; ``loc_lost``: the fraction of updates (equally spaced in readings, so in
        time) with a position error above ``lost_mm``; ``loc_odometry_rms_mm``: the RMS error of
        the degraded odometry alone, dead-reckoned from the true start (the same for every
        map: what a useless map reaches); ``loc_global_converge_s``: the time, reading index
        x ``reading_period_s`` from the first reading, of the first update after which the
        global filter's error stays within ``lost_mm`` to the end of its horizon; ``inf`` if it
        is lost at the horizon's end (so it ranks last); NaN with ``global_particles = 0``.

    Raises
    ------
    MetricInputError
        Arrays of the wrong shape, not finite, posteriors outside [0, 1], sonar indices
        without a mount.
    ParameterError
        Options that are not a LocalisationOptions, a grid that is not a Grid, a max range
        that is not > 0.

    References
    ----------
    Dellaert, Fox, Burgard and Thrun, "Monte Carlo localization for mobile robots", ICRA 1999;
    Thrun, Burgard and Fox, *Probabilistic Robotics*, 2005, Tables 4.4, 5.6 and 6.3.
    """
    stack, odo, truth, index, ranges, mount, max_range, free = _check_inputs(
        maps, grid, odometry, truth_poses, sonar, range_mm, mounts, max_range_mm, options, free_mask)
    n = odo.shape[0]
    odo_rad = np.column_stack([odo[:, :2], np.radians(odo[:, 2])])
    truth_rad = np.column_stack([truth[:, :2], np.radians(truth[:, 2])])
    n_updates = len(range(0, n, options.update_every))
    dead_reckoned = degraded_odometry(odo_rad, truth_rad[0], options.degrade_distance_fraction,
                                      options.degrade_deg_per_turn, degradation_normals(options, n))
    updates, motion, beam_start, beam_x, beam_y = _update_plan(n, options, dead_reckoned, index, ranges, mount,
                                                               max_range)
    res_mm = grid.resolution * 1000.0
    fields = likelihood_fields(stack, res_mm, options, max_range)
    alphas = np.asarray(options.motion_alphas, dtype=np.float64)
    spread = np.array([options.start_spread_mm, options.start_spread_mm, math.radians(options.start_spread_deg)])
    corner = (grid.x0 * 1000.0, grid.y0 * 1000.0, res_mm)
    truth_at = truth_rad[updates]
    n_maps = stack.shape[0]
    position = np.empty((options.runs, n_maps, n_updates))
    heading = np.empty((options.runs, n_maps, n_updates))
    for run in range(options.runs):
        draws = tracking_random_numbers(options, n_updates, run)
        start = truth_rad[0] + spread * draws.start
        initial = np.ascontiguousarray(np.broadcast_to(start, (n_maps,) + start.shape))
        tracked = mcl_estimates(fields, *corner, initial, motion, draws.motion, draws.resample, alphas,
                                beam_start, beam_x, beam_y, options.resample_neff_fraction * options.particles)
        position[run], heading[run] = _errors(tracked, truth_at)
    converge = np.full(n_maps, np.nan)
    if options.global_particles:
        horizon = n_updates if options.global_horizon_s is None else int(
            np.searchsorted(updates * options.reading_period_s, options.global_horizon_s, side="right"))
        draws = global_random_numbers(options, horizon)
        found = mcl_estimates(fields, *corner, _global_initial(stack, grid, options, draws.start, free),
                              motion[:horizon], draws.motion, draws.resample, alphas, beam_start[:horizon + 1],
                              beam_x, beam_y, options.resample_neff_fraction * options.global_particles)
        converge = _convergence_s(_errors(found, truth_at[:horizon])[0], updates, options)
    odometry_position, _ = _errors(dead_reckoned[updates], truth_at)
    pooled = position.transpose(1, 0, 2).reshape(n_maps, -1)
    return {
        "loc_rms_mm": np.sqrt(np.mean(pooled ** 2, axis=1)),
        "loc_p95_mm": np.percentile(pooled, 95, axis=1),
        "loc_heading_deg": heading.transpose(1, 0, 2).reshape(n_maps, -1).mean(axis=1),
        "loc_lost": np.mean(pooled > options.lost_mm, axis=1),
        "loc_odometry_rms_mm": np.full(n_maps, math.sqrt(np.mean(odometry_position ** 2))),
        "loc_global_converge_s": converge,
    }


def _convergence_s(position: np.ndarray, updates: np.ndarray, options: LocalisationOptions) -> np.ndarray:
    """Per map, the time of the first update after which the error stays within ``lost_mm``; inf if none."""
    lost = position > options.lost_mm
    out = np.full(position.shape[0], np.inf)
    for k in range(position.shape[0]):
        if lost[k, -1]:
            continue
        last_lost = np.flatnonzero(lost[k])
        first = 0 if last_lost.size == 0 else last_lost[-1] + 1
        out[k] = updates[first] * options.reading_period_s
    return out
