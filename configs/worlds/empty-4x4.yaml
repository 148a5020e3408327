# Validation world (sonar-physics.md section 5, test 6): an empty, smooth 4 m x 4 m room.
name: empty-4x4
walls:
  - {points: [[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]], material: {roughness_mm: 0.2}}
