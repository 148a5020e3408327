# The study of configs/study.yaml (the same five worlds, drives, seeds and sweep) with the
# building materials replaced by the wall material fitted to a real Pioneer 3-DX's sonar
# (docs/real-logs/: the public RosAria bag short_corredor_fast_250822.bag against
# configs/worlds/corridor-real.yaml, fitted by docs/real-logs/fit_corridor_real.py).
#
# What the bag shows: a real sonar at 30-50 deg to a wall almost always hears it (no-echo
# 0.01-0.05), which the simulator does only with diffuse scattering (S_d) on the wall.
# The worlds name their materials, so the replacement is the study-level `materials:`
# below (it replaces the materials of these names in every world): paint, block and brick
# (plaster, concrete block, brick: the walls a corridor like the bag's is made of; the bag
# cannot tell them apart) get the fitted real-wall. wood, metal, glass and curtain keep
# their own: the fit kept the corridor's doors wood, and the bag does not show the
# others. Run it (about 11 minutes on two cores, like the plain study):
#
#   sonargrid study configs/study-calibrated.yaml --out runs/study-calibrated
name: study-calibrated
worlds:
  - {world: worlds/paper-room.yaml, drive: drives/uturn.yaml}
  - {world: worlds/corridor.yaml, drive: drives/corridor.yaml}
  - {world: worlds/office.yaml, drive: drives/office.yaml}
  - {world: worlds/lab.yaml, drive: drives/lab.yaml}
  - {world: worlds/hall.yaml, drive: drives/hall.yaml}
seeds: [1, 2, 3]
sweep: paper.yaml
materials:   # real-wall of configs/worlds/corridor-real.yaml, the fit
  paint: {reflectivity: 1.0, roughness_mm: 0.2, diffuse_db: -10.0, edge_db: -15.0}
  block: {reflectivity: 1.0, roughness_mm: 0.2, diffuse_db: -10.0, edge_db: -15.0}
  brick: {reflectivity: 1.0, roughness_mm: 0.2, diffuse_db: -10.0, edge_db: -15.0}
