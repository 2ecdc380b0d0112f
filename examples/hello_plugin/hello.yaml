# Runs the out-of-tree stage hello.pose_offset between two stages of Strata's
# own plugins. From the repository root, with the example built:
#   STRATA_PLUGIN_PATH=<example build>/plugins strata run examples/hello_plugin/hello.yaml --out out
pipeline: hello
version: 1
stages:
  - id: log
    type: driver.carmen
    params: {path: ../shared/data/mit-csail/mit-csail.clf, odom_from_laser: true}
  - id: shift
    type: hello.pose_offset
    in: {odom: log.odom}
    params: {dx: 100.0, dy: -50.0}
  - id: save
    type: io.trajectory_writer
    in: {odom: shift.odom}
    params: {path: hello_trajectory.tum}
