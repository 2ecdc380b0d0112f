# The two scan-matching front ends, each at three values of the param its result moves with
# most, on the two benchmark logs, with loop closure (slam.pose_graph) behind them; scored with
# the relations metric of Kummerle et al. 2009 (eval_slam: the final trajectory; eval_frontend:
# the front end alone). 6 points x 2 logs = 12 runs of pipelines/intel_slam.yaml (the MIT CSAIL
# dataset swaps its driver for driver.carmen: one base pipeline for both).
#
#   build/bin/strata sweep sweeps/slam_matchers.yaml --out out/slam_matchers -j 2
#
# slam.correlative: likelihood_sigma, the width of the Gaussian each map point spreads (the
# match's basin and its precision at once); slam.icp: huber_delta, the residual beyond which a
# correspondence counts linearly (how much the few wrong pairs pull).
sweep: slam-matchers
version: 1
pipeline: pipelines/intel_slam.yaml
datasets:
  - name: intel
    path: ../shared/data/intel/intel.bag
    set:
      - log.path={data}
      - eval_slam.ground_truth=../shared/data/intel/intel.relations
      - eval_frontend.ground_truth=../shared/data/intel/intel.relations
  - name: mit_csail
    path: ../shared/data/mit-csail/mit-csail.clf
    set:
      - log.type=driver.carmen
      - log.path={data}
      - log.laser=auto
      - eval_slam.ground_truth=../shared/data/mit-csail/mit-csail.relations
      - eval_frontend.ground_truth=../shared/data/mit-csail/mit-csail.relations
axes:
  - name: frontend
    variants:
      - name: correlative-sigma0.05
      - name: correlative-sigma0.03
        set: [slam.likelihood_sigma=0.03]
      - name: correlative-sigma0.10
        set: [slam.likelihood_sigma=0.10]
      - name: icp-huber0.015
        set: [slam.type=slam.icp]
      - name: icp-huber0.005
        set: [slam.type=slam.icp, slam.huber_delta=0.005]
      - name: icp-huber0.05
        set: [slam.type=slam.icp, slam.huber_delta=0.05]
