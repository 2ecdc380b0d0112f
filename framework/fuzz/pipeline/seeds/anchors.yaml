pipeline: anchors
version: 1
x-defaults: &defaults {iterations: 7, mode: exact}
stages:
  - id: log
    type: f.source
  - id: a
    type: f.matcher
    in: {scan: log.scan}
    params: *defaults
  - id: b
    type: f.matcher
    in: {scan: log.scan, odom: log.odom}
    params: {<<: *defaults, iterations: 3}
  - id: out
    type: f.sink
    in: {pose: b.pose}
