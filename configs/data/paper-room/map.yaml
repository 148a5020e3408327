# the paper room's true map (world frame; the robot starts at [1.0, 2.0, 0.0]),
# made by docs/make_rosmap_example.py from world.yaml
image: map.pgm
mode: trinary
resolution: 0.05
origin: [-1.0, -1.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
