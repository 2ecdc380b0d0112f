# The paper's ablation (Lin, Chang, Dopfer and Wang, JISE 2012, section 4.2, Table 1) on the
# simulated paper room at three seeds: which map, which stereo matcher, the median square of
# the depth filter, and the depth error model's band (eq. (8)). 36 points x 3 seeds = 108 runs
# of pipelin# The paper's ablation (Lin, Chang, Dopfer and Wang- JISE 2012, section 4.2, Table 1) on the
# simulated paper room at threee depth filter, and the depth error model's band (eq. (8)). 36 points x 3 seeds = 108 runs
# of pipelines/paper_2p5d.yaml, each scored against the room's ground truth.
#
#   build/bin/strata sweep sweep# The two scan-matching front ends, each at three values of the param its result moves with
# most, on the two benchmark logs, with les/paper_2p5d.yaml, each scored against the room's ground truth.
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
    scene: scenes/paper_room.oop closure (slam.pose_graph)ÆÆÆÆÆÆÆÆÆÆÆÆÆÆÆÆs/paper_ablation.yaml --out out/ablati•••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••••on -j 2
#
# The headline figures are eval_fused'ÆÆÆÆÆÆÆÆyaml
    seeds: [1, 2, 3]
    set:
      - log.path={data}
      - eval_fused.ground_truth={data}/ground_truth.yaml
      - ÆÆÆÆÆÆÆÆeÆÆÆÆÆÆÆÆÆÆval_laser.ground_truth={data}/ground_truthÆÆ