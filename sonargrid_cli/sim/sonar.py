"""The echo model of one sonar firing (sonar-physics.md sections 1-3).

Every firing collects reflection candidates (plane feet, corner retro-reflectors,
edge diffractors, image-method multipath to order 3, one-bounce images of corners and
edges, diffuse patches of rough walls), gives each an echo level and a receiver
margin, and reports the earliest echo whose margin clears the threshold. Candidates
that cannot clear it even with a 5-sigma fluctuation are dropped before the costly
occlusion test, so a whole run vectorises over firings, walls and candidates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from itertools import combinations, permutations

import numpy as np

from .beam import FLOOR_DB, beam_table
from ..formats.sonar_params import SonarParams
from ..formats.world import World, wedges

DB_PER_NEPER2 = 40.0 / math.log(10.0)  # 20 log10(exp(-2 x^2)) = -DB_PER_NEPER2 * x^2

# Codes for the kind of echo a reading came from (diagnostics and tests).
NO_ECHO, PLANE, CORNER, EDGE, MULTIPATH, VERTEX_IMAGE, DIFFUSE, OUTLIER = range(8)
KIND_NAMES = ("no-echo", "plane", "corner", "edge", "multipath", "vertex-image", "diffuse", "outlier")


@dataclass(frozen=True)
class Scene:
    """A world compiled to arrays for the echo model (sonar-visible walls only)."""

    p0: np.ndarray  # (W, 2) wall starts, m
    p1: np.ndarray  # (W, 2) wall ends
    tangent: np.ndarray  # (W, 2) unit vectors p0 -> p1
    normal: np.ndarray  # (W, 2) unit normals (left of the tangent)
    length: np.ndarray  # (W,)
    refl_db: np.ndarray  # (W,) 20 log10 R
    rough_mm: np.ndarray  # (W,) roughness h rms
    diffuse_db: np.ndarray  # (W,) S_d, NaN where the wall does not scatter
    vx: np.ndarray  # (K, 2) vertex positions
    v_start: np.ndarray  # (K,) sector start angle
    v_width: np.ndarray  # (K,) sector width
    v_corner: np.ndarray  # (K,) True: retro-reflecting corner, False: edge
    v_bisector: np.ndarray  # (K, 2) unit bisector of the sector
    v_walls: np.ndarray  # (K, 2) scene wall indices bounding the sector (-1: none)
    v_edge_db: np.ndarray  # (K,) diffraction strength E
    seq2: np.ndarray  # (P, 2) wall pairs for A-B multipath
    seq3: np.ndarray  # (Q, 3) wall triples A-B-A


def build_scene(world: World) -> Scene:
    """Compile the sonar-visible walls of ``world`` and its corners and edges."""
    keep = [i for i, w in enumerate(world.walls) if w.material.sonar_visible]
    remap = {i: j for j, i in enumerate(keep)}
    walls = [world.walls[i] for i in keep]
    p0 = np.array([w.start for w in walls], dtype=float).reshape(-1, 2)
    p1 = np.array([w.end for w in walls], dtype=float).reshape(-1, 2)
    length = np.linalg.norm(p1 - p0, axis=1)
    tangent = (p1 - p0) / np.maximum(length, 1e-12)[:, None]
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)
    ws = wedges(world)
    vx = np.array([(v.x, v.y) for v in ws], dtype=float).reshape(-1, 2)
    start = np.array([v.start_rad for v in ws], dtype=float)
    width = np.array([v.width_rad for v in ws], dtype=float)
    mid = start + width / 2
    vwalls = np.full((len(ws), 2), -1, dtype=np.int64)
    for k, v in enumerate(ws):
        for j, i in enumerate(v.walls[:2]):
            vwalls[k, j] = remap[i]
    corner = np.array([v.kind == "corner" for v in ws], dtype=bool)
    adjacent = {tuple(sorted(p)) for p, c in zip(vwalls.tolist(), corner) if c}
    n = len(walls)
    seq2 = [p for p in combinations(range(n), 2) if p not in adjacent]
    seq3 = [(a, b, a) for a, b in permutations(range(n), 2)]
    return Scene(
        p0=p0, p1=p1, tangent=tangent, normal=normal, length=length,
        refl_db=np.array([20 * math.log10(w.material.reflectivity) for w in walls]),
        rough_mm=np.array([w.material.roughness_mm for w in walls]),
        diffuse_db=np.array([np.nan if w.material.diffuse_db is None else w.material.diffuse_db
                             for w in walls]),
        vx=vx, v_start=start, v_width=width, v_corner=corner,
        v_bisector=np.stack([np.cos(mid), np.sin(mid)], axis=1).reshape(-1, 2),
        v_walls=vwalls,
        v_edge_db=np.array([v.edge_db for v in ws], dtype=float),
        seq2=np.array(seq2, dtype=np.int64).reshape(-1, 2),
        seq3=np.array(seq3, dtype=np.int64).reshape(-1, 3),
    )


def near_scene(scene: Scene, points: np.ndarray, reach_m: float) -> Scene:
    """The part of ``scene`` within ``reach_m`` of any of ``points`` (N, 2).

    Every leg of an echo path of range r lies within r of the transducer (the path is
    a closed loop of length 2r through it), so walls and vertices farther than r_max
    from every firing of a batch can neither echo nor occlude for it: dropping them
    leaves the readings unchanged and saves the O(W^2) multipath work in big worlds.
    """
    P = np.asarray(points, dtype=float).reshape(-1, 2)
    rel = P[:, None, :] - scene.p0[None]
    u = np.clip(_dot(rel, scene.tangent[None]), 0.0, scene.length[None])
    gap = rel - u[..., None] * scene.tangent[None]
    keep_w = (np.hypot(gap[..., 0], gap[..., 1]) <= reach_m).any(axis=0)
    if keep_w.all():
        return scene
    new = np.full(len(keep_w) + 1, -1, dtype=np.int64)  # new[-1] = -1 keeps "no wall"
    new[np.flatnonzero(keep_w)] = np.arange(int(keep_w.sum()))
    dv = scene.vx[None] - P[:, None, :]
    keep_v = (np.hypot(dv[..., 0], dv[..., 1]) <= reach_m).any(axis=0)

    def seq(a):
        return new[a[keep_w[a].all(axis=1)]].reshape(-1, a.shape[1])

    return replace(
        scene,
        p0=scene.p0[keep_w], p1=scene.p1[keep_w], tangent=scene.tangent[keep_w],
        normal=scene.normal[keep_w], length=scene.length[keep_w], refl_db=scene.refl_db[keep_w],
        rough_mm=scene.rough_mm[keep_w], diffuse_db=scene.diffuse_db[keep_w],
        vx=scene.vx[keep_v], v_start=scene.v_start[keep_v], v_width=scene.v_width[keep_v],
        v_corner=scene.v_corner[keep_v], v_bisector=scene.v_bisector[keep_v],
        v_walls=new[scene.v_walls[keep_v]], v_edge_db=scene.v_edge_db[keep_v],
        seq2=seq(scene.seq2), seq3=seq(scene.seq3),
    )


# ---------------------------------------------------------------- geometry helpers

def _dot(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _mirror(p, p0, normal):
    """Reflect points ``p`` in the lines through ``p0`` with unit ``normal``."""
    d = _dot(p - p0, normal)
    return p - 2 * d[..., None] * normal


def _off_axis(direction, axis):
    """Angle between ``direction`` vectors and unit ``axis`` vectors (radians, 0..pi)."""
    norm = np.maximum(np.hypot(direction[..., 0], direction[..., 1]), 1e-12)
    return np.arccos(np.clip(_dot(direction, axis) / norm, -1.0, 1.0))


def _specular_db(scene, wall, cos_psi, k_mm):
    """20 log10 of R exp(-2 (k h cos psi)^2): reflectivity cut by roughness (Ament)."""
    x = k_mm * scene.rough_mm[wall] * cos_psi
    return scene.refl_db[wall] - DB_PER_NEPER2 * x * x


def blocked(p, q, scene: Scene, eps: float = 1e-7) -> np.ndarray:
    """True where the open segment ``p -> q`` crosses or touches a wall.

    Contacts at the segment's own ends (the reflection points) do not count.
    """
    d = (q - p)[:, None, :]
    e = (scene.p1 - scene.p0)[None]
    w = scene.p0[None] - p[:, None, :]
    den = _cross(d, e)
    ok = np.abs(den) > 1e-12
    den = np.where(ok, den, 1.0)
    t = _cross(w, e) / den
    u = _cross(w, d) / den
    hit = ok & (t > eps) & (t < 1 - eps) & (u >= -1e-9) & (u <= 1 + 1e-9)
    return hit.any(axis=1)


def first_hit(S, d, scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Along each ray ``S + t d`` (t > 0, ``d`` a unit vector, both (..., 2)): the distance to the
    first wall it meets (inf: none) and that wall's index (0 where none), shapes (...)."""
    e = scene.p1 - scene.p0
    w = scene.p0 - S[..., None, :]
    dd = d[..., None, :]
    den = _cross(dd, e)
    ok = np.abs(den) > 1e-12
    den = np.where(ok, den, 1.0)
    t = _cross(w, e) / den
    u = _cross(w, dd) / den
    t = np.where(ok & (t > 1e-9) & (u >= 0) & (u <= 1), t, np.inf)
    first = np.argmin(t, axis=-1)
    return np.take_along_axis(t, first[..., None], axis=-1)[..., 0], first


