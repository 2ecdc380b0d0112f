# Laser SLAM on the simulated paper room (paper section 2.1-2.2): scan matching
# against a local map, seeded by odometry, loop closure behind it (slam.pose_graph), into a
# log-odds occupancy grid drawn from the final poses.
# The final trajectory and the front end's are scored against the simulator's true one (ATE
# after rigid alignment) by eval.trajectory at the end of the run (slam_eval.json,
# frontend_eval.json, `--metrics FILE`: eval_slam.ate_rmse ...), as the CLI scores the files.
# Render the room first, then map it:
#
#   build/bin/strata sim scenes/paper_room.yaml out/paper_room
#   build/bin/strata run pipelines/laser_slam.yaml --out out/laser_slam
#   build/bin/strata eval traj out/laser_slam/slam.tum out/paper_room/trajectory.txt
#
# Another dataset: --set log.path=DIR --set eval_slam.ground_truth=DIR/trajectory.txt (and
# eval_frontend's).
# Ablation: --set slam.type=slam.icp swaps the matcher.
pipeline: laser-slam
version: 1
stages:
  - id: log
    type: driver.dataset
    params: {path: out/paper_room, stereo: false}
  - id: slam
    type: slam.correlative
    in: {scan: log.scan, odom: log.odom}
  - id: graph
    type: slam.pose_graph
    in: {scan: log.scan, pose: slam.pose}
    params: {constraints: constraints.txt}
  - id: laser_map
    type: map.grid2d
    in: {scan: log.scan, pose: graph.pose, trajectory: graph.trajectory}
    params: {resolution: 0.05}
  - id: save_map
    type: io.map_writer
    in: {map: laser_map.map}
    params: {path: laser_map}
  - id: save_slam
    type: io.trajectory_writer
    in: {trajectory: graph.trajectory}
    params: {path: slam.tum}
  - id: save_frontend
    type: io.trajectory_writer
    in: {pose: slam.pose}
    params: {path: frontend.tum}
  - id: save_odometry
    type: io.trajectory_writer
    in: {odom: log.odom}
    params: {path: odometry.tum}
  - id: eval_slam
    type: eval.trajectory
    in: {trajectory: graph.trajectory}
    params: {ground_truth: out/paper_room/trajectory.txt, path: slam_eval.json, label: slam}
  - id: eval_frontend
    type: eval.trajectory
    in: {pose: slam.pose}
    params: {ground_truth: out/paper_room/trajectory.txt, path: frontend_eval.json,
             label: frontend}
