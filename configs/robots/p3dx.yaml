# Pioneer 3-DX (ARIA params/p3dx.p): front and rear sonar rings
name: p3dx
description: MobileRobots Pioneer 3-DX
conversions:
  angle: 0.001534
  distance: 1.0
  velocity: 1.0
  range: 1.0
  diff: 0.0056
radius_mm: 250
width_mm: 425
length_mm: 511
max_velocity_mm_s: 1500
max_rot_velocity_deg_s: 300
max_range_mm: 5000
sonar_cycle_ms: 40
sonars:
  - [69, 136, 90]
  - [114, 119, 50]
  - [148, 78, 30]
  - [166, 27, 10]
  - [166, -27, -10]
  - [148, -78, -30]
  - [114, -119, -50]
  - [69, -136, -90]
  - [-157, -136, -90]
  - [-203, -119, -130]
  - [-237, -78, -150]
  - [-255, -27, -170]
  - [-255, 27, 170]
  - [-237, 78, 150]
  - [-203, 119, 130]
  - [-157, 136, 90]
used_sonars: [0, 1, 2, 3, 4, 5, 6, 7]