# ---------------------------------------------------------------- candidates
# Each returns (kind, r, margin_without_noise, valid, legs) over (F, K) candidates;
# legs are (start, end) point arrays to test for occlusion.

def _planes(S, U, sc, prm, beam):
    rel = S[:, None, :] - sc.p0[None]
    u = _dot(rel, sc.tangent[None])
    r = np.abs(_dot(rel, sc.normal[None]))
    foot = sc.p0[None] + u[..., None] * sc.tangent[None]
    valid = (u > 0) & (u < sc.length[None]) & (r > 1e-9)
    theta = _off_axis(foot - S[:, None, :], U[:, None, :])
    wall = np.arange(len(sc.length))[None]
    m = (2 * beam.one_way_db(theta) + _specular_db(sc, wall, 1.0, prm.wavenumber_per_mm)
         - prm.absorption_db_m * (2 * r - 2) + prm.m0_db)
    Sb = np.broadcast_to(S[:, None, :], foot.shape)
    return PLANE, r, m, valid, [(Sb, foot)]


def _vertex_level(v, sc, prm, beam, theta, extra_db, k=slice(None)):
    """Margins of corners and edges ``k`` (default all) seen from points at ``V + v``.

    ``v`` is (..., K, 2) with K the vertices ``k`` selects, in that order.
    """
    r = np.maximum(np.hypot(v[..., 0], v[..., 1]), 1e-12)
    ang = np.arctan2(v[..., 1], v[..., 0])
    rel = (ang - sc.v_start[k]) % (2 * np.pi)
    inside = (rel > 1e-6) & (rel < sc.v_width[k] - 1e-6)
    absorb = prm.absorption_db_m * (2 * r - 2)
    gamma = np.degrees(_off_axis(v, sc.v_bisector[k]))
    taper = 20 * np.log10(np.clip((prm.corner_cutoff_deg - gamma)
                                  / (prm.corner_cutoff_deg - prm.corner_full_deg), 1e-10, 1.0))
    vhat = v / r[..., None]
    wa, wb = sc.v_walls[k, 0], sc.v_walls[k, 1]
    corner_r = (_specular_db(sc, wa, np.abs(_dot(vhat, sc.normal[wa])), prm.wavenumber_per_mm)
                + _specular_db(sc, wb, np.abs(_dot(vhat, sc.normal[wb])), prm.wavenumber_per_mm))
    two_way = 2 * beam.one_way_db(theta)
    m = np.where(sc.v_corner[k], two_way + corner_r + taper,
                 two_way + sc.v_edge_db[k] - 20 * np.log10(r)) - absorb + prm.m0_db + extra_db
    return r, m, inside


