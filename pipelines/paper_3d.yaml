# The paper's proposed extension from 2.5D to 3D (Lin, Chang, Dopfer and Wang, JISE 2012,
# section 5) on the simulated paper room: paper_2p5d.yaml with an OctoMap backend in place of the
# 2D stereo grid and its fusion. Laser scans and stereo depth go into one octree (map.octomap3d:
# the stereo grid's sensor model, eq. (8)'s band and the 25-75 % beam filter, in 3D); the tree is
# projected over the robot's height band (map.octomap_project: a column is free only where the
# band was seen free) and scored like Table 1, over every cell the map knows; the SLAM poses
# against the simulator's true trajectory (eval_slam: ATE after rigid alignment).
#
#   build/bin/strata sim scenes/paper_room.yaml out/paper_room
#   build/bin/strata run pipelines/paper_3d.yaml --out out/paper_3d
#   build/bin/strata eval voxels out/paper_3d/map.bt out/paper_room/ground_truth.bt
#
# The depth reaches the octree before depth.height_filter: the floor's and the upper walls'
# points carve the free space of the band in 3D (the projection's band does the height
# filter's job). Ablation: --set map3d.stereo_band=endpoint (plain OctoMap).
pipeline: paper-3d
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
  - id: squares
    type: depth.median_downsample
    in: {depth: depth.depth}
    params: {square: 8}
  - id: map3d
    type: map.octomap3d
    in: {depth: squares.depth, scan: log.scan, pose: slam.pose}
    # No max_depth: in 3D a far point still proves the space in front of its band free (a point
    # noisier than max_hit_sigma adds no occupancy), and the room's middle is seen only from afar.
    params: {resolution: 0.05, disparity_sigma: 0.5, bound_sigmas: 2, beam_quantiles: [0.25, 0.75]}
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
  - id: eval_slam
    type: eval.trajectory
    in: {pose: slam.pose}
    params: {ground_truth: out/paper_room/trajectory.txt, path: slam_eval.json, label: slam}
