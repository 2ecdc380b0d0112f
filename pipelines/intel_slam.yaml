# Laser scan matching on the Intel Research Lab benchmark log (ROS bag): scans matched against
# a local map of recent scans, seeded by wheel odometry, no loop closure. Writes the pose of
# every scan as a TUM trajectory, scored with the relations metric (Kummerle et al. 2009):
#
#   build/bin/strata run pipelines/intel_slam.yaml --out out/intel
#   build/bin/strata eval traj out/intel/intel_slam.tum ../shared/data/intel/intel.relations
#
# Ablation: --set slam.type=slam.icp swaps the matcher.
pipeline: intel-slam
version: 1
description: Intel bag -> slam.correlative -> TUM trajectory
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
