# Ablation of pipelines/paper_2p5d.yaml: the stereo grid alone (paper Table 1,
# "stereo"). The laser still gives the poses and the per-beam filter. The grid is
# scored as paper_2p5d.yaml scores it: over the cells the run discovered, those
# the laser grid or the stereo grid knows (`discovered`, the two max-fused, is
# only the eval's mask); the JSON's own_mask holds the figures over the stereo
# grid's own known cells.
#   build/bin/strata run pipelines/stereo_only.yaml --out out/stereo_only
#   BM vs SGBM: --set depth.type=stereo.sgbm
pipeline: stereo-only
version: 1
stages:
  - id: log
    type: driver.dataset
    params: {path: out/paper_room}
  - id: slam
    type: slam.correlative
    in: {scan: log.scan, odom: log.odom}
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
  - id: laser_map
    type: map.grid2d
    in: {scan: log.scan, pose: slam.pose}
    params: {resolution: 0.05}
  - id: discovered
    type: map.max_fuse
    in: {a: laser_map.map, b: stereo_map.map}
  - id: save
    type: io.map_writer
    in: {map: stereo_map.map}
    params: {path: stereo_map}
  - id: eval
    type: eval.detection
    in: {map: stereo_map.map, mask: discovered.map}
    params: {ground_truth: out/paper_room/ground_truth.yaml, path: stereo_eval.json, label: stereo}
