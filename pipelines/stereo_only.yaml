# Ablation of pipelines/paper_2p5d.yaml: the stereo grid alone (paper Table 1,
# "stereo"). The laser still gives the poses and the per-beam filter.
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
    params: {resolution: 0.05, disparity_sigma: 0.5, bound_sigmas: 2, beam_quantiles: [0.25, 0.75],
             clear_free: true, max_depth: 4.0}
  - id: save
    type: io.map_writer
    in: {map: stereo_map.map}
    params: {path: stereo_map}
  - id: eval
    type: eval.detection
    in: {map: stereo_map.map}
    params: {ground_truth: out/paper_room/ground_truth.yaml, path: stereo_eval.json, label: stereo}
