# AmigoBot SH (ARIA params/amigo-sh.p; ../shared/spec/arcos.md). The robot of the paper.
name: amigo-sh
description: ActivMedia/MobileRobots AmigoBot (SH firmware, AmigOS)
# AngleConvFactor as ARIA reads it from params/amigo-sh.p ("AngleConvFactor 0.00153", a rounding
# of 2 pi / 4096). The robot counts 4096 heading units per turn whatever this says, and
# sim-robot encodes true headings so; record decodes with 2 pi / 4096 unless given
# --heading-units aria, which uses this value to read headings as ARIA and RosAria do
# (0.26 % low: 4096 units read as 359.06 deg). ../shared/spec/arcos.md, "Headings".
angle_conv_factor: 0.00153
conversions:
  distance: 1.0        # mm per position unit
  velocity: 1.0        # mm/s per velocity unit
  range: 1.0           # mm per sonar range unit
  diff: 0.011
radius_mm: 180
width_mm: 279
length_mm: 330
max_velocity_mm_s: 1000
max_rot_velocity_deg_s: 300
max_range_mm: 5000
sonar_cycle_ms: 40
# index = sonar number: [x_mm, y_mm, heading_deg], x forward, y left
sonars:
  - [70, 100, 90]
  - [125, 75, 41]
  - [144, 30, 15]
  - [144, -30, -15]
  - [120, -75, -41]
  - [70, -100, -90]
  - [-146, -58, -145]
  - [-146, 58, 145]
# the paper used the six front transducers
used_sonars: [0, 1, 2, 3, 4, 5]
