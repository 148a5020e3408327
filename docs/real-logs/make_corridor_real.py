"""Write configs/worlds/corridor-real.yaml and configs/drives/corridor-real.yaml.

The world is the corridor of the public Pioneer 3-DX bag short_corredor_fast_250822.bag
(github:fupbot/ROSActiveExplorationCMP545, see README.md here) as far as its readings
show, in the bag's start frame (the robot starts at the origin facing +x):

* the centre line follows the bag's odometry on the way out (t = 4..30 s), simplified to
  five straight stretches with bends of 10-25 deg (PATH below);
* the corridor is 2.2 m wide: on straight stretches the side sonars (mounts +-90 deg,
  136 mm off the centre) read a median 0.99 m to the left and 0.87 m to the right, so
  the walls are 1.13 and 1.01 m from the robot's centre; the robot drives 0.06 m right
  of the corridor's centre line;
* the side walls have door recesses (0.9 m wide, 0.4 m deep; six on the left, three on
  the right): the side sonars' 95 % quantiles (1.56 m left, 1.31 m right) are 0.4-0.6 m
  beyond their medians, their upper quartiles 0.22 (left) and 0.17 m (right), and they
  never read "no echo", so there are no open doorways to far rooms;
* a wall closes the corridor 1.8 m beyond the place the robot turned round (the front
  sonars read 1.4-2 m there); behind the start it goes on 4.5 m (the bag's robot came
  back along another corridor: on the way back nothing should be near ahead).

The door recesses (jambs and leaf) are ``wood``; every other wall is of the material
``real-wall``, defined in the world's ``materials:`` section; its parameters are the fit of fit_corridor_real.py (edit them there, then run
this script and the fit again). The drive stands still for 4 s (as the bag does), drives
out through the bag's odometry poses (one a second: it wanders about the centre line and
its heading swings about 10 deg about the corridor's, which is what lets the front sonars
hear the side walls 2.5-4.5 m ahead) at 540 mm/s (the bag's median speed while moving),
turns round and drives back the same way; three times over (``repeat: 3``), so that a
run is as long as the bundled drives'.

    python docs/real-logs/make_corridor_real.py [--material KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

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
REPEAT = 3  # passes per run: 3 x 77 s, about as long as the bundled drives (5 minutes at most)
# the drive: the bag's odometry on the way out at t = 5, 6, ... 30 s (start frame, m, rounded to cm);
# it wanders up to 0.2 m about PATH and its heading 10 deg about the corridor's, as the robot did
ODOMETRY = [(0.18, -0.02), (0.49, -0.11), (0.94, -0.25), (1.45, -0.40), (2.04, -0.53), (2.54, -0.64),
            (3.16, -0.77), (3.75, -0.96), (4.35, -1.25), (4.96, -1.47), (5.54, -1.67), (6.16, -1.87),
            (6.77, -2.08), (7.39, -2.32), (7.89, -2.71), (8.37, -3.10), (8.80, -3.46), (9.16, -3.89),
            (9.59, -4.39), (10.08, -4.78), (10.59, -5.14), (11.09, -5.52), (11.56, -5.94), (11.80, -6.30),
            (12.07, -6.83), (12.34, -7.18)]

#: The fitted material (fit_corridor_real.py): every wall of the world.
MATERIAL = {"reflectivity": 1.0, "roughness_mm": 0.2, "diffuse_db": -10.0, "edge_db": -15.0}


def _unit(a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy)
    return dx / n, dy / n


def _offset(path, d):
    """The polyline ``path`` moved ``d`` to its left (negative: right), mitred at the bends,
    the ends extended START_BEHIND_M back and END_BEYOND_M on."""
    dirs = [_unit(a, b) for a, b in zip(path, path[1:])]
    normals = [(-uy, ux) for ux, uy in dirs]
    pts = []
    for i, p in enumerate(path):
        if i == 0:
            nx, ny = normals[0]
            ux, uy = dirs[0]
            pts.append((p[0] + d * nx - START_BEHIND_M * ux, p[1] + d * ny - START_BEHIND_M * uy))
        elif i == len(path) - 1:
            nx, ny = normals[-1]
            ux, uy = dirs[-1]
            pts.append((p[0] + d * nx + END_BEYOND_M * ux, p[1] + d * ny + END_BEYOND_M * uy))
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
    raise ValueError("beyond the path")


def _segments_of(poly):
    return [(poly[i], poly[i + 1]) for i in range(len(poly) - 1)]


def _split_with_doors(wall_poly, side, path):
    """The side wall as a polyline with door recesses cut into it."""
    d = LEFT_M if side == "left" else -RIGHT_M
    sgn = 1.0 if side == "left" else -1.0
    cuts = []
    for door_side, s in DOORS:
        if door_side != side:
            continue
        c, u, n = _along(path, s)
        # the recess's four corners: on the wall line, then DOOR_D deeper
        def at(t, depth):
            return (c[0] + t * u[0] + (d + sgn * depth) * n[0], c[1] + t * u[1] + (d + sgn * depth) * n[1])
        cuts.append((s, [at(-DOOR_W / 2, 0), at(-DOOR_W / 2, DOOR_D), at(DOOR_W / 2, DOOR_D), at(DOOR_W / 2, 0)]))
    return cuts


def build(material: dict):
    left = _offset(PATH, LEFT_M)
    right = _offset(PATH, -RIGHT_M)
    walls = []
    for side, poly in (("left", left), ("right", right)):
        cuts = _split_with_doors(poly, side, PATH)
        # walk the wall polyline, breaking it at each recess (recesses sit on straight stretches)
        pieces, current = [], [poly[0]]
        seg_index = 0
        for s, corners in sorted(cuts):
            a, b = corners[0], corners[3]
            # advance along the wall until the segment that holds the recess
            while True:
                p, q = poly[seg_index], poly[seg_index + 1]
                ux, uy = _unit(p, q)
                ta = (a[0] - p[0]) * ux + (a[1] - p[1]) * uy
                L = math.dist(p, q)
                if ta < L:
                    break
                current.append(q)
                seg_index += 1
            current.append(a)
            pieces.append(current)
            walls.append(("door", corners))
            current = [b]
        current.extend(poly[seg_index + 1:])
        pieces.append(current)
        walls.extend(("wall", piece) for piece in pieces)
    walls.append(("wall", [right[-1], left[-1]]))  # the end
    walls.append(("wall", [left[0], right[0]]))  # behind the start
    return walls


def _fmt(p):
    return f"[{p[0]:.3f}, {p[1]:.3f}]"


def write(material: dict) -> None:
    walls = build(material)
    mat = ", ".join(f"{k}: {v}" for k, v in material.items())
    lines = [
        "# The corridor of the public Pioneer 3-DX bag short_corredor_fast_250822.bag",
        "# (github:fupbot/ROSActiveExplorationCMP545, commit 1eb3aa0c; docs/real-logs/README.md),",
        "# as far as its readings show, in the bag's start frame: 2.2 m wide, five straight",
        "# stretches with bends of 10-25 deg along the robot's odometry on the way out, door",
        "# recesses 0.9 x 0.4 m (wood), closed 1.8 m beyond the place the robot turned round,",
        "# open 4.5 m behind the start.",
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
        material = "wood" if kind == "door" else "real-wall"
        note = "   # door recess: jambs and leaf" if kind == "door" else ""
        lines.append(f"  - {{points: [{', '.join(_fmt(p) for p in pts)}], material: {material}}}{note}")
    WORLD.write_text("\n".join(lines) + "\n")
    drive = [
        "# Through configs/worlds/corridor-real.yaml as the bag's robot went: 4 s standing, out",
        "# through the bag's odometry at t = 5, 6, ... 30 s at 540 mm/s (the bag's median speed",
        "# while moving), round, back the same way; three times. Written by docs/real-logs/make_corridor_real.py.",
        "name: corridor-real",
        "start_pose: [0.0, 0.0, 0.0]   # x_m, y_m, th_deg in the world (the bag's start frame)",
        f"repeat: {REPEAT}                     # out and back {REPEAT} times: a run as long as the study's",
        "segments:",
        "  - {v_mm_s: 0, w_deg_s: 0, duration_s: 4}",
    ]
    back = list(reversed(ODOMETRY[:-1])) + [PATH[0]]
    for p in ODOMETRY + back:
        drive.append(f"  - {{goto: {_fmt(p)}, speed_mm_s: {SPEED_MM_S:g}, rate_deg_s: {RATE_DEG_S:g}}}")
    DRIVE.write_text("\n".join(drive) + "\n")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", nargs="*", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    material = dict(MATERIAL)
    for item in args.material:
        k, _, v = item.partition("=")
        material[k] = None if v == "null" else float(v)
    write(material)
    print(f"wrote {WORLD.relative_to(ROOT)} and {DRIVE.relative_to(ROOT)}")
