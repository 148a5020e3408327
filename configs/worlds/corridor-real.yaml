# The corridors of the public Pioneer 3-DX bag short_corredor_fast_250822.bag
# (github:fupbot/ROSActiveExplorationCMP545, commit 1eb3aa0c; docs/real-logs/README.md),
# as far as its readings show, in the bag's start frame. The way out along the robot's
# odometry (five straight stretches, bends of 10-25 deg), its walls where the side sonars
# hear them (the median offset of their echoes per 0.5 m: recesses and steps of 0.1-0.3 m),
# closed 1.8 m beyond the place the robot turned round, open 4.5 m behind the start; the way
# back, a side corridor leaving the first one's left wall 10 m along (where the out leg's
# left sonar reads 3.98 m; turned -75 deg from the odometry at the junction), bends
# to the right, walls from its side sonars, closed 1.3 m beyond the place the robot stopped.
# paint: stretches the bag's sonar 5 does not hear at 55-65 deg while its neighbours hear the wall.
# Written by docs/real-logs/make_corridor_real.py; the material real-wall is the fit of
# docs/real-logs/fit_corridor_real.py (per-sonar no-echo shares and range quantiles of
# the bag's straight stretches). Drive: configs/drives/corridor-real.yaml.
name: corridor-real
drive: ../drives/corridor-real.yaml
materials:
  real-wall: {reflectivity: 1.0, roughness_mm: 0.2, diffuse_db: -10.0, edge_db: -15.0}
walls:
  - {points: [[12.893, 1.596], [13.240, 1.781], [13.170, 1.913], [14.493, 2.619], [14.545, 2.522], [14.816, 2.667]], material: paint}   # not heard by sonar 5 at 55-65 deg: smooth
  - {points: [[14.816, 2.667], [15.007, 2.769], [15.934, 3.897], [17.426, 2.673], [16.255, 1.247], [15.453, 0.819], [15.557, 0.625], [14.674, 0.154], [14.736, 0.040], [13.853, -0.431], [13.933, -0.581], [13.806, -0.596], [13.702, -0.488], [11.848, -2.273], [11.393, -2.862], [11.218, -2.728], [10.765, -3.314], [12.742, -4.976], [14.545, -7.982], [12.723, -9.075], [12.702, -9.041]], material: real-wall}
  - {points: [[12.702, -9.041], [11.416, -6.897]], material: paint}   # not heard by sonar 5 at 55-65 deg: smooth
  - {points: [[11.416, -6.897], [11.159, -6.468], [10.957, -6.589], [10.921, -6.529], [8.848, -4.786], [8.144, -4.244], [8.217, -4.149], [7.028, -3.234], [6.857, -3.456], [6.461, -3.151], [6.360, -3.282], [6.212, -3.168], [5.796, -3.015], [5.870, -2.813], [4.086, -2.159]], material: real-wall}
  - {points: [[4.086, -2.159], [2.911, -1.729], [1.709, -1.435], [1.735, -1.329], [1.249, -1.210]], material: paint}   # not heard by sonar 5 at 55-65 deg: smooth
  - {points: [[1.249, -1.210], [0.277, -0.973], [0.213, -1.236], [-4.644, -0.052], [-4.100, 2.183], [0.758, 0.999], [0.739, 0.921], [2.682, 0.448], [2.730, 0.642], [3.570, 0.437], [4.770, -0.003], [4.821, 0.138], [5.291, -0.034], [5.253, -0.137], [5.722, -0.310], [5.753, -0.225], [6.223, -0.397], [6.157, -0.576], [7.391, -1.028], [8.229, -1.673], [8.217, -1.688], [9.065, -2.341], [9.683, -1.541], [9.604, -1.480], [10.161, -0.760], [12.254, 1.255], [12.893, 1.596]], material: real-wall}
