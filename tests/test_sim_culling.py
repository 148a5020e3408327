"""Pruning the echo model's work: walls beyond r_max of every firing in a batch, wall
sequences no firing of the batch faces, (wall, vertex) pairs none is placed for. The
readings must not change: each prune is compared with the model doing all the work."""

import math

import numpy as np

from sonargrid_cli.resources import CONFIGS_DIR
from sonargrid_cli.sim import sonar
from sonargrid_cli.sim.sonar import build_scene, fire_batch, near_scene
from sonargrid_cli.formats.sonar_params import SonarParams
from sonargrid_cli.formats.world import load_world


def firings(n, x, y, seed=3):
    rng = np.random.default_rng(seed)
    S = np.column_stack([rng.uniform(*x, n), rng.uniform(*y, n)])
    return S, rng.uniform(-math.pi, math.pi, n)


def test_near_scene_keeps_exactly_the_walls_in_reach():
    scene = build_scene(load_world(CONFIGS_DIR / "worlds" / "corridor.yaml"))
    sub = near_scene(scene, np.array([[1.0, 1.0]]), 5.0)
    # from (1, 1): every wall with a point within 5 m, by brute force over 1 mm steps
    t = np.linspace(0, 1, 20001)[:, None, None]
    pts = scene.p0[None] + t * (scene.p1 - scene.p0)[None]
    reach = np.hypot(pts[..., 0] - 1.0, pts[..., 1] - 1.0).min(axis=0) <= 5.0
    assert 0 < len(sub.length) == reach.sum() < len(scene.length)
    assert np.array_equal(sub.p0, scene.p0[reach])
    assert len(sub.seq3) == reach.sum() * (reach.sum() - 1)


def test_readings_with_and_without_culling_are_identical(monkeypatch):
    scene = build_scene(load_world(CONFIGS_DIR / "worlds" / "corridor.yaml"))
    S, H = firings(300, (0.5, 19.5), (0.3, 1.7))
    order = np.argsort(S[:, 0])  # neighbouring firings in a batch, as along a drive
    S, H = S[order], H[order]
    culled = fire_batch(S, H, scene, SonarParams(), np.random.default_rng(7), return_kind=True, chunk=32)
    monkeypatch.setattr(sonar, "near_scene", lambda sc, points, reach: sc)
    full = fire_batch(S, H, scene, SonarParams(), np.random.default_rng(7), return_kind=True, chunk=32)
    assert np.array_equal(culled[0], full[0]) and np.array_equal(culled[1], full[1])
    assert (culled[0] < 5000).mean() > 0.3  # echoes, not only no-echo readings


def test_multipath_sequences_pruned_by_facing_give_the_same_readings(monkeypatch):
    scene = build_scene(load_world(CONFIGS_DIR / "worlds" / "lab.yaml"))  # many small objects
    S, H = firings(160, (1.3, 5.7), (1.3, 3.7))
    pruned = fire_batch(S, H, scene, SonarParams(), np.random.default_rng(5), return_kind=True, chunk=40)
    kept = sonar._facing(S[:40], scene, scene.seq3)
    assert 0 < kept.sum() < len(kept)  # the prune does drop sequences here
    monkeypatch.setattr(sonar, "_facing", lambda S, sc, seq: np.ones(len(seq), dtype=bool))
    full = fire_batch(S, H, scene, SonarParams(), np.random.default_rng(5), return_kind=True, chunk=40)
    assert np.array_equal(pruned[0], full[0]) and np.array_equal(pruned[1], full[1])
    assert (pruned[1] == sonar.MULTIPATH).any() or (pruned[1] == sonar.VERTEX_IMAGE).any()