def _vertices(S, U, sc, prm, beam):
    v = S[:, None, :] - sc.vx[None]
    theta = _off_axis(-v, U[:, None, :])
    r, m, inside = _vertex_level(v, sc, prm, beam, theta, 0.0)
    kind = np.where(sc.v_corner, CORNER, EDGE)[None]
    V = np.broadcast_to(sc.vx[None], v.shape)
    Sb = np.broadcast_to(S[:, None, :], v.shape)
    return kind, r, m, inside, [(Sb, V)]


def _vertex_images(S, U, sc, prm, beam):
    """S -> wall A -> vertex -> wall A -> S, as the vertex seen from S's image in A.

    A (wall, vertex) pair can only work for a firing on the vertex's side of the wall's
    line; the geometry runs over the pairs some firing of the batch is placed for, and
    the costly levels over those whose reflection point falls on the wall.
    """
    W = len(sc.length)
    dS = _dot(S[:, None, :] - sc.p0[None], sc.normal[None])  # (F, W)
    dV_all = _dot(sc.vx[None] - sc.p0[:, None], sc.normal[:, None])  # (W, K)
    own = (sc.v_walls[None, :, :] == np.arange(W)[:, None, None]).any(axis=2)  # (W, K)
    placed = (((dV_all > 1e-6) & (dS > 0).any(axis=0)[:, None])
              | ((dV_all < -1e-6) & (dS < 0).any(axis=0)[:, None])) & ~own
    wi, ki = np.nonzero(placed)  # row-major: the candidates keep their (wall, vertex) order
    img = _mirror(S[:, None, :], sc.p0[wi][None], sc.normal[wi][None])  # (F, Q, 2)
    V = sc.vx[ki][None]
    dI = _dot(img - sc.p0[wi][None], sc.normal[wi][None])  # (F, Q)
    dV = dV_all[wi, ki][None]
    cross = (dI * dV < 0) & (np.abs(dV) > 1e-6)
    t = dI / np.where(cross, dI - dV, 1.0)
    # where img -> V crosses the wall, along it (scalars: no point arrays yet)
    uI = _dot(img - sc.p0[wi][None], sc.tangent[wi][None])
    uV = _dot(V - sc.p0[wi][None], sc.tangent[wi][None])
    u = uI + t * (uV - uI)
    valid = cross & (u > 1e-6) & (u < sc.length[wi][None] - 1e-6)
    q = np.flatnonzero(valid.any(axis=0))
    wi, ki, valid, img, V, t = wi[q], ki[q], valid[:, q], img[:, q], V[:, q], t[:, q]
    P = img + t[..., None] * (V - img)  # (F, Q, 2)
    Sb = np.broadcast_to(S[:, None, :], P.shape)
    theta = _off_axis(P - Sb, U[:, None, :])
    leg = V - P
    cos_psi = np.abs(_dot(leg, sc.normal[wi][None])) / np.maximum(
        np.hypot(leg[..., 0], leg[..., 1]), 1e-12)
    extra = 2 * _specular_db(sc, wi[None], cos_psi, prm.wavenumber_per_mm)
    r, m, inside = _vertex_level(img - V, sc, prm, beam, theta, extra, ki)
    Vb = np.broadcast_to(V, P.shape)
    return VERTEX_IMAGE, r, m, valid & inside, [(Sb, P), (P, Vb)]


