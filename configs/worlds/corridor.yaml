# A long corridor with doors (world frame, metres): 20 m x 2 m, x 0..20, y 0..2.
# Two doors on the south side open into rooms, one on the north side opens into a
# room with a steel cabinet; two doors are closed (a wooden leaf set 5 cm back in its
# frame, so the jambs still show as edges). The corridor's west end is a plain wall,
# its east end a glazed door. Doors are 1.0 m wide, the robot's disc 0.36 m.
#
# Pairing: `drive:` names this world's default drive (relative to this file); the
# drive's start_pose and waypoints are in this world's frame. Materials are the
# simulator's (sonargrid_cli.formats.world.MATERIALS): paint, brick, block, metal, glass,
# wood, curtain.
name: corridor
drive: ../drives/corridor.yaml
walls:
  # south wall, y = 0 (split where room walls meet it): open door 3.0-4.0 (room S1),
  # closed door 10.5-11.5, open door 16.0-17.0 (room S2)
  - {points: [[0.0, 0.0], [1.5, 0.0], [3.0, 0.0]], material: block}
  - {points: [[4.0, 0.0], [5.5, 0.0], [10.5, 0.0]], material: block}
  - {points: [[10.5, 0.0], [10.5, -0.05], [11.5, -0.05], [11.5, 0.0]], material: wood}   # closed door
  - {points: [[11.5, 0.0], [15.0, 0.0], [16.0, 0.0]], material: block}
  - {points: [[17.0, 0.0], [19.0, 0.0], [20.0, 0.0]], material: block}
  # north wall, y = 2: open door 6.5-7.5 (room N1), closed door 13.0-14.0
  - {points: [[0.0, 2.0], [5.0, 2.0], [6.5, 2.0]], material: paint}
  - {points: [[7.5, 2.0], [9.0, 2.0], [13.0, 2.0]], material: paint}
  - {points: [[13.0, 2.0], [13.0, 2.05], [14.0, 2.05], [14.0, 2.0]], material: wood}     # closed door
  - {from: [14.0, 2.0], to: [20.0, 2.0], material: paint}
  # the ends
  - {from: [0.0, 0.0], to: [0.0, 2.0], material: paint}
  - {from: [20.0, 0.0], to: [20.0, 2.0], material: glass}                                # glazed door
  # room S1 (x 1.5..5.5, y -4..0), brick back wall, a desk against its east wall
  - {points: [[1.5, 0.0], [1.5, -4.0], [5.5, -4.0], [5.5, 0.0]], material: brick}
  - {points: [[4.7, -1.0], [5.5, -1.0], [5.5, -2.6], [4.7, -2.6], [4.7, -1.0]], material: wood}
  # room S2 (x 15..19, y -3.5..0)
  - {points: [[15.0, 0.0], [15.0, -3.5], [19.0, -3.5], [19.0, 0.0]], material: paint}
  # room N1 (x 5..9, y 2..6) with a steel cabinet in its north-east corner
  - {points: [[5.0, 2.0], [5.0, 6.0], [9.0, 6.0], [9.0, 2.0]], material: paint}
  - {points: [[8.4, 6.0], [8.4, 5.4], [9.0, 5.4]], material: metal}
