# Back and forth in U-turns along one line of the room, as in the paper (section 4):
# 4 m out at 200 mm/s, turn 180 deg on the spot, 4 m back, turn back the other way.
# The turns alternate so that wheel-base errors do not pile up. 6 x 50 s = 5 minutes.
name: uturn
start_pose: [1.0, 2.0, 0.0]   # x_m, y_m, th_deg in the world (configs/worlds/paper-room.yaml)
repeat: 6
segments:
  - {forward_mm: 4000, speed_mm_s: 200}
  - {turn_deg: 180, rate_deg_s: 36}
  - {forward_mm: 4000, speed_mm_s: 200}
  - {turn_deg: -180, rate_deg_s: 36}