def _facing(S, sc, seq):
    """Wall sequences some firing of the batch could use (a necessary condition).

    An echo leaving wall A toward wall B returns to the firing's side of A, so B must
    reach into that side; on an A-B path also A into the firing's side of B.
    """
    d = _dot(S[:, None, :] - sc.p0[None], sc.normal[None])  # (F, W)
    pos, neg = (d > 0).any(axis=0), (d < 0).any(axis=0)
    ends = np.stack([sc.p0, sc.p1], axis=1)  # (W, 2, 2)
    side = _dot(ends[None] - sc.p0[:, None, None], sc.normal[:, None, None])  # (W_line, W, 2)
    into = (((side > 1e-9).any(axis=2) & pos[:, None])
            | ((side < -1e-9).any(axis=2) & neg[:, None]))  # into[a, b]: b reaches a's firing side
    ok = into[seq[:, 0], seq[:, 1]]
    if seq.shape[1] == 2:
        ok &= into[seq[:, 1], seq[:, 0]]
    return ok


def _multipath(S, U, sc, prm, beam, seq):
    """Image-method paths S -> w1 -> ... -> wn -> S for wall sequences ``seq`` (P, n).

    After each bounce only the sequences still valid for some firing of the batch are
    kept (in their order), so the levels are computed for the few that remain.
    """
    n = seq.shape[1]
    seq = seq[_facing(S, sc, seq)]
    Sb = np.broadcast_to(S[:, None, :], (len(S), len(seq), 2))
    images = [None] * n
    img = _mirror(S[:, None, :], sc.p0[None], sc.normal[None])[:, seq[:, n - 1]]  # once per wall
    images[n - 1] = img
    for k in range(n - 2, -1, -1):
        img = _mirror(img, sc.p0[seq[:, k]][None], sc.normal[seq[:, k]][None])
        images[k] = img
    X = Sb
    valid = np.ones(Sb.shape[:2], dtype=bool)
    points, cosines = [], []
    for k in range(n):
        w = seq[:, k]
        p0, nrm = sc.p0[w][None], sc.normal[w][None]
        dX = _dot(X - p0, nrm)
        dR = _dot(images[k] - p0, nrm)
        cross = dX * dR < 0
        t = dX / np.where(cross, dX - dR, 1.0)
        uX, uR = _dot(X - p0, sc.tangent[w][None]), _dot(images[k] - p0, sc.tangent[w][None])
        u = uX + t * (uR - uX)  # where X -> image crosses the wall, along it
        valid &= cross & (u > 1e-6) & (u < sc.length[w][None] - 1e-6)
        q = np.flatnonzero(valid.any(axis=0))
        seq, valid, Sb, X, t = seq[q], valid[:, q], Sb[:, q], X[:, q], t[:, q]
        images = [im[:, q] for im in images]
        points = [p[:, q] for p in points]
        cosines = [c[:, q] for c in cosines]
        P = X + t[..., None] * (images[k] - X)
        leg = P - X
        nrm = sc.normal[seq[:, k]][None]
        cosines.append(np.abs(_dot(leg, nrm)) / np.maximum(np.hypot(leg[..., 0], leg[..., 1]), 1e-12))
        points.append(P)
        X = P
    refl = np.zeros(valid.shape)
    for k in range(n):
        refl = refl + _specular_db(sc, seq[:, k][None], cosines[k], prm.wavenumber_per_mm)
    path = np.hypot(*(images[0] - Sb).transpose(2, 0, 1))
    theta_t = _off_axis(points[0] - Sb, U[:, None, :])
    theta_r = _off_axis(points[-1] - Sb, U[:, None, :])
    m = (beam.one_way_db(theta_t) + beam.one_way_db(theta_r) + refl
         - prm.absorption_db_m * (path - 2) + prm.m0_db)
    ends = [Sb, *points, Sb]
    return MULTIPATH, path / 2, m, valid, list(zip(ends[:-1], ends[1:]))


