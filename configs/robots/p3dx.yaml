# Pioneer 3-DX, original firmware (ARIA params/p3dx.p, subclass p3dx): front and rear sonar rings.
# Conversions, sizes and speeds as in p3dx.p (DistConvFactor 0.485, MaxVelocity 2200,
# MaxRVelocity 500); a P3-DX with SH firmware reports p3dx-sh (DistConvFactor 1.0).
name: p3dx
description: MobileRobots Pioneer 3-DX
# AngleConvFactor as ARIA reads it from params/p3dx.p ("AngleConvFactor 0.00153", a rounding
# of 2 pi / 4096). The robot counts 4096 heading units per turn whatever this says, and
# sim-robot encodes true headings so; record decodes with 2 pi / 4096 unless given
# --heading-units aria, which uses this value to read headings as ARIA and RosAria do
# (0.26 % low: 4096 units read as 359.06 deg). ../shared/spec/arcos.md, "Headings".
angle_conv_factor: 0.00153
conversions:
  distance: 0.485
  velocity: 1.0
  range: 1.0
  diff: 0.0056
radius_mm: 250
width_mm: 425
length_mm: 511
max_velocity_mm_s: 2200
max_rot_velocity_deg_s: 500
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
