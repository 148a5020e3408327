# The peers in every world: configs/peers.yaml (every sensor model under every fusion rule,
# each model's grid around its authors' defaults) in the study's five simulated worlds, three
# seeds each (two runs per seed: logs a and b). Each world's own drive.
# `sonargrid study configs/study-peers.yaml` simulates, sweeps and judges every case as
# configs/study.yaml does, and, because the sweep has several model x fusion runs, compares
# the combinations across the cases (peers.md, peers.csv, peers_cases.csv). Paths are
# relative to this file.
name: study-peers
worlds:
  - {world: worlds/paper-room.yaml, drive: drives/uturn.yaml}
  - {world: worlds/corridor.yaml, drive: drives/corridor.yaml}
  - {world: worlds/office.yaml, drive: drives/office.yaml}
  - {world: worlds/lab.yaml, drive: drives/lab.yaml}
  - {world: worlds/hall.yaml, drive: drives/hall.yaml}
seeds: [1, 2, 3]
sweep: peers.yaml
