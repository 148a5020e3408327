# A large hall (world frame, metres): 24 m x 16 m, x 0..24, y 0..16, where most of the
# room is beyond the sonar's 5 m: from the middle no wall is in range, only pillars.
# Two rows of 0.4 m concrete pillars, a stage (its wooden front at x = 21) along the
# east end, a glazed north facade, a brick west wall, and two 2 m double doors in the
# south wall opening into a lobby (its far wall 3 m beyond).
#
# Pairing: `drive:` names this world's default drive (relative to this file); the
# drive's start_pose and waypoints are in this world's frame. Materials are the
# simulator's (sonargrid_cli.formats.world.MATERIALS): paint, brick, block, metal, glass,
# wood, curtain.
name: hall
drive: ../drives/hall.yaml
walls:
  # south wall with double doors at x 5..7 and 17..19
  - {points: [[5, 0], [3, 0], [0, 0], [0, 16], [4, 16]], material: brick}
  - {from: [4, 16], to: [20, 16], material: glass}
  - {points: [[20, 16], [24, 16], [24, 12], [24, 4], [24, 0], [21, 0], [19, 0]], material: block}
  - {from: [7, 0], to: [17, 0], material: block}
  # the lobby beyond the doors
  - {points: [[3, 0], [3, -3], [21, -3], [21, 0]], material: paint}
  # the stage: front, and its steps at the north end
  - {points: [[24, 4], [21, 4], [21, 11], [21.4, 11], [21.4, 11.4], [21.8, 11.4], [21.8, 12], [24, 12]],
     material: wood}
  - {points: [[5.8, 5.3], [6.2, 5.3], [6.2, 5.7], [5.8, 5.7], [5.8, 5.3]], material: block}   # pillar (6, 5.5)
  - {points: [[11.8, 5.3], [12.2, 5.3], [12.2, 5.7], [11.8, 5.7], [11.8, 5.3]], material: block}   # pillar (12, 5.5)
  - {points: [[17.8, 5.3], [18.2, 5.3], [18.2, 5.7], [17.8, 5.7], [17.8, 5.3]], material: block}   # pillar (18, 5.5)
  - {points: [[5.8, 10.3], [6.2, 10.3], [6.2, 10.7], [5.8, 10.7], [5.8, 10.3]], material: block}   # pillar (6, 10.5)
  - {points: [[11.8, 10.3], [12.2, 10.3], [12.2, 10.7], [11.8, 10.7], [11.8, 10.3]], material: block}   # pillar (12, 10.5)
  - {points: [[17.8, 10.3], [18.2, 10.3], [18.2, 10.7], [17.8, 10.7], [17.8, 10.3]], material: block}   # pillar (18, 10.5)
