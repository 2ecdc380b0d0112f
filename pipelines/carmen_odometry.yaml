# Plays a CARMEN benchmark log and writes its wheel odometry as a TUM
# trajectory. The richest pipeline until laser SLAM lands (issue #5): it reads
# a real log end to end through a driver and a writer.
#
#   build/bin/strata run pipelines/carmen_odometry.yaml --out out/carmen
#   build/bin/strata run pipelines/carmen_odometry.yaml --set log.path=my.clf.gz
pipeline: carmen-odometry
version: 1
description: CARMEN log -> odometry trajectory (TUM)
stages:
  - id: log
    type: driver.carmen
    # MIT CSAIL has no ODOM lines: its odometry is the pose inside each FLASER line.
    params: {path: ../shared/data/mit-csail/mit-csail.clf}
  - id: odometry
    type: io.trajectory_writer
    in: {odom: log.odom}
    params: {path: odometry.tum}
