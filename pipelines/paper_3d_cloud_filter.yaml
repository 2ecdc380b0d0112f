# Ablation of pipelines/paper_3d.yaml (issue #11): the depth image's noise filter swapped, one
# file per variant, the rest unchanged: median squares (paper_3d.yaml itself:
# depth.median_downsample, a = 8) or, here, depth.to_cloud on the full-resolution depth and
# cloud.voxel_grid with 5 cm leaves; paper_3d_outlier_removal.yaml is the third variant.
# The cloud reaches map.octomap3d's `cloud` input in the laser frame; eq. (8) needs the pair's focal
# length and baseline there (the paper room's calibration.yaml).
pipeline: paper-3d-voxel-grid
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
    in: {depth: depth.depth}
    params: {frame: laser}
  - id: filter
    type: cloud.voxel_grid
    in: {cloud: cloud.cloud}
    params: {leaf_size: 0.05}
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
