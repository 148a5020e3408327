# The paper's sweep (Table 1 of "Parameterized sensor model and an approach for
# measuring goodness of robotic maps"): 4 x 4 x 6 x 15 = 1440 points.
#   P1 = 1 - P4 (Table 1 footnote *), P4 in 0.95..0.98 step 0.01,
#   P2 in 0.05..0.20 step 0.05, 2*P3 in 0.5..3.0 step 0.5 (so p3 in 0.25..1.5),
#   P5 in the listed, arbitrarily chosen cone half-widths (footnote **).
# Paths are relative to this file.
name: paper
logs:
  a: data/paper-room/run-1.sonarlog
  b: data/paper-room/run-2.sonarlog   # second run: two-run agreement
grid:
  resolution: 0.1          # metres per cell: the paper's maps are 100 x 100 cells
  size: [100, 100]
  # origin: fitted to the log
model: proposed
max_range_policy: drop
parameters:
  p4: {min: 0.95, max: 0.98, step: 0.01}
  p1: "1 - p4"
  p2: {min: 0.05, max: 0.20, step: 0.05}
  p3: {min: 0.25, max: 1.5, step: 0.25}   # Table 1 lists 2*P3 in {0.5, 1.0, ..., 3.0}
  p5: [6, 7, 8, 10, 13, 14, 15, 16, 17, 18, 20, 25, 27, 35, 40]
metrics:
  threshold: 0.5           # binary threshold for two-run agreement
  window: [3, 3]           # derivative window: 8 neighbours
  bins: 14                 # VSDNS histogram bins
truth: data/paper-room/world.yaml
backend: threads          # threads in this process (default) | loky: worker processes | dask: a cluster
