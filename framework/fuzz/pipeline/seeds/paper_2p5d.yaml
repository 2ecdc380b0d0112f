# The paper's 2.5D map (Lin, Chang, Dopfer and Wang, JISE 2012, section 3 and
# 4.2) on the simulated paper room: laser SLAM into a log-odds grid; stereo
# block matching, median squares (a = 8), height filter, projection into the
# laser plane with the depth error model eq. (8) and the 25-75 % beam filter;
# the two grids max-fused. Each map is scored against the simulator's ground
# truth (detection rate, false-obstacle rate, IoU: the paper's Table 1), all
# three over the same cells: those the run discovered (known in the fused map,
# input `mask`). Each JSON's "own_mask" holds the figures over that map's own
# known cells. The SLAM poses are scored against the simulator's true
# trajectory (eval_slam: ATE after rigid alignment, slam_eval.json).
#
#   build/bin/strata sim scenes/paper_room.yaml out/paper_room
#   build/bin/strata run pipelines/paper_2p5d.yaml --out out/paper_2p5d
#
# Ablations: --set depth.type=stereo.sgbm (matcher), --set slam.type=slam.icp.
pipeline: paper-2p5d
version: 1
stages:
  - id: log
    type: driver.dataset
    params: {path: out/paper_room}
  - id: slam
    type: slam.correlative
    in: {scan: log.scan, odom: log.odom}
  - id: laser_map
    type: map.grid2d
    in: {scan: log.scan, pose: slam.pose}
    params: {resolution: 0.05}
  - id: depth
    type: stereo.bm
    in: {stereo: log.stereo}
    # 7 px blocks: a table top's underside is a sliver a few dozen rows high whose disparity
    # changes by 0.44 px per row; 15 px blocks smear it into the edge in front (same for sgbm).
    params: {block_size: 7}
  - id: squares
    type: depth.median_downsample
    in: {depth: depth.depth}
    params: {square: 8}
  - id: height
    type: depth.height_filter
    in: {depth: squares.depth}
  - id: stereo_map
    type: map.stereo_grid2d
    in: {depth: height.depth, scan: log.scan, pose: slam.pose}
    # clear_free: the stereo grid also learns free space, up to the nearest band start of each
    # laser beam's group of points, so that its obstacles are counted against what it saw;
    # l_free -2 (l_min -4): one such free update outweighs two hits of eq. (8)'s band, whose
    # far cells are mostly not the surface; max_depth 6: a table top's far half is in view only
    # from 3-6 m. laser_explains (default): no band in front of a surface the laser measured.
    params: {resolution: 0.05, disparity_sigma: 0.5, bound_sigmas: 2, beam_quantiles: [0.25, 0.75],
             clear_free: true, l_free: -2.0, l_min: -4.0, max_depth: 6.0}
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
    params: {path: slam.tum}
  - id: eval_fused
    type: eval.detection
    in: {map: fused.map}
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
