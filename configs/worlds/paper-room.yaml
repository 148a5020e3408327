# The room of the paper's experiment (sections 4-5): straight walls and two open doors.
# World frame, metres: the room's interior is x 0..6, y 0..4.5. The robot's start pose
# is in the drive file (configs/drives/uturn.yaml); logs are in the robot's start frame.
#
# Pairing: `drive:` names this world's default drive (relative to this file). Named
# materials beyond the simulator's own (sonargrid_cli.formats.world.MATERIALS: paint,
# brick, block, metal, glass, wood, curtain) may be defined under `materials:`; the
# four below repeat the simulator's values.
name: paper-room
drive: ../drives/uturn.yaml
materials:
  paint:    {reflectivity: 1.0, roughness_mm: 0.2}                    # smooth painted plaster
  brick:    {reflectivity: 1.0, roughness_mm: 3.0, diffuse_db: -20}   # bare brick: rough
  block:    {reflectivity: 1.0, roughness_mm: 1.5, diffuse_db: -15}   # painted concrete block
  metal:    {reflectivity: 1.0, roughness_mm: 0.05}                   # steel cabinet
walls:
  # the room
  - {from: [0.0, 0.0], to: [6.0, 0.0], material: brick}        # south wall, bare brick
  - {from: [0.0, 0.0], to: [0.0, 4.5], material: paint}        # west wall
  - {from: [0.0, 4.5], to: [1.5, 4.5], material: paint}        # north wall, west of door 1
  - {from: [2.4, 4.5], to: [6.0, 4.5], material: paint}        # north wall, east of door 1
  - {from: [6.0, 0.0], to: [6.0, 1.6], material: paint}        # east wall, south of door 2
  - {from: [6.0, 2.5], to: [6.0, 4.5], material: paint}        # east wall, north of door 2
  # beyond door 2 (east): the far wall of a corridor, open at both ends
  - {from: [7.4, -0.5], to: [7.4, 5.0], material: block}
  # beyond door 1 (north): a steel cabinet in the next room, and that room's far wall
  - {points: [[1.3, 5.2], [2.5, 5.2], [2.5, 5.8], [1.3, 5.8], [1.3, 5.2]], material: metal}
  - {from: [-0.2, 6.8], to: [4.0, 6.8], material: paint}
