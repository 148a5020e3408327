"""Regenerate configs/data/paper-room/map.yaml + map.pgm: the paper room's true map as a ROS
map_server pair, in the room's (world) frame, as a lab's lidar map would come.

Walls (world.yaml rasterised at 5 cm) are occupied; the floor a scanner at the robot's start
would reach, 4-connected through the open doors and no farther than the box around the room,
its corridor and the next room, is free; the rest (behind the walls, beyond the box) unknown.

    python docs/make_rosmap_example.py
"""

from pathlib import Path

import numpy as np
from scipy import ndimage

from sonargrid_cli.formats.rosmap import FREE, OCCUPIED, UNKNOWN, write_rosmap
from sonargrid_cli.formats.world import load_world, rasterize

ROOM = Path(__file__).resolve().parents[1] / "configs" / "data" / "paper-room"
RESOLUTION, ORIGIN, SIZE = 0.05, (-1.0, -1.0), (200, 180)  # x -1..9 m, y -1..8 m
BOX = (-0.2, 7.6, -0.6, 6.9)  # x0, x1, y0, y1 (m): what the scanner saw
START = (1.0, 2.0)  # the drive's start (configs/drives/uturn.yaml), world frame


def main() -> None:
    walls = rasterize(load_world(ROOM / "world.yaml"), RESOLUTION, ORIGIN, SIZE).astype(bool)
    iy, ix = np.indices(walls.shape)
    x, y = ORIGIN[0] + (ix + 0.5) * RESOLUTION, ORIGIN[1] + (iy + 0.5) * RESOLUTION
    in_box = (x > BOX[0]) & (x < BOX[1]) & (y > BOX[2]) & (y < BOX[3])
    regions, _ = ndimage.label(~walls & in_box)
    start = regions[int((START[1] - ORIGIN[1]) / RESOLUTION), int((START[0] - ORIGIN[0]) / RESOLUTION)]
    cells = np.full(walls.shape, UNKNOWN, dtype=np.int8)
    cells[regions == start] = FREE
    cells[walls] = OCCUPIED
    for path in write_rosmap(ROOM / "map.yaml", cells, RESOLUTION, ORIGIN,
                             "the paper room's true map (world frame; the robot starts at [1.0, 2.0, 0.0]),\n"
                             "made by docs/make_rosmap_example.py from world.yaml"):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
