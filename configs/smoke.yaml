# A small sweep for CI on the same logs as configs/paper.yaml: 2 x 2 x 2 x 4 = 32 points.
name: smoke
logs:
  a: data/paper-room/run-1.sonarlog
  b: data/paper-room/run-2.sonarlog
grid:
  resolution: 0.1
  size: [100, 100]
model: proposed
max_range_policy: drop
parameters:
  p4: [0.95, 0.98]
  p1: "1 - p4"
  p2: [0.05, 0.2]
  p3: [0.25, 1.5]
  p5: [6, 15, 27, 40]
metrics:
  threshold: 0.5
  window: [3, 3]
  bins: 14
truth: data/paper-room/world.yaml
jobs: 2
backend: threads          # threads in this process (default) | loky: worker processes | dask: a cluster
