# AmigoBot, original firmware (ARIA params/amigo.p; ../shared/spec/arcos.md)
name: amigo
description: ActivMedia AmigoBot (original AmigOS firmware)
# AngleConvFactor as ARIA reads it from params/amigo.p ("AngleConvFactor 0.00153", a rounding
# of 2 pi / 4096). The robot counts 4096 heading units per turn whatever this says, and
# sim-robot encodes true headings so; record decodes with 2 pi / 4096 unless given
# --heading-units aria, which uses this value to read headings as ARIA and RosAria do
# (0.26 % low: 4096 units read as 359.06 deg). ../shared/spec/arcos.md, "Headings".
angle_conv_factor: 0.00153
conversions:
  distance: 0.5083
  velocity: 0.6154
  range: 1.0
  diff: 0.011
radius_mm: 180
width_mm: 279
length_mm: 330
max_velocity_mm_s: 1000
max_rot_velocity_deg_s: 300
max_range_mm: 5000
sonar_cycle_ms: 40
sonars:
  - [76, 100, 90]
  - [125, 75, 41]
  - [150, 30, 15]
  - [150, -30, -15]
  - [125, -75, -41]
  - [76, -100, -90]
  - [-140, -58, -145]
  - [-140, 58, 145]
used_sonars: [0, 1, 2, 3, 4, 5]