def _fan(sc, prm, beam):
    """Ray offsets of the diffuse fan that could ever clear the threshold."""
    if not np.isfinite(sc.diffuse_db).any():
        return np.zeros(0)
    phi = np.deg2rad(np.arange(-prm.fan_half_deg, prm.fan_half_deg + 1e-9, prm.fan_step_deg))
    best = (np.nanmax(sc.diffuse_db) + prm.m0_db + prm.prune_sigmas * prm.sigma_a_db
            - 10 * math.log10(prm.r_min_m) - prm.absorption_db_m * (2 * prm.r_min_m - 2))
    return phi[2 * beam.one_way_db(phi) + best >= 0]


def _diffuse(S, U, sc, prm, beam, phi):
    """First wall hit by each fan ray; rough walls scatter a patch echo back."""
    heading = np.arctan2(U[:, 1], U[:, 0])
    ang = heading[:, None] + phi[None]
    d = np.stack([np.cos(ang), np.sin(ang)], axis=-1)  # (F, R, 2)
    r, first = first_hit(S[:, None, :], d, sc)
    sd = sc.diffuse_db[first]
    valid = np.isfinite(r) & np.isfinite(sd)
    r = np.where(valid, r, 1.0)
    cos_psi = np.maximum(np.abs(_dot(d, sc.normal[first])), 1e-12)
    m = (2 * beam.one_way_db(phi)[None] + np.where(valid, sd, FLOOR_DB) + 20 * np.log10(cos_psi)
         - 10 * np.log10(r) - prm.absorption_db_m * (2 * r - 2) + prm.m0_db)
    return DIFFUSE, r, m, valid, []


# ---------------------------------------------------------------- firing

def _candidates(S, U, sc, prm, beam, phi):
    """Survivors of all candidate kinds: (firing index, r, margin, kind) arrays."""
    gens = [_planes(S, U, sc, prm, beam)]
    if len(sc.vx):
        gens.append(_vertices(S, U, sc, prm, beam))
        if prm.vertex_images:
            gens.append(_vertex_images(S, U, sc, prm, beam))
    if prm.multipath_order >= 2 and len(sc.seq2):
        gens.append(_multipath(S, U, sc, prm, beam, sc.seq2))
    if prm.multipath_order >= 3 and len(sc.seq3):
        gens.append(_multipath(S, U, sc, prm, beam, sc.seq3))
    if len(phi) and len(sc.length):
        gens.append(_diffuse(S, U, sc, prm, beam, phi))
    cutoff = -prm.prune_sigmas * prm.sigma_a_db
    out = []
    for kind, r, m, valid, legs in gens:
        keep = valid & (m >= cutoff) & (r >= prm.r_min_m) & (r <= prm.r_max_m)
        fid, cid = np.nonzero(keep)
        if fid.size and legs:
            occluded = np.zeros(fid.size, dtype=bool)
            for a, b in legs:
                occluded |= blocked(a[fid, cid], b[fid, cid], sc)
            fid, cid = fid[~occluded], cid[~occluded]
        kinds = np.broadcast_to(kind, r.shape)[fid, cid]
        out.append((fid, r[fid, cid], m[fid, cid], kinds))
    return [np.concatenate(parts) for parts in zip(*out)]


