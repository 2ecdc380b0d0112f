# Laser SLAM on a ROS bag, by default the Intel Research Lab benchmark log: scans matched against
# a local map of recent scans, seeded by wheel odometry, with loop closure behind it
# (slam.pose_graph). Point it at any bag with --set log.path=FILE (and log.scan_topic /
# log.odom_topic if the bag names them otherwise). Writes the pose of every scan as a TUM
# trajectory, scored with the relations metric (Kummerle et al. 2009):
#
#   build/bin/strata run pipelines/intel_slam.yaml --out out/intel
#   build/bin/strata eval traj out/intel/intel_slam.tum ../shared/data/intel/intel.relations
#
# Ablation: --set slam.type=slam.icp swaps the front end; frontend.tum is the front end alone.
pipeline: intel-slam
version: 1
description: ROS bag -> slam.correlative -> slam.pose_graph -> TUM trajectory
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
  - id: trajectory
    type: io.trajectory_writer
    in: {trajectory: graph.trajectory}
    params: {path: intel_slam.tum}
  - id: frontend_trajectory
    type: io.trajectory_writer
    in: {pose: slam.pose}
    params: {path: frontend.tum}
