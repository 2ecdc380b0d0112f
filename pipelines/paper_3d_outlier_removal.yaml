# Ablation of pipelines/paper_3d.yaml (issue #11): the median squares' depth (a = 8) as a cloud in
# the laser frame through PCL's statistical outlier removal (8 neighbours, 1 sigma) into
# map.octomap3d's `cloud` input. Compare with paper_3d.yaml (squares alone) and
# paper_3d_cloud_filter.yaml (full-resolution cloud, voxel grid). Eq. (8) needs the pair's focal
# length and baseline there (the paper room's calibration.yaml).
pipeline: paper-3d-outlier-removal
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
    params: {block_size: 7}
  - id: cloud
    type: depth.to_cloud
    in: {depth: squares.depth}
    params: {frame: laser}
  - id: squares
    type: depth.median_downsample
    in: {depth: depth.depth}
    params: {square: 8}
  - id: filter
    type: cloud.outlier_removal
    in: {cloud: cloud.cloud}
    params: {mean_k: 8, stddev_mul: 1.0}
  - id: map3d
    type: map.octomap3d
    in: {cloud: filter.cloud, scan: log.scan, pose: slam.pose}
    params: {resolution: 0.05, disparity_sigma: 0.5, bound_sigmas: 2, beam_quantiles: [0.25, 0.75],
             laser_height: 0.2, cloud_focal: 554.256258422, cloud_baseline: 0.12}
  - id: projected
    type: map.octomap_project
    in: {octree: map3d.octree}
  - id: save_tree
    type: io.octomap_writer
    in: {octree: map3d.octree}
    params: {path: map.bt}
  - id: save_projected
    type: io.map_writer
    in: {map: projected.map, laser: laser_map.map}
    params: {path: projected}
  - id: save_laser
    type: io.map_writer
    in: {map: laser_map.map}
    params: {path: laser_map}
  - id: save_slam
    type: io.trajectory_writer
    in: {pose: slam.pose}
    params: {path: slam.tum}
  - id: eval_projected
    type: eval.detection
    in: {map: projected.map}
    params: {ground_truth: out/paper_room/ground_truth.yaml, path: projected_eval.json, label: projected}
  - id: eval_laser
    type: eval.detection
    in: {map: laser_map.map}
    params: {ground_truth: out/paper_room/ground_truth.yaml, path: laser_eval.json, label: laser}
