pipeline: broken
version: 1
stages:
  - id: log
    type: f.sorce
    params: {rate: -1}
  - id: slam
    type: f.matcher
    in: {scan: log.scan, odom: slam.pose}
    params: {iterations: 0, unknown: 1}
  - id: slam
    type: f.sink
    in: {pose: nowhere.pose}
