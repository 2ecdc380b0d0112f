# Laser SLAM on a CARMEN log, by default the MIT CSAIL benchmark: scans matched against a local
# map of recent scans, seeded by odometry, with loop closure behind it (slam.pose_graph). Point
# it at any CARMEN log with --set log.path=FILE: the driver reads which laser stream the log has
# (laser: auto) and where its odometry is (odom_from_laser's default, auto: MIT CSAIL has no ODOM
# lines, its odometry is the pose inside each FLASER line). Scored with the relations metric by
# eval.trajectory at the end of the run (the log line, slam_eval.json, and `--metrics FILE`:
# eval_slam.trans_mean ...), as the CLI scores the file:
#
#   build/bin/strata run pipelines/mit_csail_slam.yaml --out out/mit_csail
#   build/bin/strata eval traj out/mit_csail/mit_csail_slam.tum ../shared/data/mit-csail/mit-csail.relations
#
# Ablation: --set slam.type=slam.icp swaps the front end; frontend.tum (frontend_eval.json) is the
# front end alone. Another log: --set eval_slam.ground_truth=FILE (and eval_frontend's), or
# leave them out of the pipeline.
pipeline: mit-csail-slam
version: 1
description: CARMEN log -> slam.correlative -> slam.pose_graph -> TUM trajectory and map
stages:
  - id: log
    type: driver.carmen
    params: {path: ../shared/data/mit-csail/mit-csail.clf, laser: auto}
  - id: slam
    type: slam.correlative
    in: {scan: log.scan, odom: log.odom}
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
    params: {path: mit_csail_slam.tum}
  - id: frontend_trajectory
    type: io.trajectory_writer
    in: {pose: slam.pose}
    params: {path: frontend.tum}
  - id: eval_slam
    type: eval.trajectory
    in: {trajectory: graph.trajectory}
    params: {ground_truth: ../shared/data/mit-csail/mit-csail.relations, path: slam_eval.json,
             label: slam}
  - id: eval_frontend
    type: eval.trajectory
    in: {pose: slam.pose}
    params: {ground_truth: ../shared/data/mit-csail/mit-csail.relations, path: frontend_eval.json,
             label: frontend}
