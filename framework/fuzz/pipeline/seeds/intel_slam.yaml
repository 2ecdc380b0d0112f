# Laser SLAM on a ROS bag, by default the Intel Research Lab benchmark log: scans matched against
# a local map of recent scans, seeded by wheel odometry, with loop closure behind it
# (slam.pose_graph). Point it at any bag with --set log.path=FILE (and log.scan_topic /
# log.odom_topic if the bag names them otherwise). Writes the pose of every scan as a TUM
# trajectory, scored with the relations metric (Kummerle et al. 2009) by eval.trajectory at the
# end of the run (the log line, slam_eval.json, and `--metrics FILE`: eval_slam.trans_mean ...),
# as the CLI scores the file:
#
#   build/bin/strata run pipelines/intel_slam.yaml --out out/intel
#   build/bin/strata eval traj out/intel/intel_slam.tum ../shared/data/intel/intel.relations
#
# Ablation: --set slam.type=slam.icp swaps the front end; frontend.tum (frontend_eval.json) is the
# front end alone. Another bag: --set eval_slam.ground_truth=FILE (and eval_frontend's), or
# leave them out of the pipeline.
pipeline: intel-slam
version: 1
description: ROS bag -> slam.correlative -> slam.pose_graph -> TUM trajectory and map
stages:
  - id: log
    type: driver.rosbag
    params: {path: ../shared/data/intel/intel.bag}
  - id: slam
    type: slam.correlative
    in: {scan: log.scan, odom: log.odom}
    # The bag's scan and odometry stamps both jitter (631 and 602 go backwards) while its order
    # is the true one: odom_lookup's default, auto, reads that from the log and switches to the
    # arrival lookup (each scan takes the odometry message received just before it).
  - id: graph
    type: slam.pose_graph
    in: {scan: log.scan, pose: slam.pose}
    params: {constraints: constraints.txt}
  # The map, drawn once at the end from the optimised trajectory (map.grid2d redraws every scan
  # at its final pose when the trajectory input is wired).
  - id: laser_map
    type: map.grid2d
    in: {scan: log.scan, pose: graph.pose, trajectory: graph.trajectory}
    params: {resolution: 0.05}
  - id: save_map
    type: io.map_writer
    in: {map: laser_map.map}
    params: {path: map}
  - id: trajectory
    type: io.trajectory_writer
    in: {trajectory: graph.trajectory}
    params: {path: intel_slam.tum}
  - id: frontend_trajectory
    type: io.trajectory_writer
    in: {pose: slam.pose}
    params: {path: frontend.tum}
  - id: eval_slam
    type: eval.trajectory
    in: {trajectory: graph.trajectory}
    params: {ground_truth: ../shared/data/intel/intel.relations, path: slam_eval.json, label: slam}
  - id: eval_frontend
    type: eval.trajectory
    in: {pose: slam.pose}
    params: {ground_truth: ../shared/data/intel/intel.relations, path: frontend_eval.json,
             label: frontend}
