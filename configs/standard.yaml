# Murphy's standard sonar model (the paper's eqs. 1-4) over ranges comparable to
# Table 1, for comparison with configs/paper.yaml: 15 x 6 x 4 = 360 points.
# beta takes the P5 values, tolerance the P3 values, max_occupied the P4 values.
# max_range is left out: it comes from the log (max_range_mm / resolution).
name: standard
logs:
  a: data/paper-room/run-1.sonarlog
  b: data/paper-room/run-2.sonarlog
grid:
  resolution: 0.1
  size: [100, 100]
model: standard
max_range_policy: drop
parameters:
  beta: [6, 7, 8, 10, 13, 14, 15, 16, 17, 18, 20, 25, 27, 35, 40]
  tolerance: {min: 0.25, max: 1.5, step: 0.25}
  max_occupied: {min: 0.95, max: 0.98, step: 0.01}
metrics:
  threshold: 0.5
  window: [3, 3]
  bins: 14
truth: data/paper-room/world.yaml
backend: threads          # threads in this process (default) | loky: worker processes | dask: a cluster
