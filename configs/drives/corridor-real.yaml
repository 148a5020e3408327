# Through configs/worlds/corridor-real.yaml as the bag's robot went: 4 s standing, out
# through the bag's odometry at t = 5, 6, ... 30 s, round, back through its odometry at
# t = 38 ... 57 s (heading corrected by 11.8 deg after the turn on the spot, turned
# -75 deg more in the side corridor), round, 3 s standing facing back (as the bag),
# at 540 mm/s (the bag's median speed while moving); then home the same way (not in the bag:
# fit_corridor_real.py leaves it out) for the next pass; REPEAT passes, a run as long as the study's.
# Written by docs/real-logs/make_corridor_real.py.
name: corridor-real
start_pose: [0.0, 0.0, 0.0]   # x_m, y_m, th_deg in the world (the bag's start frame)
repeat: 2
segments:
  - {v_mm_s: 0, w_deg_s: 0, duration_s: 4}
  - {goto: [0.180, -0.020], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [0.490, -0.110], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [0.940, -0.250], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [1.450, -0.400], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [2.040, -0.530], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [2.540, -0.640], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [3.160, -0.770], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [3.750, -0.960], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [4.350, -1.250], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [4.960, -1.470], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [5.540, -1.670], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [6.160, -1.870], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [6.770, -2.080], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [7.390, -2.320], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [7.890, -2.710], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [8.370, -3.100], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [8.800, -3.460], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [9.160, -3.890], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [9.590, -4.390], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.080, -4.780], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.590, -5.140], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.090, -5.520], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.560, -5.940], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.800, -6.300], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [12.070, -6.830], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [12.340, -7.180], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [12.350, -6.345], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.987, -5.931], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.420, -5.467], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.805, -5.065], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.213, -4.627], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [9.636, -4.165], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [9.188, -3.686], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [9.682, -3.134], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.087, -2.649], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.514, -2.053], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.923, -1.443], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.332, -1.011], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.872, -0.660], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [12.370, -0.117], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [12.860, 0.422], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [13.305, 0.804], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [13.966, 1.116], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [14.581, 1.405], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [15.144, 1.666], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [15.693, 1.933], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [15.928, 2.220], speed_mm_s: 540, rate_deg_s: 30}
  - {turn_deg: 162.7, rate_deg_s: 30}
  - {pause_s: 3}          # the end of the bag's path: what follows is not in the bag
  - {goto: [15.693, 1.933], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [15.144, 1.666], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [14.581, 1.405], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [13.966, 1.116], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [13.305, 0.804], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [12.860, 0.422], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [12.370, -0.117], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.872, -0.660], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.332, -1.011], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.923, -1.443], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.514, -2.053], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.087, -2.649], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [9.682, -3.134], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [9.188, -3.686], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [8.800, -3.460], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [8.370, -3.100], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [7.890, -2.710], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [7.390, -2.320], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [6.770, -2.080], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [6.160, -1.870], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [5.540, -1.670], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [4.960, -1.470], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [4.350, -1.250], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [3.750, -0.960], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [3.160, -0.770], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [2.540, -0.640], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [2.040, -0.530], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [1.450, -0.400], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [0.940, -0.250], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [0.490, -0.110], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [0.180, -0.020], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [0.000, 0.000], speed_mm_s: 540, rate_deg_s: 30}
  - {turn_deg: -173.7, rate_deg_s: 30}   # as at the start
