# The corridor of the public Pioneer 3-DX bag short_corredor_fast_250822.bag
# (github:fupbot/ROSActiveExplorationCMP545, commit 1eb3aa0c; docs/real-logs/README.md),
# as far as its readings show, in the bag's start frame: 2.2 m wide, five straight
# stretches with bends of 10-25 deg along the robot's odometry on the way out, door
# recesses 0.9 x 0.4 m (wood), closed 1.8 m beyond the place the robot turned round,
# open 4.5 m behind the start.
# Written by docs/real-logs/make_corridor_real.py; the material real-wall is the fit of
# docs/real-logs/fit_corridor_real.py (per-sonar no-echo shares and range quantiles of
# the bag's straight stretches). Drive: configs/drives/corridor-real.yaml.
name: corridor-real
drive: ../drives/corridor-real.yaml
materials:
  real-wall: {reflectivity: 1.0, roughness_mm: 0.2, diffuse_db: -10.0, edge_db: -15.0}
walls:
  - {points: [[1.142, 0.885], [1.237, 1.273], [2.111, 1.060], [2.016, 0.672]], material: wood}   # door recess: jambs and leaf
  - {points: [[2.114, 0.648], [2.208, 1.037], [3.083, 0.823], [2.988, 0.435]], material: wood}   # door recess: jambs and leaf
  - {points: [[4.393, -0.014], [4.531, 0.362], [5.376, 0.052], [5.238, -0.324]], material: wood}   # door recess: jambs and leaf
  - {points: [[5.426, -0.393], [5.563, -0.017], [6.408, -0.327], [6.271, -0.702]], material: wood}   # door recess: jambs and leaf
  - {points: [[8.061, -1.645], [8.305, -1.327], [9.018, -1.876], [8.775, -2.193]], material: wood}   # door recess: jambs and leaf
  - {points: [[10.771, -3.777], [11.029, -3.471], [11.718, -4.050], [11.460, -4.356]], material: wood}   # door recess: jambs and leaf
  - {points: [[-4.104, 2.164], [1.142, 0.885]], material: real-wall}
  - {points: [[2.016, 0.672], [2.114, 0.648]], material: real-wall}
  - {points: [[2.988, 0.435], [3.529, 0.303], [4.393, -0.014]], material: real-wall}
  - {points: [[5.238, -0.324], [5.426, -0.393]], material: real-wall}
  - {points: [[6.271, -0.702], [7.352, -1.099], [8.061, -1.645]], material: real-wall}
  - {points: [[8.775, -2.193], [10.108, -3.219], [10.771, -3.777]], material: real-wall}
  - {points: [[11.460, -4.356], [12.472, -5.207], [14.245, -8.162]], material: real-wall}
  - {points: [[3.656, -2.023], [3.519, -2.399], [4.364, -2.708], [4.501, -2.333]], material: wood}   # door recess: jambs and leaf
  - {points: [[7.073, -3.585], [6.830, -3.902], [7.543, -4.450], [7.787, -4.133]], material: wood}   # door recess: jambs and leaf
  - {points: [[9.700, -5.672], [9.443, -5.978], [10.132, -6.558], [10.389, -6.251]], material: wood}   # door recess: jambs and leaf
  - {points: [[-4.611, 0.084], [2.906, -1.748], [3.656, -2.023]], material: real-wall}
  - {points: [[4.501, -2.333], [6.307, -2.995], [7.073, -3.585]], material: real-wall}
  - {points: [[7.787, -4.133], [8.767, -4.887], [9.700, -5.672]], material: real-wall}
  - {points: [[10.389, -6.251], [10.821, -6.614], [12.410, -9.263]], material: real-wall}
  - {points: [[12.410, -9.263], [14.245, -8.162]], material: real-wall}
  - {points: [[-4.104, 2.164], [-4.611, 0.084]], material: real-wall}
