# A bundled log swept against a ROS map_server map as its truth (README, "ROS map files"):
# configs/data/paper-room/map.yaml + map.pgm is the room's map in its own (world) frame, as a
# lab's lidar map would be; truth_pose says where the log's start pose is on that map.
# 2 x 2 x 2 = 8 points.
name: rosmap-truth
logs:
  a: data/paper-room/run-1.sonarlog
  b: data/paper-room/run-2.sonarlog
grid:
  resolution: 0.1
  size: [100, 100]
model: proposed
parameters:
  p4: 0.98
  p1: "1 - p4"
  p2: [0.05, 0.2]
  p3: [0.25, 1.0]
  p5: [6, 15]
truth: data/paper-room/map.yaml
truth_pose: [1.0, 2.0, 0.0]      # x_m, y_m, th_deg of the log's start on the map
jobs: 2
