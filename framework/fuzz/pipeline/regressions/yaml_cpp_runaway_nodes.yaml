# The paper's 2.5D map (Lin, Chang, Dopfer and Wang, JISE 2012, section 3 and
# 4.2) on the simulated paper room: laser SLAM into a log-odds grid; stereo
# block matching, median squares (a = 8), height filter, projection into the
# laser plane with the depth error model eq. (8) and the 25-75 % beam filter;
# the two grids max-fused. Each map is scored against the simulator's groun true, l_free: -2.0, l_min: -4.0, max_depth: 6.0}
  - id: fused
    type: map.max_fuse
    in: {a: laser_map.map, b: stereo_map.map}
  - id: save_fused
    type: io.map_writer
    in: {map: fused.map, laser: laser_map.map}
    params: {path: fused}
  - id: save_laser
    type: io.map_writer
    in: {map: laser_map.map}
    params: {path: laser_map}
  - id: save_stereo
    type: io.map_writer
    in: {map: stereo_map.map}
    params: {path: stereo_map}
  - id: save_slam
    type: io.trajectory_writer
    in: {pose: slam.pose}
    psed.map, laser: laser_map.map}
    params: {path: fused}
  - id: save_laser
    type: io.map_writer
    in: {map: laser_map.map}
    params: {path: laser_map}
  - id: save_stereo
    type: io.map_writer
    in: {map: stereo_map.map}
    params: {path: stereo_map}
  - id: save_slam
    type: io.trajectory_writer
    in: {pose: slam.pose}
    params: {path: slam.tum}
  - id: eval_fused
    type: eval.detection
,    in: {map: fused.map}
    params: {ground_truth: out/paper_room/ground_truth.yaml, path: fused_eval.json, label: fused}
  - id: eval_laser
    type: eval.detection
    in: {map: laser_map.map, mask: fused.map}
    params: {ground_truth: out/paper_room/ground_truth.yaml, path: laser_eval.json, label: laser}
  - id: eval_stereo
    type: eval.detection
    in: {map: stereo_map.map, mask: fused.map}
    params: {ground_truth: out/paper_room/ground_truth.yaml, path: stereo_eval.json, label: stereo}
  - id: eval_slam
    type: eval.trajectory
    in: {pose: slam.pose}
    params: {ground_truth: out/paper_room/trajectory.txt, path: slam_eval.json, label: slam}
