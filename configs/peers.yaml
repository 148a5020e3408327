# Every sensor model under every fusion rule on the bundled paper room.
#
#   sonargrid sweep configs/peers.yaml && sonargrid report runs/peers
#
# Each model's grid holds its default parameters (`sonargrid map --help` says where each
# comes from): proposed: the paper's Figure 6 set; standard: the paper's Figure 6 (beta 15,
# tolerance 1, Max_occupied 0.98); elfes: half_beam 15, epsilon 1, weights 0.96 (ours);
# ros: max_angle 15 (ours: ROS reads it from each message), phi 1.2 (RangeSensorLayer.cfg);
# mrpt: half_aperture 10 (MRPT's 20 deg aperture), certainty 0.65 (TInsertionOptions),
# its cone as MRPT aims it (centred_cone 0) and centred (1, our correction).
# ros-layer is ROS' own update of the layer (233 mark, byte costs, 1.2 x range box); under
# max_range_policy drop it never sees a max-range reading, so clear_on_max_reading is moot.
# HIMM has its own sensor model (the acoustic axis, +3/-1): its map does not depend on
# the model named, so it is run once, with and without the growth-rate operator.
name: peers
logs:
  a: data/paper-room/run-1.sonarlog
  b: data/paper-room/run-2.sonarlog
grid:
  resolution: 0.1
  size: [100, 100]
max_range_policy: drop
runs:
  - model: proposed
    fusion: bayes
    parameters:
        p4: [0.95, 0.98]
        p1: "1 - p4"
        p2: [0.05, 0.15]
        p3: [0.5, 1.0]
        p5: [8, 10, 15]
  - model: standard
    fusion: bayes
    parameters:
        beta: [8, 10, 12.5, 15]
        tolerance: [0.5, 1.0, 1.5]
        max_occupied: [0.9, 0.98]
  - model: elfes
    fusion: bayes
    parameters:
        half_beam: [8, 10, 12.5, 15]
        epsilon: [0.5, 1.0, 1.5]
        empty_weight: [0.6, 0.96]
  - model: ros
    fusion: bayes
    parameters:
        max_angle: [8, 10, 12.5, 15]
        phi_v: [0.6, 1.2, 2.4]
        # resolution and max_range: the grid's and the log's
  - model: mrpt
    fusion: bayes
    parameters:
        half_aperture: [8, 10, 12.5, 15]
        max_occupancy_update_certainty: [0.55, 0.65, 0.8]
        centred_cone: [0, 1]
  - model: ros
    fusion: ros-layer
    parameters:
        max_angle: [8, 10, 12.5, 15]
        phi_v: [0.6, 1.2, 2.4]
  - model: proposed
    fusion: dempster-shafer
    parameters:
        p4: [0.95, 0.98]
        p1: "1 - p4"
        p2: [0.05, 0.15]
        p3: [0.5, 1.0]
        p5: [8, 10, 15]
  - model: standard
    fusion: dempster-shafer
    parameters:
        beta: [8, 10, 12.5, 15]
        tolerance: [0.5, 1.0, 1.5]
        max_occupied: [0.9, 0.98]
  - model: elfes
    fusion: dempster-shafer
    parameters:
        half_beam: [8, 10, 12.5, 15]
        epsilon: [0.5, 1.0, 1.5]
        empty_weight: [0.6, 0.96]
  - model: ros
    fusion: dempster-shafer
    parameters:
        max_angle: [8, 10, 12.5, 15]
        phi_v: [0.6, 1.2, 2.4]
        # resolution and max_range: the grid's and the log's
  - model: mrpt
    fusion: dempster-shafer
    parameters:
        half_aperture: [8, 10, 12.5, 15]
        max_occupancy_update_certainty: [0.55, 0.65, 0.8]
        centred_cone: [0, 1]
  - model: proposed
    fusion: himm
  - model: proposed
    fusion: {rule: himm, gro: true}
metrics:
  threshold: 0.5
  window: [3, 3]
  bins: 14
truth: data/paper-room/world.yaml
backend: threads          # threads in this process (default) | loky: worker processes | dask: a cluster
