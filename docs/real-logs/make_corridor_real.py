"""Write configs/worlds/corridor-real.yaml and configs/drives/corridor-real.yaml.

The world is the corridors of the public Pioneer 3-DX bag short_corredor_fast_250822.bag
(github:fupbot/ROSActiveExplorationCMP545, see README.md here) as far as its readings
show, in the bag's start frame (the robot starts at the origin facing +x):

* the way out: the centre line follows the bag's odometry (t = 4..30 s), simplified to five
  straight stretches with bends of 10-25 deg (PATH); its walls are where the side sonars
  (mounts +-90 deg) hear them: per 0.5 m along PATH the median offset of their echo points
  (OUT_PROFILE, from profile_from_log), as stretches with steps where that offset moves by more
  than 8 cm (recesses, door frames); closed 1.8 m beyond the place the robot turned round, open
  4.5 m behind the start;
* the way back (t = 37..57 s) is not the way out reversed: the odometry (its heading corrected
  by spin_deg() after the turn on the spot) runs back along the out corridor for 4.6 m and then
  bears right where the out leg's left sonar read 3.98 m (t = 22 s), into a side corridor with
  bends to the right, walls from its side sonars (SIDE_PROFILE), closed 1.3 m beyond the place
  the robot stopped; the junction's angle is the one assumption against the odometry
  (JUNCTION_TURN_DEG, see there);
* stretches that the bag's sonar 5 (-30 deg) does not hear at 55-65 deg off the normal while
  sonars 6 and 7 read the same wall are of the preset ``paint`` (no diffuse scattering;
  SMOOTH_OUT_RIGHT, SMOOTH_SIDE_END); every other wall is ``real-wall``, defined in the world's
  ``materials:`` section, the fit of fit_corridor_real.py (edit MATERIAL, run this and the fit).

The drive stands still for 4 s (as the bag does), drives out through the bag's odometry poses
(one a second) at 540 mm/s (the bag's median speed while moving), turns round, back through the
(corrected) odometry of the way back, turns to the bag's last heading and stands 3 s (the bag's
end); then home the same way (not in the bag; the fit leaves it out) for the next of REPEAT
passes, so that a run is as long as the bundled drives'. Needs shapely (the corridors' union).

    python docs/real-logs/make_corridor_real.py [--material KEY=VALUE ...] [--offset-walls]
    python docs/real-logs/make_corridor_real.py --profile short.sonarlog   # the side profiles
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
WORLD = ROOT / "configs" / "worlds" / "corridor-real.yaml"
DRIVE = ROOT / "configs" / "drives" / "corridor-real.yaml"

# the robot's path (start frame, m): the bag's odometry at t = 4, 11, 17, 22.5, 27 and 30 s, rounded
PATH = [(0.0, 0.0), (3.2, -0.78), (6.8, -2.1), (9.4, -4.1), (11.6, -5.95), (12.35, -7.2)]
LEFT_M, RIGHT_M = 1.13, 1.01  # centre of the robot to the walls
END_BEYOND_M = 1.8  # the end wall, beyond the last point of the path
START_BEHIND_M = 4.5  # the wall behind the start: the corridor goes on (on the way back the front sonars see no wall near)
# door recesses: (side, distance along the path of the recess centre, m), each 0.8 m or more from a bend
DOORS = [("left", 1.35), ("left", 2.35), ("left", 4.6), ("left", 5.7), ("left", 8.3), ("left", 11.7),
         ("right", 4.6), ("right", 8.7), ("right", 12.1)]
DOOR_W, DOOR_D = 0.9, 0.4
SPEED_MM_S = 540.0
RATE_DEG_S = 30.0
REPEAT = 2  # passes per run: 2 x 2.3 min (the bag's path, 84 s, and the way home), as long as the bundled drives (5 minutes at most)
HOME_INDEX = 17  # ODOMETRY[17] (t = 22 s) is the out leg's point nearest the junction
# the drive: the bag's odometry on the way out at t = 5, 6, ... 30 s (start frame, m, rounded to cm);
# it wanders up to 0.2 m about PATH and its heading 10 deg about the corridor's, as the robot did
ODOMETRY = [(0.18, -0.02), (0.49, -0.11), (0.94, -0.25), (1.45, -0.40), (2.04, -0.53), (2.54, -0.64),
            (3.16, -0.77), (3.75, -0.96), (4.35, -1.25), (4.96, -1.47), (5.54, -1.67), (6.16, -1.87),
            (6.77, -2.08), (7.39, -2.32), (7.89, -2.71), (8.37, -3.10), (8.80, -3.46), (9.16, -3.89),
            (9.59, -4.39), (10.08, -4.78), (10.59, -5.14), (11.09, -5.52), (11.56, -5.94), (11.80, -6.30),
            (12.07, -6.83), (12.34, -7.18)]

# The way back (t = 37 .. 57 s, one a second, then the place the robot turned round and stood
# at t = 59 .. 65.6 s): the bag's odometry as read. It is not the way out reversed: the first
# 4.6 m (t 37-44) run back along the out corridor (within 0.7 m and 10 deg of it: the
# odometry's heading is SPIN_DEG short after the 142 deg turn on the spot, which is corrected
# by turning these points about the turning place), then the robot bears right (heading
# 130 -> 112 -> 90 deg: bends to the right where the out corridor reversed bends to the left)
# into a side corridor that leaves the out corridor's left wall where the out leg's left
# side sonar read 3.98 m (t = 22 s, 10.1 m along PATH, the only reading of the out leg
# beyond 1.6 m on that side).
RETURN = [(12.65, -6.75), (12.51, -6.31), (12.24, -5.83), (11.78, -5.26), (11.26, -4.74), (10.77, -4.19),
          (10.30, -3.62), (9.96, -3.06), (9.69, -2.37), (9.44, -1.79), (9.10, -1.14), (8.74, -0.50),
          (8.54, 0.06), (8.47, 0.70), (8.21, 1.39), (7.95, 2.07), (7.81, 2.64), (7.83, 3.37), (7.85, 4.05),
          (7.87, 4.67), (7.88, 5.28), (7.73, 5.62)]
JUNCTION_INDEX = 7  # RETURN[7] (t = 44 s): the first point in the side corridor
PIVOT = (12.6, -7.1)  # where the robot turned round at the end of the way out (t 31-37 s)
# the side corridor: its centre line through these RETURN points (simplified, as PATH is for the
# way out), its walls 1.04 m left and 1.19 m right of it (the side sonars' medians on the
# straight stretches of t 44-57 s, 0.90 and 1.05 m, plus 0.136 m), closed SIDE_END_M beyond the
# place the robot stopped (the front sonars read 1.5-1.7 m at t = 57 s, 0.35 m before it)
SIDE_KEYS = [7, 11, 15, 20, 21]
SIDE_LEFT_M, SIDE_RIGHT_M = 1.04, 1.19
SIDE_END_M = 1.3
END_STAND_S = 3.0
END_HEADING_DEG = -83.5  # the bag's heading (odometry) while it stands at the end
# The side corridor's junction: the odometry (corrected by spin_deg) puts the way back's
# junction where the out leg's left sonar read 3.98 m (t = 22 s), but leaving the out corridor
# 15 deg off its direction, which would open the out corridor's left wall over 5 m where the
# out leg's left sonar reads the wall (0.8-1.3 m, t 15-21 s). Turned -75 deg about the
# junction, the side corridor leaves at right angles and the opening is 2.3 m long, as that
# sonar shows (one reading beyond 1.6 m): the odometry's heading is taken as wrong at the
# junction (the one place where the bag's readings and its odometry disagree).
JUNCTION_TURN_DEG = -75.0
# Walls the bag's sonar 5 (-30 deg, 55-65 deg off the wall's normal) does not hear while the
# sonars at -50 and -90 deg read the same wall beside the robot, and the same sonar hears the
# other stretches of that side at the same incidence: with the robot 0-3 m along PATH (t 5-10 s;
# sonar 5's axis meets the right wall about 1.6 m ahead: the wall 1.5-4.6 m along), 13-15 m along
# (t 27-29 s: the wall 14-16.5 m along, past the last bend) and at the end, standing (the side
# corridor's wall on the robot's right, 0.8-3.0 m ahead).
# Smooth there: SMOOTH_MATERIAL, no diffuse scattering (sonar-physics.md section 4's paint).
SMOOTH_OUT_RIGHT = [(1.5, 4.6), (14.0, 16.5)]  # metres along PATH (beyond its end: extended), right wall
SMOOTH_SIDE_END = (0.8, 3.0)  # metres back from the place the robot stood at the end, the wall on its right
SMOOTH_MATERIAL = "paint"  # the bag stands still facing back the way it came, t 62.5-65.6 s (straight readings)

# Where the side sonars hear the walls (profile_from_log of the bag: per 0.5 m along the path, the
# median offset of the side sonars' echo points on straight stretches; None: fewer than 3 readings).
# The way out along PATH (t 4.5-30.5 s) and the way back along RETURN[SIDE_KEYS] (t 44-57.5 s):
#   python docs/real-logs/make_corridor_real.py --profile short.sonarlog   (prints them)
OUT_PROFILE = {
    "left": [1.15, 1.02, 1.05, 1.09, 1.12, 1.27, 1.27, None, 1.27, 1.42, 1.31, 1.4, 1.25, 1.21, 1.17, None, 1.12,
             1.17, 1.21, 1.22, 1.43, 1.48, 1.52, 1.45, 1.43, 1.4, 1.48, 1.49, 1.54, None],
    "right": [1.15, 0.92, 0.88, 0.85, 0.99, 1.01, 1.01, 0.99, 1.0, 0.97, 0.97, 0.99, 1.02, 1.21, 1.2, 1.04, 0.82,
              0.76, 0.72, 0.88, 0.9, None, 0.81, 0.82, 0.84, 0.88, None, 0.67, 0.62, None]}
SIDE_PROFILE = {
    "left": [1.06, 0.91, 0.92, 0.92, 1.04, 1.05, None, 1.01, 1.0, 1.02, 0.97, 0.96, 1.05, 1.12, 1.17, 1.2, 1.06,
             None, 1.02],
    "right": [1.21, 1.02, 1.01, 1.02, 1.19, 1.22, 1.24, 1.26, None, 1.3, 1.26, 1.39, 1.25, 1.19, 1.11, 1.07, 0.87,
              None, None]}

#: The fitted material (fit_corridor_real.py): every wall of the world.
MATERIAL = {"reflectivity": 1.0, "roughness_mm": 0.2, "diffuse_db": -10.0, "edge_db": -15.0}


def _unit(a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy)
    return dx / n, dy / n


def _offset(path, d, behind=None, beyond=None):
    """The polyline ``path`` moved ``d`` to its left (negative: right), mitred at the bends,
    the ends extended ``behind`` back and ``beyond`` on (default START_BEHIND_M, END_BEYOND_M)."""
    behind = START_BEHIND_M if behind is None else behind
    beyond = END_BEYOND_M if beyond is None else beyond
    dirs = [_unit(a, b) for a, b in zip(path, path[1:])]
    normals = [(-uy, ux) for ux, uy in dirs]
    pts = []
    for i, p in enumerate(path):
        if i == 0:
            nx, ny = normals[0]
            ux, uy = dirs[0]
            pts.append((p[0] + d * nx - behind * ux, p[1] + d * ny - behind * uy))
        elif i == len(path) - 1:
            nx, ny = normals[-1]
            ux, uy = dirs[-1]
            pts.append((p[0] + d * nx + beyond * ux, p[1] + d * ny + beyond * uy))
        else:
            n1, n2 = normals[i - 1], normals[i]
            bx, by = n1[0] + n2[0], n1[1] + n2[1]
            bn = math.hypot(bx, by)
            bx, by = bx / bn, by / bn
            scale = d / (bx * n1[0] + by * n1[1])
            pts.append((p[0] + scale * bx, p[1] + scale * by))
    return pts


def _along(path, s):
    """Point, direction and left normal at distance ``s`` along ``path`` (from its first point)."""
    for a, b in zip(path, path[1:]):
        L = math.dist(a, b)
        if s <= L:
            u = _unit(a, b)
            return (a[0] + s * u[0], a[1] + s * u[1]), u, (-u[1], u[0])
        s -= L
    u = _unit(path[-2], path[-1])  # beyond the end: on along the last stretch
    return (path[-1][0] + s * u[0], path[-1][1] + s * u[1]), u, (-u[1], u[0])


def _rotate(points, centre, deg):
    c, sn = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [(centre[0] + c * (x - centre[0]) - sn * (y - centre[1]),
             centre[1] + sn * (x - centre[0]) + c * (y - centre[1])) for x, y in points]


def _heading(a, b):
    return math.degrees(math.atan2(b[1] - a[1], b[0] - a[0]))


def spin_deg() -> float:
    """The odometry's heading error after the turn on the spot: the mean difference between the
    out corridor's reversed direction and the way back's direction over t = 38 .. 44 s (RETURN[1:8]),
    while the robot drives back along the out corridor."""
    out_back = _heading(PATH[4], PATH[3])  # the out corridor's stretch from 9.4 to 11.6 m, reversed
    back = _heading(RETURN[1], RETURN[JUNCTION_INDEX])
    return math.remainder(out_back - back, 360.0)


def way_back(junction_turn_deg: float = 0.0):
    """RETURN corrected: turned SPIN about PIVOT; the side corridor's part (from RETURN[JUNCTION_INDEX])
    turned ``junction_turn_deg`` more about the junction point (0: the odometry as read)."""
    pts = _rotate(RETURN, PIVOT, spin_deg())
    j = JUNCTION_INDEX
    return pts[:j] + _rotate(pts[j:], pts[j], junction_turn_deg)


def _door_boxes():
    """The door recesses as rectangles (shapely), reaching 1 cm into the corridor."""
    from shapely.geometry import Polygon
    boxes = []
    for side, s in DOORS:
        d = LEFT_M if side == "left" else -RIGHT_M
        sgn = 1.0 if side == "left" else -1.0
        c, u, n = _along(PATH, s)

        def at(t, depth):
            return (c[0] + t * u[0] + (d + sgn * depth) * n[0], c[1] + t * u[1] + (d + sgn * depth) * n[1])
        boxes.append(Polygon([at(-DOOR_W / 2, -0.01), at(-DOOR_W / 2, DOOR_D), at(DOOR_W / 2, DOOR_D),
                              at(DOOR_W / 2, -0.01)]))
    return boxes


PROFILE_BIN_M = 0.5
PROFILE_STEP_M = 0.08  # a wall moves in or out where the side echoes' offset changes by more than this


def profile_from_log(log, path, t0, t1, transform=None):
    """Where the side sonars (0: left, 7: right) hear the walls, per PROFILE_BIN_M along ``path``:
    the median offset of the echo points (straight stretches of t0 <= t < t1, odometry poses,
    optionally moved by ``transform``) from ``path``, left and right (None: no reading)."""
    from sonargrid_cli.analysis import stats as st
    frame = log.frame
    straight = st.straight_mask(log)
    mounts = log.header["sonars"]
    rows = {0: [], 7: []}
    sel = frame[straight & (frame.t_s >= t0) & (frame.t_s < t1) & frame.sonar.isin([0, 7])
                & (frame.range_mm < log.max_range_mm)]
    for r in sel.itertuples():
        x, y, th = r.x_mm / 1000, r.y_mm / 1000, math.radians(r.th_deg)
        mx, my, ma = (v / 1000 for v in mounts[r.sonar][:2]) + (mounts[r.sonar][2],) if False else (
            mounts[r.sonar][0] / 1000, mounts[r.sonar][1] / 1000, mounts[r.sonar][2])
        sx, sy = x + mx * math.cos(th) - my * math.sin(th), y + mx * math.sin(th) + my * math.cos(th)
        a = th + math.radians(ma)
        e = (sx + r.range_mm / 1000 * math.cos(a), sy + r.range_mm / 1000 * math.sin(a))
        if transform is not None:
            e = transform(e)
        s_along, lat = _project(path, e)
        rows[r.sonar].append((s_along, lat if r.sonar == 0 else -lat))
    length = sum(math.dist(a, b) for a, b in zip(path, path[1:]))
    n = int(math.ceil(length / PROFILE_BIN_M))
    out = {}
    for sonar, side in ((0, "left"), (7, "right")):
        arr = np.array(rows[sonar]) if rows[sonar] else np.zeros((0, 2))
        vals = []
        for i in range(n):
            m = (arr[:, 0] >= i * PROFILE_BIN_M) & (arr[:, 0] < (i + 1) * PROFILE_BIN_M) if len(arr) else []
            vals.append(round(float(np.median(arr[m, 1])), 2) if len(arr) and m.sum() >= 3 else None)
        out[side] = vals
    return out


def _project(path, p):
    """(distance along ``path``, offset to its left) of the nearest point of ``path`` to ``p``."""
    best, s0 = None, 0.0
    for a, b in zip(path, path[1:]):
        L = math.dist(a, b)
        ux, uy = _unit(a, b)
        t = max(0.0, min(L, (p[0] - a[0]) * ux + (p[1] - a[1]) * uy))
        q = (a[0] + t * ux, a[1] + t * uy)
        lat = -(p[0] - a[0]) * uy + (p[1] - a[1]) * ux
        if best is None or math.dist(p, q) < best[0]:
            best = (math.dist(p, q), s0 + t, lat)
        s0 += L
    return best[1], best[2]


def _stretches(values, default):
    """A bin profile as piecewise-constant stretches [(s0, s1, offset)]: a new stretch where the
    offset moves by more than PROFILE_STEP_M from the stretch's median (bins without readings
    join the stretch before)."""
    out, cur = [], None
    for i, v in enumerate(values):
        if v is None:
            v = cur[2] if cur else default
        if cur is not None and abs(v - float(np.median(cur[3]))) <= PROFILE_STEP_M:
            cur[3].append(v)
            cur[1] = (i + 1) * PROFILE_BIN_M
            cur[2] = float(np.median(cur[3]))
        else:
            if cur:
                out.append(tuple(cur[:3]))
            cur = [i * PROFILE_BIN_M, (i + 1) * PROFILE_BIN_M, v, [v]]
    out.append(tuple(cur[:3]))
    return out


def _profile_wall(path, stretches, side, behind, beyond):
    """The wall beside ``path`` (side 1 left, -1 right) at the stretches' offsets, with
    perpendicular steps between stretches, extended ``behind`` and ``beyond`` at the end offsets."""
    length = sum(math.dist(a, b) for a, b in zip(path, path[1:]))
    cum = [0.0]
    for a, b in zip(path, path[1:]):
        cum.append(cum[-1] + math.dist(a, b))

    def at(s_along, d):
        if s_along < 0:
            (c, u, n) = _along(path, 0.0)
            c = (c[0] + s_along * u[0], c[1] + s_along * u[1])
        elif s_along > length:
            (c, u, n) = _along(path, length - 1e-9)
            c = (c[0] + (s_along - length) * u[0], c[1] + (s_along - length) * u[1])
        else:
            c, u, n = _along(path, min(s_along, length - 1e-9))
        return (c[0] + side * d * n[0], c[1] + side * d * n[1])

    def vertex(i, d):  # a bend of the path: the mitred offset point
        n1 = _unit(path[i - 1], path[i]); n2 = _unit(path[i], path[i + 1])
        a1, a2 = (-n1[1], n1[0]), (-n2[1], n2[0])
        bx, by = a1[0] + a2[0], a1[1] + a2[1]
        bn = math.hypot(bx, by)
        bx, by = bx / bn, by / bn
        k = side * d / (bx * a1[0] + by * a1[1])
        return (path[i][0] + k * bx, path[i][1] + k * by)

    st = list(stretches)
    st[0] = (-behind, st[0][1], st[0][2])
    st[-1] = (st[-1][0], length + beyond, st[-1][2])
    pts = []
    for j, (s0, s1, d) in enumerate(st):
        pts.append(at(s0, d))
        for i in range(1, len(path) - 1):
            if s0 + 0.05 < cum[i] < s1 - 0.05:
                pts.append(vertex(i, d))
        pts.append(at(s1, d))
    clean = [pts[0]]
    for q in pts[1:]:
        if math.dist(q, clean[-1]) > 1e-3:
            clean.append(q)
    return clean


def _zone(path, s0, s1, side):
    """A band beside ``path`` from ``s0`` to ``s1`` along it, on its left (side 1) or right (-1),
    from 0.3 to 1.6 m off it: the walls inside it get SMOOTH_MATERIAL."""
    from shapely.geometry import Polygon
    n = max(2, int((s1 - s0) / 0.05) + 1)
    near, far = [], []
    for i in range(n):
        c, u, nrm = _along(path, s0 + (s1 - s0) * i / (n - 1))
        near.append((c[0] + side * 0.3 * nrm[0], c[1] + side * 0.3 * nrm[1]))
        far.append((c[0] + side * 1.6 * nrm[0], c[1] + side * 1.6 * nrm[1]))
    return Polygon(near + list(reversed(far)))


def build(junction_turn_deg: float = JUNCTION_TURN_DEG, offset_walls: bool = False):
    """The walls: the boundary of the free space, the out corridor, its door recesses and the side
    corridor of the way back (shapely's union), as (kind, polyline) with kind "door" or "wall"."""
    from shapely.geometry import LineString, Point, Polygon
    from shapely.ops import unary_union
    out_left = _profile_wall(PATH, _stretches(OUT_PROFILE["left"], LEFT_M), 1.0, START_BEHIND_M, END_BEYOND_M)
    out_right = _profile_wall(PATH, _stretches(OUT_PROFILE["right"], RIGHT_M), -1.0, START_BEHIND_M, END_BEYOND_M)
    out = Polygon(out_left + list(reversed(out_right)))
    if offset_walls:  # the first world's walls: constant offsets, door recesses from the side sonars' quartiles
        out = Polygon(_offset(PATH, LEFT_M) + list(reversed(_offset(PATH, -RIGHT_M))))
    back = way_back(junction_turn_deg)
    j = JUNCTION_INDEX
    # the side corridor starts on the out corridor's centre line, where the way back leaves it
    best = _along(PATH, _project(PATH, back[j])[0])[0]
    side_path = [best] + [back[k] for k in SIDE_KEYS]
    lead = math.dist(best, back[j])

    def shifted(values, default):
        st = _stretches(values, default)
        return [(0.0 if i == 0 else s0 + lead, s1 + lead, d) for i, (s0, s1, d) in enumerate(st)]
    side_left = _profile_wall(side_path, shifted(SIDE_PROFILE["left"], SIDE_LEFT_M), 1.0, 0.0, SIDE_END_M)
    side_right = _profile_wall(side_path, shifted(SIDE_PROFILE["right"], SIDE_RIGHT_M), -1.0, 0.0, SIDE_END_M)
    side = Polygon(side_left + list(reversed(side_right)))
    if offset_walls:
        side = Polygon(_offset(side_path, SIDE_LEFT_M, behind=0.0, beyond=SIDE_END_M)
                       + list(reversed(_offset(side_path, -SIDE_RIGHT_M, behind=0.0, beyond=SIDE_END_M))))
    # the door recesses are in the profiles (where the side sonars read deeper); offset walls get boxes
    boxes = _door_boxes() if offset_walls else []
    if not out.is_valid or not side.is_valid:
        raise SystemExit("a corridor's outline crosses itself")
    free = unary_union([out, side] + boxes).simplify(1e-4)
    if free.geom_type != "Polygon":
        raise SystemExit(f"the free space is not one polygon: {free.geom_type}")
    zones = [_zone(PATH, s0, s1, -1.0) for s0, s1 in SMOOTH_OUT_RIGHT]
    length = sum(math.dist(a, b) for a, b in zip(side_path, side_path[1:]))
    zones.append(_zone(side_path, length - SMOOTH_SIDE_END[1], length - SMOOTH_SIDE_END[0], 1.0))
    walls = []
    for ring in [free.exterior] + list(free.interiors):
        ring_pts = list(ring.coords)[:-1]
        pts, kinds = [], []
        for a, b in zip(ring_pts, ring_pts[1:] + ring_pts[:1]):
            seg = LineString([a, b])
            cuts = {0.0, seg.length}
            for zone in zones:
                x = seg.intersection(zone.exterior)
                for g in getattr(x, "geoms", [x]):
                    if not g.is_empty:
                        for c in g.coords:
                            cuts.add(seg.project(Point(c)))
            cuts = sorted(c for c in cuts if 0 <= c <= seg.length)
            for t0, t1 in zip(cuts, cuts[1:]):
                if t1 - t0 < 1e-3:
                    continue
                q0, q1 = seg.interpolate(t0), seg.interpolate(t1)
                mid = Point((q0.x + q1.x) / 2, (q0.y + q1.y) / 2)
                if any(box.exterior.distance(mid) < 1e-6 for box in boxes):
                    kind = "door"
                elif any(zone.contains(mid) for zone in zones):
                    kind = "smooth"
                else:
                    kind = "wall"
                pts.append((q0.x, q0.y))
                kinds.append(kind)
        k0 = next((i for i in range(len(kinds)) if kinds[i] != kinds[i - 1]), 0)
        order = list(range(k0, len(pts))) + list(range(k0))
        run_kind, run = kinds[order[0]], [pts[order[0]]]
        for i in order:
            if kinds[i] != run_kind:
                walls.append((run_kind, run))
                run_kind, run = kinds[i], [pts[i]]
            run.append(pts[(i + 1) % len(pts)])
        walls.append((run_kind, run))
    return walls, back


def _fmt(p):
    return f"[{p[0]:.3f}, {p[1]:.3f}]"


def write(material: dict, junction_turn_deg: float = JUNCTION_TURN_DEG, world_path: Path = WORLD, drive_path: Path = DRIVE,
          offset_walls: bool = False) -> None:
    walls, back = build(junction_turn_deg, offset_walls)
    mat = ", ".join(f"{k}: {v}" for k, v in material.items())
    lines = [
        "# The corridors of the public Pioneer 3-DX bag short_corredor_fast_250822.bag",
        "# (github:fupbot/ROSActiveExplorationCMP545, commit 1eb3aa0c; docs/real-logs/README.md),",
        "# as far as its readings show, in the bag's start frame. The way out along the robot's",
        "# odometry (five straight stretches, bends of 10-25 deg), its walls where the side sonars",
        "# hear them (the median offset of their echoes per 0.5 m: recesses and steps of 0.1-0.3 m),",
        "# closed 1.8 m beyond the place the robot turned round, open 4.5 m behind the start; the way",
        "# back, a side corridor leaving the first one's left wall 10 m along (where the out leg's",
        f"# left sonar reads 3.98 m; turned {junction_turn_deg:g} deg from the odometry at the junction), bends",
        f"# to the right, walls from its side sonars, closed {SIDE_END_M:g} m beyond the place the robot stopped.",
        "# paint: stretches the bag's sonar 5 does not hear at 55-65 deg while its neighbours hear the wall.",
        "# Written by docs/real-logs/make_corridor_real.py; the material real-wall is the fit of",
        "# docs/real-logs/fit_corridor_real.py (per-sonar no-echo shares and range quantiles of",
        "# the bag's straight stretches). Drive: configs/drives/corridor-real.yaml.",
        "name: corridor-real",
        "drive: ../drives/corridor-real.yaml",
        "materials:",
        f"  real-wall: {{{mat}}}",
        "walls:",
    ]
    for kind, pts in walls:
        material = {"door": "wood", "smooth": SMOOTH_MATERIAL}.get(kind, "real-wall")
        note = {"door": "   # door recess: jambs and leaf",
                "smooth": "   # not heard by sonar 5 at 55-65 deg: smooth"}.get(kind, "")
        lines.append(f"  - {{points: [{', '.join(_fmt(p) for p in pts)}], material: {material}}}{note}")
    world_path.write_text("\n".join(lines) + "\n")
    drive = [
        "# Through configs/worlds/corridor-real.yaml as the bag's robot went: 4 s standing, out",
        "# through the bag's odometry at t = 5, 6, ... 30 s, round, back through its odometry at",
        f"# t = 38 ... 57 s (heading corrected by {spin_deg():.1f} deg after the turn on the spot, turned",
        f"# {junction_turn_deg:g} deg more in the side corridor), round, {END_STAND_S:g} s standing facing back (as the bag),",
        "# at 540 mm/s (the bag's median speed while moving); then home the same way (not in the bag:",
        "# fit_corridor_real.py leaves it out) for the next pass; REPEAT passes, a run as long as the study's.",
        "# Written by docs/real-logs/make_corridor_real.py.",
        "name: corridor-real",
        "start_pose: [0.0, 0.0, 0.0]   # x_m, y_m, th_deg in the world (the bag's start frame)",
        f"repeat: {REPEAT}",
        "segments:",
        "  - {v_mm_s: 0, w_deg_s: 0, duration_s: 4}",
    ]
    for p in ODOMETRY + back[1:]:
        drive.append(f"  - {{goto: {_fmt(p)}, speed_mm_s: {SPEED_MM_S:g}, rate_deg_s: {RATE_DEG_S:g}}}")
    last = _heading(back[-2], back[-1])
    face = END_HEADING_DEG + spin_deg() + junction_turn_deg  # the bag's last heading, corrected as its points
    turn = math.remainder(face - last, 360.0)
    drive.append(f"  - {{turn_deg: {turn:.1f}, rate_deg_s: {RATE_DEG_S:g}}}")
    drive.append(f"  - {{pause_s: {END_STAND_S:g}}}          # the end of the bag's path: what follows is not in the bag")
    # the way home (for the next pass): back down the side corridor, along the out corridor to the start
    home = list(reversed(back[JUNCTION_INDEX:-1])) + list(reversed(ODOMETRY[:HOME_INDEX])) + [PATH[0]]
    for p in home:
        drive.append(f"  - {{goto: {_fmt(p)}, speed_mm_s: {SPEED_MM_S:g}, rate_deg_s: {RATE_DEG_S:g}}}")
    last = _heading(ODOMETRY[0], PATH[0])
    drive.append(f"  - {{turn_deg: {math.remainder(0.0 - last, 360.0):.1f}, rate_deg_s: {RATE_DEG_S:g}}}   # as at the start")
    drive_path.write_text("\n".join(drive) + "\n")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--junction-turn", type=float, default=JUNCTION_TURN_DEG,
                        help="turn the side corridor (and the way back in it) this many deg about the junction")
    parser.add_argument("--profile", type=Path, metavar="LOG", help="print OUT_PROFILE and SIDE_PROFILE from the bag's sonarlog")
    parser.add_argument("--offset-walls", action="store_true",
                        help="the first world's walls (constant offsets, door recesses) instead of the side sonars' profile")
    parser.add_argument("--world", type=Path, default=WORLD)
    parser.add_argument("--drive", type=Path, default=DRIVE)
    args = parser.parse_args()
    if args.profile:
        from sonargrid_cli.logs.sonarlog import read_log
        log = read_log(args.profile)
        print("OUT_PROFILE =", profile_from_log(log, PATH, 4.5, 30.5))
        print("SIDE_PROFILE =", profile_from_log(log, [RETURN[k] for k in SIDE_KEYS], 44.0, 57.5))
        raise SystemExit(0)
    material = dict(MATERIAL)
    for item in args.material:
        k, _, v = item.partition("=")
        material[k] = None if v == "null" else float(v)
    write(material, args.junction_turn, args.world, args.drive, args.offset_walls)
    print(f"wrote {args.world} and {args.drive} (spin correction {spin_deg():.1f} deg)")
