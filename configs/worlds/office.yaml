# An office with furniture (world frame, metres): 8 m x 6 m, x 0..8, y 0..6.
# Three desks (1.6 m x 0.8 m, wood), a chair at each (the chair's column as a 6 cm
# steel post: what a sonar 20 cm above the floor sees of it), a round meeting table
# (1 m, an octagon), a steel filing cabinet against the east wall, a window wall with
# a curtain on the north side and the door on the west side.
#
# Pairing: `drive:` names this world's default drive (relative to this file); the
# drive's start_pose and waypoints are in this world's frame. Materials are the
# simulator's (sonargrid_cli.formats.world.MATERIALS): paint, brick, block, metal, glass,
# wood, curtain.
name: office
drive: ../drives/office.yaml
walls:
  # the room: door 0.9 m wide in the west wall at y 4.2..5.1
  - {points: [[0.0, 4.2], [0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [5.0, 6.0]], material: paint}
  - {from: [5.0, 6.0], to: [2.0, 6.0], material: glass}          # window
  - {points: [[2.0, 6.0], [0.0, 6.0], [0.0, 5.1]], material: paint}
  - {from: [5.1, 5.95], to: [7.8, 5.95], material: curtain}       # curtain drawn over the east part
  # desks against the north wall, and one by the south wall
  - {points: [[1.0, 4.6], [2.6, 4.6], [2.6, 5.4], [1.0, 5.4], [1.0, 4.6]], material: wood}
  - {points: [[4.0, 4.6], [5.6, 4.6], [5.6, 5.4], [4.0, 5.4], [4.0, 4.6]], material: wood}
  - {points: [[5.5, 0.6], [7.1, 0.6], [7.1, 1.4], [5.5, 1.4], [5.5, 0.6]], material: wood}
  # chairs: 6 cm posts
  - {points: [[1.77, 4.07], [1.83, 4.07], [1.83, 4.13], [1.77, 4.13], [1.77, 4.07]], material: metal}
  - {points: [[4.77, 4.07], [4.83, 4.07], [4.83, 4.13], [4.77, 4.13], [4.77, 4.07]], material: metal}
  - {points: [[6.27, 1.87], [6.33, 1.87], [6.33, 1.93], [6.27, 1.93], [6.27, 1.87]], material: metal}
  # round meeting table, 1 m across
  - {points: [[3.462, 2.391], [3.191, 2.662], [2.809, 2.662], [2.538, 2.391], [2.538, 2.009],
              [2.809, 1.738], [3.191, 1.738], [3.462, 2.009], [3.462, 2.391]], material: wood}
  # filing cabinet, 0.5 m x 1.2 m, against the east wall
  - {points: [[8.0, 2.5], [7.5, 2.5], [7.5, 3.7], [8.0, 3.7]], material: metal}
