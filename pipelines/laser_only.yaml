# Ablation of pipelines/paper_2p5d.yaml: the laser grid alone (paper Table 1,
# "laser"). The table tops, above the 20 cm laser plane, are missed. Without a
# camera the run discovers only what the laser grid knows, so it is scored over
# its own known cells (paper_2p5d.yaml's Table 1 row, over the cells laser and
# stereo discovered together, is lower: 20.4 against 24.9 %).
#   build/bin/strata run pipelines/laser_only.yaml --out out/laser_only
pipeline: laser-only
version: 1
stages:
  - id: log
    type: driver.dataset
    params: {path: out/paper_room, stereo: false}
  - id: slam
    type: slam.correlative
    in: {scan: log.scan, odom: log.odom}
  - id: laser_map
    type: map.grid2d
    in: {scan: log.scan, pose: slam.pose}
    params: {resolution: 0.05}
  - id: save
    type: io.map_writer
    in: {map: laser_map.map}
    params: {path: laser_map}
  - id: eval
    type: eval.detection
    in: {map: laser_map.map}
    params: {ground_truth: out/paper_room/ground_truth.yaml, path: laser_eval.json, label: laser}
