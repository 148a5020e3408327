# A cluttered lab (world frame, metres): 7 m x 5 m, x 0..7, y 0..5.
# A rough wall (the south wall: bare brick with 30 cm pilasters every 1.4 m), a long
# bench along the north wall, an island bench in the middle, a fume cupboard on the
# west wall with two pipes beside it, and many small objects on the floor: boxes, a
# waste bin, a gas cylinder, two stools (4 cm posts) and a tripod (3 cm legs).
# The door is in the east wall.
#
# Pairing: `drive:` names this world's default drive (relative to this file); the
# drive's start_pose and waypoints are in this world's frame. Materials are the
# simulator's (sonargrid_cli.formats.world.MATERIALS): paint, brick, block, metal, glass,
# wood, curtain.
name: lab
drive: ../drives/lab.yaml
walls:
  # the rough south wall
  - {points: [[0, 0], [1.2, 0], [1.2, 0.1], [1.5, 0.1], [1.5, 0], [2.6, 0], [2.6, 0.1], [2.9, 0.1],
              [2.9, 0], [4, 0], [4, 0.1], [4.3, 0.1], [4.3, 0], [5.4, 0], [5.4, 0.1], [5.7, 0.1],
              [5.7, 0], [7, 0]], material: brick}
  # east wall with the door (y 0.5..1.4), north wall, west wall (split where things stand)
  - {from: [7, 0], to: [7, 0.5], material: block}
  - {points: [[7, 1.4], [7, 5], [6.5, 5]], material: block}
  - {points: [[6.5, 5], [0.5, 5]], material: block}
  - {points: [[0.5, 5], [0, 5], [0, 4.05]], material: block}
  - {from: [0, 4.05], to: [0, 3.95], material: block}
  - {from: [0, 3.95], to: [0, 3.55], material: block}
  - {from: [0, 3.55], to: [0, 3.45], material: block}
  - {from: [0, 3.45], to: [0, 3.0], material: block}
  - {from: [0, 3.0], to: [0, 1.5], material: block}
  - {from: [0, 1.5], to: [0, 0], material: block}
  # benches, fume cupboard, pipes
  - {points: [[0.5, 5], [0.5, 4.3], [6.5, 4.3], [6.5, 5]], material: wood}
  - {points: [[2.2, 2.2], [4.8, 2.2], [4.8, 2.8], [2.2, 2.8], [2.2, 2.2]], material: wood}
  - {points: [[0, 1.5], [0.8, 1.5], [0.8, 3.0], [0, 3.0]], material: metal}
  - {points: [[0, 3.45], [0.1, 3.45], [0.1, 3.55], [0, 3.55]], material: metal}
  - {points: [[0, 3.95], [0.1, 3.95], [0.1, 4.05], [0, 4.05]], material: metal}
  # small objects on the floor
  - {points: [[2.35, 0.35], [2.65, 0.35], [2.65, 0.65], [2.35, 0.65], [2.35, 0.35]], material: metal}
  - {points: [[4, 0.25], [4.4, 0.25], [4.4, 0.55], [4, 0.55], [4, 0.25]], material: wood}
  - {points: [[5.939, 0.657], [5.857, 0.739], [5.743, 0.739], [5.661, 0.657], [5.661, 0.543],
              [5.743, 0.461], [5.857, 0.461], [5.939, 0.543], [5.939, 0.657]], material: paint}   # bin
  - {points: [[6.711, 3.046], [6.646, 3.111], [6.554, 3.111], [6.489, 3.046], [6.489, 2.954],
              [6.554, 2.889], [6.646, 2.889], [6.711, 2.954], [6.711, 3.046]], material: metal}   # cylinder
  - {points: [[6.38, 2.18], [6.42, 2.18], [6.42, 2.22], [6.38, 2.22], [6.38, 2.18]], material: metal}    # stool
  - {points: [[2.98, 3.98], [3.02, 3.98], [3.02, 4.02], [2.98, 4.02], [2.98, 3.98]], material: metal}    # stool
  - {points: [[1.835, 2.485], [1.865, 2.485], [1.865, 2.515], [1.835, 2.515], [1.835, 2.485]], material: metal}  # tripod
  - {points: [[2.035, 2.335], [2.065, 2.335], [2.065, 2.365], [2.035, 2.365], [2.035, 2.335]], material: metal}
  - {points: [[2.035, 2.635], [2.065, 2.635], [2.065, 2.665], [2.035, 2.665], [2.035, 2.635]], material: metal}