def fire_batch(
    sensor_xy_m: np.ndarray,
    heading_rad: np.ndarray,
    scene: Scene,
    params: SonarParams,
    rng: np.random.Generator,
    return_kind: bool = False,
    chunk: int = 256,
):
    """Simulate many firings at once.

    Parameters
    ----------
    sensor_xy_m : (N, 2) array
        Transducer positions in the scene's frame, metres.
    heading_rad : (N,) array
        Acoustic-axis directions, radians CCW from +x.
    scene : Scene
        From :func:`build_scene`.
    params : SonarParams
    rng : numpy.random.Generator
        All randomness (margin fluctuation, range noise, outliers) comes from it.
    return_kind : bool
        Also return what each reading came from (``KIND_NAMES`` codes).

    Returns
    -------
    range_mm : (N,) float array
        Readings in whole millimetres; ``r_max`` exactly where nothing echoed.
    """
    S_all = np.asarray(sensor_xy_m, dtype=float).reshape(-1, 2)
    H_all = np.asarray(heading_rad, dtype=float).reshape(-1)
    if len(S_all) != len(H_all):
        raise ValueError("sensor_xy_m and heading_rad must have the same length")
    beam = beam_table(params.transducer_radius_mm, params.frequency_hz, params.sound_speed_m_s,
                      params.bandwidth_frac)
    phi = _fan(scene, params, beam)
    scale = params.assumed_speed_m_s / params.sound_speed_m_s
    ranges = np.empty(len(S_all))
    kinds = np.empty(len(S_all), dtype=np.int64)
    for lo in range(0, len(S_all), chunk):
        S, H = S_all[lo:lo + chunk], H_all[lo:lo + chunk]
        U = np.stack([np.cos(H), np.sin(H)], axis=1)
        sub = near_scene(scene, S, params.r_max_m)
        fid, r, m, kind = _candidates(S, U, sub, params, beam, phi)
        m = m + params.sigma_a_db * rng.standard_normal(m.size)
        heard = m >= 0
        fid, r, m, kind = fid[heard], r[heard], m[heard], kind[heard]
        bias = params.bias_max_m * 10 ** (-m / 20)
        bias = np.round(bias / params.bias_step_m) * params.bias_step_m
        arrival = r + bias
        order = np.lexsort((arrival, fid))
        first = order[np.r_[True, fid[order][1:] != fid[order][:-1]]] if order.size else order
        n = len(S)
        echo = np.full(n, np.nan)
        kind_n = np.full(n, NO_ECHO)
        echo[fid[first]] = arrival[first]
        kind_n[fid[first]] = kind[first]
        true_r = np.where(np.isnan(echo), 0.0, echo)
        noise = np.hypot(params.range_sigma_mm, params.range_sigma_frac * true_r * 1e3)
        mm = true_r * scale * 1e3 + noise * rng.standard_normal(n)
        mm = np.clip(mm, params.r_min_m * 1e3, params.r_max_m * 1e3)
        mm = np.where(np.isnan(echo), params.r_max_m * 1e3, mm)
        outlier = rng.random(n) < params.p_outlier
        wild = rng.uniform(params.r_min_m * 1e3, params.r_max_m * 1e3, n)
        mm = np.where(outlier, wild, mm)
        kind_n = np.where(outlier, OUTLIER, kind_n)
        q = params.quantum_mm
        ranges[lo:lo + n] = np.where(mm >= params.r_max_m * 1e3, params.r_max_m * 1e3,
                                     np.round(mm / q) * q)
        kinds[lo:lo + n] = kind_n
    return (ranges, kinds) if return_kind else ranges


def fire(
    sensor_xy_m,
    heading_rad: float,
    world_geometry: Scene | World,
    params: SonarParams = SonarParams(),
    rng: np.random.Generator | None = None,
) -> float:
    """One reading, in mm, of a transducer at ``sensor_xy_m`` aimed along ``heading_rad``.

    Pass a :class:`Scene` (``build_scene(world)``, once) when firing repeatedly.
    """
    scene = world_geometry if isinstance(world_geometry, Scene) else build_scene(world_geometry)
    rng = np.random.default_rng() if rng is None else rng
    return float(fire_batch(np.asarray(sensor_xy_m, dtype=float)[None], np.array([heading_rad]),
                            scene, params, rng)[0])
