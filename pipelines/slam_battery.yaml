# The SLAM robustness battery's base pipeline (sweeps/slam_battery.yaml, issue #24): a log,
# perturbed by perturb.laser_odom (every param at its default passes the log through unchanged),
# into a front end with loop closure behind it, scored against the unperturbed log's ground
# truth. By default the Intel Research Lab bag:
#
#   build/bin/strata run pipelines/slam_battery.yaml --out out/battery \
#     --set perturb.keep_every_scan=4
#
# Another log: --set log.path=FILE (and log.type=driver.carmen for a CARMEN log), the evals'
# ground_truth to its relations (or a simulated room's trajectory.txt, scored by the ATE).
pipeline: slam-battery
version: 1
description: log -> perturb.laser_odom -> front end -> slam.pose_graph -> relations / ATE
stages:
  - id: log
    type: driver.rosbag
    params: {path: ../shared/data/intel/intel.bag}
  - id: perturb
    type: perturb.laser_odom
    in: {scan: log.scan, odom: log.odom}
  - id: slam
    type: slam.correlative
    in: {scan: perturb.scan, odom: perturb.odom}
  - id: graph
    type: slam.pose_graph
    in: {scan: perturb.scan, pose: slam.pose}
  - id: trajectory
    type: io.trajectory_writer
    in: {trajectory: graph.trajectory}
    params: {path: slam.tum}
  - id: eval_slam
    type: eval.trajectory
    in: {trajectory: graph.trajectory}
    params: {ground_truth: ../shared/data/intel/intel.relations, path: slam_eval.json, label: slam}
  - id: eval_frontend
    type: eval.trajectory
    in: {pose: slam.pose}
    params: {ground_truth: ../shared/data/intel/intel.relations, path: frontend_eval.json,
             label: frontend}
