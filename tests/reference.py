"""Slow, straightforward reference implementations: the oracles for the fast paths.

Written from spec/sensor-models.md directly, the way the paper's authors would have:
per reading, find the cone's cells, evaluate the model, update each cell with eq. 6.
"""

from __future__ import annotations

import math

import numpy as np


def proposed_p(r, alpha, s, p1, p2, p3, p4, p5, free=False):
    if alpha > p5:
        return 0.5
    if free:
        if r >= s:
            return 0.5
        p0 = p1 + (0.5 - p2 - p1) * r / s
    elif abs(r - s) <= p3:  # Region 1 wins where the two overlap
        p0 = p4 - (p4 - (0.5 + p2)) * abs(r - s) / p3
    elif 0 <= r < s - p3:
        p0 = p1 + (0.5 - p2 - p1) * r / (s - p3)
    else:
        return 0.5
    return (p5 - alpha) / p5 * (p0 - 0.5) + 0.5


def standard_p(r, alpha, s, beta, tolerance, max_occupied, max_range, free=False):
    if alpha > beta or r >= max_range:  # eqs. 1-4 hold inside the sensor's range only
        return 0.5
    strength = ((max_range - r) / max_range + (beta - alpha) / beta) / 2
    if free:
        return 1 - strength if r < s else 0.5
    if abs(r - s) <= tolerance:
        return strength * max_occupied
    if r < s - tolerance:
        return 1 - strength
    return 0.5


def reference_map(sensor_x, sensor_y, heading, range_m, no_echo, grid, model_p, policy="drop"):
    """Posterior map and per-cell value lists, by the sequential Bayes rule (eq. 6).

    ``model_p(r, alpha, s, free)`` gives P(s|O) of one cell; lengths in cells.
    """
    prob = np.full(grid.shape, 0.5)
    samples = {}
    res = grid.resolution
    for k in range(len(sensor_x)):
        free = bool(no_echo[k])
        if free and policy == "drop":
            continue
        s = range_m[k] / res
        ux, uy = math.cos(heading[k]), math.sin(heading[k])
        for iy in range(grid.ny):
            for ix in range(grid.nx):
                dx = (grid.x0 + (ix + 0.5) * res - sensor_x[k]) / res
                dy = (grid.y0 + (iy + 0.5) * res - sensor_y[k]) / res
                r = math.hypot(dx, dy)
                alpha = 0.0 if r == 0 else abs(math.degrees(math.atan2(ux * dy - uy * dx, ux * dx + uy * dy)))
                p = model_p(r, alpha, s, free)
                if p == 0.5:
                    continue
                prior = prob[iy, ix]
                den = p * prior + (1 - p) * (1 - prior)
                prob[iy, ix] = p * prior / den if den > 0 else prior
                samples.setdefault(iy * grid.nx + ix, []).append(p)
    return prob, samples


def reference_map_vectorised_cone(sensor_x, sensor_y, heading, range_m, no_echo, grid, model_p, cone_deg,
                                  region1, policy="drop"):
    """Posterior map, the way a MATLAB-era implementation would do it.

    Per reading: r and alpha of every cell with numpy, the cone's cells selected with
    a mask, then each of those cells evaluated and updated by eq. 6 in a loop.
    """
    prob = np.full(grid.n_cells, 0.5)
    xs, ys = grid.cell_centres()
    xs, ys = xs.ravel(), ys.ravel()
    res = grid.resolution
    for k in range(len(sensor_x)):
        free = bool(no_echo[k])
        if free and policy == "drop":
            continue
        s = range_m[k] / res
        dx = (xs - sensor_x[k]) / res
        dy = (ys - sensor_y[k]) / res
        r = np.hypot(dx, dy)
        ux, uy = math.cos(heading[k]), math.sin(heading[k])
        alpha = np.abs(np.degrees(np.arctan2(ux * dy - uy * dx, ux * dx + uy * dy)))
        reach = s if free else s + region1
        for c in np.flatnonzero((alpha <= cone_deg) & (r <= reach)):
            p = model_p(r[c], alpha[c], s, free)
            if p == 0.5:
                continue
            prior = prob[c]
            den = p * prior + (1 - p) * (1 - prior)
            prob[c] = p * prior / den if den > 0 else prior
    return prob.reshape(grid.shape)
