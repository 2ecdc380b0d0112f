# The paper's ablation (Lin, Chang, Dopfer and Wang, JISE 2012, section 4.2, Table 1) on the
# simulated paper room at three seeds: which map, which stereo matcher, the median square of
# the depth filter, and the depth error model's band (eq. (8)). 36 points x 3 seeds = 108 runs
# of pipelines/paper_2p5d.yaml, each scored against the room's ground truth.
#
#   build/bin/strata sweep sweeps/paper_ablation.yaml --out out/ablation -j 2
#
# The headline figures are eval_fused's: the map the run ends with, scored over the cells that
# run discovered. The `map` axis chooses what goes into that map: both grids max-fused (the
# paper's method), or one grid alone (map.max_fuse of a grid with itself is that grid).
sweep: paper-ablation
version: 1
pipeline: pipelines/paper_2p5d.yaml
datasets:
  - name: paper_room
    scene: scenes/paper_room.yaml
    seeds: [1, 2, 3]
    set:
      - log.path={data}
      - eval_fused.ground_truth={data}/ground_truth.yaml
      - eval_laser.ground_truth={data}/ground_truth.yaml
      - eval_stereo.ground_truth={data}/ground_truth.yaml
      - eval_slam.ground_truth={data}/trajectory.txt
axes:
  - name: map
    variants:
      - name: fused
      - name: laser
        set: [fused.in.b=laser_map.map]
      - name: stereo
        set: [fused.in.a=stereo_map.map]
  - name: matcher
    variants:
      - name: bm
      - name: sgbm
        set: [depth.type=stereo.sgbm]
  - name: square
    description: the side of the depth filter's median squares, pixels (paper a = 8)
    variants:
      - name: "8"
      - name: "4"
        set: [squares.square=4]
      - name: "16"
        set: [squares.square=16]
  - name: band
    description: "eq8: cells within bound_sigmas x sigma' of a point take the hit (the paper's depth error model); off: only the point's own cell"
    variants:
      - name: eq8
      - name: "off"
        set: [stereo_map.bound_sigmas=1.0e-6]
