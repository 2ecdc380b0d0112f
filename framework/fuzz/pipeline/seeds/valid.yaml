pipeline: demo
version: 1
stages:
  - id: log
    type: f.source
    params: {path: data/run1, rate: 20}
  - id: slam
    type: f.matcher
    in: {scan: log.scan, odom: log.odom}
    params:
      iterations: 5
      quantiles: [0.1, 0.9]
      filter: {min: 0.2, max: 8.0}
  - id: save
    type: f.sink
    in: {pose: slam.pose, scan: log.scan}
    params: {path: out/slam.tum}
