# Through configs/worlds/corridor-real.yaml as the bag's robot went: 4 s standing, out
# through the bag's odometry at t = 5, 6, ... 30 s at 540 mm/s (the bag's median speed
# while moving), round, back the same way; three times. Written by docs/real-logs/make_corridor_real.py.
name: corridor-real
start_pose: [0.0, 0.0, 0.0]   # x_m, y_m, th_deg in the world (the bag's start frame)
repeat: 3                     # out and back 3 times: a run as long as the study's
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
  - {goto: [12.070, -6.830], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.800, -6.300], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.560, -5.940], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [11.090, -5.520], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.590, -5.140], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [10.080, -4.780], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [9.590, -4.390], speed_mm_s: 540, rate_deg_s: 30}
  - {goto: [9.160, -3.890], speed_mm_s: 540, rate_deg_s: 30}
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
